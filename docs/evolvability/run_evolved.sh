#!/usr/bin/env bash
# The best setup of the optimiser study (CMA-ES with clonal evaluation) at
# the preset's budget and on the other experiments:
# - exp1a-evolved: the preset, 5 trials x 160 generations (2e9 robot-ticks a
#   trial), and its blind control BDM at the same budget;
# - exp1b, exp2a, exp2b: CMA-ES with clonal evaluation, NDM, 3 trials x 100
#   generations (as the optimiser study); exp1b and exp2a with their blind
#   control BDM.
# Runs go to results/evolved/<name>, their data to
# docs/evolvability/runs/evolved/ (study.sh); `kilobots compare` draws
# docs/evolvability/evolved-<experiment>/. A stopped run goes on where it
# stopped.
#
#   bash docs/evolvability/run_evolved.sh          # about 45 min on 2 cores
. "$(dirname "$0")/study.sh"
e=$runs/evolved
evolve evolved/exp1a exp1a-evolved
evolve evolved/exp1a-blind exp1a-evolved --setting BDM
"$k" compare --out docs/evolvability/evolved-exp1a \
  "CMA-ES clonal (NDM)=$e/exp1a" "CMA-ES clonal blind (BDM)=$e/exp1a-blind"
short=(--trials 3 --seed 1 --evaluation clonal --generations 100 --optimizer cmaes)
for exp in exp1b exp2a exp2b; do
  evolve evolved/$exp $exp --setting NDM "${short[@]}"
done
for exp in exp1b exp2a; do
  evolve evolved/$exp-blind $exp --setting BDM "${short[@]}"
  "$k" compare --out docs/evolvability/evolved-$exp \
    "CMA-ES clonal (NDM)=$e/$exp" "CMA-ES clonal blind (BDM)=$e/$exp-blind"
done
"$k" compare --out docs/evolvability/evolved-exp2b "CMA-ES clonal (NDM)=$e/exp2b"
