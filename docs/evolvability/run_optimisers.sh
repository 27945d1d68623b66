#!/usr/bin/env bash
# Optimisers on the same budget (issue "Evolve what the paper claims"): exp1a,
# setting NDM, clonal evaluation (50 evaluations a generation, so every
# generation costs 1.25e7 robot-ticks whatever breeds it), 100 generations
# (1.25e9 robot-ticks a trial), 3 trials (seed 1), for the paper's GA, CMA-ES
# and the (mu/mu, lambda)-ES, and the blind control BDM under each.
# Runs go to results/optimisers/<variant>; then `kilobots compare` draws
# docs/evolvability/optimisers-exp1a/ (figure and compare.md).
#
#   bash docs/evolvability/run_optimisers.sh       # about 30 min on 2 cores
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --quiet
k=target/release/kilobots
out=results/optimisers
mkdir -p "$out"
common=(exp1a --trials 3 --seed 1 --jobs 2 -q --evaluation clonal --generations 100 --record none)
for opt in ga cmaes es; do
  "$k" evolve "${common[@]}" --setting NDM --optimizer $opt --out "$out/$opt"
  "$k" evolve "${common[@]}" --setting BDM --optimizer $opt --out "$out/$opt-blind"
done
"$k" compare --out docs/evolvability/optimisers-exp1a \
  "GA (NDM)=$out/ga" "CMA-ES (NDM)=$out/cmaes" "ES (NDM)=$out/es" \
  "GA blind (BDM)=$out/ga-blind" "CMA-ES blind (BDM)=$out/cmaes-blind" "ES blind (BDM)=$out/es-blind"
