#!/usr/bin/env bash
# The sensitivity study of the paper's GA: one factor of the model changed at
# a time, each variant run with the paper's GA and budget (heterogeneous
# evaluation, 150 generations of 5000 ticks; exp2b 200 of 10000), 10 trials
# on master seed 11 (which chose nothing), the six paper settings beside
# their blind controls (B for O and N, BM for OM and NM, BDM for ODM and
# NDM: the same GA, budget and trial seeds, no light term).
#
# Each run's config.yaml and generations.csv (zstd) are written into
# docs/sensitivity/EXPERIMENT-VARIANT, then `kilobots sensitivity` tests
# every setting against its blind control and every variant against the
# model as specified (docs/sensitivity/EXPERIMENT.md). A stopped run goes on
# where it stopped (--resume); a finished one is kept.
#
#   bash docs/sensitivity/run_sensitivity.sh        # about 1 hour on 2 cores
set -euo pipefail
export LC_ALL=C # the variants in byte order, as the test that regenerates the tables lists them
cd "$(dirname "$0")/../.."
cargo build --release --quiet
k=${KILOBOTS:-target/release/kilobots}
out=results/sensitivity
docs=docs/sensitivity
settings=O,OM,ODM,N,NM,NDM,B,BM,BDM
mkdir -p "$out"

# variant name, then the flags that make it (MODEL.md names each value).
variants_exp1=(
  "specified|"
  "light-span|--light-height-m 0.01 --light-intensity 0.5"
  "alpha-1|--alpha 1"
  "reachable-bins|--index-bins reachable"
  "noise-off|--light-noise-probability 0 --distance-sigma-mm 0"
  "noise-doubled|--light-noise-probability 0.4 --distance-sigma-mm 2"
  "rapier2d|--physics rapier2d"
)
variants_exp2=(
  "specified|"
  "paper-rule|--distance-aggregate mean --light-noise-probability 1"
)

run_one() { # experiment, variant name, flags
  local exp=$1 name=$2 flags=$3 run=$out/$1-$2 dest=$docs/$1-$2
  if [ -f "$run/report.md" ]; then
    :
  elif [ -d "$run/checkpoints" ]; then
    "$k" evolve --resume "$run" --jobs 2 -q
  else
    # shellcheck disable=SC2086 # the flags are words
    "$k" evolve "$exp" --setting "$settings" --trials 10 --seed 11 $flags \
      --jobs 2 -q --record none --out "$run"
  fi
  mkdir -p "$dest"
  cp "$run/config.yaml" "$dest/"
  zstd -q -19 -f "$run/generations.csv" -o "$dest/generations.csv.zst"
}

for exp in exp1a exp1b; do
  for v in "${variants_exp1[@]}"; do run_one "$exp" "${v%%|*}" "${v#*|}"; done
done
for exp in exp2a exp2b; do
  for v in "${variants_exp2[@]}"; do run_one "$exp" "${v%%|*}" "${v#*|}"; done
done

for exp in exp1a exp1b exp2a exp2b; do
  args=("specified=$docs/$exp-specified") # the first run is the one the others are tested against
  for dir in "$docs/$exp"-*/; do
    dir=${dir%/}
    [ "$dir" = "$docs/$exp-specified" ] || args+=("${dir#"$docs/$exp"-}=$dir")
  done
  "$k" sensitivity --out "$docs/$exp.md" "${args[@]}"
done
