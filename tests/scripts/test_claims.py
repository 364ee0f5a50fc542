#!/usr/bin/env python3
"""scripts/claims.py on synthetic sweep reports whose verdicts are known.
Usage: test_claims.py PATH/TO/claims.py"""
import importlib.util
import json
import os
import re
import sys
import tempfile
import unittest

spec = importlib.util.spec_from_file_location("claims", sys.argv.pop(1))
claims = importlib.util.module_from_spec(spec)
spec.loader.exec_module(claims)


def returns_row(variant, agent, values, threshold):
    n = len(values)
    mean = sum(values) / n
    std = (sum((v - mean) ** 2 for v in values) / (n - 1)) ** 0.5 if n > 1 else None
    return {"variant": variant, "agent": agent, "threshold": threshold, "return_cv": None,
            "return": {"mean": mean, "n": n, "std": std, "values": values},
            "budget": {"updates": 300000, "hidden_size": 256}}


def spread(mean, n=5, step=0.002):
    """n values around mean (a seed spread)."""
    return [mean + step * (i - (n - 1) / 2) for i in range(n)]


def sms_rows(variant, agent, b2m, m2b=None, layer="bottleneck"):
    """A report's D_s rows of one cell's layer: the trained values of each direction."""
    m2b = m2b if m2b is not None else spread(0.05, len(b2m))
    return [{"variant": variant, "agent": agent, "layer": layer, "measure": "D_s", "direction": d,
             "trained": {"values": values}} for d, values in (("bayes_to_meta", b2m), ("meta_to_bayes", m2b))]


def sms_report(cells, state="belief", returns=()):
    """cells: (variant, agent, layer, B→M values[, M→B values])."""
    rows = []
    for variant, agent, layer, b2m, *m2b in cells:
        rows += sms_rows(variant, agent, b2m, m2b[0] if m2b else None, layer)
    report = {"sms": rows, "returns": list(returns)}
    if state:
        report["bayes_state"] = state
    return report


def kinds_row(variant, difference, p, task=None, n=5):
    return {"variant": variant, "agent": "predictive", "against": "rl2", "task": task, "difference": difference,
            "p": p, "n": [n, n]}


class Claims(unittest.TestCase):
    def test_no_reports_leave_every_claim_pending(self):
        reports = {}
        for decide in (claims.claim_c1, claims.claim_c2, claims.claim_c5, claims.claim_c6):
            self.assertTrue(decide(reports)[0].startswith("pending"), decide)
        for setting in ("paper", "solved"):
            for entry in claims.sms_claims(reports, setting):
                self.assertEqual(entry["verdict"], "undecided", entry)
                self.assertTrue(entry["detail"].startswith("pending"), entry)

    def test_c1_pools_a_cell_split_over_two_sweeps_into_five_seeds(self):
        a = {"returns": [returns_row("cart", "predictive", [-4.5, -4.55], -4.6)]}
        b = {"returns": [returns_row("cart", "predictive", [-4.5, -4.52, -4.58], -4.6)]}
        row = claims.pooled_row([a, b], "cart", "predictive")
        self.assertEqual(row["n"], 5)
        self.assertTrue(claims.solves(row) is True)
        self.assertEqual(claims.solves(claims.pooled_row([a], "cart", "predictive")), "provisional")
        self.assertFalse(claims.solves(claims.pooled_row([{"returns": [returns_row("cart", "rl2", [-5.0] * 5, -4.6)]}],
                                                         "cart", "rl2")))

    def test_c2_needs_the_predictive_agent_to_solve_and_rl2_not(self):
        def sweep(variant, pred, rl2, threshold):
            return {"returns": [returns_row(variant, "predictive", [pred] * 5, threshold),
                                returns_row(variant, "rl2", [rl2] * 5, threshold)],
                    "kinds_compared": [kinds_row(variant, pred - rl2, 0.001)]}
        paper = {"paper_oracle": sweep("oracle", 25.0, 14.0, 24.5), "paper_tiger_d07": sweep("tiger_d07", -21, -25, -21.5)}
        self.assertEqual(claims.claim_c2(paper)[0], "reproduced")
        paper["paper_tiger_d07"] = sweep("tiger_d07", -21, -21, -21.5)  # RL² solves it too
        self.assertEqual(claims.claim_c2(paper)[0], "partly")

    def test_c5_reads_the_zero_shot_comparison_and_its_direction(self):
        task = "tiger(accuracy=0.8,horizon=40,stay_prob=0.9)"
        rep = {"kinds_compared": [kinds_row("tiger_d07", -3.0, 0.01, task, n=3)], "other_tasks": []}
        self.assertEqual(claims.claim_c5({"paper_tiger_d07": rep})[0], "not reproduced (provisional)")
        rep["kinds_compared"] = [kinds_row("tiger_d07", +9.6, 0.001, task)]
        self.assertEqual(claims.claim_c5({"paper_tiger_d07": rep})[0], "reproduced")

    def test_c6_compares_the_pretrained_kinds_and_each_against_its_scratch_control(self):
        def speed(agent, updates, curve):
            return {"agent": agent, "seeds": 3, "updates_to_fraction": {"values": updates},
                    "curve_mean_return": {"values": curve}}
        faster = {"a": "predictive", "b": "rl2", "measure": "updates to reach the fraction",
                  "difference": -50000.0, "p": 0.01, "n": [3, 3]}
        transfer = {"learning_speed_compared": [faster],
                    "learning_speed": [speed("predictive", [20000.0, 25000.0, 22000.0], [20.0, 21.0, 20.5]),
                                       speed("rl2", [70000.0, 75000.0, 72000.0], [15.0, 16.0, 15.5])]}
        scratch = {"learning_speed": [speed("predictive", [90000.0, 95000.0, 92000.0], [12.0, 12.5, 12.2]),
                                      speed("rl2", [71000.0, 74000.0, 73000.0], [15.1, 15.9, 15.6])]}
        v, lines = claims.claim_c6({"paper_oracle_transfer": transfer, "paper_oracle_scratch": scratch})
        self.assertEqual(v, "reproduced (provisional)")
        text = "\n".join(lines)
        self.assertIn("predictive pretrained − from scratch, updates to 90% of Bayes: -7e+04", text)
        self.assertIn("rl2 pretrained − from scratch, updates to 90% of Bayes: -333.3", text)
        faster["difference"] = +50000.0  # the predictive agent slower
        self.assertEqual(claims.claim_c6({"paper_oracle_transfer": transfer})[0], "not reproduced (provisional)")

    def test_welch_matches_the_reports_own_test(self):
        # The two-sided p of t with df degrees of freedom is I_{df/(df+t^2)}(df/2, 1/2); a row of
        # paper_tiger_s08's report (the C++ Welch): t 2.3534, df 2.6476 -> p 0.111560.
        t, df = 2.353360345107853, 2.64760392696529
        self.assertAlmostEqual(claims.betainc(df / 2, 0.5, df / (df + t * t)), 0.11155953558781664, places=9)
        self.assertAlmostEqual(claims.betainc(5.0, 0.5, 10 / (10 + 4.0)), 0.0733880, places=6)  # t 2, df 10
        self.assertAlmostEqual(claims.welch([1.0, 2.0, 3.0], [1.0, 2.0, 3.0])[1], 1.0)
        diff, p = claims.welch([10.0, 10.1, 9.9, 10.05], [1.0, 1.1, 0.9, 1.05])
        self.assertAlmostEqual(diff, 9.0)
        self.assertLess(p, 1e-6)

    def test_c3_holds_where_measured_and_counts_the_places(self):
        def sweep(variant, predictive, rl2, n=5):
            return sms_report([(variant, "predictive", "bottleneck", spread(predictive, n)),
                               (variant, "rl2", "bottleneck", spread(rl2, n))])
        def c3(reports):
            return claims.claim_c3("paper", claims.on_state(reports, "belief"), "belief")
        self.assertEqual(c3({"paper_tiger_s08": sweep("tiger_s08", 0.03, 0.08)})["detail"], "reproduced so far")
        four = {"paper_tiger_s08": sweep("tiger_s08", 0.03, 0.08), "paper_tiger_d07": sweep("tiger_d07", 0.03, 0.08),
                "paper_bandit": sweep("bandit", 0.08, 0.03),  # significant, but RL² lower
                "paper_oracle": sweep("oracle", 0.05, 0.05)}  # no difference
        entry = c3(four)
        self.assertEqual((entry["verdict"], entry["detail"]), ("partly", "partly"))
        self.assertEqual((entry["kinds"], entry["n"]), (["predictive", "rl2"], [5, 5]))
        self.assertEqual([r["result"] for r in entry["rows"]], [True, True, False, False])
        none_hold = {k: sweep("v", 0.08, 0.03) for k in claims.SMS_SWEEPS}
        self.assertEqual(c3(none_hold)["verdict"], "not reproduced")
        three_seeds = {k: sweep("v", 0.03, 0.08, n=3) for k in claims.SMS_SWEEPS}
        self.assertEqual(c3(three_seeds)["detail"], "reproduced (provisional)")
        self.assertEqual(c3(three_seeds)["n"], [3, 3])

    def test_a_layer_that_holds_no_belief_makes_its_place_vacuous(self):
        # A collapsed latent: B→M far below RL²'s (any Bayes state simulates a near-constant
        # state), but nothing maps it back to the belief (M→B 0.95): no evidence for alignment.
        def sweep(predictive_m2b):
            return sms_report([("oracle", "predictive", "bottleneck", [0.01, 0.02, 0.01], predictive_m2b),
                               ("oracle", "rl2", "bottleneck", [0.40, 0.45, 0.42], [0.01, 0.02, 0.01])])
        collapsed, aligned = sweep([0.95, 0.97, 0.93]), sweep([0.05, 0.04, 0.06])
        save = claims.SMS_SWEEPS
        try:
            claims.SMS_SWEEPS = ("paper_oracle",)
            entry = claims.claim_c3("paper", claims.on_state({"paper_oracle": collapsed}, "belief"), "belief")
            self.assertEqual(entry["detail"], "undecided; 1 place vacuous")
            self.assertIn("predictive bottleneck holds no belief (D_s M→B 0.95)", entry["lines"][0])
            entry = claims.claim_c3("paper", claims.on_state({"paper_oracle": aligned}, "belief"), "belief")
            self.assertEqual(entry["detail"], "reproduced (provisional)")
            claims.SMS_SWEEPS = ("paper_bandit", "paper_oracle")
            both = claims.on_state({"paper_oracle": collapsed, "paper_bandit": aligned}, "belief")
            self.assertEqual(claims.claim_c3("paper", both, "belief")["detail"], "reproduced (provisional); 1 place vacuous")
        finally:
            claims.SMS_SWEEPS = save

    def test_each_report_names_its_bayes_state_and_states_are_never_mixed(self):
        # A report's own field decides; older reports: a _sms_belief copy is on the belief alone,
        # any other on the belief with the steps-to-go.
        steps = sms_report([("tiger_d07", "predictive", "bottleneck", spread(0.09)),
                            ("tiger_d07", "rl2", "bottleneck", spread(0.02))], state=None)
        belief = sms_report([("tiger_d07", "predictive", "bottleneck", spread(0.03)),
                             ("tiger_d07", "rl2", "bottleneck", spread(0.30))], state=None)
        reports = {"paper_tiger_d07": steps, "paper_tiger_d07_sms_belief": belief,
                   "solved_c7": sms_report([("bandit", "predictive", "bottleneck", spread(0.01))])}
        self.assertEqual(claims.bayes_state("paper_tiger_d07", steps), "belief_and_steps_to_go")
        self.assertEqual(claims.bayes_state("paper_tiger_d07_sms_belief", belief), "belief")
        self.assertEqual(set(claims.on_state(reports, "belief")), {"paper_tiger_d07", "solved_c7"})
        self.assertEqual(claims.on_state(reports, "belief")["paper_tiger_d07"][0], "paper_tiger_d07_sms_belief")
        self.assertEqual(set(claims.on_state(reports, "belief_and_steps_to_go")), {"paper_tiger_d07"})
        by_state = {state: {e["claim"]: e for e in claims.sms_claims(reports, "paper", state)} for state in claims.STATES}
        self.assertEqual(by_state["belief_and_steps_to_go"]["C3"]["detail"], "not reproduced so far")
        self.assertEqual(by_state["belief"]["C3"]["detail"], "reproduced so far")
        self.assertEqual(by_state["belief"]["C3"]["bayes_state"], "belief")
        # Cells of two reports on different states are refused, whatever asks.
        a = claims.Cell(("paper_tiger_d07", steps), "tiger_d07", "predictive")
        b = claims.Cell(("paper_tiger_d07_sms_belief", belief), "tiger_d07", "rl2")
        with self.assertRaises(claims.MixedStates) as refused:
            claims.compare(a, "bottleneck", b, "bottleneck", -1)
        self.assertIn("paper_tiger_d07 (belief_and_steps_to_go)", str(refused.exception))
        self.assertIn("paper_tiger_d07_sms_belief (belief)", str(refused.exception))
        self.assertEqual(claims.compare(b, "bottleneck", b, "bottleneck", -1)["difference"], 0.0)

    def test_the_solved_setting_compares_only_cells_that_solve(self):
        def returns(variant, agent, mean, n=5):
            return returns_row(variant, agent, spread(mean, n), 25.3)
        rl2 = sms_report([(v, "rl2", layer, spread(level)) for v in ("bandit", "oracle")
                          for layer, level in (("bottleneck", 0.05), ("recurrent", 0.30))],
                         returns=[returns("bandit", "rl2", 25.4), returns("oracle", "rl2", 25.5)])
        first = sms_report([("bandit", "predictive", layer, spread(level)) for layer, level in
                            (("bottleneck", 0.01), ("recurrent", 0.2))], returns=[returns("bandit", "predictive", 25.0)])
        later = sms_report([("bandit", "predictive", layer, spread(level)) for layer, level in
                            (("bottleneck", 0.02), ("recurrent", 0.2))], returns=[returns("bandit", "predictive", 25.35)])
        unsolved = sms_report([("oracle", "predictive", "bottleneck", spread(0.01))],
                              returns=[returns("oracle", "predictive", 14.0)])
        sources = claims.on_state({"recommended_rl2_sms_belief": rl2, "recommended_predictive": first,
                                   "recommended_predictive_bandit_anneal": later,
                                   "recommended_oracle_predictive_decode": unsolved}, "belief")
        solved, notes = claims.solved_cells(sources)
        self.assertEqual(sorted(solved), [("bandit", "predictive"), ("bandit", "rl2"), ("oracle", "rl2")])
        self.assertEqual(solved[("bandit", "predictive")].name, "recommended_predictive_bandit_anneal")  # the later
        self.assertIn("oracle predictive (recommended_oracle_predictive_decode): not solved", "\n".join(notes))
        c3 = claims.claim_c3("solved", sources, "belief")
        self.assertEqual([r["place"] for r in c3["rows"]], ["bandit"])  # the oracle: RL² alone solves it
        self.assertAlmostEqual(c3["rows"][0]["difference"], 0.02 - 0.05)
        self.assertEqual(c3["verdict"], "reproduced")
        c4 = claims.claim_c4("solved", sources, "belief")
        self.assertEqual([(r["place"], r["a"]) for r in c4["rows"]],
                         [("bandit", "predictive recurrent"), ("bandit", "rl2 recurrent"), ("oracle", "rl2 recurrent")])
        self.assertEqual(c4["verdict"], "reproduced")

    def test_c7_no_kl_worse_and_joint_rl_not_better(self):
        def sweep(no_kl, joint_rl, predictive_return=25.35, n=5):
            cells = [("bandit", "predictive", "bottleneck", spread(0.01, n)), ("bandit", "no_kl", "bottleneck", spread(no_kl, n)),
                     ("bandit", "joint_rl", "bottleneck", spread(joint_rl, n))]
            return {"solved_c7": sms_report(cells, returns=[returns_row("bandit", "predictive", spread(predictive_return), 25.3)])}
        def c7(reports):
            return claims.claim_c7("solved", claims.on_state(reports, "belief"), "belief")
        entry = c7(sweep(0.20, 0.0105))
        self.assertEqual(entry["verdict"], "reproduced")
        self.assertEqual((entry["kinds"], entry["n"]), (["no_kl", "predictive", "joint_rl"], [5, 5, 5]))
        self.assertEqual(c7(sweep(0.20, 0.001))["verdict"], "partly")  # joint_rl better aligned
        self.assertEqual(c7(sweep(0.01, 0.001))["verdict"], "not reproduced")
        # the predictive agent does not solve the task: no place in the solved setting
        self.assertEqual(c7(sweep(0.20, 0.0105, predictive_return=24.0))["verdict"], "undecided")
        # one seed: a difference but no p decides nothing
        self.assertEqual(c7(sweep(0.20, 0.0105, n=1))["verdict"], "undecided")

    def test_c8_asks_every_latent_above_the_tasks_belief_dimension_to_beat_the_smaller_ones(self):
        def sweep(large_m2b, sizes_small=(2, 4), sizes_large=(8, 16, 32)):
            cells = []
            for size in sizes_small:  # too small, high in both directions
                cells.append((f"bottleneck{size}", "predictive", "bottleneck", [0.60, 0.62, 0.61], [0.90, 0.85, 0.88]))
            for size, m2b in zip(sizes_large, large_m2b):
                cells.append((f"bottleneck{size}", "predictive", "bottleneck", [0.10, 0.12, 0.11], m2b))
            return {"paper_sensitivity": sms_report(cells)}
        def c8(reports):
            return claims.claim_c8("paper", claims.on_state(reports, "belief"), "belief")
        low = [0.05, 0.06, 0.04]
        # a size with one seed so far: pending there, not an error
        self.assertEqual(c8(sweep([low, low, [0.05]]))["detail"], "reproduced so far (provisional)")
        self.assertEqual(c8(sweep([low, low, low]))["detail"], "reproduced (provisional)")
        self.assertEqual(c8(sweep([low, low, low]))["n"], [3])
        # the largest latent as poorly aligned as the too-small ones, in one direction
        self.assertEqual(c8(sweep([low, low, [0.90, 0.86, 0.87]]))["detail"], "partly (provisional)")
        # no contrast at all: every size at the same level
        flat = sweep([[0.88, 0.87, 0.89]] * 3)
        for r in flat["paper_sensitivity"]["sms"]:
            r["trained"]["values"] = [0.0, 1e-5, 2e-5] if r["direction"] == "bayes_to_meta" else [0.88, 0.87, 0.89]
        self.assertEqual(c8(flat)["verdict"], "not reproduced")
        # A direction the untrained networks already score ≈ 0 in (the oracle's M→B) is vacuous.
        clock = sweep([low, low, low])
        for r in clock["paper_sensitivity"]["sms"]:
            r["untrained"] = {"values": [0.0002, 0.0001, 0.0003] if r["direction"] == "meta_to_bayes" else [0.4] * 3}
        entry = c8(clock)
        self.assertEqual(entry["detail"], "reproduced (provisional); 3 places vacuous")
        self.assertIn("nothing to learn in it", "\n".join(entry["lines"]))
        # The belief dimension is the task's: on the bandit (4) a latent of 4 is among the small.
        save = claims.C8_SOURCES
        try:
            claims.C8_SOURCES = {"paper": ("paper_sensitivity", "bandit")}
            entry = c8(sweep([low, low, low]))
            self.assertIn("(bandit: 4)", entry["text"])
            self.assertEqual(sorted({r["a"] for r in entry["rows"]}), ["L 16", "L 8"])
            self.assertEqual({r["b"] for r in entry["rows"]}, {"L ≤ 4"})
        finally:
            claims.C8_SOURCES = save

    def test_every_variant_has_a_belief_dimension(self):
        configs = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(spec.origin))), "configs")
        variants = {d for d in os.listdir(configs)
                    if os.path.isfile(os.path.join(configs, d, "rl2.json")) and not d.startswith("pomdp")}
        self.assertEqual(set(claims.BELIEF_DIMENSION), variants)
        self.assertEqual(claims.BELIEF_DIMENSION["oracle"], 2)  # the paper's appendix: "> 2 for the oracle"
        # docs/method.md §4.7 states each with its reason: the same numbers.
        with open(os.path.join(os.path.dirname(configs), "docs", "method.md")) as f:
            table = dict(re.findall(r"^   \| `([a-z_0-9*]+)` \| (\d+) \|", f.read(), re.M))
        self.assertTrue(table)
        for variant, dim in claims.BELIEF_DIMENSION.items():
            key = next(k for k in table if k == variant or (k.endswith("*") and variant.startswith(k[:-1])))
            self.assertEqual(int(table[key]), dim, variant)

    def test_json_has_one_object_per_claim_and_setting(self):
        entries = claims.all_claims({})
        keys = [(e["claim"], e["setting"]) for e in entries]
        self.assertEqual(len(keys), len(set(keys)))
        for cid in ("C3", "C4", "C7", "C8"):
            self.assertIn((cid, "paper"), keys)
            self.assertIn((cid, "solved"), keys)
        for e in entries:
            self.assertIn(e["verdict"], ("reproduced", "partly", "not reproduced", "undecided"))
            json.dumps(e)

    def test_the_table_is_printed_from_a_directory_of_reports(self):
        with tempfile.TemporaryDirectory() as root:
            os.makedirs(os.path.join(root, "paper_tiger_s08"))
            with open(os.path.join(root, "paper_tiger_s08", "report.json"), "w") as f:
                json.dump({"returns": [returns_row("tiger_s08", "rl2", [3.4] * 5, 2.9)]}, f)
            reports = claims.load_reports(root)
            self.assertEqual(list(reports), ["paper_tiger_s08"])
            self.assertIn("tiger_s08 rl2: paper_tiger_s08 3.40", "\n".join(claims.claim_c1(reports)[1]))


if __name__ == "__main__":
    unittest.main()
