#!/usr/bin/env bash
# `metarl sweep --backend local` on the small grid (2 variants x 2 kinds x 2 seeds, tiny
# budgets): every run trained, evaluated and analysed; a second sweep skips them; a sweep
# stopped by Ctrl-C resumes its runs; `metarl report` writes the tables and figures; the
# Slurm batch script of --dry-run.
set -euo pipefail
bin=$1
src=$(cd "$2" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
spec="$src/tests/data/small_sweep.json"

"$bin" sweep --spec "$spec" --out "$tmp/small" --jobs 2 >"$tmp/sweep.out" 2>&1 || { cat "$tmp/sweep.out"; exit 1; }
grep -q "8 finished, 0 already done, 0 failed" "$tmp/sweep.out" || { cat "$tmp/sweep.out"; exit 1; }
for run in tiger_s08-rl2-seed1 tiger_s08-predictive-seed2 bandit-rl2-seed2 bandit-predictive-seed1; do
  for f in config.json metrics.csv checkpoints/final.pt eval.json analysis/sms.json; do
    [ -f "$tmp/small/runs/$run/$f" ] || { echo "missing $run/$f"; exit 1; }
  done
done
grep -q '"episodes": 400' "$tmp/small/runs/bandit-rl2-seed1/eval.json" || { echo "eval.episodes not applied"; exit 1; }
grep -q '"seed": 2' "$tmp/small/runs/bandit-rl2-seed2/config.json" || { echo "seed axis not applied"; exit 1; }

"$bin" sweep --spec "$spec" --out "$tmp/small" --jobs 2 >"$tmp/again.out" 2>&1
grep -q "0 finished, 8 already done" "$tmp/again.out" || { cat "$tmp/again.out"; exit 1; }
"$bin" sweep --spec "$spec" --out "$tmp/small" --status | grep -q "8 runs, 8 done" || { echo "status"; exit 1; }

"$bin" report --sweep "$tmp/small" >"$tmp/report.md" 2>"$tmp/report.err" || { cat "$tmp/report.err"; exit 1; }
for f in report.md report.json sms_tables.tex sms_pooled.svg curves_tiger_s08.svg curves_bandit.svg; do
  [ -s "$tmp/small/report/$f" ] || { echo "report lacks $f"; exit 1; }
done
grep -q "| tiger_s08 | predictive | 2 |" "$tmp/report.md" || { cat "$tmp/report.md"; exit 1; }
grep -q "D_s B→M" "$tmp/report.md" || { echo "no SMS table"; exit 1; }
# A PNG beside every SVG the report and the analysis draw, where rsvg-convert is installed.
if command -v rsvg-convert >/dev/null; then
  for svg in "$tmp"/small/report/*.svg "$tmp"/small/runs/tiger_s08-rl2-seed1/analysis/*.svg; do
    [ -s "${svg%.svg}.png" ] || { echo "no PNG beside $svg"; exit 1; }
  done
fi
python3 - "$tmp/small/report/report.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert r["evaluated"] == 8 and not r["missing"], r
assert {(x["variant"], x["agent"]) for x in r["returns"]} == {
    (v, k) for v in ("tiger_s08", "bandit") for k in ("rl2", "predictive")}
assert all(x["return"]["n"] == 2 for x in r["returns"])
assert len(r["sms"]) == 2 * 2 * 2 * 4  # variants x kinds x layers x dissimilarities
PY

# Another analysis of the same runs, in a copy (scripts/reanalyse.sh): the sweep's own analysis
# (the default Bayes state, the belief alone) stays as it was, the copy's Bayes state is the
# belief with the steps-to-go; a second call skips every run.
bash "$src/scripts/reanalyse.sh" "$tmp/small" "$tmp/belief" --bin "$bin" --set analysis.bayes_state=belief_and_steps_to_go \
  >"$tmp/reanalyse.out" 2>&1 || { cat "$tmp/reanalyse.out"; exit 1; }
[ "$(grep -c '^analysed ' "$tmp/reanalyse.out")" -eq 8 ] || { cat "$tmp/reanalyse.out"; exit 1; }
grep -q '"bayes_state": "belief_and_steps_to_go"' "$tmp/belief/runs/tiger_s08-rl2-seed1/analysis/sms.json" || {
  echo "the copy was not analysed with the belief and the steps-to-go"; exit 1; }
grep -q '"bayes_state": "belief"' "$tmp/small/runs/tiger_s08-rl2-seed1/analysis/sms.json" || {
  echo "the sweep's own analysis changed, or its default is not the belief alone"; exit 1; }
bash "$src/scripts/reanalyse.sh" "$tmp/small" "$tmp/belief" --bin "$bin" --set analysis.bayes_state=belief_and_steps_to_go >"$tmp/again2.out"
[ "$(grep -c '^skip .*analysed so already' "$tmp/again2.out")" -eq 8 ] || { cat "$tmp/again2.out"; exit 1; }
"$bin" report --sweep "$tmp/belief" --out "$tmp/belief_report" >/dev/null 2>&1 || { echo "report of the copy"; exit 1; }
grep -q '"bayes_state": "belief_and_steps_to_go"' "$tmp/belief_report/report.json" || { echo "the copy's report names no state"; exit 1; }
grep -q '"bayes_state": "belief"' "$tmp/small/report/report.json" || { echo "the sweep's report names no state"; exit 1; }

# The results kept beside a report (no checkpoints): the report made from them is the same,
# and the sweep restored from them into another directory trains and evaluates nothing again.
"$bin" report --sweep "$tmp/small" --out "$tmp/kept" --archive-runs >/dev/null 2>"$tmp/kept.err" || {
  cat "$tmp/kept.err"; exit 1; }
grep -q "kept the results of 8 run(s)" "$tmp/kept.err" || { cat "$tmp/kept.err"; exit 1; }
[ -f "$tmp/kept/runs/bandit-rl2-seed1/analysis/sms.json" ] || { echo "sms.json not kept"; exit 1; }
[ ! -e "$tmp/kept/runs/bandit-rl2-seed1/checkpoints" ] || { echo "checkpoints were kept"; exit 1; }
# With --keep-checkpoints the archive's runs evaluate on their own (untrained.pt and final.pt).
"$bin" report --sweep "$tmp/small" --out "$tmp/kept_pt" --archive-runs --keep-checkpoints >/dev/null 2>"$tmp/kept_pt.err" || {
  cat "$tmp/kept_pt.err"; exit 1; }
grep -q "kept the results and checkpoints of 8 run(s)" "$tmp/kept_pt.err" || { cat "$tmp/kept_pt.err"; exit 1; }
for f in untrained.pt final.pt; do
  [ -f "$tmp/kept_pt/runs/bandit-rl2-seed1/checkpoints/$f" ] || { echo "$f not kept"; exit 1; }
done
"$bin" eval --run "$tmp/kept_pt/runs/bandit-rl2-seed1" --checkpoint untrained --episodes 100 --json >/dev/null 2>&1 || {
  echo "a kept run does not evaluate"; exit 1; }
if "$bin" report --sweep "$tmp/small" --out "$tmp/pt_only" --keep-checkpoints >/dev/null 2>&1; then
  echo "--keep-checkpoints without --archive-runs was accepted"; exit 1
fi
"$bin" report --sweep "$tmp/kept" --out "$tmp/kept_report" >/dev/null 2>&1
cmp "$tmp/small/report/report.json" "$tmp/kept_report/report.json" || { echo "the archive reports otherwise"; exit 1; }
"$bin" sweep --spec "$spec" --out "$tmp/moved" --restore "$tmp/kept" --jobs 2 >"$tmp/moved.out" 2>&1 || {
  cat "$tmp/moved.out"; exit 1; }
grep -q "restored 8 finished run(s)" "$tmp/moved.out" || { cat "$tmp/moved.out"; exit 1; }
grep -q "0 finished, 8 already done" "$tmp/moved.out" || { cat "$tmp/moved.out"; exit 1; }
if "$bin" report --sweep "$tmp/small" --sweep "$tmp/moved" --out "$tmp/two" --archive-runs >"$tmp/two.out" 2>&1; then
  echo "--archive-runs took two sweeps"; exit 1
fi
grep -q "give one --sweep" "$tmp/two.out" || { cat "$tmp/two.out"; exit 1; }

# Ctrl-C in the middle of a sweep with one worker: the run in progress checkpoints, the other
# is never started, the sweep says so and exits 130; again: resumes and finishes both.
cat >"$tmp/long.json" <<JSON
{"name": "long", "config": "$src/configs/tiger_s08/rl2.json", "axes": {"seed": [1, 2]},
 "set": {"train.updates": 12000, "train.log_interval": 100, "agent.hidden_size": 16, "train.checkpoint_interval": 0},
 "eval": {"episodes": 200}}
JSON
"$bin" sweep --spec "$tmp/long.json" --out "$tmp/long" --jobs 1 >"$tmp/long.out" 2>&1 &
pid=$!
for _ in $(seq 1 600); do
  [ -f "$tmp/long/runs/seed1/metrics.csv" ] && [ "$(wc -l <"$tmp/long/runs/seed1/metrics.csv")" -gt 2 ] && break
  sleep 0.05
done
# A second pool on the same sweep directory is refused while the first runs.
if "$bin" sweep --spec "$tmp/long.json" --out "$tmp/long" --jobs 1 >"$tmp/second.out" 2>&1; then
  echo "a second sweep ran beside the first"; exit 1
fi
grep -q "is in use by pid $pid (metarl sweep --jobs 1" "$tmp/second.out" || { cat "$tmp/second.out"; exit 1; }
kill -INT "$pid"
status=0
wait "$pid" || status=$?
[ "$status" -eq 130 ] || { echo "sweep exit status $status after SIGINT, expected 130"; cat "$tmp/long.out"; exit 1; }
grep -q "0 finished, 0 already done, 0 failed, 1 stopped, 1 not started" "$tmp/long.out" || { cat "$tmp/long.out"; exit 1; }
[ ! -e "$tmp/long/runs/seed2/metrics.csv" ] || { echo "seed2 started after the stop"; exit 1; }
ls "$tmp"/long/runs/*/checkpoints/resume.pt >/dev/null 2>&1 || { echo "no run was checkpointed"; exit 1; }
"$bin" sweep --spec "$tmp/long.json" --out "$tmp/long" --jobs 2 >"$tmp/long2.out" 2>&1 || { cat "$tmp/long2.out"; exit 1; }
grep -q "resumed from" "$tmp"/long/runs/*/train.log || { echo "no run resumed"; exit 1; }
for s in 1 2; do [ -f "$tmp/long/runs/seed$s/eval.json" ] || { echo "seed$s not finished"; exit 1; }; done

# The Slurm script, printed and not submitted.
"$bin" sweep --spec "$spec" --backend slurm --dry-run --out "$tmp/dry" >"$tmp/script.sh"
grep -q "^#SBATCH --array=0,1,2,3,4,5,6,7$" "$tmp/script.sh" || { cat "$tmp/script.sh"; exit 1; }
grep -q "^#SBATCH --time=00:10:00$" "$tmp/script.sh" || { cat "$tmp/script.sh"; exit 1; }
grep -q "^exec .*metarl sweep-run --sweep .*/dry --index \"\$SLURM_ARRAY_TASK_ID\"$" "$tmp/script.sh" || {
  cat "$tmp/script.sh"; exit 1; }
[ ! -e "$tmp/dry" ] || { echo "--dry-run wrote the sweep directory"; exit 1; }
# Only the runs not done go into the array.
"$bin" sweep --spec "$spec" --backend slurm --dry-run --out "$tmp/small" >"$tmp/none.sh" 2>&1 && {
  echo "a finished sweep produced a script"; exit 1; }
grep -q "no runs to submit" "$tmp/none.sh" || { cat "$tmp/none.sh"; exit 1; }

# Errors name the file and key.
echo '{"name": "bad", "config": "x.json", "axes": {"seed": [1]}, "jobs": 3}' >"$tmp/bad.json"
if "$bin" sweep --spec "$tmp/bad.json" --out "$tmp/bad" >"$tmp/bad.out" 2>&1; then echo "bad spec accepted"; exit 1; fi
grep -q "bad.json: unknown key 'jobs'" "$tmp/bad.out" || { cat "$tmp/bad.out"; exit 1; }
echo "sweep ok"
