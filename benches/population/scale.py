"""Scale of a computed scenario through HTTP, against one release serve
process on a fresh SQLite database: session creations per second and
committed answers per second (both from wrk, 16 connections), and the
time and server CPU from POST to the first question for a session of a
computed scenario against a session computed from scratch on the same
models.

Usage: scale.py BINARY SECONDS CONNECTIONS DOMAIN_DIR...
"""
import json, os, re, shutil, sqlite3, subprocess, sys, tempfile, time

sys.path.insert(0, os.path.dirname(__file__))
from population import Client, computed_scenario, free_port, start_server

here = os.path.dirname(os.path.abspath(__file__))
binary, seconds, connections = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
domains = sys.argv[4:]
ANSWER_SESSIONS, CANDIDATES, REPEATS = 2000, 40, 100


def cpu_seconds(pid):
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def wrk(script, url, env):
    out = subprocess.run(["wrk", "-t", "2", "-c", str(connections), "-d", f"{seconds}s", "--latency", "-s", script, url],
                         env=dict(os.environ, **env), capture_output=True, text=True, check=True).stdout
    requests = int(re.search(r"(\d+) requests in", out).group(1))
    non2xx = re.search(r"Non-2xx or 3xx responses: (\d+)", out)
    lat = dict(re.findall(r"^\s+(50|99)%\s+(\S+)", out, re.M))
    return requests, int(non2xx.group(1)) if non2xx else 0, lat, out


work = tempfile.mkdtemp()
port = free_port()
server = start_server(binary, work, port)
url = f"http://127.0.0.1:{port}"
client = Client(port)
result = {}
try:
    # Sequential creations of sessions of one scenario (the first domain's),
    # at the start and after each phase below.
    def creation_cost(scenario, n=200):
        c0, t0 = cpu_seconds(server.pid), time.perf_counter()
        for _ in range(n):
            client.call("POST", "/v1/sessions", {"scenario": scenario})
        return round((time.perf_counter() - t0) / n * 1000, 3), round((cpu_seconds(server.pid) - c0) / n * 1000, 3)

    result["sequential_creation"] = []

    def sequential_creation():
        stored = sqlite3.connect(f"{work}/s.db").execute("SELECT COUNT(*) FROM sessions").fetchone()[0]
        ms, cpu_ms = creation_cost(first)
        result["sequential_creation"].append({"stored_sessions": stored, "ms": ms, "cpu_ms": cpu_ms})

    models = {"robot": json.load(open(f"{domains[0]}/robot.json")), "humans": json.load(open(f"{domains[0]}/humans.json"))}
    first = computed_scenario(client, models, False)["id"]
    sequential_creation()

    # POST to the first question, one at a time.
    result["first_question"] = []
    for d in domains:
        models = {"robot": json.load(open(f"{d}/robot.json")), "humans": json.load(open(f"{d}/humans.json"))}
        scenario = computed_scenario(client, models, False)["id"]
        row = {"domain": os.path.basename(os.path.normpath(d))}
        # Interleaved, so that both see the same number of stored sessions.
        spent = {"scenario": [0.0, 0.0], "scratch": [0.0, 0.0]}
        for _ in range(REPEATS):
            for how in ("scenario", "scratch"):
                c0, t0 = cpu_seconds(server.pid), time.perf_counter()
                s = client.call("POST", "/v1/sessions", {"scenario": scenario} if how == "scenario" else models)
                while not s.get("next_query") and s["status"] != "finished":
                    s = client.call("GET", f"/v1/sessions/{s['id']}?wait=25")
                spent[how][0] += time.perf_counter() - t0
                spent[how][1] += cpu_seconds(server.pid) - c0
        for how, (wall, cpu) in spent.items():
            row[f"{how}_ms"] = round(wall / REPEATS * 1000, 3)
            row[f"{how}_cpu_ms"] = round(cpu / REPEATS * 1000, 3)
        row["wall_ratio"] = round(row["scratch_ms"] / row["scenario_ms"], 1)
        row["cpu_ratio"] = round(row["scratch_cpu_ms"] / row["scenario_cpu_ms"], 1) if row["scenario_cpu_ms"] else None
        result["first_question"].append(row)
    sequential_creation()
    # A scenario whose 40 candidates are all unachievable: every session
    # asks about each of them, so "no" answers keep it open.
    model = json.loads(subprocess.run([sys.executable, f"{here}/../http/model.py", str(CANDIDATES)],
                                      capture_output=True, text=True, check=True).stdout)
    scenario = computed_scenario(client, model, False)["id"]
    time.sleep(1)
    c0 = cpu_seconds(server.pid)
    n, bad, lat, _ = wrk(f"{here}/create.lua", url, {"SCENARIO": scenario})
    c1 = cpu_seconds(server.pid)
    result["creations"] = {"per_s": round(n / seconds), "non_201": bad, "p50": lat.get("50"), "p99": lat.get("99"),
                           "server_cpu_pct": round((c1 - c0) / seconds * 100)}

    ids = [client.call("POST", "/v1/sessions", {"scenario": scenario})["id"] for _ in range(ANSWER_SESSIONS)]
    with open(f"{work}/ids", "w") as f:
        f.write("\n".join(ids) + "\n")
    db = sqlite3.connect(f"{work}/s.db")
    before = db.execute("SELECT COUNT(*) FROM answers").fetchone()[0]
    time.sleep(1)
    c0 = cpu_seconds(server.pid)
    n, bad, lat, _ = wrk(f"{here}/../http/answers.lua", url,
                         {"SESSIONS": f"{work}/ids", "CANDIDATES": str(CANDIDATES), "THREADS": "2"})
    c1 = cpu_seconds(server.pid)
    committed = db.execute("SELECT COUNT(*) FROM answers").fetchone()[0] - before
    result["answers"] = {"per_s": round(committed / seconds), "requests": n, "non_2xx": bad,
                         "p50": lat.get("50"), "p99": lat.get("99"), "server_cpu_pct": round((c1 - c0) / seconds * 100)}

    sequential_creation()
finally:
    server.terminate()
    server.wait()
    shutil.rmtree(work, ignore_errors=True)
print(json.dumps(result, indent=1))
