"""A session request with N candidates the robot cannot honour: human model
i walks start -> c<i> -> goal, the robot walks start -> goal. Every candidate
is in B0, so the session asks about each of them and answering "no" to all
N keeps it open until the last one: N committed answers per session."""
import json
import sys

n = int(sys.argv[1])
states = ["start", "goal"] + [f"c{i}" for i in range(n)]
robot = {
    "states": states,
    "start": "start",
    "goals": ["goal"],
    "transitions": [{"from": "start", "action": "go", "outcomes": {"goal": 1.0}}]
    + [{"from": f"c{i}", "action": "go", "outcomes": {"goal": 1.0}} for i in range(n)],
}
humans = [
    {
        "transitions": [
            {"from": "start", "action": "go", "outcomes": {f"c{i}": 1.0}},
            {"from": f"c{i}", "action": "go", "outcomes": {"goal": 1.0}},
        ]
    }
    for i in range(n)
]
print(json.dumps({"robot": robot, "humans": humans}))
