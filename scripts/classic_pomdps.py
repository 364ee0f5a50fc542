#!/usr/bin/env python3
"""Writes data/pomdp/*.POMDP: seven classic POMDPs, each built here from its published
definition (the numbers are the models'; the files are metarl's own, generated from the rules
below rather than copied). Usage: python3 scripts/classic_pomdps.py [OUT_DIR]"""
import os
import sys


def fmt(p):
    return "0" if p == 0 else ("1" if p == 1 else f"{p:.9f}".rstrip("0"))


def matrix(rows):
    return "\n".join(" ".join(fmt(p) for p in row) for row in rows)


def write(path, header, discount, states, actions, observations, start, T, O, R):
    """T[a][s][s'], O[a][s'][o]; R: list of (action, start, end, value) entries ('*' allowed);
    start: a probability list, or ('include', [states])."""
    lines = [f"# {line}" if line else "#" for line in header]
    lines += ["", f"discount: {discount}", "values: reward"]
    def names(xs):  # unnamed (0, 1, ...) are given by their count, as the format requires
        return str(len(xs)) if xs == [str(k) for k in range(len(xs))] else " ".join(xs)
    lines += [f"states: {names(states)}", f"actions: {names(actions)}", f"observations: {names(observations)}", ""]
    if isinstance(start, tuple):
        lines += [f"start include: {' '.join(start[1])}", ""]
    else:
        lines += ["start:", " ".join(fmt(p) for p in start), ""]
    for a, name in enumerate(actions):
        lines += [f"T: {name}", matrix(T[a]), ""]
    for a, name in enumerate(actions):
        lines += [f"O: {name}", matrix(O[a]), ""]
    for a, s, e, v in R:
        lines.append(f"R: {a} : {s} : {e} : * {v}")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def one_hot(n, i):
    return [1.0 if j == i else 0.0 for j in range(n)]


def tiger(out, discount, name, with_start):
    # Kaelbling, Littman & Cassandra (1998) / Cassandra, Kaelbling & Littman (AAAI 1994):
    # listening costs 1 and is right with probability 0.85; a door pays +10 (no tiger) or -100
    # (tiger), and the problem then starts over with the tiger placed uniformly.
    s, a = ["tiger-left", "tiger-right"], ["listen", "open-left", "open-right"]
    reset = [[0.5, 0.5], [0.5, 0.5]]
    T = [[[1, 0], [0, 1]], reset, reset]
    O = [[[0.85, 0.15], [0.15, 0.85]], reset, reset]
    R = [("listen", "*", "*", -1), ("open-left", "tiger-left", "*", -100), ("open-left", "tiger-right", "*", 10),
         ("open-right", "tiger-left", "*", 10), ("open-right", "tiger-right", "*", -100)]
    write(os.path.join(out, name),
          ["The tiger problem (Cassandra, Kaelbling & Littman, AAAI 1994; Kaelbling, Littman &",
           f"Cassandra 1998), discount {discount}. Written by metarl's scripts/classic_pomdps.py."],
          discount, s, a, s, [0.5, 0.5] if with_start else [0.5, 0.5], T, O, R)


def maze_1d(out):
    # Michael Littman's four-state 1-D maze: left, middle, right and a goal between middle and
    # right... reached by going east from the middle or west from the right; the goal is seen,
    # pays 1 on arrival, and the next step restarts in one of the other three uniformly.
    s, a, o = ["left", "middle", "right", "goal"], ["w0", "e0"], ["nothing", "goal"]
    restart = [1 / 3, 1 / 3, 1 / 3, 0]
    T = [[one_hot(4, 0), one_hot(4, 0), one_hot(4, 3), restart],
         [one_hot(4, 1), one_hot(4, 3), one_hot(4, 2), restart]]
    obs = [one_hot(2, 0)] * 3 + [one_hot(2, 1)]
    write(os.path.join(out, "1d.POMDP"),
          ["Littman's 1-D maze (Cassandra's collection, `1d`). Written by metarl's",
           "scripts/classic_pomdps.py."],
          0.75, s, a, o, [0.25] * 4, T, [obs, obs], [("*", "*", "goal", 1.0)])


def parr95(out):
    # Parr & Russell (IJCAI 1995, SPOVA): from I the agent lands in hi-A or lo-A (seen alike as
    # A) with 0.5 each; in hi-A action c reaches plus1 and b minus1, in lo-A the other way round;
    # a leads to the distinguishing states C / D and back. plus1 pays 2, minus1 0 (the paper's
    # +1/-1 shifted to be non-negative), and both return to I.
    s = ["I", "hi-A", "lo-A", "C", "D", "plus1", "minus1"]
    a, o = ["a", "b", "c"], ["I", "A", "C", "D", "plus1", "minus1"]
    i = {n: k for k, n in enumerate(s)}
    nxt = {"hi-A": {"a": "C", "b": "minus1", "c": "plus1"}, "lo-A": {"a": "D", "b": "plus1", "c": "minus1"},
           "C": {"a": "hi-A", "b": "I", "c": "I"}, "D": {"a": "lo-A", "b": "I", "c": "I"}}
    T = []
    for act in a:
        rows = []
        for st in s:
            if st == "I":
                rows.append([0, 0.5, 0.5, 0, 0, 0, 0])
            elif st in ("plus1", "minus1"):
                rows.append(one_hot(7, i["I"]))
            else:
                rows.append(one_hot(7, i[nxt[st][act]]))
        T.append(rows)
    seen = {"I": "I", "hi-A": "A", "lo-A": "A", "C": "C", "D": "D", "plus1": "plus1", "minus1": "minus1"}
    obs = [one_hot(6, o.index(seen[st])) for st in s]
    write(os.path.join(out, "parr95.95.POMDP"),
          ["Parr & Russell's example (IJCAI 1995, the SPOVA paper), rewards shifted to 2 / 0.",
           "Written by metarl's scripts/classic_pomdps.py."],
          0.95, s, a, o, ("include", ["I"]), T, [obs] * 3,
          [("*", "plus1", "*", 2.0), ("*", "minus1", "*", 0.0)])


def grid_moves(cells, blocked):
    """cells: {state: (x, y)}; returns move(state, (dx, dy)) -> next state (stay if blocked)."""
    at = {xy: s for s, xy in cells.items()}

    def move(state, d):
        x, y = cells[state]
        target = (x + d[0], y + d[1])
        return at.get(target, state) if target not in blocked else state
    return move


def four_by_three(out):
    # Russell & Norvig's 4x3 world: columns 1-4, rows 1-3, a wall at (2,2), +1 at (4,3) and -1 at
    # (4,2). A move goes the intended way with 0.8 and at right angles with 0.1 each, staying put
    # against a wall; every step from a non-terminal cell pays -0.04, leaving +1 / -1 pays +1 / -1
    # and restarts uniformly in a non-terminal cell. The agent senses whether there is a wall on
    # its left, its right, both or neither (or the terminal it is in).
    order = [(1, 3), (2, 3), (3, 3), (4, 3), (1, 2), (3, 2), (4, 2), (1, 1), (2, 1), (3, 1), (4, 1)]
    cells = dict(enumerate(order))
    move = grid_moves(cells, {(2, 2)})
    good, bad = 3, 6
    restart = [0 if s in (good, bad) else 1 / 9 for s in range(11)]
    dirs = {"n": (0, 1), "s": (0, -1), "e": (1, 0), "w": (-1, 0)}
    side = {"n": ("e", "w"), "s": ("e", "w"), "e": ("n", "s"), "w": ("n", "s")}
    T = []
    for act in "nsew":
        rows = []
        for st in range(11):
            if st in (good, bad):
                rows.append(restart)
                continue
            row = [0.0] * 11
            row[move(st, dirs[act])] += 0.8
            for other in side[act]:
                row[move(st, dirs[other])] += 0.1
            rows.append(row)
        T.append(rows)
    o = ["left", "right", "neither", "both", "good", "bad"]
    obs = []
    for st in range(11):
        if st in (good, bad):
            obs.append(one_hot(6, o.index("good" if st == good else "bad")))
            continue
        wall_left, wall_right = move(st, dirs["w"]) == st, move(st, dirs["e"]) == st
        name = "both" if wall_left and wall_right else "left" if wall_left else "right" if wall_right else "neither"
        obs.append(one_hot(6, o.index(name)))
    R = [("*", str(st), "*", 1.0 if st == good else -1.0 if st == bad else -0.04) for st in range(11)]
    write(os.path.join(out, "4x3.95.POMDP"),
          ["Russell & Norvig's 4x3 world as a POMDP (Cassandra's collection, `4x3.95`), states",
           "numbered row by row from the top left, skipping the wall. Written by metarl's",
           "scripts/classic_pomdps.py from the rules; it differs from Cassandra's file in one entry:",
           "there, `e` from (3,1) slips west with 0.1 instead of staying against the south wall."],
          0.95, [str(s) for s in range(11)], list("nsew"), o, restart, T, [obs] * 4, R)


def cheese(out):
    # McCallum's cheese maze (1993): a corridor of five cells over three dead-end shafts of two
    # cells; the cheese is at the bottom of the middle shaft. Moves are deterministic (stay
    # against a wall); the agent senses the walls around its cell (cells alike are aliased),
    # is paid 1 on reaching the cheese, and then restarts uniformly in another cell.
    xy = {0: (0, 0), 1: (1, 0), 2: (2, 0), 3: (3, 0), 4: (4, 0), 5: (0, 1), 6: (2, 1), 7: (4, 1), 8: (0, 2),
          9: (4, 2), 10: (2, 2)}
    move = grid_moves(xy, set())
    cheese_cell = 10
    restart = [0.1] * 10 + [0.0]
    dirs = {"N0": (0, -1), "S0": (0, 1), "E0": (1, 0), "W0": (-1, 0)}
    T = [[restart if st == cheese_cell else one_hot(11, move(st, d)) for st in range(11)] for d in dirs.values()]
    patterns, obs = [], []
    for st in range(11):
        p = "cheese" if st == cheese_cell else tuple(move(st, d) == st for d in dirs.values())
        if p not in patterns:
            patterns.append(p)
        obs.append(patterns.index(p))
    O = [[one_hot(len(patterns), k) for k in obs]] * 4
    write(os.path.join(out, "cheese.95.POMDP"),
          ["McCallum's cheese maze (1993; Cassandra's collection, `cheese.95`): cells 0-4 the top",
           "corridor, 5-7 and 8-9 the shafts below cells 0, 2 and 4, 10 the cheese; observations",
           "are the cells' wall patterns. Written by metarl's scripts/classic_pomdps.py."],
          0.95, [str(s) for s in range(11)], list(dirs), [str(k) for k in range(len(patterns))], restart, T, O,
          [("*", "*", str(cheese_cell), 1.0)])


def shuttle(out):
    # Chrisman's space shuttle docking problem (AAAI 1992), with the numbers of his code: two
    # stations, the least (LRV) and most (MRV) recently visited; docking at LRV pays 10 (and it
    # becomes MRV), bumping into a station while facing it costs 3.
    # States as Chrisman numbers them: 0 docked in LRV; 1 outside MRV, front facing it; 2 in space,
    # facing LRV; 3 outside LRV, back facing it; 4 outside MRV, back facing it; 5 in space, facing
    # LRV (after leaving MRV); 6 outside LRV, front facing it; 7 docked in MRV.
    s = [str(k) for k in range(8)]
    a = ["TurnAround", "GoForward", "Backup"]
    o = ["see-LRV", "see-MRV", "docked-MRV", "nothing", "docked-LRV"]
    turn = [1, 4, 5, 6, 1, 2, 3, 1]
    forward = [4, 1, 1, 2, 5, 6, 6, 4]
    T = [[one_hot(8, k) for k in turn], [one_hot(8, k) for k in forward],
         [one_hot(8, 7), [0, 0.4, 0.3, 0, 0.3, 0, 0, 0], [0, 0, 0.1, 0.8, 0, 0, 0.1, 0], [0.7, 0, 0, 0.3, 0, 0, 0, 0],
          [0, 0, 0, 0, 0.3, 0, 0, 0.7], [0, 0.1, 0, 0, 0.8, 0.1, 0, 0], [0, 0, 0, 0.3, 0, 0.3, 0.4, 0],
          one_hot(8, 7)]]
    obs = [one_hot(5, 4), one_hot(5, 1), [0, 0.7, 0, 0.3, 0], one_hot(5, 3), one_hot(5, 3), [0.7, 0, 0, 0.3, 0],
           one_hot(5, 0), one_hot(5, 2)]
    R = [("Backup", "3", "0", 10), ("GoForward", "1", "1", -3), ("GoForward", "6", "6", -3)]
    write(os.path.join(out, "shuttle.95.POMDP"),
          ["Chrisman's shuttle docking problem (AAAI 1992, the Perceptual Distinctions Approach;",
           "Cassandra's collection, `shuttle.95`). Written by metarl's scripts/classic_pomdps.py."],
          0.95, s, a, o, one_hot(8, 7), T, [obs] * 3, R)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "data", "pomdp")
    os.makedirs(out, exist_ok=True)
    tiger(out, 0.95, "tiger.95.POMDP", True)
    tiger(out, 0.75, "tiger.aaai.POMDP", False)
    maze_1d(out)
    parr95(out)
    four_by_three(out)
    cheese(out)
    shuttle(out)


if __name__ == "__main__":
    main()
