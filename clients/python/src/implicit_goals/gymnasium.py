"""Models from gymnasium's toy-text environments."""

from __future__ import annotations

from typing import Any, List, Optional

from .client import Json


def from_gymnasium(env: Any, start: Optional[int] = None, states: Optional[List[Any]] = None) -> Json:
    """The model of a toy-text environment (FrozenLake, Taxi, CliffWalking,
    ...) from its transition table `env.unwrapped.P`: the service's
    `{"gymnasium": {"P", "start"}}` form, whose goals are the states a
    terminating transition with a reward above 0 enters. `start` defaults
    to the state `env.reset(seed=0)` starts in; `states`, ids or `{"id",
    "label"}` objects, name the states."""
    table = env.unwrapped.P
    P = {
        str(state): {
            str(action): [[float(p), int(to), float(reward), bool(done)] for p, to, reward, done in outcomes]
            for action, outcomes in actions.items()
        }
        for state, actions in table.items()
    }
    if start is None:
        start = int(env.reset(seed=0)[0])
    model: Json = {"P": P, "start": start}
    if states is not None:
        model["states"] = states
    return {"gymnasium": model}
