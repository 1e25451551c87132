"""Recomputes, with scipy, the figures the service reports of samples:
each sample's mean, standard deviation (ddof 1) and Student's t 95%
interval, and Welch's 95% interval of the second mean minus the first with
its Welch-Satterthwaite degrees of freedom. Reads the samples and the
service's figures (JSON, from tests/intervals.rs) and exits 1 at the first
figure that differs by more than 1e-9 relative.

Usage: python tests/stats/check.py FIGURES.json
"""

import json
import math
import sys

import numpy as np
import scipy
from scipy import stats


def close(ours, theirs, what):
    if ours is None or theirs is None:
        if ours is not theirs:
            sys.exit(f"{what}: ours {ours}, scipy {theirs}")
        return
    if not math.isclose(ours, theirs, rel_tol=1e-9, abs_tol=1e-12):
        sys.exit(f"{what}: ours {ours!r}, scipy {theirs!r}")


def summary(values):
    x = np.array(values, dtype=float)
    if len(x) < 2:
        return (float(x.mean()) if len(x) else None), None, None
    mean, sd = float(x.mean()), float(x.std(ddof=1))
    if sd == 0:
        return mean, sd, (mean, mean)
    low, high = stats.t.interval(0.95, len(x) - 1, loc=mean, scale=sd / math.sqrt(len(x)))
    return mean, sd, (float(low), float(high))


def main():
    with open(sys.argv[1]) as f:
        cases = json.load(f)
    compared = 0
    for i, case in enumerate(cases):
        for side in ("first", "second"):
            mean, sd, ci = summary(case[side])
            ours = case["figures"][side]
            close(ours["mean"], mean, f"case {i} {side} mean")
            close(ours["sd"], sd, f"case {i} {side} sd")
            for k in (0, 1):
                close(ours["ci95"] and ours["ci95"][k], ci and ci[k], f"case {i} {side} ci95[{k}]")
            compared += 1
        welch = case["figures"]["welch"]
        a, b = np.array(case["first"], float), np.array(case["second"], float)
        if len(a) < 2 or len(b) < 2:
            if welch is not None:
                sys.exit(f"case {i}: a Welch interval for samples of {len(a)} and {len(b)}")
            continue
        if a.var(ddof=1) == 0 and b.var(ddof=1) == 0:
            d = float(b.mean() - a.mean())
            close(welch["difference"], d, f"case {i} difference")
            if welch["df"] is not None or welch["ci95"] != [welch["difference"]] * 2:
                sys.exit(f"case {i}: samples that do not vary give {welch}")
            continue
        result = stats.ttest_ind(b, a, equal_var=False)
        interval = result.confidence_interval(0.95)
        close(welch["difference"], float(b.mean() - a.mean()), f"case {i} difference")
        close(welch["df"], float(result.df), f"case {i} df")
        close(welch["ci95"][0], float(interval.low), f"case {i} Welch low")
        close(welch["ci95"][1], float(interval.high), f"case {i} Welch high")
        compared += 1
    print(f"{compared} figures recomputed with scipy {scipy.__version__}: the same")


if __name__ == "__main__":
    main()
