"""A study you can rerun: simulated people joining one scenario with
conditions through the HTTP API, assigned by the service in permuted
blocks, and the figures a researcher reports read off the scenario body.

Usage: conditions.py BINARY DOMAIN_DIR... [--people 300] [--seed 1] [--populations typed]
Two studies per domain and population: "two", declared against learned;
"three", declared against learned against query_all. The people (the
population of population.py) join one after another; before each join the
driver waits until the learned condition holds every version its finished
sessions call for (one per 10), so every run asks the same questions.
Prints one JSON object per study, then a row per condition.
"""
import argparse, json, os, tempfile, time

from population import Client, computed_scenario, free_port, population, start_server

STUDIES = {
    "two": [{"name": "declared", "learn": False}, {"name": "learned", "learn": True}],
    "three": [{"name": "declared", "learn": False}, {"name": "learned", "learn": True},
              {"name": "query_all", "learn": False, "options": {"strategy": "query_all"}}],
}


def finished(client, scenario):
    return client.call("GET", f"/v1/scenarios/{scenario}")["stats"]["finished"]


def wait_for_fits(client, scenario, refit_every=10, timeout=120):
    """Until the learned condition holds every version its finished
    sessions call for (a fit runs in the background every refit_every)."""
    deadline = time.monotonic() + timeout
    due = finished(client, scenario) // refit_every
    while True:
        prior = client.call("GET", f"/v1/scenarios/{scenario}/prior?condition=learned")
        if prior["version"] >= due:
            return
        if time.monotonic() > deadline:
            raise RuntimeError(f"learned prior version {prior['version']} after {timeout} s, expected {due}")
        time.sleep(0.01)


def run_study(client, models, conditions, people):
    body = dict(models, conditions=conditions, refit_every=10)
    scenario = computed_scenario(client, body, False)
    t0 = time.monotonic()
    for person in people:
        wait_for_fits(client, scenario["id"])
        s = client.call("POST", "/v1/sessions", {"scenario": scenario["id"]})
        while s["status"] != "finished":
            q = s["next_query"]["state"]
            s = client.call("POST", f"/v1/sessions/{s['id']}/answers", {"state": q, "is_subgoal": person[q]})
    read = client.call("GET", f"/v1/scenarios/{scenario['id']}")
    return read, time.monotonic() - t0


def interval(ci):
    return "—" if ci is None else f"[{ci[0]:.2f}, {ci[1]:.2f}]"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary")
    ap.add_argument("domains", nargs="+")
    ap.add_argument("--people", type=int, default=300)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--populations", default="typed")
    ap.add_argument("--studies", default="two,three", help="of: two, three")
    args = ap.parse_args()
    work = tempfile.mkdtemp()
    port = free_port()
    server = start_server(args.binary, work, port)
    client = Client(port)
    results = []
    try:
        for d in args.domains:
            name = os.path.basename(os.path.normpath(d))
            models = {"robot": json.load(open(f"{d}/robot.json")), "humans": json.load(open(f"{d}/humans.json"))}
            probe = computed_scenario(client, models, False)
            candidates = [c["state"] for c in probe["candidates"]]
            for kind in args.populations.split(","):
                people, _ = population(kind, candidates, args.people, args.seed, name)
                for study in args.studies.split(","):
                    conditions = STUDIES[study]
                    read, seconds = run_study(client, models, conditions, people)
                    stats = read["stats"]
                    result = {"domain": name, "population": kind, "study": study, "people": args.people,
                              "conditions": stats["conditions"], "comparison": stats["comparison"],
                              "learned_versions": next(c["prior_version"] for c in read["conditions"] if c["name"] == "learned"),
                              "seconds": round(seconds, 1)}
                    print(json.dumps(result), flush=True)
                    results.append(result)
    finally:
        server.terminate()
        server.wait()
    print()
    print(f"{'domain':<12} {'study':<6} {'condition':<10} {'n':>4} {'mean':>6} {'95% interval':>16} "
          f"{'against declared':>17} {'Welch 95%':>16} {'df':>6}")
    for r in results:
        against = {c["condition"]: c for c in r["comparison"]}
        for c in r["conditions"]:
            q, diff = c["questions"], against.get(c["name"])
            difference = "" if diff is None else f"{diff['difference']:+.2f}"
            welch = "" if diff is None else interval(diff["ci95"])
            df = "" if diff is None or diff["df"] is None else f"{diff['df']:.0f}"
            print(f"{r['domain']:<12} {r['study']:<6} {c['name']:<10} {c['finished']:>4} {q['mean']:>6.2f} "
                  f"{interval(q['ci95']):>16} {difference:>17} {welch:>16} {df:>6}")


if __name__ == "__main__":
    main()
