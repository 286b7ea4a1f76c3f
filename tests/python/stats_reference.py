"""scipy's figures for the cases on stdin (JSON list of {"a": [...], "b": [...]}), as JSON on stdout.

Used by crates/analysis/tests/scipy.rs to hold coach's statistics (crate `analysis`) to scipy's:
describe's 95% t CI, one-sided Welch t, one-sided Mann-Whitney U (method auto), and the power of the
one-sided two-sample t-test from the noncentral t (`nct`), with the smallest n reaching 80%.
"""
import json
import sys

import numpy as np
from scipy import stats


def ci(xs):
    xs = np.asarray(xs, dtype=float)
    if len(xs) < 2:
        return None
    m = xs.mean()
    half = stats.t.ppf(0.975, len(xs) - 1) * xs.std(ddof=1) / np.sqrt(len(xs))
    return [m - half, m + half]


def power(d, n, alpha=0.05):
    df = 2 * n - 2
    return float(stats.nct.sf(stats.t.ppf(1 - alpha, df), df, d * np.sqrt(n / 2)))


def n_for(d):
    if not d > 0:
        return None
    n = 2
    while power(d, n) < 0.8:
        n += 1
    return n


out = []
for case in json.load(sys.stdin):
    a, b = np.asarray(case["a"], float), np.asarray(case["b"], float)
    w = stats.ttest_ind(a, b, equal_var=False, alternative="greater")
    u = stats.mannwhitneyu(a, b, alternative="greater")
    r = {
        "ci_a": ci(a),
        "welch_t": float(w.statistic),
        "welch_p": float(w.pvalue),
        "welch_df": float(getattr(w, "df", float("nan"))),
        "mwu_u": float(u.statistic),
        "mwu_p": float(u.pvalue),
    }
    if "d" in case:
        r["power"] = power(case["d"], case["n"])
        r["n_for_power"] = n_for(case["d"])
    out.append(r)
json.dump(out, sys.stdout)
