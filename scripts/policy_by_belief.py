#!/usr/bin/env python3
"""Where a trained run's policy keeps its entropy: per belief (the exact Bayes filter's, binned),
the share of steps, the policy's mean entropy, how often it would pick the Bayes-optimal action,
and that belief's share of all the entropy left. Tells a policy that hedges at the Bayes policy's
decision boundary (it cannot sharpen a threshold) from one uncertain everywhere (its input does
not tell the beliefs apart), and shows which beliefs a sampled policy wastes steps at.
    PYTHONPATH=build/python python3 scripts/policy_by_belief.py RUN [RUN ...] [--episodes N] [--decimals D]
"""
import argparse
import json
from collections import defaultdict

import numpy as np
import metarl


def softmax(logits):
    z = np.exp(logits - logits.max(axis=1, keepdims=True))
    return z / z.sum(axis=1, keepdims=True)


def rollout(run, episodes, checkpoint, seed):
    """(belief bin, steps to go, policy probabilities, Bayes action) at every active step."""
    task = json.load(open(f"{run}/config.json"))["task"]
    task = task if isinstance(task, str) else json.dumps(task)
    policy = metarl.load_policy(run, checkpoint=checkpoint, seed=seed)
    vec = metarl.make_vec(task, episodes, seed=seed)
    bayes = metarl.BayesAgent(task)
    horizon = metarl.spec(task)["horizon"]
    obs, info = vec.reset()
    filters = [metarl.make_filter(task) for _ in range(episodes)]
    for i, f in enumerate(filters):
        f.reset(obs[i])
    policy.reset(episodes)
    rows, t, total = [], 0, np.zeros(episodes)
    while info["active"].any():
        probs = softmax(np.asarray(policy.step(info["inputs"])))
        actions = np.asarray(policy.sample())
        active = info["active"].astype(bool)
        for i in np.flatnonzero(active):
            belief = np.asarray(filters[i].belief)
            rows.append((belief, horizon - t, probs[i], bayes.act_on(belief, horizon - t)))
        obs, rewards, _, _, info_next = vec.step(actions)
        for i in np.flatnonzero(active):
            filters[i].update(int(actions[i]), obs[i], float(rewards[i]))
        total += rewards * active
        info, t = info_next, t + 1
    return rows, total.mean()


def table(rows, decimals):
    groups = defaultdict(list)
    for belief, _, probs, bayes_action in rows:
        groups[tuple(np.round(belief, decimals))].append((probs, bayes_action))
    entropy_all = sum(-(p * np.log(np.maximum(p, 1e-12))).sum() for _, _, p, _ in rows)
    out = []
    for key, items in groups.items():
        probs = np.array([p for p, _ in items])
        entropy = -(probs * np.log(np.maximum(probs, 1e-12))).sum(axis=1)
        bayes_share = np.mean([p[a] for p, a in items])
        actions = np.bincount([a for _, a in items], minlength=probs.shape[1]) / len(items)
        out.append((key, len(items) / len(rows), entropy.mean(), bayes_share, entropy.sum() / max(entropy_all, 1e-12),
                    probs.mean(axis=0), actions))
    return sorted(out, key=lambda r: -r[4]), entropy_all / len(rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--episodes", type=int, default=2000)
    ap.add_argument("--checkpoint", default="final")
    ap.add_argument("--decimals", type=int, default=2, help="belief bins: each component rounded to this")
    ap.add_argument("--rows", type=int, default=12, help="beliefs shown, most entropy first")
    ap.add_argument("--seed", type=int, default=12345)
    a = ap.parse_args()
    for run in a.runs:
        rows, ret = rollout(run, a.episodes, a.checkpoint, a.seed)
        groups, mean_entropy = table(rows, a.decimals)
        print(f"{run} ({a.checkpoint}): return {ret:.2f}; {len(rows)} steps; policy entropy {mean_entropy:.3f} nats a step")
        print("  belief | steps share | entropy | P(Bayes action) | share of all entropy | mean policy | Bayes actions")
        for key, share, ent, pb, eshare, mean_p, bayes_actions in groups[: a.rows]:
            print(f"  {' '.join(f'{x:.{a.decimals}f}' for x in key)} | {share:.3f} | {ent:.3f} | {pb:.3f} | {eshare:.3f} | "
                  f"{' '.join(f'{x:.2f}' for x in mean_p)} | {' '.join(f'{x:.2f}' for x in bayes_actions)}")


if __name__ == "__main__":
    main()
