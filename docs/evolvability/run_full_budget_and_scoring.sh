#!/usr/bin/env bash
# The best setups at the full budget, and the fitness scored late in the
# evaluation (`--scored-share`, beyond the paper):
# - exp1b-evolved, the preset (CMA-ES, clonal, negP's linear light term, 5
#   trials x 160 generations = 2e9 robot-ticks a trial), and its blind
#   control at the same budget;
# - the ES's blind control on exp1b (clonal, 3 x 100), the row the
#   optimiser table lacked;
# - exp2a with only the ticks after the light went off scored (share 0.6),
#   and its blind control (CMA-ES, clonal, 3 x 100);
# - exp2b with the last 50%, 20% and 10% of the ticks scored (CMA-ES,
#   clonal, 3 x 100) and the 20% one's blind control; then exp2b-evolved,
#   the preset (share 0.2, 3 x 300 = 7.5e9 robot-ticks a trial), and its
#   blind control at the same budget.
# - the blind controls of run_study.sh's K = 3, K = 5 and clonal setups.
# Runs go to results/full/<name>, their data to docs/evolvability/runs/full/
# (study.sh); `kilobots compare` draws
# docs/evolvability/{evolved-exp1b-linear,es-blind-exp1b,scored-exp2a,scored-exp2b,exp2b-evolved,
# blind-controls-exp1a,blind-controls-exp1b}/ (scored-exp2a and scored-exp2b
# need the data of run_evolved.sh and run_negative_light_and_budgets.sh).
# A stopped run goes on where it stopped.
#
#   bash docs/evolvability/run_full_budget_and_scoring.sh   # about 110 min on 2 cores
. "$(dirname "$0")/study.sh"
f=$runs/full
c=(--seed 1 --evaluation clonal --optimizer cmaes)
evolve full/exp1b-evolved-160 exp1b-evolved
evolve full/exp1b-blind-160 exp1b-evolved --setting BDM
"$k" compare --out docs/evolvability/evolved-exp1b-linear \
  "CMA-ES clonal, linear term (NDM)=$f/exp1b-evolved-160" "CMA-ES clonal blind (BDM)=$f/exp1b-blind-160"
evolve full/exp1b-es-blind exp1b --setting BDM --trials 3 --seed 1 --evaluation clonal --generations 100 --optimizer es
"$k" compare --out docs/evolvability/es-blind-exp1b "ES clonal blind (BDM)=$f/exp1b-es-blind"
evolve full/exp2a-late exp2a --setting NDM --trials 3 "${c[@]}" --generations 100 --scored-share 0.6
evolve full/exp2a-late-blind exp2a --setting BDM --trials 3 "${c[@]}" --generations 100 --scored-share 0.6
"$k" compare --out docs/evolvability/scored-exp2a \
  "CMA-ES clonal, every tick scored (NDM)=$runs/evolved/exp2a" \
  "CMA-ES clonal, last 60% scored (NDM)=$f/exp2a-late" "CMA-ES clonal, last 60% scored, blind (BDM)=$f/exp2a-late-blind"
for share in 50 20 10; do
  evolve full/exp2b-late$share exp2b --setting NDM --trials 3 "${c[@]}" --generations 100 --scored-share "0.$share"
done
evolve full/exp2b-late20-blind exp2b --setting BDM --trials 3 "${c[@]}" --generations 100 --scored-share 0.2
evolve full/exp2b-evolved exp2b-evolved
evolve full/exp2b-evolved-blind exp2b-evolved --setting BDM
"$k" compare --out docs/evolvability/scored-exp2b \
  "CMA-ES clonal, every tick scored (NDM)=$runs/longer/exp2b-200" \
  "last 50% scored (NDM)=$f/exp2b-late50" "last 20% scored (NDM)=$f/exp2b-late20" \
  "last 10% scored (NDM)=$f/exp2b-late10" "last 20% scored, blind (BDM)=$f/exp2b-late20-blind"
"$k" compare --out docs/evolvability/exp2b-evolved \
  "exp2b-evolved (NDM)=$f/exp2b-evolved" "exp2b-evolved blind (BDM)=$f/exp2b-evolved-blind"
[ ! -f results/full/exp2b-evolved/figures/snapshots_NDM.png ] ||
  cp results/full/exp2b-evolved/figures/snapshots_NDM.png docs/evolvability/exp2b-evolved/
# End and over the evaluation, 5 placements a trial: the final populations as swarms.
for run in exp2b-late20 exp2b-evolved exp2b-evolved-blind; do
  for t in 00 01 02; do
    set_name=NDM; [[ $run == *blind ]] && set_name=BDM
    echo "$run trial $t: $("$k" evaluate exp2b --setting $set_name --evaluations 5 \
      --lut "$f/$run/populations/${set_name}_trial$t.json.zst" | tail -1)"
  done
done
# The blind controls of run_study.sh's setups that it did not run, each at
# its setup's budget (5 trials, as run_study.sh).
common=(--trials 5 --seed 1)
for exp in exp1a exp1b; do
  evolve full/$exp-k3-blind $exp --setting BDM "${common[@]}" --evaluations-per-generation 3
  evolve full/$exp-clonal-blind $exp --setting BDM "${common[@]}" --evaluation clonal --generations 60
done
evolve full/exp1a-k5-blind exp1a --setting BDM "${common[@]}" --evaluations-per-generation 5
"$k" compare --out docs/evolvability/blind-controls-exp1a "K=3 blind (BDM)=$f/exp1a-k3-blind" \
  "K=5 blind (BDM)=$f/exp1a-k5-blind" "clonal blind, 60 generations (BDM)=$f/exp1a-clonal-blind"
"$k" compare --out docs/evolvability/blind-controls-exp1b "K=3 blind (BDM)=$f/exp1b-k3-blind" \
  "clonal blind, 60 generations (BDM)=$f/exp1b-clonal-blind"
