#!/usr/bin/env python3
"""Python reference for the RL^2 A2C trainer: what a user would write instead of metarl.

The same loop as `metarl train --config configs/tiger_s08/rl2.json` on tiger_s08
(accuracy 0.8, horizon 20, stationary tiger), written as a competent PyTorch user would:
vectorized numpy envs, acting under torch.inference_mode() one step at a time carrying the
hidden state, and the update replaying the stored episodes through nn.RNN in one call.
Architecture (method §3.2): tanh RNN -> bottleneck (tanh) -> hidden (tanh) -> actor, critic.
A2C with the config's coefficients: discount 0.95, value coef 0.5, entropy 0.01 -> 0 and
Adam 7e-4 -> 0 annealed linearly, rewards x 0.01 in the loss targets, gradient-norm clip 0.5,
bootstrap with V(x_T) at truncation. Frozen: it is the baseline the C++ trainer is measured
against, so changing it changes what the benchmark means.

Run with Debian's python3-torch, one thread, on the same BLAS as the C++ build:
  OPENBLAS_NUM_THREADS=1 /usr/bin/python3 bench/python/rl2_tiger.py --hidden 64 --updates 2000
Prints one JSON line: updates/s, env steps/s, wall seconds, last mean return, and (with
--until-return R) the wall time and env steps when the mean training return over the last
100 updates first reaches R.
"""
import argparse
import json
import time

import numpy as np
import torch
import torch.nn as nn

LISTEN, OPEN_LEFT, OPEN_RIGHT = 2, 0, 1  # metarl's action order: open-left, open-right, listen


class VecTiger:
    """N stationary Tiger episodes in lockstep; finished envs are not stepped."""

    def __init__(self, n, accuracy=0.8, horizon=20, seed=1):
        self.n, self.accuracy, self.horizon = n, accuracy, horizon
        self.rng = np.random.default_rng(seed)

    def reset(self):
        self.tiger_left = self.rng.random(self.n) < 0.5
        self.t = 0
        self.active = np.ones(self.n, dtype=bool)
        self.obs = np.zeros((self.n, 2), dtype=np.float32)
        self.ep_return = np.zeros(self.n)
        self.length = np.zeros(self.n, dtype=np.int64)
        self.truncated = np.zeros(self.n, dtype=bool)
        return self.obs

    def step(self, actions):
        act = self.active.copy()
        self.t += 1
        rewards = np.zeros(self.n, dtype=np.float32)
        obs = np.zeros((self.n, 2), dtype=np.float32)
        listen = act & (actions == LISTEN)
        correct = self.rng.random(self.n) < self.accuracy
        heard_left = np.where(correct, self.tiger_left, ~self.tiger_left)
        obs[listen & heard_left, 0] = 1.0
        obs[listen & ~heard_left, 1] = 1.0
        rewards[listen] = -1.0
        opened = act & ~listen
        opened_left = actions == OPEN_LEFT
        rewards[opened] = np.where(opened_left[opened] == self.tiger_left[opened], -100.0, 10.0)
        self.ep_return[act] += rewards[act]
        self.length[act] += 1
        self.truncated |= act & ~opened & (self.t >= self.horizon)
        self.active = act & ~opened & (self.t < self.horizon)
        self.obs = obs
        return obs, rewards, act


class RL2(nn.Module):
    def __init__(self, input_dim, actions, hidden, bottleneck=4, mlp=32):
        super().__init__()
        self.rnn = nn.RNN(input_dim, hidden)
        self.bottleneck = nn.Linear(hidden, bottleneck)
        self.hidden = nn.Linear(bottleneck, mlp)
        self.actor = nn.Linear(mlp, actions)
        self.critic = nn.Linear(mlp, 1)

    def forward(self, x, h):
        seq, h = self.rnn(x, h)
        z = torch.tanh(self.hidden(torch.tanh(self.bottleneck(seq))))
        return self.actor(z), self.critic(z).squeeze(-1), h


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--hidden", type=int, default=64)
    p.add_argument("--updates", type=int, default=2000)
    p.add_argument("--schedule-updates", type=int, default=30000, help="length of the lr/entropy schedules")
    p.add_argument("--envs", type=int, default=16)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--until-return", type=float, default=None)
    a = p.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(a.seed)
    N, T, D, A = a.envs, 20, 2 + 3 + 1, 3
    gamma, value_coef, reward_scale, clip = 0.95, 0.5, 0.01, 0.5
    lr0, ent0 = 7e-4, 0.01
    net = RL2(D, A, a.hidden)
    opt = torch.optim.Adam(net.parameters(), lr=lr0)
    env = VecTiger(N, seed=a.seed)
    inputs = torch.zeros(T + 1, N, D)
    actions = torch.zeros(T, N, dtype=torch.int64)
    rewards = np.zeros((T, N), dtype=np.float32)
    mask = torch.zeros(T, N)
    recent = []
    reached = None
    env_steps = 0
    start = time.perf_counter()
    for update in range(a.updates):
        obs = env.reset()
        x = np.zeros((N, D), dtype=np.float32)
        x[:, :2] = obs
        h = torch.zeros(1, N, a.hidden)
        mask.zero_()
        rewards[:] = 0
        actions.zero_()
        t = 0
        with torch.inference_mode():
            while env.active.any():
                inputs[t] = torch.from_numpy(x)
                logits, _, h = net(inputs[t : t + 1], h)
                act = torch.distributions.Categorical(logits=logits[0]).sample()
                act_np = act.numpy()
                obs, r, was_active = env.step(act_np)
                actions[t] = act
                rewards[t] = r * reward_scale * was_active
                mask[t] = torch.from_numpy(was_active.astype(np.float32))
                x = np.zeros((N, D), dtype=np.float32)
                x[:, :2] = obs
                x[np.arange(N), 2 + act_np] = 1.0
                x[:, 5] = r
                t += 1
        inputs[t] = torch.from_numpy(x)
        env_steps += int(env.length.sum())
        recent.append(float(env.ep_return.mean()))

        # Update: replay the episodes through the RNN in one call.
        logits, values, _ = net(inputs[: t + 1], torch.zeros(1, N, a.hidden))
        v = values.detach().numpy()
        returns = np.zeros((t, N), dtype=np.float32)
        for i in range(N):
            L = env.length[i]
            R = v[L, i] if env.truncated[i] else 0.0
            for s in range(L - 1, -1, -1):
                R = rewards[s, i] + gamma * R
                returns[s, i] = R
        ret = torch.from_numpy(returns)
        m = mask[:t]
        count = m.sum().clamp_min(1.0)
        logp = torch.log_softmax(logits[:t], -1)
        logp_a = logp.gather(-1, actions[:t].unsqueeze(-1)).squeeze(-1)
        entropy = -(logp.exp() * logp).sum(-1)
        delta = ret - values[:t]
        progress = min(update / max(a.schedule_updates - 1, 1), 1.0)
        loss = (-(logp_a * delta.detach() * m).sum() / count
                + value_coef * (0.5 * delta.pow(2) * m).sum() / count
                - ent0 * (1 - progress) * (entropy * m).sum() / count)
        for g in opt.param_groups:
            g["lr"] = lr0 * (1 - progress)
        opt.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(net.parameters(), clip)
        opt.step()
        if a.until_return is not None and reached is None and len(recent) >= 100:
            if np.mean(recent[-100:]) >= a.until_return:
                reached = (time.perf_counter() - start, env_steps, update + 1)
                break
    wall = time.perf_counter() - start
    done = update + 1
    out = {"hidden": a.hidden, "updates": done, "wall_s": wall, "updates_per_s": done / wall,
           "env_steps_per_s": env_steps / wall, "env_steps": env_steps,
           "mean_return_last_100": float(np.mean(recent[-100:])), "torch": torch.__version__,
           "threads": torch.get_num_threads()}
    if a.until_return is not None:
        out["until_return"] = a.until_return
        out["reached"] = None if reached is None else {"wall_s": reached[0], "env_steps": reached[1],
                                                       "updates": reached[2]}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
