"""An independent reading of a study's data directory with issue 20's definitions, held against
`coach study report`'s report.json: n, excluded, evaluation mean/sd/CI, training means/CIs, the
strategy shares, the human shares and the one-sided Welch p-values.

usage: check_report.py DATA REPORT_JSON   (exit 1 with the differences listed; prints a summary)

It reads only the files (participants/*/study.json and the session logs next to them) and shares
no code with coach: the strategy is found from the logged states, the statistics come from scipy.
"""
import json
import math
import os
import sys

import numpy as np
from scipy import stats


def read_log(path):
    header, steps, end = None, [], None
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                break  # a cut-off last line
            kind = rec.get("type")
            if kind == "header":
                header = rec
            elif kind == "step":
                steps.append(rec)
            elif kind == "end":
                end = rec
    return header, steps, end


def chefs(state):
    out = []
    for p in state["players"]:
        held = p.get("held_object")
        name = None if held is None else held["name"]
        out.append((tuple(p["position"]), tuple(p["orientation"]), name))
    return out


def onions(state):
    return {tuple(o["position"]) for o in state["objects"] if o["name"] == "onion"}


def uses_strategy(header, steps, h):
    counters = {
        (x, y)
        for y, row in enumerate(header["layout"]["grid"])
        for x, c in enumerate(row)
        if c == "X"
    }
    states = [header["start_state"]] + [s["state"] for s in steps]
    stagings = staged = 0
    last_from_counter = False
    for t in range(len(steps)):
        (pos, ori, held), (_, _, held2) = chefs(states[t])[h], chefs(states[t + 1])[h]
        faced = (pos[0] + ori[0], pos[1] + ori[1])
        now, nxt = onions(states[t]), onions(states[t + 1])
        if "potting_onion" in steps[t]["events_by_agent"][h] and last_from_counter:
            staged += 1
        if held == "onion" and held2 is None and faced in counters and faced not in now and faced in nxt:
            stagings += 1
        if held != "onion" and held2 == "onion":
            last_from_counter = (
                held is None and faced in counters and faced in now and faced not in nxt
            )
    return stagings >= 2 and staged >= 2


def skipped(record):
    slots = {}
    for g in record["games"]:
        key = json.dumps(g["slot"], sort_keys=True)
        slots.setdefault(key, []).append(g)
    return any(
        all((g.get("outcome") or {}).get("status") == "aborted" for g in tries)
        for tries in slots.values()
    )


def describe(xs):
    xs = np.asarray(xs, float)
    if len(xs) < 2:
        return float(xs.mean()) if len(xs) else 0.0, None, None
    m, sd = float(xs.mean()), float(xs.std(ddof=1))
    half = stats.t.ppf(0.975, len(xs) - 1) * sd / math.sqrt(len(xs))
    return m, sd, [m - half, m + half]


def main(data, report_path):
    report = json.load(open(report_path))
    root = os.path.join(data, "participants")
    records = []
    for pid in sorted(os.listdir(root)):
        path = os.path.join(root, pid, "study.json")
        if os.path.exists(path):
            records.append((pid, json.load(open(path))))
    order = {}
    for _, r in records:
        if r.get("condition"):
            order.setdefault(r["condition"]["index"], r["condition"]["condition"])
    conditions = [order[k] for k in sorted(order)]
    rounds = max(
        [g["slot"]["round"] for _, r in records for g in r["games"] if g["slot"]["kind"] == "training"]
        or [1]
    )
    people = []  # (condition, training [(game, score, share, strategy)], evaluation or None)
    completed = excluded = 0
    for pid, r in records:
        if r["stage"]["stage"] != "complete":
            continue
        completed += 1
        training, evaluation = [], None
        for g in r["games"]:
            if (g.get("outcome") or {}).get("status") != "finished" or g["slot"]["kind"] == "tutorial":
                continue
            header, steps, end = read_log(os.path.join(root, pid, g["log"]))
            if end is None or end["reason"] != "horizon":
                continue
            h = g["human"]
            total = end["sparse_total"]
            share = 0.0 if total == 0 else end["sparse_by_agent"][h] / total
            if g["slot"]["kind"] == "training":
                n = (g["slot"]["game"] - 1) * rounds + g["slot"]["round"]
                training.append((n, total, share, uses_strategy(header, steps, h)))
            else:
                evaluation = (g["slot"]["game"], total, share, uses_strategy(header, steps, h))
        fallback = (r.get("completion") or {}).get("fallback")
        if skipped(r) or fallback or evaluation is None:
            excluded += 1
            continue
        people.append((r["condition"]["condition"], training, evaluation))

    problems = []

    def same(what, ours, theirs, tol=1e-6):
        if ours is None or theirs is None:
            if ours is not None or theirs is not None:
                problems.append(f"{what}: python {ours}, coach {theirs}")
            return
        if isinstance(ours, list):
            for i, (a, b) in enumerate(zip(ours, theirs)):
                same(f"{what}[{i}]", a, b, tol)
            return
        if abs(ours - theirs) > tol * (1 + abs(theirs)):
            problems.append(f"{what}: python {ours}, coach {theirs}")

    same("participants", completed, report["participants"])
    same("excluded", excluded, report["excluded"])
    by_name = {c["name"]: c for c in report["conditions"]}
    evals = {}
    for c in conditions:
        mine = [p for p in people if p[0] == c]
        rc = by_name.get(c)
        if rc is None:
            problems.append(f"condition {c}: missing from report.json")
            continue
        scores = [p[2][1] for p in mine]
        evals[c] = scores
        same(f"{c}.n", len(mine), rc["n"])
        m, sd, ci = describe(scores)
        same(f"{c}.evaluation.mean", m, rc["evaluation"]["mean"])
        same(f"{c}.evaluation.sd", sd, rc["evaluation"]["sd"])
        same(f"{c}.evaluation.ci95", ci, rc["evaluation"]["ci95"])
        games = sorted({g[0] for p in mine for g in p[1]})
        same(f"{c}.training games", len(games), len(rc["training"]))
        for tg in rc["training"]:
            xs = [g[1] for p in mine for g in p[1] if g[0] == tg["game"]]
            m, _, ci = describe(xs)
            same(f"{c}.training[{tg['game']}].mean", m, tg["mean"])
            same(f"{c}.training[{tg['game']}].ci95", ci, tg["ci95"])
        found = np.mean([any(g[3] for g in p[1]) for p in mine]) if mine else 0.0
        used = np.mean([p[2][3] for p in mine]) if mine else 0.0
        same(f"{c}.strategy.found_in_training", float(found), rc["strategy"]["found_in_training"])
        same(f"{c}.strategy.used_in_evaluation", float(used), rc["strategy"]["used_in_evaluation"])
        tshare = [np.mean([g[2] for g in p[1]]) for p in mine if p[1]]
        eshare = [p[2][2] for p in mine]
        same(f"{c}.human_share.training", float(np.mean(tshare)) if tshare else 0.0, rc["human_share"]["training"])
        same(f"{c}.human_share.evaluation", float(np.mean(eshare)) if eshare else 0.0, rc["human_share"]["evaluation"])
    for t in report["tests"]:
        if t["test"] != "welch-t":
            continue
        a, b = evals.get(t["a"], []), evals.get(t["b"], [])
        if len(a) < 2 or len(b) < 2:
            same(f"welch {t['a']} > {t['b']}", None, t["p"])
            continue
        w = stats.ttest_ind(a, b, equal_var=False, alternative="greater")
        # No spread in either sample: scipy says nan (equal means) or +-inf with p 0 or 1 (different
        # means); coach says null for both, since a t-test has nothing to weigh the gap against.
        tt, pp = float(w.statistic), float(w.pvalue)
        if not math.isfinite(tt):
            tt = pp = math.nan
        same(f"welch {t['a']} > {t['b']}: t", None if math.isnan(tt) else tt, t["statistic"])
        same(f"welch {t['a']} > {t['b']}: p", None if math.isnan(pp) else pp, t["p"])
    print(json.dumps({"participants": completed, "excluded": excluded, "conditions": {c: len(evals.get(c, [])) for c in conditions}}))
    if problems:
        print("\n".join(problems), file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
