#!/usr/bin/env python3
"""The oracle bandit's reward NLL under a fixed random policy, exactly (all 10 targets x all
action sequences of the 6 steps): the prior predictive's (a decoder that ignores its latent),
the Bayes posterior predictive's (a latent that holds the exact belief), and the information
about the target gained per step, which is what a latent must pay for in KL at the least.
Rewards are deterministic given the target, so a perfect belief's NLL equals that information.
    python3 scripts/oracle_nll.py
"""
import math, itertools
def H(p): return 0.0 if p in (0,1) else -(p*math.log(p)+(1-p)*math.log(1-p))
def run(arms):  # arms: list of arms the policy picks uniformly (0..9 targets, 10 oracle)
    T=6; tot_prior=0; tot_bayes=0; tot_info=0
    # enumerate k and action sequences (exact expectation)
    for k in range(10):
        for seq in itertools.product(arms, repeat=T):
            w = 1/10 * (1/len(arms))**T
            S=set(range(10))
            for a in seq:
                n=len(S)
                # nll of observed reward under prior predictive (n=10 always)
                if a==10: pr=math.log(10); pb=math.log(n)
                else:
                    pr = -math.log(0.1 if a==k else 0.9)
                    if a in S: pb = -math.log((1/n) if a==k else (1-1/n))
                    else: pb=0.0
                tot_prior+=w*pr; tot_bayes+=w*pb
                # update
                if a==10 or a==k: S2={k}
                else: S2=S-{a}
                tot_info += w*math.log(len(S)/len(S2))
                S=S2
    return tot_prior/T, tot_bayes/T, tot_info/T
def run_episode_decoding(arms):
    """vae.decode episode: latent t (after steps 0..t) decodes every step j of the episode."""
    T = 6; prior = bayes = 0.0
    for k in range(10):
        for seq in itertools.product(arms, repeat=T):
            w = 1 / 10 * (1 / len(arms)) ** T
            S = set(range(10)); sets = []
            for a in seq:
                S = {k} if (a == 10 or a == k) else S - {a}
                sets.append(S)
            for t in range(T):
                for j, a in enumerate(seq):
                    pr = math.log(10) if a == 10 else -math.log(0.1 if a == k else 0.9)
                    if j <= t: pb = 0.0  # seen: a latent that remembers decodes it exactly
                    else:
                        n = len(sets[t])
                        pb = math.log(n) if a == 10 else (-math.log(1 / n if a == k else 1 - 1 / n) if a in sets[t] else 0.0)
                    prior += w * pr / (T * T); bayes += w * pb / (T * T)
    return prior, bayes
for name,arms in [("uniform 11 arms",list(range(11))),("uniform 10 arms (no oracle)",list(range(10)))]:
    p,b,i=run(arms)
    print(f"{name}: prior NLL {p:.4f}  Bayes NLL {b:.4f}  gain {p-b:.4f} nats/step ({(p-b)/p*100:.0f}%)  info about k {i:.4f} nats/step -> beta 0.01 price {0.01*i:.5f}")
    pe, be = run_episode_decoding(arms)
    print(f"  decoding the whole episode from each latent: prior NLL {pe:.4f}, a remembering latent's {be:.4f}, gain {pe-be:.4f} nats/step ({(pe-be)/pe*100:.0f}%)")
