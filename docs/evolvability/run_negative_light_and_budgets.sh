#!/usr/bin/env bash
# Follow-ups of the best setup (CMA-ES with clonal evaluation):
# - exp1b with negP's linear light term (`--negative-light linear`, beyond
#   the paper): 5 trials x 100 generations (the first 100 generations of the
#   preset exp1b-evolved, which runs 160: run_full_budget_and_scoring.sh) and
#   its blind control; the GA's operators on the same clonal evaluations,
#   3 trials, and their blind control;
# - exp2a at three times the budget (300 generations, 3.75e9 robot-ticks a
#   trial) with its blind control and as K = 2 placements for 150
#   generations, and exp2b at twice (200 generations);
# - the GA's operators and the ES on exp2a and exp2b (clonal, 3 trials x
#   100 generations), beside run_evolved.sh's CMA-ES rows.
# Runs go to results/longer/<name>, their data to
# docs/evolvability/runs/longer/ (study.sh); `kilobots compare` draws
# docs/evolvability/{negative-light-exp1b,longer-exp2a,longer-exp2b,optimisers-exp2a,
# optimisers-exp2b}/ (the last two need the data of run_evolved.sh and
# run_exp2b_over_time.sh). A stopped run goes on where it stopped.
#
#   bash docs/evolvability/run_negative_light_and_budgets.sh   # about 115 min on 2 cores
. "$(dirname "$0")/study.sh"
l=$runs/longer
c=(--seed 1 --evaluation clonal)
evolve longer/exp1b-linear-cmaes-5 exp1b --setting NDM --trials 5 "${c[@]}" --generations 100 --optimizer cmaes \
  --negative-light linear
evolve longer/exp1b-blind-cmaes-5 exp1b --setting BDM --trials 5 "${c[@]}" --generations 100 --optimizer cmaes
evolve longer/exp1b-linear-ga exp1b --setting NDM --trials 3 "${c[@]}" --generations 100 --optimizer ga \
  --negative-light linear
evolve longer/exp1b-blind-ga exp1b --setting BDM --trials 3 "${c[@]}" --generations 100 --optimizer ga
"$k" compare --out docs/evolvability/negative-light-exp1b \
  "CMA-ES clonal, linear term (NDM)=$l/exp1b-linear-cmaes-5" "CMA-ES clonal blind (BDM)=$l/exp1b-blind-cmaes-5" \
  "GA clonal, linear term (NDM)=$l/exp1b-linear-ga" "GA clonal blind (BDM)=$l/exp1b-blind-ga"
# The light moved off centre, to (0.3, 0.3): each trial's best individual
# cloned, 5 placements, the linear term's LUTs against the blind control's.
off=docs/evolvability/negative-light-exp1b/exp1b-offcentre.yaml
for t in 00 01 02 03 04; do
  echo "trial $t, linear: $("$k" evaluate "$off" --setting NDM --best --evaluations 5 \
    --lut "$l/exp1b-linear-cmaes-5/populations/NDM_trial$t.json.zst" | tail -1)"
  echo "trial $t, blind:  $("$k" evaluate "$off" --setting BDM --best --evaluations 5 \
    --lut "$l/exp1b-blind-cmaes-5/populations/BDM_trial$t.json.zst" | tail -1)"
done
evolve longer/exp2a-300 exp2a --setting NDM --trials 3 "${c[@]}" --generations 300 --optimizer cmaes
evolve longer/exp2a-blind-300 exp2a --setting BDM --trials 3 "${c[@]}" --generations 300 --optimizer cmaes
evolve longer/exp2a-k2-150 exp2a --setting NDM --trials 3 "${c[@]}" --evaluations-per-generation 2 --generations 150 \
  --optimizer cmaes
"$k" compare --out docs/evolvability/longer-exp2a \
  "CMA-ES clonal (NDM)=$l/exp2a-300" "CMA-ES clonal blind (BDM)=$l/exp2a-blind-300" \
  "CMA-ES clonal, K = 2 (NDM)=$l/exp2a-k2-150"
evolve longer/exp2b-200 exp2b --setting NDM --trials 3 "${c[@]}" --generations 200 --optimizer cmaes
"$k" compare --out docs/evolvability/longer-exp2b "CMA-ES clonal (NDM)=$l/exp2b-200"
for t in 00 01 02; do
  echo "exp2b trial $t, swarm: $("$k" evaluate exp2b --setting NDM --evaluations 5 \
    --lut "$l/exp2b-200/populations/NDM_trial$t.json.zst" | tail -1)"
done
for exp in exp2a exp2b; do
  for opt in ga es; do
    evolve longer/$exp-$opt $exp --setting NDM --trials 3 "${c[@]}" --generations 100 --optimizer $opt
  done
done
"$k" compare --out docs/evolvability/optimisers-exp2a "GA clonal (NDM)=$l/exp2a-ga" "ES clonal (NDM)=$l/exp2a-es" \
  "CMA-ES clonal (NDM)=$runs/evolved/exp2a" "CMA-ES clonal blind (BDM)=$runs/evolved/exp2a-blind"
"$k" compare --out docs/evolvability/optimisers-exp2b "GA clonal (NDM)=$l/exp2b-ga" "ES clonal (NDM)=$l/exp2b-es" \
  "CMA-ES clonal, 200 generations (NDM)=$l/exp2b-200" "CMA-ES clonal blind (BDM)=$runs/evolved/exp2b-blind"
for opt in ga es; do
  for t in 00 01 02; do
    echo "exp2b $opt trial $t, swarm: $("$k" evaluate exp2b --setting NDM --evaluations 5 \
      --lut "$l/exp2b-$opt/populations/NDM_trial$t.json.zst" | tail -1)"
  done
done
