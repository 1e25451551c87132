"""Scale of a computed scenario through HTTP, against release `serve`
processes on a fresh database of each store: session creations per second
and committed answers per second (both from wrk, at each connection
count), each as the operator and as participants (joins with the join key,
answers with each session's key, the same run), and the time and server CPU from POST to the first question for a
session of a computed scenario against a session computed from scratch on
the same models.

Usage: scale.py BINARY SECONDS CONNECTIONS STORES PROCESSES DOMAIN_DIR...
  CONNECTIONS  comma-separated wrk connection counts, e.g. 16,64
  STORES       comma-separated: sqlite, postgres
  PROCESSES    comma-separated process counts on PostgreSQL, e.g. 1,2
               (SQLite is one process)

PostgreSQL is a throwaway cluster started here (Debian's initdb and
pg_ctl under /usr/lib/postgresql/*/bin, run as the `postgres` user when
this runs as root), with fsync on as deployed; every run gets a database
of its own. With several processes on one database, each wrk (2 threads,
CONNECTIONS / PROCESSES connections) hits its own process at the same
time and the rates are summed. Prints one JSON object.
"""
import http.client, json, os, re, shutil, sqlite3, subprocess, sys, tempfile, time

sys.path.insert(0, os.path.dirname(__file__))
from population import Client, computed_scenario, free_port
import servers as serving
from servers import Postgres, cpu_seconds

here = os.path.dirname(os.path.abspath(__file__))
binary, seconds = sys.argv[1], int(sys.argv[2])
connection_counts = [int(c) for c in sys.argv[3].split(",")]
stores = sys.argv[4].split(",")
pg_processes = [int(p) for p in sys.argv[5].split(",")]
domains = sys.argv[6:]
ANSWER_SESSIONS, CANDIDATES, REPEATS = 2000, 40, 100


def start_server(work, database, port, index):
    return serving.start_server(binary, f"{work}/log{index}", database, port)


def wrk_start(script, url, connections, env):
    return subprocess.Popen(["wrk", "-t", "2", "-c", str(connections), "-d", f"{seconds}s", "--latency", "-s", script,
                             url], env=dict(os.environ, **env), stdout=subprocess.PIPE, text=True)


def wrk_result(p):
    out = p.communicate()[0]
    if p.returncode:
        raise RuntimeError(f"wrk failed: {out}")
    requests = int(re.search(r"(\d+) requests in", out).group(1))
    non2xx = re.search(r"Non-2xx or 3xx responses: (\d+)", out)
    errors = re.search(r"Socket errors: (.*)", out)
    lat = dict(re.findall(r"^\s+(50|99)%\s+(\S+)", out, re.M))
    return {"requests": requests, "non_2xx": int(non2xx.group(1)) if non2xx else 0, "p50": lat.get("50"),
            "p99": lat.get("99"), "socket_errors": errors.group(1) if errors else None}


def run(store, processes):
    """One fresh database of `store` and `processes` serve processes on it."""
    work = tempfile.mkdtemp()
    if store == "sqlite":
        database = f"sqlite://{work}/s.db"
        db = sqlite3.connect(f"{work}/s.db", timeout=30)
        count = lambda table: db.execute(f"SELECT COUNT(*) FROM {table}").fetchone()[0]
        store_cpu = lambda: 0.0
    else:
        name = pg.fresh_database()
        database = f"postgres://postgres@127.0.0.1:{pg.port}/{name}"
        count = lambda table: int(pg.sql(name, f"SELECT COUNT(*) FROM {table}"))
        store_cpu = pg.cpu
    ports = [free_port() for _ in range(processes)]
    servers = []
    result = {"store": store, "processes": processes}
    try:
        for i, port in enumerate(ports):
            servers.append(start_server(work, database, port, i))
        result["ready_at"] = time.strftime("%H:%M:%S", time.gmtime())
        client = Client(ports[0])
        server_cpu = lambda: sum(cpu_seconds(s.pid) for s in servers)

        # Sequential creations of sessions of one scenario (the first
        # domain's), at the start and after each phase below.
        def sequential_creation(scenario, n=200):
            stored = count("sessions")
            c0, t0 = server_cpu(), time.perf_counter()
            for _ in range(n):
                client.call("POST", "/v1/sessions", {"scenario": scenario})
            result["sequential_creation"].append({"stored_sessions": stored,
                                                  "ms": round((time.perf_counter() - t0) / n * 1000, 3),
                                                  "cpu_ms": round((server_cpu() - c0) / n * 1000, 3)})

        result["sequential_creation"] = []
        models = {"robot": json.load(open(f"{domains[0]}/robot.json")),
                  "humans": json.load(open(f"{domains[0]}/humans.json"))}
        first = computed_scenario(client, models, False)["id"]
        sequential_creation(first)

        if processes == 1:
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
                        c0, t0 = server_cpu(), time.perf_counter()
                        s = client.call("POST", "/v1/sessions", {"scenario": scenario} if how == "scenario" else models)
                        while not s.get("next_query") and s["status"] != "finished":
                            s = client.call("GET", f"/v1/sessions/{s['id']}?wait=25")
                        spent[how][0] += time.perf_counter() - t0
                        spent[how][1] += server_cpu() - c0
                for how, (wall, cpu) in spent.items():
                    row[f"{how}_ms"] = round(wall / REPEATS * 1000, 3)
                    row[f"{how}_cpu_ms"] = round(cpu / REPEATS * 1000, 3)
                row["wall_ratio"] = round(row["scratch_ms"] / row["scenario_ms"], 1)
                row["cpu_ratio"] = round(row["scratch_cpu_ms"] / row["scenario_cpu_ms"], 1) if row["scenario_cpu_ms"] else None
                result["first_question"].append(row)
            sequential_creation(first)

        # A scenario whose 40 candidates are all unachievable: every session
        # asks about each of them, so "no" answers keep it open.
        model = json.loads(subprocess.run([sys.executable, f"{here}/../http/model.py", str(CANDIDATES)],
                                          capture_output=True, text=True, check=True).stdout)
        # Joins are not held to a rate here: the bench measures the service.
        computed = computed_scenario(client, {**model, "joins_per_minute": 1000000}, False)
        scenario, join_key = computed["id"], computed["join_key"]
        for what in ("creations", "joins", "answers", "keyed_answers"):
            result[what] = []

        def measure(script, envs, connections):
            time.sleep(1)
            c0, d0 = server_cpu(), store_cpu()
            runs = [wrk_start(script, f"http://127.0.0.1:{port}", connections // processes, env)
                    for port, env in zip(ports, envs)]
            out = [wrk_result(p) for p in runs]
            c1, d1 = server_cpu(), store_cpu()
            row = {"connections": connections, "ended_at": time.strftime("%H:%M:%S", time.gmtime()), "requests": sum(o["requests"] for o in out),
                   "non_2xx": sum(o["non_2xx"] for o in out),
                   "p50": [o["p50"] for o in out], "p99": [o["p99"] for o in out],
                   "server_cpu_pct": round((c1 - c0) / seconds * 100)}
            if store == "postgres":
                row["postgres_cpu_pct"] = round((d1 - d0) / seconds * 100)
            errors = [o["socket_errors"] for o in out if o["socket_errors"]]
            if errors:
                row["socket_errors"] = errors
            return row

        for connections in connection_counts:
            # As the operator, then with the join key: the same scenario.
            for what, env in (("creations", {"SCENARIO": scenario}),
                              ("joins", {"SCENARIO": scenario, "JOIN_KEY": join_key})):
                stored = count("sessions")
                row = measure(f"{here}/create.lua", [env] * processes, connections)
                row["created"] = count("sessions") - stored
                row["per_s"] = round(row["created"] / seconds)
                row["stored_before"] = stored
                result[what].append(row)

            # Fresh sessions for each answer run: every run answers c0, c1,
            # ... (with each session's key: as its participant).
            for what, keyed in (("answers", False), ("keyed_answers", True)):
                joined = [client.call("POST", "/v1/sessions", {"scenario": scenario}) for _ in range(ANSWER_SESSIONS)]
                lines = [f"{s['id']} {s['session_key']}" if keyed else s["id"] for s in joined]
                envs = []
                for i in range(processes):
                    with open(f"{work}/ids{i}", "w") as f:
                        f.write("\n".join(lines[i::processes]) + "\n")
                    envs.append({"SESSIONS": f"{work}/ids{i}", "CANDIDATES": str(CANDIDATES), "THREADS": "2"})
                before = count("answers")
                row = measure(f"{here}/../http/answers.lua", envs, connections)
                row["committed"] = count("answers") - before
                row["per_s"] = round(row["committed"] / seconds)
                result[what].append(row)
            sequential_creation(first)

        # Anything the servers logged above INFO.
        noisy = []
        for i in range(processes):
            with open(f"{work}/log{i}") as f:
                noisy += [f"process {i}: {line.strip()[:300]}" for line in f if re.search(r"\b(WARN|ERROR)\b", line)]
        result["server_warnings"] = {"count": len(noisy), "first": noisy[:5]}
    finally:
        for s in servers:
            s.terminate()
        for s in servers:
            s.wait()
        shutil.rmtree(work, ignore_errors=True)
    return result


load_at_start = os.getloadavg()
pg = Postgres() if "postgres" in stores else None
results = []
try:
    for store in stores:
        for processes in (pg_processes if store == "postgres" else [1]):
            r = run(store, processes)
            print(json.dumps(r), file=sys.stderr, flush=True)
            results.append(r)
finally:
    if pg:
        pg.stop()

# PostgreSQL against SQLite, one process, same run.
summary = {}
base = next((r for r in results if r["store"] == "sqlite"), None)
for r in results:
    key = f"{r['store']}x{r['processes']}"
    summary[key] = {what: {row["connections"]: row["per_s"] for row in r[what]}
                    for what in ("creations", "joins", "answers", "keyed_answers")}
    # Keys against no key, same run: what a participant's key costs.
    summary[key]["keyed_ratio"] = {
        what: {row["connections"]: round(row["per_s"] / b["per_s"], 2) if b["per_s"] else None
               for row, b in zip(r[keyed], r[what])}
        for what, keyed in (("creations", "joins"), ("answers", "keyed_answers"))}
    if base and r is not base:
        summary[key]["ratio_to_sqlite"] = {
            what: {row["connections"]: round(row["per_s"] / b["per_s"], 2) if b["per_s"] else None
                   for row, b in zip(r[what], base[what])} for what in ("creations", "answers")}
out = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "cores": os.cpu_count(),
       "load_average": {"start": load_at_start, "end": os.getloadavg()}, "postgres": pg.version if pg else None, "seconds": seconds,
       "summary": summary, "runs": results}
print(json.dumps(out, indent=1))
