#!/usr/bin/env python3
"""How a trained run acts, step by step: the share of each action at every step of an episode
(sampled policy), e.g. whether an oracle-bandit agent pulls the oracle arm and when.
    PYTHONPATH=build/python python3 scripts/action_profile.py RUN [RUN ...] [--episodes N] [--checkpoint final]
"""
import argparse
import json
import numpy as np
import metarl


def profile(run, episodes, checkpoint, seed=12345):
    policy = metarl.load_policy(run, checkpoint=checkpoint, seed=seed)
    task = json.load(open(f"{run}/config.json"))["task"]
    task = task if isinstance(task, str) else json.dumps(task)
    vec = metarl.make_vec(task, episodes, seed=seed)
    _, info = vec.reset()
    policy.reset(episodes)
    spec = metarl.spec(task)
    n = spec["action"]["n"]
    counts, total, t = [], np.zeros(episodes), 0
    while info["active"].any():
        actions = policy.act(info["inputs"])
        active = info["active"].astype(bool)
        counts.append(np.bincount(np.asarray(actions)[active], minlength=n) / max(active.sum(), 1))
        _, rewards, _, _, info2 = vec.step(actions)
        total += rewards * info["active"]
        info = info2
        t += 1
    return np.array(counts), total.mean()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--episodes", type=int, default=2000)
    ap.add_argument("--checkpoint", default="final")
    a = ap.parse_args()
    for run in a.runs:
        c, ret = profile(run, a.episodes, a.checkpoint)
        print(f"{run}: return {ret:.2f}; action shares per step (rows: t, columns: actions)")
        for t, row in enumerate(c):
            print(f"  t={t}: " + " ".join(f"{x:.2f}" for x in row))


if __name__ == "__main__":
    main()
