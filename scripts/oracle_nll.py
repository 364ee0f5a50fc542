# Expected reward NLL per step of the prior predictive vs the Bayes posterior predictive,
# on the oracle bandit (10 targets, 11 arms, T=6) under a fixed random policy.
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
for name,arms in [("uniform 11 arms",list(range(11))),("uniform 10 arms (no oracle)",list(range(10)))]:
    p,b,i=run(arms)
    print(f"{name}: prior NLL {p:.4f}  Bayes NLL {b:.4f}  gain {p-b:.4f} nats/step ({(p-b)/p*100:.0f}%)  info about k {i:.4f} nats/step -> beta 0.01 price {0.01*i:.5f}")
