#!/usr/bin/env python3
"""The paper's claims C1-C8 (issue [3/6]) decided from committed sweep reports.

Usage: python3 scripts/claims.py [SWEEPS_DIR]      (default docs/sweeps; prints Markdown)

Each claim names the sweeps (and, where a sweep's cells are override sets, the cell) whose
report.json backs it; a report that does not exist yet makes its evidence "pending". The rules:
- a kind *solves* a variant when its seed mean (the control variate where every run has it)
  reaches the threshold over >= 5 seeds (method §1.8); with fewer seeds a pass is provisional;
- a comparison *holds* when Welch's two-sided p < 0.05 with the difference in the claimed direction.
Verdicts: reproduced (holds everywhere the claim speaks of), partly (somewhere), not reproduced
(nowhere), pending (no report yet, or no p: a cell with one seed); "so far" where some of its
places have no report yet.
Verdicts from fewer than 5 seeds carry "(provisional)".
An SMS comparison that involves a layer holding no belief (VACUOUS_M2B) decides nothing: that
place is counted as vacuous, not as evidence ("undecided" where every place is).
"""
import json
import math
import os
import re
import sys

ALPHA = 0.05
KINDS = ("rl2", "predictive")
C1_TASKS = ("bandit", "dynbandit_sym", "dynbandit_asym_reward", "dynbandit_asym_transition", "tiger_s07",
            "tiger_s08", "cart")
# C1's sources: (sweeps whose runs pool into one row, {variant: cell} where a sweep's cells are
# override sets, not the variant's name). Fast defaults first ([1/6]'s table and the runs of
# its new defaults), then the paper's budget.
C1_SOURCES = [(["fidelity_table"], {}), (["dynbandit_rl2_table"], {}), (["bandit_rl2_entropy_longer"], {}),
              (["cart_vae_anneal"], {"cart": "lr0.001 lr_final0"}),
              (["fidelity_paper_budget", "fidelity_paper_budget_cart2"], {}),
              (["fidelity_paper_budget_dynbandit", "fidelity_paper_budget_dynbandit_transition"], {}),
              (["paper_tiger_s08"], {}), (["paper_bandit"], {})]
RANK = {None: 0, False: 1, "provisional": 2, True: 3}  # the strongest evidence a cell has
SMS_SWEEPS = ("paper_tiger_s08", "paper_tiger_d07", "paper_bandit", "paper_oracle")
# A layer from which no map recovers even a tenth of the Bayes state's variance (its trained
# D_s(M→B) at least 0.9; 1 is the mean's) holds no belief, e.g. a collapsed latent. Every Bayes
# state simulates such a near-constant state, so its D_s(B→M) is low however little it learned,
# and a B→M comparison involving it says nothing about alignment.
VACUOUS_M2B = 0.9
VACUOUS = "vacuous"


def load_reports(root):
    reports = {}
    for name in sorted(os.listdir(root)) if os.path.isdir(root) else []:
        path = os.path.join(root, name, "report.json")
        if os.path.isfile(path):
            with open(path) as f:
                reports[name] = json.load(f)
    return reports


def fmt(x, digits=2):
    return "–" if x is None else f"{x:.{digits}f}"


def mean_sem(stats):
    n = stats.get("n", 0) if stats else 0
    if not n:
        return None, None, 0
    std = stats.get("std") or 0.0
    return stats["mean"], std / n ** 0.5, n


def pooled_row(reports, variant, kind):
    """A returns row's seed mean (the control variate where it has it), sem, n, threshold and budget,
    pooled over several reports (a cell split over sweeps)."""
    values, threshold, budgets = [], None, []
    for report in reports:
        for r in report.get("returns", []):
            if r["variant"] == variant and r["agent"] == kind:
                values += (r["return_cv"] if r.get("return_cv") else r["return"])["values"]
                threshold = r.get("threshold")
                b = r.get("budget") or {}
                budgets.append(f"{b.get('updates')} × {b.get('hidden_size')}")
    if not values:
        return None
    n = len(values)
    mean = sum(values) / n
    sem = (sum((v - mean) ** 2 for v in values) / (n - 1) / n) ** 0.5 if n > 1 else None
    return {"mean": mean, "sem": sem, "n": n, "threshold": threshold, "budget": ", ".join(sorted(set(budgets)))}


def solves(row):
    """True / False with n >= 5, 'provisional' / False below; None without a threshold."""
    if row is None or row["threshold"] is None or row["mean"] is None:
        return None
    passed = row["mean"] >= row["threshold"]
    return ("provisional" if row["n"] < 5 else True) if passed else False


def compared(report, section, measure, a, b, variant=None, task=None):
    for r in report.get(section, []):
        if variant is not None and r["variant"] != variant:
            continue
        if section == "kinds_compared":
            if r["agent"] == a and r["against"] == b and r.get("task") == task:
                return r
        elif r["measure"] == measure and r["a"] == a and r["b"] == b:
            return r
    return None


def holds(row, sign):
    """Whether a compared row shows a significant difference of `sign`; None where it cannot tell
    (no row, or no p: a cell with a single seed)."""
    if row is None or row.get("p") is None:
        return None
    return row["p"] < ALPHA and sign * row["difference"] > 0


def few_seeds(row):
    """A comparison that was tested (it has a p) with fewer than 5 seeds in a cell: provisional."""
    return row is not None and row.get("p") is not None and min(row["n"]) < 5


def verdict(results, provisional):
    """results: one bool per place the claim speaks of (None: no data there; VACUOUS: a place
    whose comparison cannot decide the claim)."""
    known = [r for r in results if r is not None and r is not VACUOUS]
    vacuous = sum(r is VACUOUS for r in results)
    note = f"; {vacuous} place{'s' if vacuous > 1 else ''} vacuous" if vacuous else ""
    if not known:
        return ("undecided" if vacuous and None not in results else "pending") + note
    so_far = "" if None not in results else " so far"
    if all(known):
        v = "reproduced" + so_far
    elif any(known):
        v = "partly"
    else:
        v = "not reproduced" + so_far
    return v + (" (provisional)" if provisional else "") + note


def p_text(row):
    return "–" if row is None else f"{row['difference']:+.4g}, p {fmt(row.get('p'), 4)} (n {row['n'][0]}/{row['n'][1]})"


def claim_c1(reports):
    lines, results, provisional = [], [], False
    for v in C1_TASKS:
        for k in KINDS:
            best, where = None, []
            for sweeps, cells in C1_SOURCES:
                row = pooled_row([reports[w] for w in sweeps if w in reports], cells.get(v, v), k)
                if row is None:
                    continue
                s = solves(row)
                where.append(f"{'+'.join(sweeps)} {fmt(row['mean'])} ± {fmt(row['sem'])} (n {row['n']}, "
                             f"{row['budget']})" + (" **solved**" if s is True else
                                                     " solved, provisional" if s == "provisional" else ""))
                best = max(best, s, key=RANK.get)
            results.append(None if best is None else bool(best))
            provisional |= best == "provisional"
            lines.append(f"{v} {k}: " + ("; ".join(where) if where else "pending"))
    return verdict(results, provisional), lines


def claim_c2(reports):
    lines, results, provisional = [], [], False
    for v, sweep in (("oracle", "paper_oracle"), ("tiger_d07", "paper_tiger_d07")):
        rep = reports.get(sweep)
        pred = pooled_row([rep], v, "predictive") if rep else None
        rl2 = pooled_row([rep], v, "rl2") if rep else None
        sp, sr = solves(pred), solves(rl2)
        ok = None if sp is None or sr is None else bool(sp) and not sr
        provisional |= ok is not None and min(pred["n"], rl2["n"]) < 5
        results.append(ok)
        gap = compared(rep, "kinds_compared", None, "predictive", "rl2", v) if rep else None
        lines.append(f"{v} ({sweep}): predictive {fmt(pred and pred['mean'])} (solves: {sp}), rl2 "
                     f"{fmt(rl2 and rl2['mean'])} (solves: {sr}); predictive − rl2 {p_text(gap)}")
    return verdict(results, provisional), lines


def beliefless(report, variant, cells):
    """The cells ("<agent> <layer>") among `cells` of `variant` whose mean trained D_s(M→B)
    reaches VACUOUS_M2B, each with that mean."""
    found = []
    for r in report.get("sms", []):
        cell, values = f"{r['agent']} {r['layer']}", r["trained"]["values"]
        if (r["variant"] != variant or r["measure"] != "D_s" or r["direction"] != "meta_to_bayes"
                or cell not in cells or not values):
            continue
        mean = sum(values) / len(values)
        if mean >= VACUOUS_M2B:
            found.append((cell, mean))
    return found


def sms_claim(reports, sweeps, pairs, sign):
    """pairs: (a, b) cells of sms_compared whose D_s B→M difference a − b must have `sign`."""
    lines, results, provisional = [], [], False
    for sweep in sweeps:
        rep = reports.get(sweep)
        for a, b in pairs:
            row = compared(rep, "sms_compared", "D_s B→M", a, b) if rep else None
            empty = beliefless(rep, row["variant"], (a, b)) if row else []
            line = f"{sweep}: {a} − {b} {p_text(row) if rep else 'pending'}"
            if empty:
                results.append(VACUOUS)
                line += " — vacuous: " + ", ".join(f"{c} holds no belief (D_s M→B {m:.2f})" for c, m in empty)
            else:
                results.append(holds(row, sign))
                provisional |= few_seeds(row)
            lines.append(line)
    return verdict(results, provisional), lines


def claim_c5(reports):
    rep = reports.get("paper_tiger_d07")
    task = "tiger(accuracy=0.8,horizon=40,stay_prob=0.9)"
    row = compared(rep, "kinds_compared", None, "predictive", "rl2", "tiger_d07", task) if rep else None
    rets = {r["agent"]: mean_sem(r["return"]) for r in (rep or {}).get("other_tasks", []) if r["task"] == task}
    line = "; ".join(f"{k} {fmt(m)} ± {fmt(s)} (n {n})" for k, (m, s, n) in rets.items()) or "pending"
    v = verdict([holds(row, +1)], few_seeds(row))
    return v, [f"zero-shot at accuracy 0.8: {line}; predictive − rl2 {p_text(row)}"]


def speed_values(report, agent, key):
    """The per-run values of a learning_speed row (key: updates_to_fraction or curve_mean_return);
    the updates only where every run reached the fraction, as the report compares them."""
    row = next((r for r in (report or {}).get("learning_speed", []) if r["agent"] == agent), None)
    if row is None or len(row[key]["values"]) < row["seeds"]:
        return []
    return row[key]["values"]


def claim_c6(reports):
    """Decided on paper_oracle_transfer alone (predictive against RL², both pretrained); the
    control paper_oracle_scratch says per kind whether the pretraining helped at all."""
    rep = reports.get("paper_oracle_transfer")
    rows = [r for r in (rep or {}).get("learning_speed_compared", []) if r["a"].startswith("predictive")]
    speed = next((r for r in rows if r["measure"] == "updates to reach the fraction"), None)
    curve = next((r for r in rows if r["measure"] == "training-curve mean return"), None)
    row, sign = (speed, -1) if speed else (curve, +1)
    v = verdict([holds(row, sign)], few_seeds(row))
    lines = [f"{r['measure']}: {r['a']} − {r['b']} {p_text(r)}" for r in rows] or ["pending"]
    scratch = reports.get("paper_oracle_scratch")
    for kind in KINDS if rep and scratch else ():
        for key, measure in (("updates_to_fraction", "updates to 90% of Bayes"), ("curve_mean_return", "curve mean")):
            a, b = speed_values(rep, kind, key), speed_values(scratch, kind, key)
            if len(a) > 1 and len(b) > 1:
                diff, p = welch(a, b)
                lines.append(f"{kind} pretrained − from scratch, {measure}: {diff:+.4g}, p {p:.4f} (n {len(a)}/{len(b)})")
    return v, lines


def claim_c7(reports):
    v, lines = sms_claim(reports, ["paper_bandit"], [("no_kl bottleneck", "predictive bottleneck")], +1)
    rep = reports.get("paper_bandit")
    row = compared(rep, "sms_compared", "D_s B→M", "joint_rl bottleneck", "predictive bottleneck") if rep else None
    # "joint_rl does not improve it": no significant decrease against the predictive agent.
    improves = holds(row, -1)
    lines.append(f"paper_bandit: joint_rl bottleneck − predictive bottleneck {p_text(row) if rep else 'pending'}")
    if v == "pending":
        return "pending", lines
    if improves is None:
        return v + ", joint_rl pending", lines
    return (v if not improves else v + "; but joint_rl does improve it"), lines


def betainc(a, b, x):
    """The regularized incomplete beta function I_x(a, b) (continued fraction, Lentz)."""
    if x <= 0 or x >= 1:
        return 0.0 if x <= 0 else 1.0
    if x > (a + 1) / (a + b + 2):
        return 1.0 - betainc(b, a, 1.0 - x)
    front = math.exp(math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log(1 - x)) / a
    tiny, f, c, d = 1e-300, 1.0, 1.0, 0.0
    for i in range(400):
        m = i // 2
        if i == 0:
            num = 1.0
        elif i % 2 == 0:
            num = m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m))
        else:
            num = -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))
        d = 1.0 + num * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + num / c
        c = c if abs(c) > tiny else tiny
        f *= c * d
        if abs(1.0 - c * d) < 1e-12:
            break
    return front * (f - 1.0)


def welch(a, b):
    """Welch's two-sided t-test of the means of samples a and b: (difference a − b, p)."""
    na, nb = len(a), len(b)
    ma, mb = sum(a) / na, sum(b) / nb
    va = sum((x - ma) ** 2 for x in a) / (na - 1)
    vb = sum((x - mb) ** 2 for x in b) / (nb - 1)
    se2 = va / na + vb / nb
    if se2 == 0:
        return ma - mb, (1.0 if ma == mb else 0.0)
    t = (ma - mb) / math.sqrt(se2)
    df = se2 ** 2 / ((va / na) ** 2 / (na - 1) + (vb / nb) ** 2 / (nb - 1))
    return ma - mb, betainc(df / 2, 0.5, df / (df + t * t))


# method §5.4 and the paper's appendix ("Sensitivity analysis"): the oracle bandit's belief
# dimension counts as 2 and the predictive bottleneck of 2L units holds a latent of L. The
# paper's figure: at L <= 2 all four dissimilarities are high, above 2 all are "similarly low".
C8_BELIEF_DIMENSION = 2
C8_DIRECTIONS = (("bayes_to_meta", "B→M"), ("meta_to_bayes", "M→B"))


def bottleneck_ds(report):
    """{(agent, L): {direction: the trained runs' D_s values}} of the bottleneck layer."""
    cells = {}
    for r in report.get("sms", []):
        size = re.search(r"(\d+)$", r["variant"])
        if size and r["measure"] == "D_s" and r["layer"] == "bottleneck":
            cells.setdefault((r["agent"], int(size.group(1)) // 2), {})[r["direction"]] = r["trained"]["values"]
    return cells


def claim_c8(reports):
    """Per D_s direction and latent L above the belief dimension: the predictive bottleneck's D_s
    significantly below that of the too-small bottlenecks (L <= 2, pooled), as in the figure."""
    rep = reports.get("paper_sensitivity")
    if rep is None:
        return "pending", ["pending"]
    cells = bottleneck_ds(rep)
    lines = []
    for agent, L in sorted(cells, key=lambda c: (c[1], c[0])):
        text = ", ".join(f"{name} {fmt(sum(v) / len(v), 3)}" for d, name in C8_DIRECTIONS
                         for v in [cells[(agent, L)].get(d, [])] if v)
        lines.append(f"L {L} (bottleneck {2 * L}) {agent}: D_s {text} (n {len(next(iter(cells[(agent, L)].values())))})")
    pred = {L: v for (agent, L), v in cells.items() if agent == "predictive"}
    small = [L for L in pred if L <= C8_BELIEF_DIMENSION]
    large = sorted(L for L in pred if L > C8_BELIEF_DIMENSION)
    if not small or not large:
        return "pending", lines
    results, n_min = [], min(len(v) for cells_L in pred.values() for v in cells_L.values())
    for d, name in C8_DIRECTIONS:
        low = [x for L in small for x in pred[L].get(d, [])]
        for L in large:
            values = pred[L].get(d, [])
            if len(values) < 2 or len(low) < 2:
                results.append(None)
                continue
            diff, p = welch(values, low)
            results.append(p < ALPHA and diff < 0)
            lines.append(f"predictive D_s {name}, L {L} − L ≤ {C8_BELIEF_DIMENSION}: {diff:+.4g}, p {p:.4f}")
    return verdict(results, n_min < 5), lines


# A sweep re-analysed with the authors' Bayes state (analysis.bayes_state=belief: the belief
# without the steps-to-go) is reported beside it as docs/sweeps/<name>_sms_belief.
BELIEF_SUFFIX = "_sms_belief"


def belief_reports(reports):
    return {name[: -len(BELIEF_SUFFIX)]: r for name, r in reports.items() if name.endswith(BELIEF_SUFFIX)}


def sms_claims(reports, state):
    """C3, C4, C7 and C8, decided on the SMS of `reports`; `state` names its Bayes state."""
    return [
        ("C3", f"predictive bottleneck D_s(B→M) below RL²'s on every task ({state})",
         sms_claim(reports, SMS_SWEEPS, [("predictive bottleneck", "rl2 bottleneck")], -1)),
        ("C4", f"both kinds' recurrent layers fail D_s(B→M) ({state})",
         sms_claim(reports, SMS_SWEEPS,
                   [("rl2 recurrent", "rl2 bottleneck"), ("predictive recurrent", "predictive bottleneck")], +1)),
        ("C7", f"no_kl worsens the bottleneck's alignment; joint_rl does not improve it ({state})", claim_c7(reports)),
        ("C8", f"the bottleneck stays aligned above the belief dimension ({state})", claim_c8(reports)),
    ]


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "docs/sweeps"
    reports = load_reports(root)
    by_id = {cid: row for cid, *row in sms_claims(reports, "Bayes state: belief and steps-to-go, method §2")}
    authors = sms_claims(belief_reports(reports), "Bayes state: the belief alone, the authors' code")
    claims = [
        ("C1", "both agents reach the Bayes-optimal return on C1's tasks", claim_c1(reports)),
        ("C2", "only the predictive agent solves the oracle bandit and tiger_d07", claim_c2(reports)),
        ("C3", *by_id["C3"]), ("C3′", *authors[0][1:]),
        ("C4", *by_id["C4"]), ("C4′", *authors[1][1:]),
        ("C5", "zero-shot tiger_d07 → accuracy 0.8: predictive ahead", claim_c5(reports)),
        ("C6", "oracle transfer: the predictive agent adapts faster", claim_c6(reports)),
        ("C7", *by_id["C7"]), ("C7′", *authors[2][1:]),
        ("C8", *by_id["C8"]), ("C8′", *authors[3][1:]),
    ]
    print("| id | claim | verdict | evidence |\n|---|---|---|---|")
    for cid, text, (v, lines) in claims:
        print(f"| {cid} | {text} | **{v}** | " + "<br>".join(lines) + " |")


if __name__ == "__main__":
    main()
