#!/usr/bin/env python3
"""The table of scripts/fidelity_ablation.sh: per variant, agent kind and step, the seed mean
+- sem of the runs' expected returns (method §1.8: the control variate where eval knew the exact
Bayes return, else the sampled mean), the paired gap to the Bayes-optimal agent, the final
training entropy and how many runs are solved on their own evaluation stream.
With --runs CSV it also writes one row per run (the numbers behind each cell).
Usage: scripts/fidelity_table.py OUT_DIR [--runs CSV]"""
import csv
import json
import math
import os
import re
import sys
from collections import defaultdict

NAME = re.compile(r"^(?P<variant>.+)-(?P<kind>rl2|predictive|no_kl|joint_rl)-(?P<step>\d-[a-z]+)-seed(?P<seed>\d+)$")


def mean_sem(xs):
    m = sum(xs) / len(xs)
    if len(xs) < 2:
        return m, float("nan")
    var = sum((x - m) ** 2 for x in xs) / (len(xs) - 1)
    return m, math.sqrt(var / len(xs))


def pm(m, sem):
    return f"{m:.3f}" if math.isnan(sem) else f"{m:.3f} ± {sem:.3f}"


def final_entropy(run):
    with open(os.path.join(run, "metrics.csv")) as f:
        rows = list(csv.DictReader(f))
    return float(rows[-1]["losses/entropy"]) if rows else float("nan")


def main(out, runs_csv=None):
    groups = defaultdict(list)
    for name in sorted(os.listdir(out)):
        m = NAME.match(name)
        run = os.path.join(out, name)
        if not m or not os.path.isfile(os.path.join(run, "eval.json")):
            continue
        e = json.load(open(os.path.join(run, "eval.json")))
        expected = e.get("return_cv_mean", e["return_mean"])
        groups[(m["variant"], m["kind"], m["step"])].append(
            dict(seed=int(m["seed"]), expected=expected, gap=e["gap_to_bayes"], solved=expected >= e["solved_threshold"],
                 entropy=final_entropy(run), threshold=e["solved_threshold"], wall=wall_seconds(run)))
    if runs_csv:
        with open(runs_csv, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["variant", "agent", "step", "seed", "expected_return", "gap_to_bayes", "final_entropy",
                        "solved", "train_wall_s"])
            for (variant, kind, step), runs in sorted(groups.items()):
                for r in sorted(runs, key=lambda r: r["seed"]):
                    w.writerow([variant, kind, step, r["seed"], f"{r['expected']:.4f}", f"{r['gap']:.4f}",
                                f"{r['entropy']:.4f}", int(r["solved"]), f"{r['wall']:.0f}"])
    print("| variant | agent | change (cumulative) | seeds | expected return | gap to Bayes | final entropy | "
          "solved runs | seed mean ≥ threshold (§1.8; * fewer than 5 seeds) | train s / run |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (variant, kind, step), runs in sorted(groups.items()):
        ret, ret_sem = mean_sem([r["expected"] for r in runs])
        gap, gap_sem = mean_sem([r["gap"] for r in runs])
        ent, _ = mean_sem([r["entropy"] for r in runs])
        wall, _ = mean_sem([r["wall"] for r in runs])
        solved = sum(r["solved"] for r in runs)
        # method §1.8 decides for a kind on >= 5 seeds; with fewer it is the same test, not a verdict.
        verdict = ("yes" if ret >= runs[0]["threshold"] else "no") + ("" if len(runs) >= 5 else "*")
        print(f"| {variant} | {kind} | {step} | {','.join(str(r['seed']) for r in sorted(runs, key=lambda r: r['seed']))} "
              f"| {pm(ret, ret_sem)} | {pm(gap, gap_sem)} | {ent:.3f} | {solved}/{len(runs)} "
              f"| {verdict} (≥ {runs[0]['threshold']}) | {wall:.0f} |")


def wall_seconds(run):
    with open(os.path.join(run, "metrics.csv")) as f:
        rows = list(csv.DictReader(f))
    return float(rows[-1]["wall_s"]) if rows else float("nan")


if __name__ == "__main__":
    args = sys.argv[1:]
    if len(args) == 3 and args[1] == "--runs":
        main(args[0], args[2])
    elif len(args) == 1:
        main(args[0])
    else:
        sys.exit(__doc__)
