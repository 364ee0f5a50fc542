#!/usr/bin/env python3
"""The paper's claims C1-C8 decided from committed sweep reports.

Usage: python3 scripts/claims.py [SWEEPS_DIR] [--json] [--bayes-state belief|belief_and_steps_to_go]
(default docs/sweeps; prints Markdown, or with --json one object per claim and setting)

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
The SMS claims (C3, C4, C7, C8) are decided in two settings, "paper" (the paper's settings) and
"solved" (the recommended configs, on the cells that solve their variant), each on one Bayes
state (each report names its own; reports are never compared across states).
"""
import argparse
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
# A direction in which even the untrained network's layer reaches a D_s below this (its mean)
# cannot show what training put there: on the oracle bandit a history of at most 6 steps fixes
# the belief and any network's state fixes the history, so M→B is ≈ 0 for every layer, untrained
# included. A comparison in such a direction is vacuous too.
VACUOUS_UNTRAINED = 0.05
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



# ---- The SMS claims (C3, C4, C7, C8), in two settings ----------------------------------------
# "paper": the paper's settings (configs/paper/, the paper's budget), whatever the agents reached.
# "solved": the recommended configs' verdict runs (docs/results/recommended-configs.md), only
# cells that solve their variant by method §1.8 (5 seeds, seed mean at the threshold).
# Each is decided on one Bayes state (method §2): SMS values against different states measure
# different things, so nothing is compared across them.
STATES = {"belief": "the belief alone", "belief_and_steps_to_go": "the belief, then the steps-to-go"}
# A sweep analysed again on the belief alone (scripts/reanalyse.sh) is reported beside it as
# docs/sweeps/<name>_sms_belief.
BELIEF_SUFFIX = "_sms_belief"
# The recommended configs' reports, in recommended_table.py's order: a later report's cell
# replaces an earlier one's (tiger_d07's predictive cell: the bottleneck-8 config).
SOLVED_SOURCES = ("recommended_rl2", "recommended_oracle_rl2", "recommended_predictive",
                  "recommended_predictive_dynbandit", "recommended_predictive_bandit_anneal",
                  "recommended_predictive_cart", "recommended_predictive_tiger_d07_bottleneck8",
                  "recommended_oracle_predictive_decode")
C7_SOURCES = {"paper": "paper_bandit", "solved": "solved_c7"}
C8_SOURCES = {"paper": ("paper_sensitivity", "oracle"), "solved": ("solved_c8", "oracle")}
# method §4.7 (with the reasons): how many numbers fix the belief on the histories the analysis
# samples. C8 asks the latents above it to stay aligned.
BELIEF_DIMENSION = {
    "bandit": 4,  # pulls and rewarded pulls of each arm
    "dynbandit_sym": 2, "dynbandit_asym_reward": 2, "dynbandit_asym_transition": 2,  # P(arm a good)
    "tiger_s07": 1, "tiger_s08": 1, "tiger_d07": 1, "tiger_d08": 1,  # P(tiger left)
    "cart": 1,  # P(goal = +1)
    "oracle": 2,  # whether the oracle has been read, and its reading (the paper's "> 2")
}
C8_DIRECTIONS = (("bayes_to_meta", "B→M"), ("meta_to_bayes", "M→B"))


class MixedStates(ValueError):
    """Two reports' SMS values were computed against different Bayes states."""


def bayes_state(name, report):
    """The Bayes state of a report's SMS: its own "bayes_state"; in a report written before that
    field, the belief alone for a `_sms_belief` copy and the belief with the steps-to-go else."""
    return report.get("bayes_state") or ("belief" if name.endswith(BELIEF_SUFFIX) else "belief_and_steps_to_go")


def on_state(reports, state):
    """{sweep: (report name, report)} of the reports with SMS on `state`, a `_sms_belief` copy
    under its sweep's name."""
    out = {}
    for name, report in sorted(reports.items()):
        if report.get("sms") and bayes_state(name, report) == state:
            out[name[: -len(BELIEF_SUFFIX)] if name.endswith(BELIEF_SUFFIX) else name] = (name, report)
    return out


def kind_of(agent):
    """The agent kind of a report's agent label ("predictive (ppo)" → "predictive")."""
    return agent.split(" (")[0]


class Cell:
    """The runs of one agent on one variant in one report."""

    def __init__(self, source, variant, agent):
        self.name, self.report = source
        self.variant, self.agent = variant, agent

    def _row(self, layer, direction):
        """Its report's D_s row of `layer` in `direction` (None if absent)."""
        return next((r for r in self.report.get("sms", [])
                     if (r["variant"], r["agent"], r["layer"], r["measure"], r["direction"]) ==
                     (self.variant, self.agent, layer, "D_s", direction)), None)

    def ds(self, layer, direction="bayes_to_meta"):
        """The trained runs' D_s values of `layer` in `direction`."""
        row = self._row(layer, direction)
        return row["trained"]["values"] if row else []

    def untrained_mean(self, layer, direction="bayes_to_meta"):
        row = self._row(layer, direction)
        values = ((row or {}).get("untrained") or {}).get("values") or []
        return sum(values) / len(values) if values else None

    def direction_is_vacuous(self, layer, direction="bayes_to_meta"):
        """Its untrained D_s in `direction` below VACUOUS_UNTRAINED: nothing to learn there."""
        m = self.untrained_mean(layer, direction)
        return m is not None and m < VACUOUS_UNTRAINED

    def holds_no_belief(self, layer):
        """Its trained mean D_s(M→B) if that reaches VACUOUS_M2B, else None."""
        values = self.ds(layer, "meta_to_bayes")
        mean = sum(values) / len(values) if values else None
        return mean if mean is not None and mean >= VACUOUS_M2B else None

    def returns(self):
        return pooled_row([self.report], self.variant, self.agent)


def same_state(*cells):
    states = {(c.name, bayes_state(c.name, c.report)) for c in cells}
    if len({s for _, s in states}) > 1:
        raise MixedStates("refusing to compare SMS values computed against different Bayes states: " +
                          ", ".join(f"{n} ({s})" for n, s in sorted(states)))


def compare(a, layer_a, b, layer_b, sign, rule="holds"):
    """A row: D_s(B→M) of a's layer_a minus b's layer_b (Welch). Its result: with rule "holds",
    whether the difference is significant with `sign`; with "not_against", whether it is not
    significant against `sign` (joint_rl "does not improve"); VACUOUS if a layer holds no belief;
    None without a p (a cell missing, or of one seed)."""
    same_state(a, b)
    va, vb = a.ds(layer_a), b.ds(layer_b)
    row = {"place": a.variant, "a": f"{a.agent} {layer_a}", "b": f"{b.agent} {layer_b}",
           "reports": sorted({a.name, b.name}), "kinds": [kind_of(a.agent), kind_of(b.agent)],
           "n": [len(va), len(vb)], "difference": None, "p": None, "result": None}
    if len(va) > 1 and len(vb) > 1:
        row["difference"], row["p"] = welch(va, vb)
        significant = row["p"] < ALPHA
        row["result"] = (significant and sign * row["difference"] > 0) if rule == "holds" else \
            not (significant and sign * row["difference"] < 0)
    empty = [(f"{c.agent} {layer}", m) for c, layer in ((a, layer_a), (b, layer_b))
             for m in [c.holds_no_belief(layer)] if m is not None]
    if empty:
        row["result"] = VACUOUS
        row["vacuous"] = [f"{cell} holds no belief (D_s M→B {m:.2f})" for cell, m in empty]
    elif a.direction_is_vacuous(layer_a) and b.direction_is_vacuous(layer_b):
        row["result"] = VACUOUS
        row["vacuous"] = [f"untrained D_s B→M below {VACUOUS_UNTRAINED} in both: nothing to learn in it"]
    return row


def pending_row(place, a, b):
    return {"place": place, "a": a, "b": b, "reports": [], "kinds": [], "n": [], "difference": None, "p": None,
            "result": None}


def row_text(row):
    n = "/".join(str(k) for k in row["n"])
    if row["difference"] is None:
        text = f"{row['place']}: {row['a']} − {row['b']} " + ("pending" if not row["n"] else f"(n {n}, no p)")
    else:
        text = f"{row['place']}: {row['a']} − {row['b']} {row['difference']:+.4g}, p {fmt(row['p'], 4)} (n {n})"
    return text + ("" if "vacuous" not in row else " — vacuous: " + ", ".join(row["vacuous"]))


def decide(claim, setting, state, text, rows, notes=()):
    """A claim's entry: its verdict over the rows' results, the smallest n of each kind compared."""
    provisional = any(r["p"] is not None and r["result"] is not VACUOUS and min(r["n"]) < 5 for r in rows)
    detail = verdict([r["result"] for r in rows] or [None], provisional)
    smallest = {}  # over the rows compared (a p): a cell without SMS yet is pending, not compared
    for r in rows:
        for kind, n in zip(r["kinds"], r["n"] if r["p"] is not None else []):
            smallest[kind] = min(n, smallest.get(kind, n))
    return {"claim": claim, "setting": setting, "bayes_state": state, "text": text, "verdict": core_verdict(detail),
            "detail": detail, "kinds": list(smallest), "n": list(smallest.values()), "rows": rows,
            "lines": [row_text(r) for r in rows] + list(notes)}


def core_verdict(detail):
    for word in ("reproduced", "partly", "not reproduced"):
        if detail.startswith(word):
            return word
    return "undecided"


def paper_cells(sources, sweeps):
    """{variant: {agent: Cell}} of each sweep's report on the state (None where it has none)."""
    out = {}
    for sweep in sweeps:
        source = sources.get(sweep)
        cells = {}
        for r in (source[1].get("sms", []) if source else []):
            cells.setdefault(r["variant"], {})[r["agent"]] = Cell(source, r["variant"], r["agent"])
        out[sweep] = cells or None
    return out


def solved_cells(sources):
    """({(variant, kind): Cell} of the recommended cells that solve their variant, notes on the
    others), a later report's cell replacing an earlier one's."""
    latest = {}
    for sweep in SOLVED_SOURCES:
        source = sources.get(sweep)
        for r in (source[1].get("returns", []) if source else []):
            latest[(r["variant"], kind_of(r["agent"]))] = Cell(source, r["variant"], r["agent"])
    solved, notes = {}, []
    for key, cell in sorted(latest.items()):
        row = cell.returns()
        if solves(row) is True:
            solved[key] = cell
        else:
            notes.append(f"{key[0]} {cell.agent} ({cell.name}): not solved by §1.8 ({fmt(row and row['mean'])}, "
                         f"n {row['n'] if row else 0}), left out")
    missing = [s for s in SOLVED_SOURCES if s not in sources]
    if missing:
        notes.append("not analysed on this state yet: " + ", ".join(missing))
    return solved, notes


def claim_c3(setting, sources, state):
    text = "the predictive bottleneck's D_s(B→M) below RL²'s on every task"
    pair = ("predictive bottleneck", "rl2 bottleneck")
    rows, notes = [], []
    if setting == "paper":
        for sweep, cells in paper_cells(sources, SMS_SWEEPS).items():
            for variant, by_agent in (cells or {sweep: {}}).items():
                if "predictive" in by_agent and "rl2" in by_agent:
                    rows.append(compare(by_agent["predictive"], "bottleneck", by_agent["rl2"], "bottleneck", -1))
                else:
                    rows.append(pending_row(sweep, *pair))
    else:
        solved, notes = solved_cells(sources)
        for variant in sorted({v for v, _ in solved}):
            if (variant, "predictive") in solved and (variant, "rl2") in solved:
                rows.append(compare(solved[(variant, "predictive")], "bottleneck", solved[(variant, "rl2")],
                                    "bottleneck", -1))
    return decide("C3", setting, state, text, rows, notes)


def claim_c4(setting, sources, state):
    text = "both kinds' recurrent layers fail D_s(B→M): above their bottlenecks"
    rows, notes = [], []
    if setting == "paper":
        for sweep, cells in paper_cells(sources, SMS_SWEEPS).items():
            for variant, by_agent in (cells or {sweep: {}}).items():
                for kind in KINDS:
                    rows.append(compare(by_agent[kind], "recurrent", by_agent[kind], "bottleneck", +1)
                                if kind in by_agent else pending_row(sweep, f"{kind} recurrent", f"{kind} bottleneck"))
    else:
        solved, notes = solved_cells(sources)
        for (variant, kind), cell in sorted(solved.items()):
            rows.append(compare(cell, "recurrent", cell, "bottleneck", +1))
    return decide("C4", setting, state, text, rows, notes)


def claim_c7(setting, sources, state):
    """no_kl's bottleneck significantly worse aligned than the predictive agent's; joint_rl's not
    significantly better. Solved: on the variants where the predictive cell solves."""
    text = "no_kl worsens the bottleneck's alignment; joint_rl does not improve it"
    sweep = C7_SOURCES[setting]
    rows, notes = [], []
    for variant, by_agent in (paper_cells(sources, [sweep])[sweep] or {sweep: {}}).items():
        base = by_agent.get("predictive")
        if setting == "solved" and base is not None and solves(base.returns()) is not True:
            notes.append(f"{variant}: the predictive cell does not solve it ({fmt(base.returns()['mean'])}), left out")
            continue
        if base is not None and setting == "solved":
            notes.append(f"{variant} predictive return {fmt(base.returns()['mean'])} (solves: True)")
        for kind, rule in (("no_kl", "holds"), ("joint_rl", "not_against")):
            other = by_agent.get(kind)
            rows.append(compare(other, "bottleneck", base, "bottleneck", +1, rule) if other and base else
                        pending_row(variant, f"{kind} bottleneck", "predictive bottleneck"))
            if other and setting == "solved":
                r = other.returns()
                notes.append(f"{variant} {kind} return {fmt(r and r['mean'])} (solves: {solves(r)})")
    return decide("C7", setting, state, text, rows, notes)


def claim_c8(setting, sources, state):
    """Per D_s direction and latent L above the task's belief dimension: the predictive
    bottleneck's D_s significantly below that of the bottlenecks too small for it (pooled), as in
    the paper's figure. The bottleneck of 2L units holds a latent of L (method §5.4)."""
    sweep, task = C8_SOURCES[setting]
    dim = BELIEF_DIMENSION[task]
    text = f"the bottleneck stays aligned above the belief dimension ({task}: {dim})"
    source = sources.get(sweep)
    if source is None:
        return decide("C8", setting, state, text, [pending_row(sweep, f"L > {dim}", f"L ≤ {dim}")])
    sizes = {}
    for r in source[1].get("sms", []):
        size = re.search(r"(\d+)$", r["variant"])
        if size and r["agent"] == "predictive":
            sizes[int(size.group(1)) // 2] = Cell(source, r["variant"], "predictive")
    notes = []
    for L, cell in sorted(sizes.items()):
        ret = cell.returns()
        values = ", ".join(f"{name} {fmt(sum(v) / len(v), 3)}" for d, name in C8_DIRECTIONS
                           for v in [cell.ds("bottleneck", d)] if v)
        notes.append(f"L {L} (bottleneck {2 * L}): D_s {values}; return {fmt(ret and ret['mean'])} "
                     f"(n {ret['n'] if ret else 0}, solves: {solves(ret)})")
    small, large = [L for L in sizes if L <= dim], sorted(L for L in sizes if L > dim)
    rows = []
    for d, name in C8_DIRECTIONS:
        low = [x for L in small for x in sizes[L].ds("bottleneck", d)]
        for L in large:
            values = sizes[L].ds("bottleneck", d)
            row = {"place": f"{task} D_s {name}", "a": f"L {L}", "b": f"L ≤ {dim}", "reports": [source[0]],
                   "kinds": ["predictive"], "n": [len(values)], "difference": None, "p": None, "result": None}
            if len(values) > 1 and len(low) > 1:
                row["difference"], row["p"] = welch(values, low)
                row["result"] = row["p"] < ALPHA and row["difference"] < 0
                row["n"] = [len(values), len(low)]
                row["kinds"] = ["predictive", "predictive"]
            if all(sizes[k].direction_is_vacuous("bottleneck", d) for k in small + [L]):
                row["result"] = VACUOUS
                row["vacuous"] = [f"untrained D_s {name} below {VACUOUS_UNTRAINED} at every size compared: "
                                  "nothing to learn in it"]
            rows.append(row)
    return decide("C8", setting, state, text, rows, notes)


SMS_CLAIMS = (claim_c3, claim_c4, claim_c7, claim_c8)


def off_state(reports, state, sweeps):
    """Notes on the sweeps among `sweeps` analysed on another Bayes state only."""
    sources, notes = on_state(reports, state), []
    for other in sorted(set(STATES) - {state}):
        for sweep in sweeps:
            if sweep not in sources and sweep in on_state(reports, other):
                notes.append(f"{sweep}: analysed on {STATES[other]} only ({other})")
    return notes


def sms_claims(reports, setting, state="belief"):
    sources = on_state(reports, state)
    entries = [decide_claim(setting, sources, state) for decide_claim in SMS_CLAIMS]
    if setting == "paper":
        for e in entries:
            sweeps = {"C3": SMS_SWEEPS, "C4": SMS_SWEEPS, "C7": [C7_SOURCES["paper"]], "C8": [C8_SOURCES["paper"][0]]}
            e["lines"] += off_state(reports, state, sweeps[e["claim"]])
    return entries


def other_claims(reports):
    """C1, C2, C5, C6: returns and learning speed, in the paper's settings (no Bayes state)."""
    out = []
    for cid, text, decide_claim in (
            ("C1", "both agents reach the Bayes-optimal return on C1's tasks", claim_c1),
            ("C2", "only the predictive agent solves the oracle bandit and tiger_d07", claim_c2),
            ("C5", "zero-shot tiger_d07 → accuracy 0.8: predictive ahead", claim_c5),
            ("C6", "oracle transfer: the predictive agent adapts faster", claim_c6)):
        detail, lines = decide_claim(reports)
        out.append({"claim": cid, "setting": "paper", "bayes_state": None, "text": text,
                    "verdict": core_verdict(detail), "detail": detail, "kinds": [], "n": [], "rows": [],
                    "lines": lines})
    return out


def all_claims(reports, state="belief"):
    by_id = {}
    for entry in other_claims(reports) + sms_claims(reports, "paper", state) + sms_claims(reports, "solved", state):
        by_id.setdefault(entry["claim"], []).append(entry)
    return [e for cid in sorted(by_id) for e in by_id[cid]]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sweeps", nargs="?", default="docs/sweeps", help="the directory of committed reports")
    parser.add_argument("--json", action="store_true", help="one JSON object per claim and setting")
    parser.add_argument("--bayes-state", choices=sorted(STATES), default="belief",
                        help="the Bayes state the SMS claims are decided on (method §2)")
    args = parser.parse_args()
    claims = all_claims(load_reports(args.sweeps), args.bayes_state)
    if args.json:
        print(json.dumps([{k: e[k] for k in ("claim", "setting", "bayes_state", "verdict", "detail", "kinds", "n",
                                             "rows")} for e in claims], indent=2))
        return
    print("| id | setting | claim | Bayes state | verdict | evidence |\n|---|---|---|---|---|---|")
    for e in claims:
        state = STATES.get(e["bayes_state"], "–")
        print(f"| {e['claim']} | {e['setting']} | {e['text']} | {state} | **{e['detail']}** | " +
              "<br>".join(e["lines"]) + " |")


if __name__ == "__main__":
    main()
