#!/usr/bin/env python3
"""scripts/recommended_table.py on synthetic report archives whose table is known.
Usage: test_recommended_table.py PATH/TO/recommended_table.py"""
import copy
import importlib.util
import json
import os
import sys
import tempfile
import unittest

path = sys.argv.pop(1)
sys.path.insert(0, os.path.dirname(os.path.abspath(path)))  # its helper module fidelity_table
spec = importlib.util.spec_from_file_location("recommended_table", path)
table = importlib.util.module_from_spec(spec)
spec.loader.exec_module(table)


def resolved(kind, **keys):
    """A resolved config of the kind's recipe with the dotted keys changed."""
    config = {"task": "bandit", "agent": {"kind": kind}}
    for key, value in list(table.RECIPES[kind].items()) + list(keys.items()):
        group, name = key.split(".")
        config.setdefault(group, {})[name] = value
    config["train"]["updates"] = keys.get("train.updates", 40000)
    config["agent"]["hidden_size"] = 64
    return config


def evaluation(sampled, cv=None, threshold=25.3):
    return {"return_mean": sampled, "return_cv_mean": cv, "bayes_return": 25.4, "greedy_return_mean": sampled + 0.01,
            "solved_threshold": threshold, "solved": sampled >= threshold}


def write_json(value, path):
    with open(path, "w") as f:
        json.dump(value, f)


def write_report(root, name, runs, agent="predictive", seconds=100.0):
    d = os.path.join(root, name)
    for run, (config, ev) in runs.items():
        os.makedirs(os.path.join(d, "runs", run))
        write_json(config, os.path.join(d, "runs", run, "config.json"))
        write_json(ev, os.path.join(d, "runs", run, "eval.json"))
    variant = next(iter(runs.values()))[0]["task"]
    write_json({"returns": [{"variant": variant, "agent": agent, "train_seconds": {"mean": seconds}}]},
               os.path.join(d, "report.json"))
    return d


class RecommendedTable(unittest.TestCase):
    def test_differences_are_counted_and_model_changes_labelled(self):
        config = resolved("predictive", **{"vae.decode": "episode", "train.anneal_end": 0.25, "agent.policy_obs": True})
        diffs = table.differences(config)
        self.assertEqual(len(diffs), 3)
        self.assertIn('`vae.decode` "episode" (changes the model, SPEC §3.3)', diffs)
        self.assertIn("`agent.policy_obs` true (changes the model, SPEC §3.3)", diffs)
        self.assertIn("`train.anneal_end` 0.25", diffs)
        self.assertEqual(table.differences(resolved("rl2")), [])
        # an integer where the recipe has a float is no difference
        self.assertEqual(table.differences(resolved("rl2", **{"train.anneal_end": 1})), [])

    def test_verdict_uses_the_expected_return_and_runs_solved_their_own_streams(self):
        with tempfile.TemporaryDirectory() as root:
            # sampled means just below the threshold, control variates above: solved by the mean
            runs = {f"seed{s}": (resolved("predictive"), evaluation(25.29, cv=25.31 + 0.01 * s)) for s in range(1, 6)}
            d = write_report(root, "report_a", runs)
            cells = table.cells([d])
            text = table.line("bandit", "predictive", cells[("bandit", "predictive")])
            self.assertIn("| 25.34 ± 0.01 |", text)
            self.assertIn("| 0/5 | **yes** (≥ 25.3) |", text)
            self.assertIn("| 100 |", text)  # train seconds from the report's row
            self.assertIn("| 0: – | 40000 × 64 |", text)

    def test_a_later_report_replaces_an_earlier_cell_and_few_seeds_are_not_judged(self):
        with tempfile.TemporaryDirectory() as root:
            old = write_report(root, "old", {f"seed{s}": (resolved("predictive"), evaluation(25.0)) for s in range(1, 6)})
            changed = resolved("predictive", **{"train.updates": 60000, "vae.lr_final": 0})
            new = write_report(root, "new", {f"seed{s}": (copy.deepcopy(changed), evaluation(25.4)) for s in (1, 2)})
            cells = table.cells([old, new])
            cell = cells[("bandit", "predictive")]
            self.assertEqual(cell["report"], new)
            text = table.line("bandit", "predictive", cell)
            self.assertIn("`new`", text)
            self.assertIn("| 1: `vae.lr_final` 0 | 60000 × 64 |", text)
            self.assertIn("| 2/2 | – (2 seeds) (≥ 25.3) |", text)
            # below the threshold with five seeds: no
            text = table.line("bandit", "predictive", table.cells([old])[("bandit", "predictive")])
            self.assertIn("| 0/5 | no (≥ 25.3) |", text)


if __name__ == "__main__":
    unittest.main()
