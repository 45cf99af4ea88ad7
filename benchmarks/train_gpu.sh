#!/usr/bin/env bash
# The GPU training runs of the standard course (benchmarks/README.md, "train_gpu.sh").
#
#   bash benchmarks/train_gpu.sh OUT [SECONDS] [SKILL...]
#
# Compiles specs/obstacle_course.genhrl and trains each SKILL (default: walk_to_low_wall) in
# order into runs/gpu with the spec's settings, each for at most SECONDS wall seconds (default
# 240): at the limit it is stopped with SIGINT, which checkpoints it and records it in
# report.json as "interrupted" with its env steps, wall time and success rate. A skill that
# reaches its spec's success target first stops as "done". Copies report.json and every
# history.jsonl into OUT. TRAIN_FLAGS adds options to each `genhrlc train` (e.g.
# TRAIN_FLAGS="--contact-scope observed").
set -uo pipefail
out=${1:?usage: bash benchmarks/train_gpu.sh OUT [SECONDS] [SKILL...]}
seconds=${2:-240}
shift $(( $# >= 2 ? 2 : 1 ))
if [ $# -gt 0 ]; then skills=("$@"); else skills=(walk_to_low_wall); fi
mkdir -p "$out"
python3 -m genhrl_dsl compile specs/obstacle_course.genhrl -o build/obstacle_course --force || exit
for skill in "${skills[@]}"; do
  echo "== $skill (at most $seconds s)"
  timeout -s INT -k 30 "$seconds" python3 -m genhrl_dsl train build/obstacle_course -o runs/gpu --skill "$skill" ${TRAIN_FLAGS:-}
  echo "== $skill exit $?"
  cp runs/gpu/skills/"$skill"/history.jsonl "$out/$skill.history.jsonl" 2>/dev/null
done
cp runs/gpu/report.json "$out/report.json"
cat runs/gpu/report.json
