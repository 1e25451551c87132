"""The fewest-questions strategy under a known mixture of classes, for the
"prior that knows the population" figure: the recursion of docs/method.md,
The query strategy, with p(q) the posterior predictive of the mixture,
written here independently of the service.

A knowledge state (K, N) is finished when K ∪ U is inside a maximal set
(achievable: U, the unknown candidates, includes the unachievable ones, so
each of those must be denied first) or when no maximal set contains K
(infeasible). Otherwise

    Q(K, N) = min over q in U of 1 + p(q|K,N) Q(K+q, N) + (1 − p(q|K,N)) Q(K, N+q)
    p(q|K,N) = Σ_c w_c θ[c][q],  w_c ∝ π_c Π_{k∈K} θ[c][k] Π_{n∈N} (1 − θ[c][n]).

The search is exact with three reductions that change no cost:
- Q depends on (K, N) only through the maximal sets compatible with K,
  the number of unknown candidates in each group of interchangeable
  candidates (same maximal sets, same θ in every class), and the class
  weights; states are memoized on those.
- A class whose weight falls below 1e-13 of the largest is dropped (its
  share of any expected cost is below 1e-11) and the groups are then
  those of the remaining classes.

- Branch and bound: a question whose lower bound exceeds the best cost
  found is skipped. The bound of a state is Σ_c w_c Q_c, with Q_c the cost
  when the person's class is known to be c (no question can be worth less
  than knowing the class).

Ties (within 1e-9) go to the first candidate in state order.
"""
import math

TIE = 1e-9
DROP = math.log(1e-13)


class Oracle:
    def __init__(self, n, maximal, weights, theta, limit=20_000_000):
        """n candidates 0..n-1; maximal: list of sets of indices; weights π;
        theta[c][q]."""
        self.n = n
        self.maximal = [frozenset(m) for m in maximal]
        self.masks = [sum(1 << q for q in m) for m in self.maximal]
        self.weights = list(weights)
        self.theta = [list(t) for t in theta]
        self.C = len(weights)
        self.limit = limit
        # Fine groups: same membership and the same θ in every class.
        signature = lambda q: (tuple(q in m for m in self.maximal), tuple(t[q] for t in self.theta))
        self.group_of = []
        sigs = {}
        self.groups = []  # list of candidate lists, in state order of their first member
        for q in range(n):
            s = signature(q)
            if s not in sigs:
                sigs[s] = len(self.groups)
                self.groups.append([])
            self.group_of.append(sigs[s])
            self.groups[sigs[s]].append(q)
        G = len(self.groups)
        first = [g[0] for g in self.groups]
        # Per group: the maximal sets (bitmask over maximal indices) containing it.
        self.in_maximal = [sum(1 << j for j, m in enumerate(self.maximal) if first[g] in m) for g in range(G)]
        self.log_yes = [[math.log(t[first[g]]) if t[first[g]] > 0 else -math.inf for g in range(G)] for t in self.theta]
        self.log_no = [[math.log(1 - t[first[g]]) if t[first[g]] < 1 else -math.inf for g in range(G)] for t in self.theta]
        self.th = [[t[first[g]] for g in range(G)] for t in self.theta]
        self.coarse = {}  # alive classes -> (fine group -> coarse id)
        self.memo = {}
        self.all_maximal = (1 << len(self.maximal)) - 1

    def _coarse(self, alive):
        if alive not in self.coarse:
            ids, out = {}, []
            for g in range(len(self.groups)):
                s = (self.in_maximal[g], tuple(self.th[c][g] for c in alive))
                out.append(ids.setdefault(s, len(ids)))
            self.coarse[alive] = (out, len(ids))
        return self.coarse[alive]

    def _status(self, F, u):
        """'infeasible', 'achievable' or 'open'."""
        if F == 0:
            return "infeasible"
        need = self.all_maximal
        for g, count in enumerate(u):
            if count:
                need &= self.in_maximal[g]
        return "achievable" if need & F else "open"

    def _normalise(self, alive, lw):
        top = max(lw)
        keep = tuple(i for i, v in enumerate(lw) if v - top >= DROP)
        return tuple(alive[i] for i in keep), tuple(lw[i] - top for i in keep)

    def _predictive(self, alive, lw, g):
        ws = [math.exp(v) for v in lw]
        total = sum(ws)
        return min(1.0, max(0.0, sum(w * self.th[c][g] for w, c in zip(ws, alive)) / total))

    def _key(self, F, u, alive, lw):
        coarse, size = self._coarse(alive)
        counts = [0] * size
        for g, count in enumerate(u):
            counts[coarse[g]] += count
        return (F, alive, tuple(counts), tuple(round(v, 9) for v in lw))

    def _children(self, F, u, alive, lw, g):
        u2 = u[:g] + (u[g] - 1,) + u[g + 1:]
        yes = (F & self.in_maximal[g], u2, *self._normalise(alive, tuple(v + self.log_yes[c][g] for v, c in zip(lw, alive))))
        no = (F, u2, *self._normalise(alive, tuple(v + self.log_no[c][g] for v, c in zip(lw, alive))))
        return yes, no

    def _options(self, F, u, alive):
        """One question per coarse group with unknowns: the fine group of
        its first unknown candidate in state order."""
        coarse, _ = self._coarse(alive)
        seen, out = set(), []
        for g in sorted((g for g in range(len(u)) if u[g]), key=lambda g: self.groups[g][len(self.groups[g]) - u[g]]):
            if coarse[g] not in seen:
                seen.add(coarse[g])
                out.append(g)
        return out

    def cost(self, F, u, alive, lw):
        if self._status(F, u) != "open":
            return 0.0
        key = self._key(F, u, alive, lw)
        hit = self.memo.get(key)
        if hit is not None:
            return hit
        if len(self.memo) >= self.limit:
            raise RuntimeError(f"the exact search passed {self.limit} knowledge states")
        # Branch and bound, exact: a question's cost is at least 1 plus
        # its answers' bounds; questions are tried from the lowest bound
        # and skipped once the bound exceeds the best cost.
        options = []
        for g in self._options(F, u, alive):
            p = self._predictive(alive, lw, g)
            yes, no = self._children(F, u, alive, lw, g)
            bound = 1.0 + p * self.bound(*yes) + (1 - p) * self.bound(*no)
            options.append((bound, g, p, yes, no))
        options.sort(key=lambda o: (o[0], o[1]))
        best = math.inf
        for bound, g, p, yes, no in options:
            if bound > best + TIE:
                break
            c = 1.0
            if p > 0:
                c += p * self.cost(*yes)
            if p < 1:
                c += (1 - p) * self.cost(*no)
            best = min(best, c)
        self.memo[key] = best
        return best

    def bound(self, F, u, alive, lw):
        """A lower bound of Q: Σ_c w_c Q_c, where Q_c is the cost when the
        class is known to be c (knowing more never costs questions)."""
        if self._status(F, u) != "open":
            return 0.0
        if len(alive) == 1:
            return self.cost(F, u, alive, (0.0,))
        ws = [math.exp(v) for v in lw]
        total = sum(ws)
        return sum(w / total * self.cost(F, u, (c,), (0.0,)) for w, c in zip(ws, alive))

    def start(self):
        return (self.all_maximal, tuple(len(g) for g in self.groups), tuple(range(self.C)),
                self._normalise(tuple(range(self.C)), tuple(math.log(w) if w > 0 else -math.inf for w in self.weights))[1])

    def expected_cost(self):
        F, u, alive, _ = self.start()
        alive, lw = self._normalise(alive, tuple(math.log(w) if w > 0 else -math.inf for w in self.weights))
        return self.cost(F, u, alive, lw)

    def run(self, answer):
        """Asks one person (answer(q) -> bool) until finished; the number of
        questions asked."""
        F, u, alive, _ = self.start()
        alive, lw = self._normalise(alive, tuple(math.log(w) if w > 0 else -math.inf for w in self.weights))
        # The candidates still unknown in each fine group, in state order.
        unknown = [list(g) for g in self.groups]
        asked = 0
        while self._status(F, u) == "open":
            best, choice = math.inf, None
            for g in self._options(F, u, alive):
                p = self._predictive(alive, lw, g)
                yes, no = self._children(F, u, alive, lw, g)
                c = 1.0 + (p * self.cost(*yes) if p > 0 else 0.0) + ((1 - p) * self.cost(*no) if p < 1 else 0.0)
                q = unknown[g][0]
                if c < best - TIE or (abs(c - best) <= TIE and q < choice[1]):
                    best, choice = min(best, c), (g, q)
            g, q = choice
            unknown[g].pop(0)
            yes, no = self._children(F, u, alive, lw, g)
            F, u, alive, lw = yes if answer(q) else no
            asked += 1
        return asked
