#!/usr/bin/env python3
"""Share of a `perf record --call-graph dwarf` profile of `metarl train` per phase of an
update: each sample goes to the innermost frame of its call chain that names a phase.
  perf script -i perf.data -F sym --no-inline | python3 bench/profile_phases.py
"""
import collections
import sys

# (phase, substring of a frame's symbol); the innermost matching frame of a sample decides.
PHASES = [
    ("acting step (rollout)", "AgentPolicy::act"),
    ("environment step (rollout)", "VecEnv::step"),
    ("recurrence backward", "PackedRecurrenceFunction>::apply"),
    ("recurrence backward", "PackedRecurrenceFunction::backward"),
    ("recurrence forward (replay)", "forward_states"),
    ("VAE loss", "vae_loss"),
    ("policy head", "PolicyHeadFunction"),
    ("A2C loss", "a2c_gradients"),
    ("PPO loss", "ppo_"),
    ("clip + Adam", "step_policy"),
    ("clip + Adam", "step_vae"),
    ("clip + Adam", "adam_step_flat"),
    ("replay buffer", "EpisodeBuffer"),
    ("other autograd backward", "Engine::thread_main"),
    ("update forward (embedding, bottleneck, gathers)", "forward_packed"),
    ("update forward (embedding, bottleneck, gathers)", "encode_packed"),
    ("update forward (embedding, bottleneck, gathers)", "PackedRollout"),
    ("noise draws", "standard_normal"),
    ("rollout bookkeeping", "collect_rollout"),
    ("update bookkeeping", "::update"),
    ("metrics, checkpoints, logging", "metarl::train"),
]


def main():
    counts = collections.Counter()
    total = 0
    chain = []
    for line in list(sys.stdin) + [""]:
        line = line.strip()
        if line:
            chain.append(line)
            continue
        if not chain:
            continue
        total += 1
        phase = "start-up and other (outside training)"
        for frame in chain:  # innermost first
            hit = next((p for p, s in PHASES if s in frame), None)
            if hit:
                phase = hit
                break
        counts[phase] += 1
        chain = []
    train = sum(v for k, v in counts.items() if not k.startswith("start-up"))
    print(f"| phase | share of training | ")
    print("|---|---:|")
    for phase, n in counts.most_common():
        if phase.startswith("start-up"):
            continue
        print(f"| {phase} | {100.0 * n / train:.1f}% |")
    print(f"\n{total} samples, {train} in training ({100.0 * train / max(1, total):.0f}%)")


if __name__ == "__main__":
    main()
