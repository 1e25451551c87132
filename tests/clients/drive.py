"""Drives the real binary through the Python client that
openapi-python-client generated from openapi.yaml (tests/clients/run):
a museum session answered to its outcome, a session of a museum scenario
answered to its outcome, and an invalid request whose 422 parses into
`ValidationProblem` with the field it points at. Every body comes back
as one of the generated models, never as raw JSON.

Usage: PYTHONPATH=target/clients python tests/clients/drive.py BINARY
"""

import json
import os
import socket
import subprocess
import sys
import tempfile
import time

from python import Client
from python.api.scenarios import create_scenario, get_scenario
from python.api.sessions import (
    change_answer,
    create_session,
    get_policy,
    get_query,
    get_session,
    post_answer,
    withdraw_answer,
)
from python.models import (
    NextQuery,
    NotSureAnswerRequest,
    Scenario,
    ScenarioRequest,
    ScenarioSessionRequest,
    Session,
    SessionRequest,
    SureAnswerRequest,
    SureChange,
    ValidationProblem,
)

EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "..", "examples")


def museum():
    with open(os.path.join(EXAMPLES, "museum", "robot.json")) as f:
        robot = json.load(f)
    with open(os.path.join(EXAMPLES, "museum", "humans.json")) as f:
        humans = json.load(f)
    return {"robot": robot, "humans": humans}


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def expect(value, kind, what):
    if not isinstance(value, kind):
        sys.exit(f"{what}: expected a {kind.__name__}, got {value!r}")
    return value


def answered(client, session, truth):
    """Answers `session` from its questions until it finishes; its body."""
    first = True
    while True:
        query = get_query.sync(client=client, id=session.id)
        if not isinstance(query, NextQuery):
            break
        if first:
            # Not sure at first, taken back, then not sure again and changed:
            # every form of answer and change, parsed into its models.
            unsure = NotSureAnswerRequest(state=query.state, not_sure=True)
            body = expect(post_answer.sync(client=client, id=session.id, body=unsure), Session, "not sure")
            if body.answers[-1].to_dict() != {"state": query.state, "not_sure": True}:
                sys.exit(f"not sure was recorded as {body.answers[-1].to_dict()}")
            expect(withdraw_answer.sync(client=client, id=session.id, state=query.state), Session, "a withdrawal")
            expect(post_answer.sync(client=client, id=session.id, body=unsure), Session, "not sure again")
            change = SureChange(is_subgoal=query.state in truth)
            expect(change_answer.sync(client=client, id=session.id, state=query.state, body=change), Session, "a change")
            first = False
            continue
        answer = SureAnswerRequest(state=query.state, is_subgoal=query.state in truth)
        expect(post_answer.sync(client=client, id=session.id, body=answer), Session, "an answer")
    body = expect(get_session.sync(client=client, id=session.id), Session, "the session")
    if str(body.status) != "finished":
        sys.exit(f"session {body.id} ended {body.status}")
    return body


def main(binary):
    port = free_port()
    with tempfile.TemporaryDirectory() as dir:
        database = "sqlite://" + os.path.join(dir, "clients.db")
        service = subprocess.Popen(
            [binary, "serve", "--addr", f"127.0.0.1:{port}", "--database", database],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        try:
            run(Client(base_url=f"http://127.0.0.1:{port}", timeout=30.0))
        finally:
            service.terminate()
            service.wait()


def wait_up(client):
    for _ in range(200):
        try:
            client.get_httpx_client().get("/healthz")
            return
        except Exception:
            time.sleep(0.05)
    sys.exit("the service did not start")


def run(client):
    wait_up(client)
    created = create_session.sync(client=client, body=SessionRequest.from_dict(museum()))
    created = expect(created, Session, "a created session")
    computed = expect(get_session.sync(client=client, id=created.id, wait=25), Session, "a read")
    finished = answered(client, computed, {"bridge"})
    outcome = get_policy.sync(client=client, id=finished.id)
    if outcome is None or isinstance(outcome, ValidationProblem):
        sys.exit(f"no policy for {finished.id}: {outcome!r}")
    print(f"a session: {len(finished.answers)} answers, outcome {type(outcome).__name__}: ok")

    scenario = create_scenario.sync(client=client, body=ScenarioRequest.from_dict(museum()))
    scenario = expect(scenario, Scenario, "a created scenario")
    scenario = expect(get_scenario.sync(client=client, id=scenario.id, wait=25), Scenario, "a scenario")
    joined = create_session.sync(client=client, body=ScenarioSessionRequest(scenario=scenario.id))
    joined = expect(joined, Session, "a session of the scenario")
    finished = answered(client, joined, set())
    scenario = expect(get_scenario.sync(client=client, id=scenario.id), Scenario, "the scenario")
    figures = scenario.stats.conditions[0]
    if figures.finished != 1 or figures.questions.mean != len(finished.answers):
        sys.exit(f"the scenario's figures do not count the session: {figures!r}")
    print(f"a scenario session: {len(finished.answers)} answers, the figures count it: ok")

    body = museum()
    body["humans"][0]["transitions"][0]["outcomes"] = {"nowhere": 1.0}
    refused = create_session.sync(client=client, body=SessionRequest.from_dict(body))
    refused = expect(refused, ValidationProblem, "an invalid request")
    pointers = [e.pointer for e in refused.errors]
    if not any(p.startswith("/humans/0/transitions/0/outcomes") for p in pointers):
        sys.exit(f"the 422 points elsewhere: {pointers}")
    print(f"a 422: ValidationProblem at {pointers[0]}: ok")


main(os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "target/debug/implicit-goals"))
