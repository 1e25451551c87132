"""A scenario's stats at study sizes: one computed museum scenario is grown
to each size by people joining and answering through HTTP (8 client
processes), and at each size this measures:

- reads: `GET /v1/scenarios/{id}` one at a time (median and 90th
  percentile of 200);
- followers: joins and answers per second with no follower and with ten
  clients following `GET /v1/scenarios/{id}/events`, in alternating
  periods of the same run (their ratio is what following costs), and the
  events the followers received per second;
- the export at each size: every finished session in NDJSON pages, its
  time and the server's resident memory (anonymous: not the database file's
  mapped pages) before and at most during it.

Usage: stats.py BINARY SIZES STORES [PERIOD_SECONDS]
  SIZES   comma-separated, e.g. 1000,10000,100000
  STORES  comma-separated: sqlite, postgres
Prints one JSON object.
"""
import http.client, json, multiprocessing, os, random, statistics, sys, tempfile, threading, time

sys.path.insert(0, os.path.dirname(__file__))
from population import Client, computed_scenario, free_port
from servers import Postgres, start_server

binary = sys.argv[1]
sizes = [int(s) for s in sys.argv[2].split(",")]
stores = sys.argv[3].split(",")
period = float(sys.argv[4]) if len(sys.argv) > 4 else 5.0
CLIENTS, FOLLOWERS = 8, 10
PERIODS = int(os.environ.get("PERIODS", "4"))
root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")


def person(client, scenario, rng):
    """One person: joins, answers every question (a random yes or no, with
    a response time), until finished; how many requests that took."""
    s = client.call("POST", "/v1/sessions", {"scenario": scenario})
    requests = 1
    while s["status"] == "awaiting_answer":
        body = {"state": s["next_query"]["state"], "is_subgoal": rng.random() < 0.5,
                "response_ms": rng.randint(300, 20000)}
        s = client.call("POST", f"/v1/sessions/{s['id']}/answers", body)
        requests += 1
    return requests


def people(args):
    """`count` people, or as many as fit before `until` (a time)."""
    port, scenario, count, until, seed = args
    client, rng = Client(port), random.Random(seed)
    done = requests = 0
    while (count is None or done < count) and (until is None or time.time() < until):
        requests += person(client, scenario, rng)
        done += 1
    return done, requests


def grow(pool, port, scenario, count, seed):
    share = [count // CLIENTS + (i < count % CLIENTS) for i in range(CLIENTS)]
    pool.map(people, [(port, scenario, n, None, seed * 100 + i) for i, n in enumerate(share)])


def reads(port, scenario, n=200):
    client = Client(port)
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        client.call("GET", f"/v1/scenarios/{scenario}")
        times.append((time.perf_counter() - t0) * 1000)
    times.sort()
    return {"median_ms": round(statistics.median(times), 3), "p90_ms": round(times[int(0.9 * n)], 3)}


class Follower(threading.Thread):
    """A client following the scenario's events, counting them."""

    def __init__(self, port, scenario):
        super().__init__(daemon=True)
        self.port, self.scenario, self.events, self.stop = port, scenario, 0, False

    def run(self):
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=60)
        conn.request("GET", f"/v1/scenarios/{self.scenario}/events", headers={"accept": "text/event-stream"})
        response = conn.getresponse()
        while not self.stop:
            line = response.fp.readline()
            if not line:
                return
            if line.startswith(b"event:"):
                self.events += 1
        conn.close()


def followed(pool, port, scenario, seed):
    """Joins and answers per second, alternately with no follower and with
    ten, `PERIODS` periods each (the environment's PERIODS, 4 unless set)."""
    rates = {"none": [], "ten": []}
    events = []
    for i in range(2 * PERIODS):
        kind = "ten" if i % 2 else "none"
        followers = [Follower(port, scenario) for _ in range(FOLLOWERS if kind == "ten" else 0)]
        for f in followers:
            f.start()
        time.sleep(0.3 if followers else 0)
        start = time.time()
        done = pool.map(people, [(port, scenario, None, start + period, seed * 1000 + i * 10 + c)
                                 for c in range(CLIENTS)])
        elapsed = time.time() - start
        requests = sum(r for _, r in done)
        rates[kind].append(requests / elapsed)
        if followers:
            events.append(sum(f.events for f in followers) / FOLLOWERS / elapsed)
        for f in followers:
            f.stop = True
    none, ten = statistics.mean(rates["none"]), statistics.mean(rates["ten"])
    return {"requests_per_s": {"no_followers": round(none), "ten_followers": round(ten)},
            "ratio": round(ten / none, 3), "events_per_s_per_follower": round(statistics.mean(events), 2),
            "periods": {kind: [round(r) for r in rs] for kind, rs in rates.items()}}


def resident_kib(pid):
    """The process's own resident memory: its heap and stacks, not the
    pages of the database file SQLite maps, which are the page cache's."""
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("RssAnon:"):
                return int(line.split()[1])
    return 0


def export(port, scenario, pid):
    """Every finished session, page by page, with the server's memory."""
    before = resident_kib(pid)
    peak, running = [before], True

    def sample():
        while running:
            peak.append(resident_kib(pid))
            time.sleep(0.05)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=120)
    path, rows, pages, t0 = f"/v1/scenarios/{scenario}/sessions?limit=1000&status=finished", 0, 0, time.perf_counter()
    while path:
        conn.request("GET", path, headers={"accept": "application/x-ndjson"})
        response = conn.getresponse()
        rows += response.read().count(b"\n")
        pages += 1
        link = response.getheader("link")
        path = link[1:link.index(">")] if link else None
    seconds = time.perf_counter() - t0
    running = False
    sampler.join()
    return {"sessions": rows, "pages": pages, "seconds": round(seconds, 2),
            "resident_mib": {"before": round(before / 1024, 1), "peak": round(max(peak) / 1024, 1)}}


def run(store, pg):
    work = tempfile.mkdtemp(prefix="stats-")
    database = f"sqlite://{work}/s.db" if store == "sqlite" else \
        f"postgres://postgres@127.0.0.1:{pg.port}/{pg.fresh_database()}"
    port = free_port()
    server = start_server(binary, f"{work}/log", database, port)
    result = {"store": store, "sizes": []}
    try:
        models = {"robot": json.load(open(f"{root}/examples/museum/robot.json")),
                  "humans": json.load(open(f"{root}/examples/museum/humans.json")),
                  "joins_per_minute": 1000000}
        scenario = computed_scenario(Client(port), models, False)["id"]
        with multiprocessing.Pool(CLIENTS) as pool:
            for i, size in enumerate(sizes):
                have = Client(port).call("GET", f"/v1/scenarios/{scenario}")["stats"]["sessions"]
                t0 = time.perf_counter()
                grow(pool, port, scenario, max(0, size - have), i + 1)
                grown = time.perf_counter() - t0
                row = {"sessions": Client(port).call("GET", f"/v1/scenarios/{scenario}")["stats"]["sessions"],
                       "grow_s": round(grown, 1), "read": reads(port, scenario)}
                row["followers"] = followed(pool, port, scenario, i + 1)
                row["read_after"] = reads(port, scenario)
                row["export"] = export(port, scenario, server.pid)
                print(json.dumps({"store": store, **row}), file=sys.stderr, flush=True)
                result["sizes"].append(row)
    finally:
        server.terminate()
        server.wait()
    return result


pg = Postgres() if "postgres" in stores else None
try:
    results = [run(store, pg) for store in stores]
finally:
    if pg:
        pg.stop()
print(json.dumps({"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "cores": os.cpu_count(),
                  "postgres": pg.version if pg else None, "period_s": period, "runs": results}, indent=1))
