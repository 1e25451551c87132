"""Reads two scrapes of GET /metrics with prometheus_client's parser (the
text format as Prometheus reads it) and checks that every metric the
service lists is there and that the counters moved with the traffic
between them.

Usage: python tests/stats/check_metrics.py BEFORE.txt AFTER.txt EXPECTED.json
EXPECTED: {"requests": [[method, route, status, at least], ...],
           "answers": at least, "refits": at least, "absent": [label values
           no series may carry]}
"""

import importlib.metadata
import json
import sys

from prometheus_client.parser import text_string_to_metric_families

FAMILIES = {
    "http_requests": "counter",
    "http_request_duration_seconds": "histogram",
    "implicit_goals_sessions": "gauge",
    "implicit_goals_computations_running": "gauge",
    "implicit_goals_computation_phase_seconds": "histogram",
    "implicit_goals_answers_committed": "counter",
    "implicit_goals_commit_batch_size": "histogram",
    "implicit_goals_planner_cache": "counter",
    "implicit_goals_refits": "counter",
}


def parse(path):
    with open(path) as f:
        families = {family.name: family for family in text_string_to_metric_families(f.read())}
    values = {}
    for family in families.values():
        for sample in family.samples:
            values[(sample.name, tuple(sorted(sample.labels.items())))] = sample.value
    return families, values


def total(values, name, **labels):
    return sum(v for (n, ls), v in values.items() if n == name and labels.items() <= dict(ls).items())


def main():
    before_path, after_path, expected_path = sys.argv[1:4]
    _, before = parse(before_path)
    families, after = parse(after_path)
    with open(expected_path) as f:
        expected = json.load(f)
    for name, kind in FAMILIES.items():
        if name not in families:
            sys.exit(f"no {name} in the scrape: {sorted(families)}")
        if families[name].type != kind:
            sys.exit(f"{name} is a {families[name].type}, not a {kind}")
    for method, route, status, least in expected["requests"]:
        labels = {"method": method, "route": route, "status": status}
        moved = total(after, "http_requests_total", **labels) - total(before, "http_requests_total", **labels)
        if moved < least:
            sys.exit(f"http_requests_total{labels} moved by {moved}, not at least {least}")
        durations = total(after, "http_request_duration_seconds_count", method=method, route=route)
        if durations < least:
            sys.exit(f"http_request_duration_seconds{{{method} {route}}} counts {durations}")
    for name, least in [("implicit_goals_answers_committed_total", expected["answers"]),
                        ("implicit_goals_refits_total", expected["refits"])]:
        moved = total(after, name) - total(before, name)
        if moved < least:
            sys.exit(f"{name} moved by {moved}, not at least {least}")
    if total(after, "implicit_goals_sessions", status="finished") < 1:
        sys.exit("no finished session counted by status")
    for (name, labels), _ in after.items():
        for _, value in labels:
            if value in expected["absent"]:
                sys.exit(f"{name} has a series labelled {value!r}: a scanner could make series")
    version = importlib.metadata.version("prometheus-client")
    print(f"{len(after)} series read with prometheus_client {version}: every metric there, the counters moved")


if __name__ == "__main__":
    main()
