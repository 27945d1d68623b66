#!/usr/bin/env bash
# kilobots against Kilombo, side by side on one core: the same world (50
# robots per m^2 in a walled square, one light at the centre, a 100 mm
# radio with 1 mm of distance noise, a message per robot per 0.1 s tick,
# the paper's LUT controller of setting NDM, random LUTs) in Kilombo's
# headless simulator (vendor/kilombo, built here with the kilolib program
# benches/kilombo/lut_bench.c) and in `kilobots evolve --generations 1`
# (one evaluation, kinematic physics, --jobs 1, --record none).
#
# Marginal, as benches/core.sh: each side runs a short and a long
# simulation and the rate is the extra robot-ticks over the extra CPU
# seconds (user + sys), so start-up, placement and output cancel. Which
# side goes first swaps every round. Prints one line per run, then per
# size the medians and the ratio kilobots / Kilombo.
#
#   benches/kilombo.sh [BIN_DIR] [RUNS]       (BENCHMARKS.md, "Against Kilombo")
#   SIZES="50 500" benches/kilombo.sh ...     (only those swarm sizes)
#
# BIN_DIR: the folder of the kilobots binary (default target/release).
# Needs a C compiler (cc) and Jansson's headers (Debian: libjansson-dev).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-$here/target/release}
runs=${2:-5}
sizes=${SIZES:-50 500 5000}
for n in $sizes; do
  case $n in 50 | 500 | 5000) ;; *) echo "SIZES: unknown size '$n' (50, 500, 5000)" >&2; exit 2 ;; esac
done
[ -x "$bin/kilobots" ] || { echo "no kilobots binary in $bin (cargo build --release)" >&2; exit 2; }
command -v cc >/dev/null || { echo "benches/kilombo.sh needs a C compiler (cc)" >&2; exit 2; }
echo '#include <jansson.h>' | cc -E - >/dev/null 2>&1 \
  || { echo "benches/kilombo.sh needs Jansson's headers (Debian: apt-get install libjansson-dev)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# Kilombo's headless library and the bench program, as its CMake build
# does it (-fcommon: Kilombo defines some globals in more than one file).
src=$here/vendor/kilombo/src
mkdir -p "$work/include/kilombo"
cp "$src"/{kilolib.h,message.h,message_crc.h,params.h,skilobot.h} "$work/include/kilombo/"
cp "$src/kilombo.h" "$work/include/"
cc -O2 -std=gnu99 -fcommon -DSKILO_HEADLESS -w -I"$src" -I"$work/include" -o "$work/lut_bench" \
  "$here/benches/kilombo/lut_bench.c" "$src"/{skilobot.c,kbapi.c,params.c,stateio.c,runsim.c,neighbors.c,distribution.c} \
  -ljansson -lm

# Arena side in m for N robots at 50 per m^2.
side_m() { awk -v n="$1" 'BEGIN { printf "%.4f", sqrt(n / 50) }'; }

# The exp1a preset for N robots: path
preset() {
  local n=$1 side
  side=$(side_m "$n")
  sed -e "s/^\(    count:\) *[0-9]*/\1 $n/" -e "s/^\(    size_m:\) *[0-9.]*/\1 $side/" \
    "$here/presets/exp1a.yaml" >"$work/n$n.yaml"
  grep -q "count: $n" "$work/n$n.yaml" || { echo "could not size presets/exp1a.yaml to $n robots" >&2; exit 1; }
  echo "$work/n$n.yaml"
}

# CPU seconds of the last timed command.
cpu_of() { awk '{ print $1 + $2 }' "$work/t"; }

# CPU seconds of kilobots: N TICKS
kilobots_cpu() {
  /usr/bin/time -o "$work/t" -f "%U %S" "$bin/kilobots" evolve "$(preset "$1")" --setting NDM --trials 1 \
    --generations 1 --ticks "$2" --jobs 1 --record none -q --force --out "$work/out" >/dev/null 2>"$work/err" \
    || { cat "$work/err" >&2; exit 1; }
  cpu_of
}

# CPU seconds of Kilombo: N TICKS (its steps are the model's 0.1 s ticks)
kilombo_cpu() {
  local mm
  mm=$(awk -v n="$1" 'BEGIN { printf "%d", 1000 * sqrt(n / 50) }')
  cat >"$work/kilombo.json" <<EOF
{"botName": "lut", "randSeed": 1, "nBots": $1, "timeStep": 0.1, "simulationTime": $(($2 / 10)),
 "commsRadius": 100, "distanceNoise": 1.0, "displayWidth": $mm, "displayHeight": $mm,
 "distributePercent": 1.0, "formation": "random", "GUI": 0, "storeHistory": 0,
 "stateFileSteps": 0, "stepsPerFrame": 1, "useGrid": 1, "speed": 10, "turnRate": 13}
EOF
  (cd "$work" && /usr/bin/time -o "$work/t" -f "%U %S" ./lut_bench -p kilombo.json >/dev/null 2>"$work/err") \
    || { cat "$work/err" >&2; exit 1; }
  cpu_of
}

# Ticks of the short and the long run of each size, chosen so that the
# long run of kilobots takes about a second.
short_ticks() { case $1 in 50) echo 1000 ;; 500) echo 1000 ;; 5000) echo 200 ;; esac; }
long_ticks() { case $1 in 50) echo 201000 ;; 500) echo 41000 ;; 5000) echo 4200 ;; esac; }

# One measure: SIDE N -> a line "N SIDE short_cpu long_cpu rate"
measure() {
  local side=$1 n=$2 t1 t2 c1 c2
  t1=$(short_ticks "$n")
  t2=$(long_ticks "$n")
  c1=$("${side}_cpu" "$n" "$t1")
  c2=$("${side}_cpu" "$n" "$t2")
  awk -v s="$side" -v n="$n" -v c1="$c1" -v c2="$c2" -v t1="$t1" -v t2="$t2" \
    'BEGIN { printf "%s %s %.2f %.2f %.2f\n", n, s, c1, c2, n * (t2 - t1) / (c2 - c1) / 1e6 }'
}

echo "robots side short_cpu_s long_cpu_s marginal_M_robot_ticks_per_s"
for r in $(seq "$runs"); do
  if [ $((r % 2)) -eq 1 ]; then first=kilobots second=kilombo; else first=kilombo second=kilobots; fi
  for n in $sizes; do
    measure "$first" "$n" | tee -a "$work/lines"
    measure "$second" "$n" | tee -a "$work/lines"
  done
done

median() { sort -g | awk '{ a[NR] = $1 } END { print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2 }'; }
echo "medians over $runs runs, M robot-ticks/s: robots kilobots kilombo kilobots/kilombo"
for n in $sizes; do
  a=$(awk -v n="$n" '$1 == n && $2 == "kilobots" { print $5 }' "$work/lines" | median)
  b=$(awk -v n="$n" '$1 == n && $2 == "kilombo" { print $5 }' "$work/lines" | median)
  awk -v n="$n" -v a="$a" -v b="$b" 'BEGIN { printf "%s %.2f %.2f %.2f\n", n, a, b, a / b }'
done
