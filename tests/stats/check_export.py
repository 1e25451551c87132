"""Recomputes, with scipy, a scenario's per-condition figures from its CSV
export alone: for each condition its sessions, finished and abandoned
counts, the mean, standard deviation (ddof 1) and Student's t 95% interval
of the questions of its finished sessions, the median time to answer their
asked questions, and their outcomes; and Welch's 95% interval of each
condition's mean minus the first's. Compares them with the scenario body's
`stats.conditions` and `stats.comparison`, and exits 1 at the first that
differs by more than 1e-9 relative.

Usage: python tests/stats/check_export.py SESSIONS.csv ANSWERS.csv SCENARIO.json
(SESSIONS.csv: `?status=all`; ANSWERS.csv: `?shape=answers`.)
"""

import csv
import json
import math
import sys

import numpy as np
import scipy
from scipy import stats

from check import close


def interval(x):
    if len(x) < 2:
        return None, None
    sd = float(x.std(ddof=1))
    if sd == 0:
        return sd, (float(x.mean()),) * 2
    low, high = stats.t.interval(0.95, len(x) - 1, loc=x.mean(), scale=sd / math.sqrt(len(x)))
    return sd, (float(low), float(high))


def main():
    sessions_csv, answers_csv, scenario_json = sys.argv[1:4]
    with open(sessions_csv, newline="") as f:
        sessions = list(csv.DictReader(f))
    with open(answers_csv, newline="") as f:
        answers = list(csv.DictReader(f))
    with open(scenario_json) as f:
        body = json.load(f)
    finished_ids = {s["id"] for s in sessions if s["status"] == "finished"}
    reported = body["stats"]["conditions"]
    names = [c["name"] for c in body["conditions"]]
    if [c["name"] for c in reported] != names:
        sys.exit(f"stats.conditions name {[c['name'] for c in reported]}, not {names}")
    questions = {}
    compared = 0
    for ours in reported:
        name = ours["name"]
        mine = [s for s in sessions if s["condition"] == name]
        finished = [s for s in mine if s["status"] == "finished"]
        for what, count in [
            ("sessions", len(mine)),
            ("finished", len(finished)),
            ("abandoned", sum(s["status"] == "abandoned" for s in mine)),
        ]:
            if ours[what] != count:
                sys.exit(f"{name} {what}: ours {ours[what]}, the export {count}")
        x = np.array([float(s["questions"]) for s in finished])
        questions[name] = x
        close(ours["questions"]["mean"], float(x.mean()) if len(x) else None, f"{name} mean")
        sd, ci = interval(x)
        close(ours["questions"]["sd"], sd, f"{name} sd")
        for k in (0, 1):
            got = ours["questions"]["ci95"]
            close(got and got[k], ci and ci[k], f"{name} ci95[{k}]")
        times = [
            float(a["response_ms"])
            for a in answers
            if a["condition"] == name
            and a["session"] in finished_ids
            and a["asked"] == "true"
            and a["response_ms"] != ""
        ]
        close(
            ours["response_ms"]["median"],
            float(np.median(times)) if times else None,
            f"{name} median response",
        )
        for kind in ("achievable", "infeasible"):
            count = sum(s["outcome_kind"] == kind for s in finished)
            if ours["outcomes"][kind] != count:
                sys.exit(f"{name} {kind}: ours {ours['outcomes'][kind]}, the export {count}")
        compared += 1
    comparison = body["stats"]["comparison"]
    if [c["condition"] for c in comparison] != names[1:]:
        sys.exit(f"stats.comparison is of {[c['condition'] for c in comparison]}, not {names[1:]}")
    a = questions[names[0]]
    for entry in comparison:
        b = questions[entry["condition"]]
        if entry["against"] != names[0]:
            sys.exit(f"{entry} is not against {names[0]}")
        if len(a) < 1 or len(b) < 1:
            close(entry["difference"], None, f"{entry['condition']} difference")
            continue
        close(entry["difference"], float(b.mean() - a.mean()), f"{entry['condition']} difference")
        if len(a) < 2 or len(b) < 2:
            close(entry["df"], None, f"{entry['condition']} df")
            continue
        if a.var(ddof=1) == 0 and b.var(ddof=1) == 0:
            d = float(b.mean() - a.mean())
            if entry["df"] is not None or entry["ci95"] != [d, d]:
                sys.exit(f"{entry}: samples that do not vary")
            continue
        result = stats.ttest_ind(b, a, equal_var=False)
        ci = result.confidence_interval(0.95)
        close(entry["df"], float(result.df), f"{entry['condition']} df")
        close(entry["ci95"][0], float(ci.low), f"{entry['condition']} Welch low")
        close(entry["ci95"][1], float(ci.high), f"{entry['condition']} Welch high")
        compared += 1
    print(
        f"{compared} conditions and comparisons recomputed from the export "
        f"({len(sessions)} sessions) with scipy {scipy.__version__}: the same"
    )


main()
