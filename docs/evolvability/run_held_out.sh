#!/usr/bin/env bash
# The evolved setups on master seed 11, which chose no setup, 10 trials
# each, beside their blind controls (BDM) at the same budget and seeds:
# exp1a-evolved (CMA-ES, clonal evaluation, NDM, 160 generations) and
# exp1b-evolved (the same with negP's linear light term). Each run is
# written into the repository with its data (docs/evolvability/evolved-EXP-seed11
# and ...-seed11-blind: config.yaml, generations.csv, final populations,
# report and figures, from which `kilobots plot` regenerates them; the
# populations zstd-compressed), then
# `kilobots compare` tests them against each other in
# docs/evolvability/held-out-EXP. A stopped run goes on where it stopped
# (--resume).
#
#   bash docs/evolvability/run_held_out.sh [exp1a] [exp1b]   # about 21 min each on 2 cores
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --quiet
k=${KILOBOTS:-target/release/kilobots}
out=results/held-out
docs=docs/evolvability
mkdir -p "$out"
[ $# -gt 0 ] || set -- exp1a exp1b
for exp in "$@"; do
  case $exp in exp1a | exp1b) ;; *) echo "run_held_out.sh: '$exp' is neither exp1a nor exp1b" >&2; exit 2 ;; esac
  for setting in NDM BDM; do
    run=$out/$exp-$setting
    if [ -f "$run/report.md" ]; then
      :
    elif [ -d "$run/checkpoints" ]; then
      "$k" evolve --resume "$run" --jobs 2 -q
    else
      "$k" evolve "$exp-evolved" --setting "$setting" --trials 10 --seed 11 --jobs 2 -q --record none --out "$run"
    fi
    dest=$docs/evolved-$exp-seed11
    [ "$setting" = BDM ] && dest=$dest-blind
    rm -rf "$dest"
    mkdir -p "$dest"
    cp -r "$run"/{config.yaml,generations.csv,report.md,figures,populations} "$dest/"
    zstd -q -19 --rm "$dest"/populations/*.json # read as they are by plot, compare and evaluate
  done
  "$k" compare --out "$docs/held-out-$exp" \
    "CMA-ES clonal (NDM)=$docs/evolved-$exp-seed11" "blind control (BDM)=$docs/evolved-$exp-seed11-blind"
done
