#!/usr/bin/env python3
"""The 10 x 2 table of docs/results/recommended-configs.md, from committed sweep reports
(`metarl report --archive-runs`): per variant and kind, the config, its differences from the
kind's recipe (counted), the budget, train time, the seed mean ± sem of the runs' expected
returns (method §1.8) beside the Bayes return and the agent's greedy return, runs solved and
the seed-mean verdict.
    python3 scripts/recommended_table.py docs/sweeps/recommended_rl2 docs/sweeps/recommended_predictive ...
"""
import argparse
import json
import math
import os
import sys
from collections import defaultdict

from fidelity_table import mean_sem  # seed mean and its standard error

# What every cell of a kind shares, as resolved config keys. Set per task and not counted as
# differences: the bottleneck (the paper's per task), the reward scale (rewards to about one
# unit: 1 / the largest |reward|, roughly) and the budget (a column of its own).
RECIPES = {
    "rl2": {
        "agent.rnn": "rnn", "agent.hidden_size": 64, "agent.init": "orthogonal", "agent.embed_dim": 8,
        "agent.reward_input": "raw", "train.algorithm": "a2c", "train.num_envs": 16, "train.lr": 0.0007,
        "train.lr_final": 0, "train.anneal_end": 1.0, "loss.entropy_coef": 0.01, "loss.entropy_coef_final": 0, "loss.value_coef": 0.5,
        "loss.max_grad_norm": 0.5, "loss.normalize_rewards": False,
    },
    "predictive": {
        "agent.rnn": "gru", "agent.hidden_size": 64, "agent.init": "authors", "agent.embed_dim": 8,
        "agent.reward_input": "raw", "agent.policy_obs": False, "train.algorithm": "a2c", "train.num_envs": 16,
        "train.lr": 0.0007, "train.lr_final": -1, "train.anneal_end": 1.0, "loss.entropy_coef": 0.01, "loss.entropy_coef_final": 0,
        "loss.value_coef": 0.5, "loss.max_grad_norm": 0.5, "loss.normalize_rewards": False, "vae.lr": 0.003,
        "vae.lr_final": -1, "vae.kl_coef": 0.01, "vae.gaussian_std": 1.0, "vae.kl_anneal": 0.0, "vae.free_bits": 0.0, "vae.decode": "step",
        "vae.reward_decoder": "action_input", "vae.buffer_episodes": 0,
    },
}
# Differences that change the paper's model (SPEC §3.3), labelled in the table.
MODEL_CHANGES = {"vae.decode": "episode", "vae.reward_decoder": "per_action", "agent.policy_obs": True}
ORDER = ["tiger_s07", "tiger_d08", "cart", "dynbandit_sym", "dynbandit_asym_reward", "dynbandit_asym_transition",
         "tiger_s08", "tiger_d07", "bandit", "oracle"]


_ABSENT = object()


def read_json(path):
    with open(path) as f:
        return json.load(f)


# Keys renamed since runs were archived (metarl's ConfigAlias): current name -> former name.
FORMER_NAMES = {f"loss.{k}": f"a2c.{k}" for k in (
    "entropy_coef", "entropy_coef_final", "value_coef", "max_grad_norm", "reward_scale", "bootstrap_truncation",
    "normalize_rewards")}


def lookup(config, path, default):
    for part in path.split("."):
        if not isinstance(config, dict) or part not in config:
            return default
        config = config[part]
    return config


def get(config, path, default=None):
    """A resolved key; absent: a key added after the run (its default then was the recipe's)."""
    value = lookup(config, path, _ABSENT)
    if value is _ABSENT and path in FORMER_NAMES:
        value = lookup(config, FORMER_NAMES[path], _ABSENT)  # an archive written under the former name
    return default if value is _ABSENT else value


def differences(config):
    kind = config["agent"]["kind"]
    out = []
    for key, want in RECIPES[kind].items():
        have = get(config, key, want)
        if have != want and not (isinstance(want, float) and isinstance(have, (int, float)) and math.isclose(have, want)):
            label = f"`{key}` {json.dumps(have)}"
            if MODEL_CHANGES.get(key) == have:
                label += " (changes the model, SPEC §3.3)"
            out.append(label)
    return out


def cells(report_dirs):
    """A cell's runs come from one report: a later report on the command line replaces an
    earlier one's cell (a config changed after its first verdict)."""
    out = {}
    for d in report_dirs:
        found = defaultdict(lambda: {"runs": []})
        for name in sorted(os.listdir(os.path.join(d, "runs"))):
            run = os.path.join(d, "runs", name)
            if not os.path.exists(os.path.join(run, "eval.json")):
                continue
            config = read_json(os.path.join(run, "config.json"))
            ev = read_json(os.path.join(run, "eval.json"))
            cell = found[(config["task"], config["agent"]["kind"])]
            cell["report"] = d
            cell["config"] = config
            cell["runs"].append((config, ev))
        for key, cell in found.items():
            if key in out:
                print(f"{key[0]} {key[1]}: {d} replaces {out[key]['report']}", file=sys.stderr)
            out[key] = cell
    for (variant, kind), cell in out.items():
        report = read_json(os.path.join(cell["report"], "report.json"))
        # The report names a non-default algorithm's cell "kind (algorithm)".
        algorithm = get(cell["config"], "train.algorithm")
        agent = kind if algorithm in (None, "a2c") else f"{kind} ({algorithm})"
        row = [r for r in report["returns"] if r["variant"] == variant and r["agent"] == agent]
        cell["row"] = row[0] if row else None
    return out


def expected_return(ev):
    # method §1.8: the control variate where eval knows the exact Bayes return
    if ev.get("return_cv_mean") is not None:
        return ev["return_cv_mean"]
    return ev["return_mean"]


def line(variant, kind, cell):
    evs = [ev for _, ev in cell["runs"]]
    m, sem = mean_sem([expected_return(ev) for ev in evs])
    bayes = sum(ev["bayes_return"] for ev in evs) / len(evs)
    greedy = sum(ev["greedy_return_mean"] for ev in evs) / len(evs)
    threshold = evs[0]["solved_threshold"]
    solved = sum(bool(ev["solved"]) for ev in evs)
    row = cell["row"]
    secs = row["train_seconds"]["mean"] if row else float("nan")
    diffs = differences(cell["config"])
    verdict = "**yes**" if len(evs) >= 5 and m >= threshold else ("no" if len(evs) >= 5 else f"– ({len(evs)} seeds)")
    return (f"| {variant} | {kind} | `{os.path.basename(cell['report'])}` | {len(diffs)}: "
            f"{', '.join(diffs) if diffs else '–'} | {get(cell['config'], 'train.updates')} × "
            f"{get(cell['config'], 'agent.hidden_size')} | {secs:.0f} | {m:.2f} ± {sem:.2f} | {bayes:.2f} | "
            f"{greedy:.2f} | {solved}/{len(evs)} | {verdict} (≥ {threshold:g}) |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("reports", nargs="+", help="report directories with archived runs")
    a = ap.parse_args()
    table = cells(a.reports)
    print("| variant | kind | report | differences from the kind's recipe | budget (updates × units) | "
          "train s a run | return (mean ± sem) | Bayes | greedy | runs solved | solved (§1.8) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for variant in ORDER:
        for kind in ("rl2", "predictive"):
            if (variant, kind) in table:
                print(line(variant, kind, table[(variant, kind)]))


if __name__ == "__main__":
    main()
