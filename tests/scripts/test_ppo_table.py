#!/usr/bin/env python3
"""scripts/ppo_table.py on a synthetic report whose table is known.
Usage: test_ppo_table.py PATH/TO/ppo_table.py"""
import importlib.util
import sys
import unittest

spec = importlib.util.spec_from_file_location("ppo_table", sys.argv.pop(1))
ppo_table = importlib.util.module_from_spec(spec)
spec.loader.exec_module(ppo_table)


def stats(values):
    n = len(values)
    mean = sum(values) / n if n else None
    std = (sum((v - mean) ** 2 for v in values) / (n - 1)) ** 0.5 if n > 1 else None
    return {"n": n, "mean": mean, "std": std, "values": values}


def returns_row(variant, agent, values, cv=None, solved=0, seconds=(10.0, 20.0, 30.0)):
    return {"variant": variant, "agent": agent, "return": stats(values), "return_cv": stats(cv) if cv else None,
            "solved": solved, "judged": len(values), "train_seconds": stats(list(seconds)),
            "budget": {"updates": 30000, "hidden_size": 64}}


def speed_row(variant, agent, updates, seconds, judged=3):
    return {"variant": variant, "agent": agent, "solved": len(updates), "judged_solve": judged,
            "updates_to_solve": stats(updates), "seconds_to_solve": stats(seconds)}


class PpoTable(unittest.TestCase):
    def test_pairs_each_kind_with_its_ppo_cell(self):
        report = {
            # a report of two sweeps names each cell's sweep
            "returns": [returns_row("tiger_s08", "rl2 [a2c_sweep]", [3.0, 3.2, 3.4], solved=2),
                        returns_row("tiger_s08", "rl2 (ppo) [ppo_sweep]", [3.3, 3.3, 3.3], solved=3,
                                    seconds=(40.0, 50.0, 60.0)),
                        # the control variate replaces the sampled mean where the cell has it
                        returns_row("bandit", "predictive", [1.0, 1.0, 1.0], cv=[25.30, 25.31, 25.32]),
                        returns_row("bandit", "predictive (ppo)", [1.0, 1.0, 1.0], cv=[25.34, 25.35, 25.36]),
                        returns_row("oracle", "rl2", [13.0, 14.0, 15.0])],  # no PPO cell: no row
            "learning_speed": [speed_row("tiger_s08", "rl2 [a2c_sweep]", [1000.0, 3000.0], [1.0, 3.0]),
                               speed_row("tiger_s08", "rl2 (ppo) [ppo_sweep]", [500.0, 700.0, 900.0], [5.0, 7.0, 9.0]),
                               speed_row("bandit", "predictive", [], [])],
        }
        lines = ppo_table.table(report).splitlines()
        self.assertEqual(len(lines), 4, lines)
        tiger = lines[2]
        # A2C 3.2 ± 0.1155, PPO 3.3 ± 0: Welch +0.1 with df 2, t 0.866 -> p 0.478
        self.assertIn("| tiger_s08 | rl2 | 3.200 ± 0.115 | 3.300 ± 0.000 | +0.100, p 0.478 | 2/3 / 3/3 |", tiger)
        self.assertIn("| 2000 (2/3) / 700 (3/3) | 2.0 / 7.0 | 20.0 / 50.0 | 30000 × 64 |", tiger)
        bandit = lines[3]
        self.assertIn("| bandit | predictive | 25.310 ± 0.006 | 25.350 ± 0.006 | +0.040, p 0.008 |", bandit)
        self.assertIn("| – (0/3) / – (0/0) | – / – |", bandit)


if __name__ == "__main__":
    unittest.main()
