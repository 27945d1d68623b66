#!/usr/bin/env bash
# The reality gap (docs/reality-gap/README.md): four positive-phototaxis
# LUTs, each in kilobots under the differential drive and under Kilobot
# motion (MODEL.md §10), and exported by `kilobots export kilolib` and run
# in Kilombo's headless simulator (vendor/kilombo) in the experiment's
# world; the share of the 50 robots within 0.2 m of the light at the end
# of each of PLACEMENTS evaluations of 5000 ticks.
#
#   docs/reality-gap/run.sh [BIN_DIR] [PLACEMENTS]    (default target/release, 20)
#   LEG_ANGLE=90 docs/reality-gap/run.sh ...          (Kilombo turning about a point
#       at the side of the body, as kilobots does, not a rear leg at 125.5 degrees)
#
# Writes docs/reality-gap/shares.csv (one row per LUT, simulator, motion
# model and placement) and prints the table of README.md: the mean share
# and its 95% t-interval. Needs a C compiler and Jansson's headers
# (Debian: libjansson-dev) for Kilombo.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
bin=${1:-$here/target/release}
placements=${2:-20}
[ -x "$bin/kilobots" ] || { echo "no kilobots binary in $bin (cargo build --release)" >&2; exit 2; }
echo '#include <jansson.h>' | cc -E - >/dev/null 2>&1 \
  || { echo "docs/reality-gap/run.sh needs a C compiler and Jansson's headers (Debian: apt-get install libjansson-dev)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
out=$here/docs/reality-gap/shares.csv
leg_angle=${LEG_ANGLE:-}
[ -z "$leg_angle" ] || out=$here/docs/reality-gap/shares-leg-$leg_angle.csv

# label, LUT file, extra flags of `kilobots evaluate` and `export kilolib`
luts=(
  "hand-made (arcs)|examples/luts/hand_made_phototaxis.yaml|"
  "exp1a-evolved (differential)|docs/evolvability/evolved-exp1a-seed11/populations/NDM_trial00.json|--best"
  "hand-made for Kilobot motion|examples/luts/hand_made_kilobot_phototaxis.yaml|"
  "exp1a-kilobot (Kilobot motion)|examples/luts/exp1a_kilobot_evolved.yaml|"
)

# Kilombo's headless library, as benches/kilombo.sh builds it; with
# LEG_ANGLE, a copy whose robots pivot about a leg at that angle from the
# heading (Kilombo's own: 125.5 degrees, a rear leg).
src=$here/vendor/kilombo/src
if [ -n "$leg_angle" ]; then
  cp -r "$src" "$work/src"
  src=$work/src
  sed -i "s|bot->leg_angle = 125.5 \* M_PI/180;|bot->leg_angle = $leg_angle * M_PI/180;|" "$src/skilobot.c"
  grep -q "leg_angle = $leg_angle \*" "$src/skilobot.c" || { echo "could not set Kilombo's leg angle" >&2; exit 1; }
fi
mkdir -p "$work/include/kilombo"
cp "$src"/{kilolib.h,message.h,message_crc.h,params.h,skilobot.h} "$work/include/kilombo/"
cp "$src/kilombo.h" "$work/include/"

echo "lut,simulator,motion,placement,share" >"$out"
for entry in "${luts[@]}"; do
  IFS='|' read -r label lut flags <<<"$entry"
  # kilobots: the share column of `evaluate`, one line per placement.
  for motion in differential kilobot; do
    # shellcheck disable=SC2086
    "$bin/kilobots" evaluate exp1a-kilobot --motion "$motion" --lut "$here/$lut" $flags \
      --evaluations "$placements" --seed 1 | awk -v l="$label" -v m="$motion" \
      'NR > 1 && $1 ~ /^[0-9]+$/ { print "\"" l "\",kilobots," m "," $1 "," $4 }' >>"$out"
  done
  # Kilombo: the exported program in the experiment's world.
  rm -rf "$work/program"
  # shellcheck disable=SC2086
  "$bin/kilobots" export kilolib exp1a-kilobot --lut "$here/$lut" $flags --out "$work/program" >/dev/null 2>&1
  cc -O2 -std=gnu99 -fcommon -DSKILO_HEADLESS -DKILOMBO -w -I"$src" -I"$work/include" -I"$work/program" \
    -o "$work/robots" "$work/program/main.c" "$src"/{skilobot.c,kbapi.c,params.c,stateio.c,runsim.c,neighbors.c,distribution.c} \
    -ljansson -lm
  for seed in $(seq 1 "$placements"); do
    cat >"$work/kilombo.json" <<JSON
{"botName": "robots", "randSeed": $seed, "nBots": 50, "timeStep": 0.1, "simulationTime": 500,
 "commsRadius": 100, "distanceNoise": 1.0, "displayWidth": 966, "displayHeight": 966,
 "distributePercent": 1.0, "formation": "random", "GUI": 0, "storeHistory": 0,
 "stateFileSteps": 0, "useGrid": 1, "speed": 10, "turnRate": 45}
JSON
    (cd "$work" && ./robots -p kilombo.json >/dev/null 2>&1)
    python3 - "$work/endstate.json" "$label" "$((seed - 1))" >>"$out" <<'PY'
import json, math, sys
bots = json.load(open(sys.argv[1]))["bot_states"]
near = sum(1 for b in bots if math.hypot(b["x_position"], b["y_position"]) <= 200.0)
print(f'"{sys.argv[2]}",Kilombo,kilobot,{sys.argv[3]},{near / len(bots)}')
PY
  done
done

# The table: mean and 95% t-interval per LUT and column.
python3 - "$out" <<'PY'
import csv, math, sys
from collections import defaultdict
T975 = {19: 2.093, 9: 2.262, 29: 2.045}
rows = defaultdict(list)
order = []
for r in csv.DictReader(open(sys.argv[1])):
    if r["lut"] not in order:
        order.append(r["lut"])
    rows[(r["lut"], r["simulator"], r["motion"])].append(float(r["share"]))
def cell(v):
    n = len(v)
    m = sum(v) / n
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (n - 1))
    h = T975.get(n - 1, 1.96) * sd / math.sqrt(n)
    return f"{m:.3f} [{max(m - h, 0):.3f}, {min(m + h, 1):.3f}]"
print("| LUT | kilobots, differential drive | kilobots, Kilobot motion | Kilombo (Kilobot motion) |")
print("|---|---|---|---|")
for lut in order:
    print(f"| {lut} | {cell(rows[(lut, 'kilobots', 'differential')])} | {cell(rows[(lut, 'kilobots', 'kilobot')])} | {cell(rows[(lut, 'Kilombo', 'kilobot')])} |")
PY
