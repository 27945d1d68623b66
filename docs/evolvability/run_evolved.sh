#!/usr/bin/env bash
# The best setup of the optimiser study (CMA-ES with clonal evaluation) at
# the issue's budget and on the other experiments:
# - exp1a-evolved: the preset, 5 trials x 160 generations (2e9 robot-ticks a
#   trial), and its blind control BDM at the same budget;
# - exp1b, exp2a, exp2b: CMA-ES with clonal evaluation, NDM, 3 trials x 100
#   generations (as the optimiser study); exp1b and exp2a with their blind
#   control BDM.
# Runs go to results/evolved/<name>; `kilobots compare` draws
# docs/evolvability/evolved-<experiment>/.
#
#   bash docs/evolvability/run_evolved.sh          # about 45 min on 2 cores
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --quiet
k=target/release/kilobots
out=results/evolved
mkdir -p "$out"
"$k" evolve exp1a-evolved --jobs 2 -q --record none --out "$out/exp1a"
"$k" evolve exp1a-evolved --jobs 2 -q --record none --setting BDM --out "$out/exp1a-blind"
"$k" compare --out docs/evolvability/evolved-exp1a \
  "CMA-ES clonal (NDM)=$out/exp1a" "CMA-ES clonal blind (BDM)=$out/exp1a-blind"
short=(--trials 3 --seed 1 --jobs 2 -q --record none --evaluation clonal --generations 100 --optimizer cmaes)
for exp in exp1b exp2a exp2b; do
  "$k" evolve $exp --setting NDM "${short[@]}" --out "$out/$exp"
done
for exp in exp1b exp2a; do
  "$k" evolve $exp --setting BDM "${short[@]}" --out "$out/$exp-blind"
  "$k" compare --out docs/evolvability/evolved-$exp \
    "CMA-ES clonal (NDM)=$out/$exp" "CMA-ES clonal blind (BDM)=$out/$exp-blind"
done
"$k" compare --out docs/evolvability/evolved-exp2b "CMA-ES clonal (NDM)=$out/exp2b"
