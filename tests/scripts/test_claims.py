#!/usr/bin/env python3
"""scripts/claims.py on synthetic sweep reports whose verdicts are known.
Usage: test_claims.py PATH/TO/claims.py"""
import importlib.util
import json
import os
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


def sms_row(a, b, difference, p, n=5):
    return {"variant": "v", "measure": "D_s B→M", "a": a, "b": b, "difference": difference, "p": p, "n": [n, n]}


def kinds_row(variant, difference, p, task=None, n=5):
    return {"variant": variant, "agent": "predictive", "against": "rl2", "task": task, "difference": difference,
            "p": p, "n": [n, n]}


class Claims(unittest.TestCase):
    def test_no_reports_leave_every_claim_pending(self):
        reports = {}
        for decide in (claims.claim_c1, claims.claim_c2, claims.claim_c5, claims.claim_c6, claims.claim_c7):
            self.assertTrue(decide(reports)[0].startswith("pending"), decide)

    def test_c3_holds_where_measured_and_counts_the_places(self):
        pair = [("predictive bottleneck", "rl2 bottleneck")]
        s08 = {"sms_compared": [sms_row(*pair[0], -0.05, 0.01)]}
        self.assertEqual(claims.sms_claim({"paper_tiger_s08": s08}, claims.SMS_SWEEPS, pair, -1)[0],
                         "reproduced so far")
        wrong_way = {"sms_compared": [sms_row(*pair[0], +0.05, 0.01)]}  # significant, but RL² lower
        not_sig = {"sms_compared": [sms_row(*pair[0], -0.05, 0.20)]}
        all_four = {"paper_tiger_s08": s08, "paper_tiger_d07": s08, "paper_bandit": wrong_way, "paper_oracle": not_sig}
        self.assertEqual(claims.sms_claim(all_four, claims.SMS_SWEEPS, pair, -1)[0], "partly")
        none_hold = {k: wrong_way for k in claims.SMS_SWEEPS}
        self.assertEqual(claims.sms_claim(none_hold, claims.SMS_SWEEPS, pair, -1)[0], "not reproduced")
        three_seeds = {k: {"sms_compared": [sms_row(*pair[0], -0.05, 0.01, n=3)]} for k in claims.SMS_SWEEPS}
        self.assertEqual(claims.sms_claim(three_seeds, claims.SMS_SWEEPS, pair, -1)[0], "reproduced (provisional)")

    def test_a_layer_that_holds_no_belief_makes_its_place_vacuous(self):
        # A collapsed latent: B→M far below RL²'s (any Bayes state simulates a near-constant
        # state), but nothing maps it back to the belief (M→B 0.95): no evidence for alignment.
        pair = [("predictive bottleneck", "rl2 bottleneck")]
        def sweep(predictive_m2b):
            m2b = [{"variant": "v", "agent": agent, "layer": "bottleneck", "measure": "D_s",
                    "direction": "meta_to_bayes", "trained": {"values": values}}
                   for agent, values in (("predictive", predictive_m2b), ("rl2", [0.01, 0.02, 0.01]))]
            return {"sms_compared": [sms_row(*pair[0], -0.4, 0.001)], "sms": m2b}
        collapsed, aligned = sweep([0.95, 0.97, 0.93]), sweep([0.05, 0.04, 0.06])
        v, lines = claims.sms_claim({"paper_oracle": collapsed}, ["paper_oracle"], pair, -1)
        self.assertEqual(v, "undecided; 1 place vacuous")
        self.assertIn("predictive bottleneck holds no belief (D_s M→B 0.95)", lines[0])
        self.assertEqual(claims.sms_claim({"paper_oracle": aligned}, ["paper_oracle"], pair, -1)[0], "reproduced")
        both = {"paper_oracle": collapsed, "paper_bandit": aligned}
        self.assertEqual(claims.sms_claim(both, ["paper_bandit", "paper_oracle"], pair, -1)[0],
                         "reproduced; 1 place vacuous")
        self.assertEqual(claims.sms_claim(both, ["paper_bandit", "paper_oracle", "paper_tiger_s08"], pair, -1)[0],
                         "reproduced so far; 1 place vacuous")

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

    def test_c7_joint_rl_must_not_improve_the_alignment(self):
        rows = [sms_row("no_kl bottleneck", "predictive bottleneck", +0.2, 0.01),
                sms_row("joint_rl bottleneck", "predictive bottleneck", -0.01, 0.6)]
        self.assertEqual(claims.claim_c7({"paper_bandit": {"sms_compared": rows}})[0], "reproduced")
        rows[1] = sms_row("joint_rl bottleneck", "predictive bottleneck", -0.2, 0.01)
        self.assertIn("joint_rl does improve it", claims.claim_c7({"paper_bandit": {"sms_compared": rows}})[0])

    def test_c7_a_single_seed_cannot_decide_it(self):
        # One no_kl seed: the report has its difference but no p; that is no evidence either way.
        rows = [sms_row("no_kl bottleneck", "predictive bottleneck", +19.5, None)]
        self.assertEqual(claims.claim_c7({"paper_bandit": {"sms_compared": rows}})[0], "pending")
        rows[0] = sms_row("no_kl bottleneck", "predictive bottleneck", +19.5, 0.01, n=3)
        rows.append(sms_row("joint_rl bottleneck", "predictive bottleneck", +1.0, None))
        self.assertEqual(claims.claim_c7({"paper_bandit": {"sms_compared": rows}})[0],
                         "reproduced (provisional), joint_rl pending")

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

    def test_c8_asks_every_latent_above_the_belief_dimension_to_beat_the_too_small_ones(self):
        def sms(size, direction, values):
            return {"variant": f"bottleneck{size}", "agent": "predictive", "measure": "D_s",
                    "direction": direction, "layer": "bottleneck", "trained": {"values": values}}
        def sweep(large_m2b):
            rows = []
            for size in (2, 4):  # L 1, 2: too small, high in both directions
                rows += [sms(size, "bayes_to_meta", [0.60, 0.62, 0.61]), sms(size, "meta_to_bayes", [0.90, 0.85, 0.88])]
            for size, m2b in zip((8, 16, 32), large_m2b):  # L 4, 8, 16
                rows += [sms(size, "bayes_to_meta", [0.10, 0.12, 0.11]), sms(size, "meta_to_bayes", m2b)]
            return {"paper_sensitivity": {"sms": rows}}
        low = [0.05, 0.06, 0.04]
        self.assertEqual(claims.claim_c8(sweep([low, low, low]))[0], "reproduced (provisional)")
        # the largest latent as poorly aligned as the too-small ones, in one direction
        self.assertEqual(claims.claim_c8(sweep([low, low, [0.90, 0.86, 0.87]]))[0], "partly (provisional)")
        # no contrast at all: every size at the same level (the B→M of a task whose Bayes states
        # determine the history is ~0 everywhere)
        flat = sweep([[0.88, 0.87, 0.89]] * 3)
        for r in flat["paper_sensitivity"]["sms"]:
            r["trained"]["values"] = [0.0, 1e-5, 2e-5] if r["direction"] == "bayes_to_meta" else [0.88, 0.87, 0.89]
        self.assertEqual(claims.claim_c8(flat)[0], "not reproduced (provisional)")

    def test_the_authors_bayes_state_is_read_from_the_sms_belief_reports(self):
        spec_state = {"sms_compared": [sms_row("predictive bottleneck", "rl2 bottleneck", +0.07, 0.001)]}
        authors = {"sms_compared": [sms_row("predictive bottleneck", "rl2 bottleneck", -0.27, 0.01)]}
        reports = {"paper_tiger_d07": spec_state, "paper_tiger_d07_sms_belief": authors}
        by_state = {state: dict((cid, row[1][0]) for cid, *row in claims.sms_claims(r, state))
                    for state, r in (("spec", reports), ("authors", claims.belief_reports(reports)))}
        self.assertEqual(by_state["spec"]["C3"], "not reproduced so far")
        self.assertEqual(by_state["authors"]["C3"], "reproduced so far")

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
