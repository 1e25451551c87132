"""The package against the real service: whole sessions, every route, the
errors as exceptions, and a model built from gymnasium's FrozenLake."""

import json

import gymnasium
import pytest

from implicit_goals import Client, ProblemError, from_gymnasium, run_session


@pytest.mark.parametrize("name,truth", [("museum", {"bridge"}), ("museum", set()), ("grid", {"r0c2"})])
def test_run_session_asks_what_solve_asks(client, example, solve, name, truth):
    robot, humans = example(name)
    asked = []

    def answer(query):
        assert query["question"] == f"Do you want the route to pass through {query['label']}?"
        asked.append(query["state"])
        return query["state"] in truth

    session = run_session(client, robot, humans, answer)
    queries, outcome = solve(name, truth)
    assert asked == queries
    assert session["outcome"] == outcome
    assert client.policy(session["id"]) == outcome


def test_not_sure_changes_and_withdrawals(client, example):
    robot, humans = example("museum")
    said = iter([None, False])
    session = run_session(client, robot, humans, lambda q: next(said, True))
    first = session["answers"][0]
    assert first == {"state": first["state"], "not_sure": True}
    client.session(session["id"])
    changed = client.change_answer(session["id"], first["state"], is_subgoal=True,
                                   if_match=client.last_headers["etag"])
    assert {"state": first["state"], "is_subgoal": True} in changed["answers"]
    withdrawn = client.withdraw_answer(session["id"], first["state"])
    assert all(a["state"] != first["state"] for a in withdrawn["answers"])
    with pytest.raises(ValueError):
        client.answer(session["id"], first["state"])
    with pytest.raises(ProblemError) as stale:
        client.change_answer(session["id"], first["state"], not_sure=True, if_match='"stale"')
    assert stale.value.status == 412


def test_every_session_route(client, example):
    robot, humans = example("museum")
    created = client.create_session(robot, humans, {"question_price": 0.01}, idempotency_key="py-1")
    assert client.create_session(robot, humans, {"question_price": 0.01}, idempotency_key="py-1")["id"] == created["id"]
    body = client.wait_computed(created["id"])
    assert body["options"]["question_price"] == 0.01
    assert body["expected_cost"]["value"] > 0
    etag = client.last_headers["etag"]
    assert client.session_if_changed(created["id"], etag, wait=1) is None
    query = client.query(created["id"], wait=5)
    assert query == body["next_query"]
    questions = client.questions(created["id"])
    assert [q["state"] for q in questions] == [c["state"] for c in body["candidates"]]
    assert client.request(created["id"])["robot"] == robot
    with pytest.raises(ProblemError) as early:
        client.policy(created["id"])
    assert early.value.status == 409
    while body["status"] == "awaiting_answer":
        body = client.answer(created["id"], body["next_query"]["state"], is_subgoal=False, response_ms=900)
    events = list(client.events(created["id"]))
    assert events[-1].name == "outcome" and events[-1].data == body["outcome"]
    client.delete_session(created["id"])
    with pytest.raises(ProblemError) as gone:
        client.session(created["id"])
    assert gone.value.status == 404


def test_every_scenario_route(client, example):
    robot, humans = example("museum")
    created = client.create_scenario(robot, humans, name="museum study", learn=True, refit_every=1)
    scenario = client.scenario(created["id"], wait=25)
    assert scenario["status"] == "awaiting_answer", scenario
    assert client.scenario_request(created["id"])["robot"] == robot
    assert client.join_view(created["id"])["name"] == "museum study"
    joined = client.join(created["id"], participant="p-1", attributes={"study": "pilot"})
    person = Client(client.base_url, token=joined["session_key"])
    session = person.session(joined["id"])
    while session["status"] == "awaiting_answer":
        session = person.answer(joined["id"], session["next_query"]["state"], is_subgoal=True)
    with pytest.raises(ProblemError) as not_theirs:
        person.scenario(created["id"])
    assert not_theirs.value.status in (401, 403)
    rows = client.scenario_rows(created["id"])
    assert [row["participant"] for row in rows] == ["p-1"]
    assert client.scenario_csv(created["id"]).splitlines()[0].startswith("id,")
    answers = client.scenario_rows(created["id"], shape="answers")
    assert len(answers) == len(session["answers"])
    assert "version" in client.scenario_prior(created["id"])
    first = next(iter(client.scenario_events(created["id"])))
    assert first.data["id"] == created["id"]
    old_key = scenario["join_key"]
    assert client.replace_join_key(created["id"])["join_key"] != old_key
    assert client.close_scenario(created["id"])["closed_at"] is not None
    with pytest.raises(ProblemError) as closed:
        client.join(created["id"], participant="p-2")
    assert closed.value.status == 409
    client.delete_scenario(created["id"])


def test_the_service_routes(client):
    assert client.healthz()
    assert client.readyz()
    assert "http_requests_total" in client.metrics()
    assert client.openapi().startswith("openapi: 3.1")


def test_errors_are_exceptions_with_the_problem(client, example, base_url):
    robot, humans = example("museum")
    with pytest.raises(ProblemError) as bad:
        client.create_session(robot, humans, {"discount": 1.5})
    assert bad.value.status == 422
    assert bad.value.errors[0]["pointer"] == "/options/discount"
    assert bad.value.problem["type"]
    with pytest.raises(ProblemError) as unknown:
        client.session("no-such-session")
    assert unknown.value.status == 404
    with pytest.raises(ProblemError) as anonymous:
        Client(base_url).create_session(robot, humans)
    assert anonymous.value.status == 401


def test_frozenlake_from_gymnasium(client):
    slippery = gymnasium.make("FrozenLake-v1", map_name="4x4", is_slippery=True)
    robot = from_gymnasium(slippery)
    # The form is the one json.dumps(env.unwrapped.P) writes.
    assert robot["gymnasium"]["P"] == json.loads(json.dumps(slippery.unwrapped.P))
    assert robot["gymnasium"]["start"] == 0
    humans = [from_gymnasium(gymnasium.make("FrozenLake-v1", map_name="4x4", is_slippery=False))]
    session = run_session(client, robot, humans, lambda query: False)
    assert session["candidates"], session
    assert session["outcome"]["kind"] in ("achievable", "infeasible")
    tabular = client.request(session["id"], models="tabular")
    assert len(tabular["robot"]["states"]) == 16


def test_the_readme_example_runs(base_url, monkeypatch):
    """README's "From Python", as written, answering no to every question."""
    import builtins
    import os
    import re

    root = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
    with open(os.path.join(root, "README.md")) as f:
        readme = f.read()
    section = readme[readme.index("## From Python"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    asked, printed = [], []
    monkeypatch.chdir(root)
    monkeypatch.setattr(builtins, "input", lambda prompt: asked.append(prompt) or "n")
    monkeypatch.setattr(builtins, "print", lambda *values: printed.append(values))
    # The service here has an operator's token; the README's has none.
    code = code.replace('Client("http://127.0.0.1:8080")', "Client(BASE, token=TOKEN)")
    exec(code, {"BASE": base_url, "TOKEN": "python-client-token"})
    assert asked and all(p.startswith("Do you want the route to pass through ") for p in asked)
    assert printed[-1][0][0] == "your hotel" and printed[-1][0][-1] == "the museum"
