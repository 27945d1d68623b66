#!/usr/bin/env bash
# Robot-ticks per second of the embedded core (`kilobots evolve`, one job,
# `--record none -q`), one binary against another, alternated run by run
# (which goes first swaps every round).
# Marginal: each measure runs a short and a long job, and the rate is the
# extra robot-ticks over the extra CPU seconds (user + sys), so start-up,
# placement and figures cancel. Prints one line per run, then per measure
# the medians and the ratio new / old.
#
#   benches/core.sh OLD_BIN_DIR NEW_BIN_DIR [RUNS]   (BENCHMARKS.md, "Core throughput")
#   MEASURES="50 clonal" benches/core.sh ...          (only those measures)
#
# Measures (all at the paper's density, 50 robots per m^2, exp1a NDM):
#   50      50 robots, 20 and 200 generations of 5000 ticks (random LUTs evolving)
#   clonal  one clonal generation (50 evaluations of 50 robots), 500 and 8500 ticks
#   500     500 robots in 3.1623 m, one generation of 1000 and 41000 ticks
#   5000    5000 robots in 10 m, one generation of 200 and 4200 ticks
#
# OLD_BIN_DIR: e.g. a build of an older commit (`git worktree add /tmp/old REV`,
# `CARGO_TARGET_DIR=/tmp/old_target cargo build --release --bin kilobots`,
# then /tmp/old_target/release); NEW_BIN_DIR: target/release.
set -euo pipefail
old=$1
new=$2
runs=${3:-5}
measures=${MEASURES:-50 clonal 500 5000}
for m in $measures; do
  case $m in 50 | clonal | 500 | 5000) ;; *) echo "MEASURES: unknown measure '$m' (50, clonal, 500, 5000)" >&2; exit 2 ;; esac
done
here=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The preset with another swarm size and arena side: ROBOTS SIDE_M -> path
sized() {
  sed -e "s/^\(    count:\) *[0-9]*/\1 $1/" -e "s/^\(    size_m:\) *[0-9.]*/\1 $2/" \
    "$here/presets/exp1a.yaml" >"$work/n$1.yaml"
  grep -q "count: $1" "$work/n$1.yaml" && grep -q "size_m: $2" "$work/n$1.yaml" \
    || { echo "could not size presets/exp1a.yaml to $1 robots" >&2; exit 1; }
  echo "$work/n$1.yaml"
}
n500=$(sized 500 3.1623)
n5000=$(sized 5000 10.0)

# CPU seconds of one run: BIN_DIR ARGS...
cpu() {
  local bin=$1
  shift
  /usr/bin/time -o "$work/t" -f "%U %S" "$bin/kilobots" evolve "$@" --trials 1 --jobs 1 --record none -q \
    --force --out "$work/out" >/dev/null 2>"$work/err" || { cat "$work/err" >&2; exit 1; }
  awk '{ print $1 + $2 }' "$work/t"
}

# One measure on one binary: NAME BIN_DIR ROBOT_TICKS_SHORT ROBOT_TICKS_LONG -- SHORT_ARGS -- LONG_ARGS
measure() {
  local name=$1 bin=$2 rt1=$3 rt2=$4
  shift 5
  local short=() long=()
  while [ "$1" != "--" ]; do short+=("$1"); shift; done
  shift
  long=("$@")
  local t1 t2
  t1=$(cpu "$bin" "${short[@]}")
  t2=$(cpu "$bin" "${long[@]}")
  awk -v n="$name" -v b="$bin" -v t1="$t1" -v t2="$t2" -v r1="$rt1" -v r2="$rt2" \
    'BEGIN { printf "%s %s %.2f %.2f %.2f\n", n, b, t1, t2, (r2 - r1) / (t2 - t1) / 1e6 }'
}

# Whether MEASURES asks for measure NAME.
wanted() { [[ " $measures " == *" $1 "* ]]; }

one_round() {
  local bin=$1
  wanted 50 && measure 50 "$bin" $((20 * 5000 * 50)) $((200 * 5000 * 50)) -- exp1a --setting NDM --generations 20 \
    -- exp1a --setting NDM --generations 200
  wanted clonal && measure clonal "$bin" $((50 * 50 * 500)) $((50 * 50 * 8500)) -- exp1a --setting NDM --evaluation clonal \
    --generations 1 --ticks 500 -- exp1a --setting NDM --evaluation clonal --generations 1 --ticks 8500
  wanted 500 && measure 500 "$bin" $((500 * 1000)) $((500 * 41000)) -- "$n500" --setting NDM --generations 1 --ticks 1000 \
    -- "$n500" --setting NDM --generations 1 --ticks 41000
  wanted 5000 && measure 5000 "$bin" $((5000 * 200)) $((5000 * 4200)) -- "$n5000" --setting NDM --generations 1 --ticks 200 \
    -- "$n5000" --setting NDM --generations 1 --ticks 4200
  true
}

echo "measure binary short_cpu_s long_cpu_s marginal_M_robot_ticks_per_s"
# Old first in odd rounds, new first in even ones: on this machine the
# second of two back-to-back runs of one binary measured 0.955x the first
# (7 runs), so a fixed order would favour one side.
for r in $(seq "$runs"); do
  if [ $((r % 2)) -eq 1 ]; then first=$old second=$new; else first=$new second=$old; fi
  one_round "$first" | tee -a "$work/lines"
  one_round "$second" | tee -a "$work/lines"
done

median() { sort -g | awk '{ a[NR] = $1 } END { print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2 }'; }
echo "medians over $runs runs, M robot-ticks/s: measure old new new/old"
for m in $measures; do
  o=$(awk -v m="$m" -v b="$old" '$1 == m && $2 == b { print $5 }' "$work/lines" | median)
  n=$(awk -v m="$m" -v b="$new" '$1 == m && $2 == b { print $5 }' "$work/lines" | median)
  awk -v m="$m" -v o="$o" -v n="$n" 'BEGIN { printf "%s %.2f %.2f %.3f\n", m, o, n, n / o }'
done
