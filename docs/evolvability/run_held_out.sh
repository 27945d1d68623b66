#!/usr/bin/env bash
# exp1a-evolved (CMA-ES, clonal evaluation, NDM, 160 generations) and its
# blind control (BDM) on master seed 11, which chose no setup, 10 trials
# each. Each run is written into the repository with its data
# (docs/evolvability/evolved-exp1a-seed11 and ...-seed11-blind: config.yaml,
# generations.csv, final populations, report and figures, from which
# `kilobots plot` regenerates them), then `kilobots compare` tests them
# against each other in docs/evolvability/held-out-exp1a. A stopped run
# goes on where it stopped (--resume).
#
#   bash docs/evolvability/run_held_out.sh          # about 21 min on 2 cores
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --quiet
k=target/release/kilobots
out=results/held-out
docs=docs/evolvability
mkdir -p "$out"
for setting in NDM BDM; do
  run=$out/exp1a-$setting
  if [ -d "$run/checkpoints" ]; then
    "$k" evolve --resume "$run" --jobs 2 -q
  else
    "$k" evolve exp1a-evolved --setting "$setting" --trials 10 --seed 11 --jobs 2 -q --record none --out "$run"
  fi
  dest=$docs/evolved-exp1a-seed11
  [ "$setting" = BDM ] && dest=$dest-blind
  rm -rf "$dest"
  mkdir -p "$dest"
  cp -r "$run"/{config.yaml,generations.csv,report.md,figures,populations} "$dest/"
done
"$k" compare --out "$docs/held-out-exp1a" \
  "CMA-ES clonal (NDM)=$docs/evolved-exp1a-seed11" "blind control (BDM)=$docs/evolved-exp1a-seed11-blind"
