#!/usr/bin/env bash
# `metarl sweep --backend slurm` against a real single-node Slurm cluster started on this
# machine (scripts/slurm_local.sh): the small grid as a job array, its report, and a run
# requeued mid-training (as on preemption) that checkpoints on SIGTERM and resumes.
set -euo pipefail
bin=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
src=$(cd "$2" && pwd)
if [ "$(id -u)" -ne 0 ]; then
  echo "SKIP: starting slurmd and munged needs root"
  exit 77
fi
tmp=$(mktemp -d)
cluster="$tmp/cluster"
trap 'bash "$src/scripts/slurm_local.sh" stop "$cluster" || true; rm -rf "$tmp"' EXIT
bash "$src/scripts/slurm_local.sh" start "$cluster"
export SLURM_CONF="$cluster/slurm.conf"

timeout 600 "$bin" sweep --spec "$src/tests/data/small_sweep.json" --backend slurm --wait --out "$tmp/small" \
  >"$tmp/sweep.out" 2>&1 || { cat "$tmp/sweep.out"; cat "$tmp"/small/logs/*.out 2>/dev/null | tail -40; exit 1; }
grep -q "finished: 8 of 8 runs done" "$tmp/sweep.out" || { cat "$tmp/sweep.out"; exit 1; }
[ -f "$tmp/small/slurm/sweep.sbatch" ] || { echo "no batch script kept"; exit 1; }
[ "$(ls "$tmp"/small/logs/slurm-*.out | wc -l)" -eq 8 ] || { echo "expected 8 array task logs"; exit 1; }
"$bin" report --sweep "$tmp/small" >"$tmp/report.md" 2>/dev/null
grep -q "| bandit | rl2 | 2 |" "$tmp/report.md" || { cat "$tmp/report.md"; exit 1; }
# Submitting again: nothing left to run.
"$bin" sweep --spec "$src/tests/data/small_sweep.json" --backend slurm --out "$tmp/small" | grep -q "all 8 runs are done"

# Requeue a running task: Slurm sends SIGTERM, the worker checkpoints; the requeued task resumes.
cat >"$tmp/requeue.json" <<JSON
{"name": "requeue", "config": "$src/configs/tiger_s08/rl2.json", "axes": {"seed": [1]},
 "set": {"train.updates": 30000, "train.log_interval": 100, "agent.hidden_size": 16, "train.checkpoint_interval": 0},
 "eval": {"episodes": 200}, "slurm": {"time": "00:10:00", "mem": "1G"}}
JSON
job=$("$bin" sweep --spec "$tmp/requeue.json" --backend slurm --out "$tmp/requeue" 2>/dev/null | sed -n 's/^submitted job \([0-9]*\):.*/\1/p')
[ -n "$job" ] || { echo "no job id"; exit 1; }
log="$tmp/requeue/runs/seed1/train.log"
for _ in $(seq 1 600); do
  [ -f "$tmp/requeue/runs/seed1/metrics.csv" ] && [ "$(wc -l <"$tmp/requeue/runs/seed1/metrics.csv")" -gt 3 ] && break
  sleep 0.1
done
scontrol requeue "${job}_0"
for _ in $(seq 1 300); do grep -q "interrupted after update" "$log" && break; sleep 0.1; done
grep -q "interrupted after update" "$log" || { echo "the requeued task did not checkpoint"; cat "$log"; exit 1; }
# A requeued job waits two minutes before it may start again: once it is pending, let it start now.
for _ in $(seq 1 300); do [ "$(squeue -h -j "${job}_0" -o %T 2>/dev/null)" = PENDING ] && break; sleep 0.1; done
scontrol update JobId="${job}_0" StartTime=now
for _ in $(seq 1 1200); do [ -f "$tmp/requeue/runs/seed1/eval.json" ] && break; sleep 0.2; done
[ -f "$tmp/requeue/runs/seed1/eval.json" ] || { echo "the requeued run did not finish"; squeue; cat "$log"; exit 1; }
grep -q "resumed from .*resume.pt" "$log" || { echo "the requeued run did not resume"; cat "$log"; exit 1; }
[ "$(tail -n 1 "$tmp/requeue/runs/seed1/metrics.csv" | cut -d, -f1)" = 30000 ] || { echo "metrics incomplete"; exit 1; }
echo "slurm ok"
