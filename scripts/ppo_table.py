#!/usr/bin/env python3
"""The table of PPO against A2C (issue [5/6]) from one report of both sweeps:

    metarl report --sweep docs/sweeps/ppo_table --sweep docs/sweeps/ppo_table_a2c --out OUT
    python3 scripts/ppo_table.py OUT/report.json

Per variant and agent kind (A2C's `rl2` beside PPO's `rl2 (ppo)`, and so on): each algorithm's
seed mean ± sem of the expected return (the control variate where every run of the cell has it,
as the report's §1.8 verdict), the runs solved on their own evaluation, PPO − A2C with Welch's
two-sided p, the time to solve from the report's learning speed (the mean over the runs that
reached the threshold of the update, and of the training seconds, at which the mean of 5 logging
rows first reaches it; "–" where no run did), the training seconds a run and the budget.
"""
import json
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from claims import welch  # noqa: E402  (one Welch test for every script)

PPO_SUFFIX = " (ppo)"
SWEEP_SUFFIX = re.compile(r" \[[^\]]*\]$")  # a report of several sweeps names each cell's: "rl2 [ppo_table_a2c]"


def expected_values(row):
    return (row["return_cv"] if row.get("return_cv") else row["return"])["values"]


def mean_sem_text(values):
    if not values:
        return "–"
    n = len(values)
    m = sum(values) / n
    digits = 2 if abs(m) >= 100 else 3
    if n < 2:
        return f"{m:.{digits}f} (n 1)"
    sem = (sum((v - m) ** 2 for v in values) / (n - 1) / n) ** 0.5
    return f"{m:.{digits}f} ± {sem:.{digits}f}"


def mean_text(stats, digits):
    return "–" if not stats or not stats.get("n") else f"{stats['mean']:.{digits}f}"


def cells(report):
    """{(variant, kind): {"returns": row, "speed": row}} over the report's rows, the kinds without
    the sweep names a report of several sweeps adds."""
    out = {}
    for section, key in (("returns", "returns"), ("learning_speed", "speed")):
        for r in report.get(section, []):
            out.setdefault((r["variant"], SWEEP_SUFFIX.sub("", r["agent"])), {})[key] = r
    return out


def budget_text(row):
    b = row.get("budget") or {}
    return f"{b.get('updates')} × {b.get('hidden_size')}" if isinstance(b, dict) and b else "–"


def pair_line(variant, kind, a2c, ppo):
    ra, rp = a2c.get("returns"), ppo.get("returns")
    va, vp = expected_values(ra), expected_values(rp)
    diff_text = "–"
    if len(va) > 1 and len(vp) > 1:
        diff, p = welch(vp, va)
        diff_text = f"{diff:+.3f}, p {p:.3f}"
    both = (ra, rp)
    solved = " / ".join(f"{r['solved']}/{r['judged']}" for r in both)
    speeds = [c.get("speed") or {} for c in (a2c, ppo)]
    to_solve = " / ".join(
        f"{mean_text(s.get('updates_to_solve'), 0)} ({s.get('solved', 0)}/{s.get('judged_solve', 0)})" for s in speeds)
    seconds_to_solve = " / ".join(mean_text(s.get("seconds_to_solve"), 1) for s in speeds)
    train_s = " / ".join(mean_text(r.get("train_seconds"), 1) for r in both)
    budgets = {budget_text(r) for r in both}
    budget = budgets.pop() if len(budgets) == 1 else " / ".join(budget_text(r) for r in both) + " (differ)"
    return (f"| {variant} | {kind} | {mean_sem_text(va)} | {mean_sem_text(vp)} | {diff_text} | {solved} | {to_solve} "
            f"| {seconds_to_solve} | {train_s} | {budget} |")


def table(report):
    c = cells(report)
    lines = ["| variant | agent | A2C return | PPO return | PPO − A2C (Welch p) | runs solved A2C / PPO | "
             "updates to solve A2C / PPO (runs that did) | train s to solve A2C / PPO | train s a run A2C / PPO | "
             "budget (updates × units) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for (variant, kind), ppo in c.items():
        if not kind.endswith(PPO_SUFFIX):
            continue
        a2c = c.get((variant, kind[: -len(PPO_SUFFIX)]))
        if a2c and "returns" in a2c and "returns" in ppo:
            lines.append(pair_line(variant, kind[: -len(PPO_SUFFIX)], a2c, ppo))
    return "\n".join(lines)


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: scripts/ppo_table.py REPORT_JSON (of metarl report --sweep PPO_SWEEP --sweep A2C_SWEEP)")
    with open(sys.argv[1]) as f:
        print(table(json.load(f)))


if __name__ == "__main__":
    main()
