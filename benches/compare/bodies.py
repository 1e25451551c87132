#!/usr/bin/env python3
"""Same-run A/B of response bodies: two builds of the service answer the
same requests, and every body they give must be the same once what is
new each run (ids, keys, times) is named by its order of appearance.

Usage: benches/compare/bodies.py OLD_BINARY NEW_BINARY [INSTANCES_DIR]

The requests: every example under examples/ and every robot/humans pair
under INSTANCES_DIR (from examples/dump_instances.rs), each as a session
under the optimal strategy and under query_all, answered to the end with
answers drawn from the state's name, with one refused answer on the way;
then a learning scenario of the museum with 16 people (refitted after
each, and waited for), its body, its
prior and its study data in every shape. All of it three times: under
the default budgets, and under budgets that move the strategy down its
tiers. Prints how many bodies were compared; exits 1 at the first
difference, showing it.
"""

import hashlib
import json
import os
import re
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

UUID = re.compile(r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}")
TIME = re.compile(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?(Z|[+-]\d\d:\d\d)")
KEY = re.compile(r'"(session_key|join_key|completion_code|code)":\s*"([^"]+)"')
MILLIS = re.compile(r'"(expires_at|abandons_at|response_ms|elapsed_ms)":\s*\d+')


class Normalizer:
    """Names each id, key and time by its order of appearance in one run."""

    def __init__(self):
        self.names = {}
        self.keys = {}

    def _name(self, kind, match):
        value = match.group(0)
        if value not in self.names:
            self.names[value] = f"<{kind}{len(self.names)}>"
        return self.names[value]

    def __call__(self, text):
        text = pending(text)
        text = UUID.sub(lambda m: self._name("id", m), text)
        # A key is named where it is given, and wherever it appears after.
        for match in KEY.finditer(text):
            self.keys.setdefault(match.group(2), f"<key{len(self.keys)}>")
        for key, name in self.keys.items():
            text = text.replace(key, name)
        text = TIME.sub("<time>", text)
        return MILLIS.sub(lambda m: f'"{m.group(1)}": <ms>', text)


def pending(text):
    """A body read while its computation may run: how far it has come is
    the worker's timing, not the build's."""
    try:
        body = json.loads(text)
    except ValueError:
        return text
    if isinstance(body, dict) and body.get("status") in ("queued", "computing"):
        body["status"], body["progress"] = "<pending>", "<pending>"
        return json.dumps(body)
    return text


class Server:
    def __init__(self, binary, work, flags):
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        self.url = f"http://127.0.0.1:{port}"
        self.log = open(os.path.join(work, "log"), "w")
        self.process = subprocess.Popen(
            [binary, "serve", "--addr", f"127.0.0.1:{port}", "--database", os.path.join(work, "s.db"), *flags],
            stdout=self.log, stderr=subprocess.STDOUT)
        for _ in range(300):
            try:
                urllib.request.urlopen(self.url + "/readyz", timeout=1)
                return
            except OSError:
                time.sleep(0.1)
        raise SystemExit(f"{binary} did not start")

    def call(self, method, path, body=None, accept="application/json"):
        data = None if body is None else json.dumps(body).encode()
        request = urllib.request.Request(self.url + path, data=data, method=method)
        request.add_header("accept", accept)
        if data is not None:
            request.add_header("content-type", "application/json")
        try:
            with urllib.request.urlopen(request, timeout=120) as response:
                return response.status, response.read().decode()
        except urllib.error.HTTPError as error:
            return error.code, error.read().decode()

    def stop(self):
        self.process.terminate()
        self.process.wait()


def wanted(state):
    """A yes or a no that depends on the state's name only."""
    return hashlib.sha256(state.encode()).digest()[0] % 2 == 0


def models():
    """(name, robot, humans) for every example and every dumped instance."""
    found = []
    examples = os.path.join(ROOT, "examples")
    for name in sorted(os.listdir(examples)):
        folder = os.path.join(examples, name)
        if os.path.isfile(os.path.join(folder, "robot.json")):
            found.append((name, folder))
    if len(sys.argv) > 3:
        folder = sys.argv[3]
        robots = sorted(f for f in os.listdir(folder) if f.endswith("robot.json"))
        for robot in robots:
            found.append((robot, folder, robot, robot.replace("robot.json", "humans.json")))
    for entry in found:
        name, folder = entry[0], entry[1]
        robot_file, humans_file = (entry[2], entry[3]) if len(entry) == 4 else ("robot.json", "humans.json")
        with open(os.path.join(folder, robot_file)) as f:
            robot = json.load(f)
        with open(os.path.join(folder, humans_file)) as f:
            humans = json.load(f)
        yield name, robot, humans


def computed(server, kind, id):
    """The body of a session or scenario once its computation ended."""
    while True:
        status, body = server.call("GET", f"/v1/{kind}/{id}?wait=25")
        if json.loads(body).get("status") not in ("queued", "computing"):
            return status, body
        time.sleep(0.05)


def answered(server, id, bodies):
    """Answers the session's questions to the end, one refused answer first."""
    bodies.append(server.call("POST", f"/v1/sessions/{id}/answers", {"state": "no such state", "is_subgoal": True}))
    for _ in range(200):
        status, body = server.call("GET", f"/v1/sessions/{id}/query")
        bodies.append((status, body))
        if status != 200:
            break
        state = json.loads(body)["state"]
        bodies.append(server.call("POST", f"/v1/sessions/{id}/answers", {"state": state, "is_subgoal": wanted(state)}))
    for path in ("", "/policy", "/questions"):
        bodies.append(server.call("GET", f"/v1/sessions/{id}{path}"))


def run(binary, flags):
    with tempfile.TemporaryDirectory() as work:
        server = Server(binary, work, flags)
        bodies = []
        try:
            for name, robot, humans in models():
                for strategy in ("optimal", "query_all"):
                    request = {"robot": robot, "humans": humans, "options": {"strategy": strategy}}
                    status, body = server.call("POST", "/v1/sessions", request)
                    bodies.append((status, body))
                    if status != 202:
                        continue
                    id = json.loads(body)["id"]
                    bodies.append(computed(server, "sessions", id))
                    answered(server, id, bodies)
            scenario(server, bodies)
        finally:
            server.stop()
        return bodies


def settled(server, sid):
    """Waits for the fit each finished session starts (refit_every 1), so
    that the next person joins under the same prior in both runs."""
    for _ in range(400):
        body = json.loads(server.call("GET", f"/v1/scenarios/{sid}")[1])
        if body["prior"]["sessions_used"] == body["stats"]["finished"]:
            return
        time.sleep(0.025)
    raise SystemExit("the scenario's prior did not settle")


def scenario(server, bodies):
    """A learning scenario of the museum: its people, its stats and its study data."""
    with open(os.path.join(ROOT, "examples", "museum", "robot.json")) as f:
        robot = json.load(f)
    with open(os.path.join(ROOT, "examples", "museum", "humans.json")) as f:
        humans = json.load(f)
    status, body = server.call("POST", "/v1/scenarios", {"robot": robot, "humans": humans, "name": "A/B", "learn": True, "refit_every": 1})
    bodies.append((status, body))
    sid = json.loads(body)["id"]
    bodies.append(computed(server, "scenarios", sid))
    for person in range(16):
        status, body = server.call("POST", "/v1/sessions", {"scenario": sid, "participant": f"p{person}"})
        bodies.append((status, body))
        id = json.loads(body)["id"]
        for _ in range(20):
            status, body = server.call("GET", f"/v1/sessions/{id}/query")
            if status != 200:
                break
            state = json.loads(body)["state"]
            bodies.append(server.call("POST", f"/v1/sessions/{id}/answers", {"state": state, "is_subgoal": wanted(f"{state}{person}")}))
        settled(server, sid)
    bodies.append(server.call("GET", f"/v1/scenarios/{sid}"))
    bodies.append(server.call("GET", f"/v1/scenarios/{sid}/prior"))
    for query in ("", "?status=all", "?shape=answers", "?participants=omit"):
        for accept in ("application/x-ndjson", "text/csv"):
            bodies.append(server.call("GET", f"/v1/scenarios/{sid}/sessions{query}", accept=accept))


# The default budgets, then budgets small enough that searches move down
# their tiers (reduced, then lookahead) and that the lookahead starts at once.
CONFIGURATIONS = ([], ["--max-knowledge-states", "40"], ["--max-exact-candidates", "3"])


def main():
    old, new = sys.argv[1], sys.argv[2]
    a, b = [], []
    for flags in CONFIGURATIONS:
        for binary, bodies in ((old, a), (new, b)):
            normalize = Normalizer()
            bodies.extend((status, normalize(body)) for status, body in run(binary, flags))
    if len(a) != len(b):
        raise SystemExit(f"the builds gave {len(a)} and {len(b)} bodies")
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            print(f"body {i} differs:\n--- old ({x[0]})\n{x[1][:2000]}\n--- new ({y[0]})\n{y[1][:2000]}")
            raise SystemExit(1)
    statuses = {}
    for status, _ in a:
        statuses[status] = statuses.get(status, 0) + 1
    tally = ", ".join(f"{n} × {status}" for status, n in sorted(statuses.items()))
    print(f"{len(a)} bodies compared ({tally}): identical")


if __name__ == "__main__":
    main()
