"""oracle.py against a plain recursion over every knowledge state (K, N),
on 60 random small instances: python3 benches/population/check_oracle.py"""
import math, os, random, sys
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from oracle import Oracle
from functools import lru_cache
def brute(n, maximal, w, th):
    ms = [frozenset(m) for m in maximal]
    @lru_cache(None)
    def Q(K, N):
        rest = frozenset(range(n)) - N
        comp = [m for m in ms if K <= m]
        if not comp: return 0.0
        if any(rest <= m for m in comp): return 0.0
        lw = [math.log(wc) + sum(math.log(t[k]) for k in K) + sum(math.log(1-t[x]) for x in N) for wc, t in zip(w, th)]
        top = max(lw); ws = [math.exp(v-top) for v in lw]; tot = sum(ws)
        best = math.inf
        for q in range(n):
            if q in K or q in N: continue
            p = sum(a*t[q] for a, t in zip(ws, th))/tot
            best = min(best, 1 + p*Q(K|{q}, N) + (1-p)*Q(K, N|{q}))
        return best
    return Q(frozenset(), frozenset())
r = random.Random(5)
worst = 0
for trial in range(60):
    n = r.randint(3, 8)
    maximal = []
    for _ in range(r.randint(1, 3)):
        m = {q for q in range(n) if r.random() < 0.6}
        maximal.append(m)
    maximal = [m for m in maximal if not any(m < o for o in maximal)]
    maximal = [set(x) for x in {frozenset(m) for m in maximal}]
    C = r.randint(1, 3)
    w = [r.random() + 0.1 for _ in range(C)]; s = sum(w); w = [x/s for x in w]
    if r.random() < 0.5:
        types = [[r.random() < 0.5 for _ in range(n)] for _ in range(C)]
        th = [[0.95 if t[q] else 0.05 for q in range(n)] for t in types]
    else:
        th = [[r.choice([0.1, 0.3, 0.5, 0.8]) for _ in range(n)] for _ in range(C)]
    a = Oracle(n, maximal, w, th).expected_cost(); b = brute(n, maximal, w, th)
    worst = max(worst, abs(a-b))
    if abs(a-b) > 1e-9: print("MISMATCH", n, maximal, w, th, a, b)
print(f"largest difference {worst:.3g} over 60 instances")
sys.exit(1 if worst > 1e-9 else 0)
