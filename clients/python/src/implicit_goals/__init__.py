"""A client for the implicit-goals service: finds the places a person
wants a route to pass but never said, asking the fewest questions.

    from implicit_goals import Client, run_session
    client = Client("http://127.0.0.1:8080")
    session = run_session(client, robot, humans, lambda q: input(q["question"] + " ") == "y")
    print(session["outcome"]["route"])
"""

from .client import Client, Event, Json, ProblemError
from .gymnasium import from_gymnasium
from .sessions import run_session

__all__ = ["Client", "Event", "Json", "ProblemError", "from_gymnasium", "run_session"]
