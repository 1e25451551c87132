"""A whole session with a callback that answers each question."""

from __future__ import annotations

from typing import Callable, List, Optional

from .client import Client, Json


def run_session(
    client: Client,
    robot: Json,
    humans: List[Json],
    answer: Callable[[Json], Optional[bool]],
    options: Optional[Json] = None,
) -> Json:
    """Creates a session and asks `answer(question)` each question (the
    `next_query` object: `state`, `label`, `question`, `explanation`, ...)
    until it is finished: `True` for yes, `False` for no, `None` for not
    sure. Returns the finished session; its `outcome` holds the policy.
    A failed session is a `RuntimeError` with its `failure`."""
    session = client.wait_computed(client.create_session(robot, humans, options)["id"])
    while session["status"] == "awaiting_answer":
        query = session["next_query"]
        said = answer(query)
        if said is None:
            session = client.answer(session["id"], query["state"], not_sure=True)
        else:
            session = client.answer(session["id"], query["state"], is_subgoal=bool(said))
    if session["status"] != "finished":
        raise RuntimeError(f"session {session['id']} {session['status']}: {session.get('failure')}")
    return session
