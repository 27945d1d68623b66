#!/usr/bin/env bash
# Instructions and mispredicted conditional branches per robot-tick of the
# embedded core, counted by callgrind (valgrind), one line per binary. The
# counts do not depend on the machine's load, so they tell a change of a few
# per cent that the timings of benches/core.sh cannot on a noisy day;
# mispredictions are callgrind's model of a simple predictor, a guide to where
# a real one stalls, not a count of it. (BENCHMARKS.md, "Instructions per robot-tick")
#
#   benches/instructions.sh BIN_DIR [BIN_DIR ...]   e.g. /tmp/old_target/release target/release
#
# The run: `kilobots evolve exp1a --setting NDM --generations 2` (50 robots,
# 2 x 5000 ticks: 5e5 robot-ticks, the second generation's evaluation with
# its snapshots), counting only the evaluations (Evaluator::evaluate and
# capture_frames, inclusive), not start-up or figures. Needs the binary's
# debug info (the release profile keeps it) and valgrind (Debian: valgrind),
# which does not know AVX-512: a binary built for x86-64-v4 stops under it.
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: $0 BIN_DIR [BIN_DIR ...]" >&2; exit 2; }
command -v valgrind >/dev/null || { echo "$0: needs valgrind (Debian: apt-get install valgrind)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
robot_ticks=500000

count() {
  local bin=$1 tag=$2
  valgrind --tool=callgrind --branch-sim=yes --callgrind-out-file="$work/$tag.out" "$bin/kilobots" evolve exp1a \
    --setting NDM --trials 1 --generations 2 --jobs 1 -q --record none --force --out "$work/$tag" \
    >/dev/null 2>"$work/$tag.err" || { cat "$work/$tag.err" >&2; exit 1; }
  callgrind_annotate --inclusive=yes --show=Ir,Bcm "$work/$tag.out" 2>/dev/null \
    | grep -E 'generation\.rs:kilobot_evolve::generation::(Evaluator::evaluate|capture_frames) \[' | sed 's/,//g' \
    | awk -v b="$bin" -v n="$robot_ticks" '{ ir += $1; bcm += $3; k++ }
        END { if (k != 2) { print b ": could not find the evaluations in the profile" > "/dev/stderr"; exit 1 }
              printf "%s %.1f %.3f\n", b, ir / n, bcm / n }'
}

for bin in "$@"; do
  [ -x "$bin/kilobots" ] || { echo "$0: no kilobots binary in $bin" >&2; exit 2; }
done
echo "binary instructions_per_robot_tick mispredicts_per_robot_tick"
i=0
pids=()
fail=0
for bin in "$@"; do
  count "$bin" "b$i" >"$work/line$i" &
  pids+=($!)
  i=$((i + 1))
  # Two at a time: the machine's two cores.
  if [ ${#pids[@]} -eq 2 ]; then
    for p in "${pids[@]}"; do wait "$p" || fail=1; done
    pids=()
  fi
done
for p in "${pids[@]}"; do wait "$p" || fail=1; done
for j in $(seq 0 $((i - 1))); do cat "$work/line$j"; done
exit $fail
