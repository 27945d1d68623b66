#!/usr/bin/env bash
# Optimisers on the same budget: exp1a,
# setting NDM, clonal evaluation (50 evaluations a generation, so every
# generation costs 1.25e7 robot-ticks whatever breeds it), 100 generations
# (1.25e9 robot-ticks a trial), 3 trials (seed 1), for the paper's GA, CMA-ES
# and the (mu/mu, lambda)-ES, and the blind control BDM under each.
# Runs go to results/optimisers/<variant>, their data to
# docs/evolvability/runs/optimisers/ (study.sh); then `kilobots compare` draws
# docs/evolvability/optimisers-exp1a/ (figure and compare.md). A stopped
# run goes on where it stopped.
#
#   bash docs/evolvability/run_optimisers.sh       # about 30 min on 2 cores
. "$(dirname "$0")/study.sh"
common=(exp1a --trials 3 --seed 1 --evaluation clonal --generations 100)
for opt in ga cmaes es; do
  evolve optimisers/$opt "${common[@]}" --setting NDM --optimizer $opt
  evolve optimisers/$opt-blind "${common[@]}" --setting BDM --optimizer $opt
done
o=$runs/optimisers
"$k" compare --out docs/evolvability/optimisers-exp1a \
  "GA (NDM)=$o/ga" "CMA-ES (NDM)=$o/cmaes" "ES (NDM)=$o/es" \
  "GA blind (BDM)=$o/ga-blind" "CMA-ES blind (BDM)=$o/cmaes-blind" "ES blind (BDM)=$o/es-blind"
