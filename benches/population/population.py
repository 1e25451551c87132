"""Simulated populations answering scenario sessions through the HTTP API:
how many questions people ask with a fixed prior, with the prior the
service learns from earlier people, and with the prior that knows the
population (computed here, see oracle.py).

Usage: population.py BINARY DOMAIN_DIR... [--people 500] [--measured 100] [--seed 1]
Each DOMAIN_DIR holds robot.json and humans.json. Prints one JSON object
per domain and population, then a table.

Populations, from fixed seeds: "typed", 3 hidden types (each a set of
true subgoals, every candidate in it with probability 1/2), each answer
flipped with probability 0.05; "coin", each candidate wanted with
probability 1/2, fixed per person. The people answer one after another;
with learn: true, person i starts once the prior's version i // 10 is
stored, so every run asks the same questions.
"""
import argparse, http.client, shutil, json, math, os, random, sys, tempfile, time

from oracle import Oracle

FLIP = 0.05
TYPES = 3


class Client:
    def __init__(self, port):
        self.port = port
        self.conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)

    def call(self, method, path, body=None):
        data = None if body is None else json.dumps(body).encode()
        for attempt in range(2):
            try:
                self.conn.request(method, path, body=data, headers={"content-type": "application/json"})
                r = self.conn.getresponse()
                text = r.read()
                break
            except (http.client.HTTPException, ConnectionError):
                self.conn.close()
                self.conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=60)
                if attempt:
                    raise
        if r.status >= 300:
            raise RuntimeError(f"{method} {path} {json.dumps(body)[:300] if body else ''} -> {r.status} {text[:500]!r}")
        return json.loads(text) if text else None


def start_server(binary, work, port):
    import servers  # it imports this module's free_port
    return servers.start_server(binary, f"{work}/log", f"sqlite://{work}/s.db", port)


def free_port():
    import socket
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def computed_scenario(client, models, learn):
    body = dict(models, learn=learn)
    created = client.call("POST", "/v1/scenarios", body)
    while True:
        s = client.call("GET", f"/v1/scenarios/{created['id']}?wait=25")
        if s["status"] in ("awaiting_answer", "finished"):
            return s
        if s["status"] == "failed":
            raise RuntimeError(f"scenario failed: {s['failure']}")


def study(client, scenario):
    """The scenario's finished sessions (the study data), oldest first."""
    rows, path = [], f"/v1/scenarios/{scenario}/sessions?limit=1000"
    while path:
        client.conn.request("GET", path)
        r = client.conn.getresponse()
        text = r.read().decode()
        if r.status != 200:
            raise RuntimeError(f"GET {path} -> {r.status} {text[:300]}")
        rows += [json.loads(line) for line in text.splitlines() if line]
        link = r.getheader("link")
        path = link.split(">")[0].lstrip("<") if link else None
    return rows


def log_likelihood(rows, index, weights, theta):
    """L = Σ_i ln Σ_c π_c Π θ[c][k] Π (1 − θ[c][n]) of the sessions' answers."""
    total = 0.0
    for row in rows:
        terms = []
        for w, t in zip(weights, theta):
            v = math.log(w)
            for a in row["answers"]:
                q = t[index[a["state"]]]
                v += math.log(q if a["is_subgoal"] else 1 - q)
            terms.append(v)
        top = max(terms)
        total += top + math.log(sum(math.exp(v - top) for v in terms))
    return total


def population(kind, candidates, people, seed, domain):
    """(answer vectors, the true mixture). An answer vector maps each
    candidate state to the person's answer."""
    n = len(candidates)
    if kind == "typed":
        rng = random.Random(f"{seed}/{domain}/types")
        types = [[rng.random() < 0.5 for _ in range(n)] for _ in range(TYPES)]
        mixture = ([1 / TYPES] * TYPES, [[1 - FLIP if t[q] else FLIP for q in range(n)] for t in types])
    else:
        types = None
        mixture = ([1.0], [[0.5] * n])
    out = []
    for i in range(people):
        rng = random.Random(f"{seed}/{domain}/{kind}/{i}")
        if kind == "typed":
            t = types[rng.randrange(TYPES)]
            answers = [t[q] != (rng.random() < FLIP) for q in range(n)]
        else:
            answers = [rng.random() < 0.5 for _ in range(n)]
        out.append(dict(zip(candidates, answers)))
    return out, mixture


def wait_for_prior(client, scenario, version, timeout=120):
    """Until the scenario's prior is at least `version` (each fit runs in
    the background after every refit_every finished sessions)."""
    deadline = time.monotonic() + timeout
    while True:
        p = client.call("GET", f"/v1/scenarios/{scenario}/prior")
        if p["version"] >= version:
            return p
        if time.monotonic() > deadline:
            raise RuntimeError(f"prior version {p['version']} after {timeout} s, expected {version}")
        time.sleep(0.01)


def drive(client, scenario, people, learn, refit_every=10):
    """Runs every person through a session of `scenario`, one after the
    other; per person: questions asked, prior version, warnings, ms to the
    first question."""
    rows = []
    for i, person in enumerate(people):
        if learn:
            wait_for_prior(client, scenario, i // refit_every)
        t0 = time.perf_counter()
        s = client.call("POST", "/v1/sessions", {"scenario": scenario})
        first_ms = (time.perf_counter() - t0) * 1000
        asked = 0
        while s["status"] != "finished":
            if s["status"] != "awaiting_answer" or not s.get("next_query"):
                s = client.call("GET", f"/v1/sessions/{s['id']}?wait=25")
                continue
            q = s["next_query"]["state"]
            s = client.call("POST", f"/v1/sessions/{s['id']}/answers", {"state": q, "is_subgoal": person[q]})
            asked += 1
        assert asked == len(s["answers"]), (asked, s["answers"])
        rows.append({"questions": asked, "prior_version": s.get("prior_version"),
                     "warnings": s.get("warnings", []), "first_ms": first_ms,
                     "outcome": (s.get("outcome") or {}).get("kind")})
    return rows


def paired_se(a, b):
    d = [x - y for x, y in zip(a, b)]
    if len(d) < 2:
        return None
    m = mean(d)
    return math.sqrt(sum((x - m) ** 2 for x in d) / (len(d) - 1) / len(d))


def mean(xs):
    return sum(xs) / len(xs) if xs else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary")
    ap.add_argument("domains", nargs="+")
    ap.add_argument("--people", type=int, default=500)
    ap.add_argument("--measured", type=int, default=100, help="the last this many people are measured")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--populations", default="typed,coin")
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
            for kind in args.populations.split(","):
                off = computed_scenario(client, models, False)
                on = computed_scenario(client, models, True)
                candidates = [c["state"] for c in off["candidates"]]
                index = {s: i for i, s in enumerate(candidates)}
                maximal = [{index[s] for s in m["states"]} for m in off["maximal_sets"]]
                people, (weights, theta) = population(kind, candidates, args.people, args.seed, name)
                measured = slice(args.people - args.measured, args.people)
                t0 = time.monotonic()
                rows_off = drive(client, off["id"], people, False)
                t1 = time.monotonic()
                rows_on = drive(client, on["id"], people, True)
                prior = wait_for_prior(client, on["id"], args.people // 10)
                rows = study(client, on["id"])[:prior["sessions_used"]]
                n_used = len(rows)
                L_true = log_likelihood(rows, index, weights, theta)
                bic_true = -2 * L_true + (len(weights) * len(candidates) + len(weights) - 1) * math.log(n_used)
                t2 = time.monotonic()
                # The solver's cross-check: under the declared prior (one
                # class, p = 0.5) it gives the service's expected cost.
                fixed_check = Oracle(len(candidates), maximal, [1.0], [[0.5] * len(candidates)]).expected_cost()
                if abs(fixed_check - off["expected_cost"]["strategy"]) > 1e-6:
                    raise RuntimeError(f"{name}: the solver's expected cost {fixed_check} is not the service's "
                                       f"{off['expected_cost']['strategy']}")
                if kind == "typed":
                    oracle = Oracle(len(candidates), maximal, weights, theta)
                    expected_true = oracle.expected_cost()
                    true_q = [oracle.run(lambda q, p=p: p[candidates[q]]) for p in people[measured]]
                    oracle_states = len(oracle.memo)
                else:
                    # One class with p = 0.5 is the declared prior: the
                    # population's own strategy is the fixed one, ties and all.
                    expected_true = fixed_check
                    true_q = [r["questions"] for r in rows_off[measured]]
                    oracle_states = None
                t3 = time.monotonic()
                m_off = mean([r["questions"] for r in rows_off[measured]])
                m_on = mean([r["questions"] for r in rows_on[measured]])
                m_true = mean(true_q)
                warned = sorted({w for r in rows_on[measured] for w in r["warnings"]})
                result = {
                    "domain": name, "population": kind, "people": args.people,
                    "measured": f"{args.people - args.measured + 1}-{args.people}",
                    "candidates": len(candidates), "unachievable": len(off["unachievable"]),
                    "maximal_sets": len(maximal),
                    "questions_fixed": m_off, "questions_learned": m_on, "questions_true": m_true,
                    "expected_fixed_declared": off["expected_cost"]["strategy"],
                    "expected_true": expected_true,
                    "learned_over_true": m_on / m_true if m_true else None,
                    "learned_over_fixed": m_on / m_off if m_off else None,
                    "true_over_fixed": m_true / m_off if m_off else None,
                    "prior_version": prior["version"], "prior_classes": len(prior["classes"]),
                    "prior_weights": [round(c["weight"], 3) for c in prior["classes"]],
                    "learned_warnings": warned,
                    "learned_prior_versions": [min(r["prior_version"] for r in rows_on[measured]),
                                               max(r["prior_version"] for r in rows_on[measured])],
                    "prior_log_likelihood": prior["log_likelihood"], "prior_bic": prior["bic"],
                    "true_mixture_log_likelihood": L_true, "true_mixture_bic": bic_true,
                    "answers_per_session": mean([len(r["answers"]) for r in rows]),
                    "ms_first_question_fixed": mean([r["first_ms"] for r in rows_off[measured]]),
                    "ms_first_question_learned": mean([r["first_ms"] for r in rows_on[measured]]),
                    "oracle_states": oracle_states,
                    "se_learned_minus_fixed": paired_se([r["questions"] for r in rows_on[measured]],
                                                        [r["questions"] for r in rows_off[measured]]),
                    "seconds": {"fixed": round(t1 - t0, 1), "learned": round(t2 - t1, 1), "true": round(t3 - t2, 1)},
                }
                if kind == "typed":
                    result["target_learned_within_10pct_of_true"] = m_on <= 1.10 * m_true
                    result["target_learned_25pct_below_fixed"] = (m_on <= 0.75 * m_off) if m_true <= 0.75 * m_off else None
                else:
                    result["target_learned_at_most_5pct_above_fixed"] = m_on <= 1.05 * m_off
                print(json.dumps(result), flush=True)
                results.append(result)
    finally:
        server.terminate()
        server.wait()
    print()
    print(f"{'domain':<12} {'population':<10} {'|H|':>4} {'|B0|':>4} {'max':>4} {'fixed':>7} {'learned':>8} {'true':>7} "
          f"{'learned/true':>13} {'learned/fixed':>14} {'true/fixed':>11}")
    for r in results:
        print(f"{r['domain']:<12} {r['population']:<10} {r['candidates']:>4} {r['unachievable']:>4} {r['maximal_sets']:>4} "
              f"{r['questions_fixed']:>7.2f} {r['questions_learned']:>8.2f} {r['questions_true']:>7.2f} "
              f"{r['learned_over_true']:>13.3f} {r['learned_over_fixed']:>14.3f} {r['true_over_fixed']:>11.3f}")


if __name__ == "__main__":
    main()
