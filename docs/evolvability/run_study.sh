#!/usr/bin/env bash
# The evolvability study: for exp1a and exp1b,
# setting NDM, 5 trials each, the paper's GA against K = 3 and K = 5
# evaluations per generation, clonal evaluation, and the blind control BDM.
# Runs go to results/study/<experiment>-<variant>, their data to
# docs/evolvability/runs/study/ (study.sh); then `kilobots compare` draws
# docs/evolvability/<experiment>/ (figures and compare.md). A stopped run
# goes on where it stopped.
#
#   bash docs/evolvability/run_study.sh            # about 10 min on 2 cores
. "$(dirname "$0")/study.sh"
for exp in exp1a exp1b; do
  common=(--trials 5 --seed 1)
  evolve study/$exp-paper $exp --setting NDM "${common[@]}"
  evolve study/$exp-k3 $exp --setting NDM "${common[@]}" --evaluations-per-generation 3
  evolve study/$exp-k5 $exp --setting NDM "${common[@]}" --evaluations-per-generation 5
  evolve study/$exp-clonal $exp --setting NDM "${common[@]}" --evaluation clonal --generations 60
  evolve study/$exp-blind $exp --setting BDM "${common[@]}"
  "$k" compare --out docs/evolvability/$exp \
    "paper GA (NDM)=$runs/study/$exp-paper" "K=3 (NDM)=$runs/study/$exp-k3" "K=5 (NDM)=$runs/study/$exp-k5" \
    "clonal (NDM)=$runs/study/$exp-clonal" "blind (BDM)=$runs/study/$exp-blind"
done
# exp1b's blind control at K = 5's budget (the K=5 NDM run above
# gives the same generations.csv again).
evolve study/exp1b-k5-blind exp1b --setting BDM "${common[@]}" --evaluations-per-generation 5
"$k" compare --out docs/evolvability/exp1b-k5-blind \
  "K=5 (NDM)=$runs/study/exp1b-k5" "K=5 blind (BDM)=$runs/study/exp1b-k5-blind"
