#!/usr/bin/env python3
"""same_metrics.py A.csv B.csv ROWS: exits non-zero unless both metrics files hold ROWS rows
with the same values in every column but the timing ones (wall_s, charts/sps), which differ
between any two processes. The cli tests' check that a resumed run trained as a whole one."""
import csv
import sys

TIMING = ("wall_s", "charts/sps")


def rows(path):
    with open(path) as f:
        return [{k: v for k, v in r.items() if k not in TIMING} for r in csv.DictReader(f)]


a, b = rows(sys.argv[1]), rows(sys.argv[2])
want = int(sys.argv[3])
assert len(a) == want and len(b) == want, f"{sys.argv[1]}: {len(a)} rows, {sys.argv[2]}: {len(b)}, expected {want}"
for ra, rb in zip(a, b):
    assert ra == rb, (ra, rb)
