#!/usr/bin/env bash
# The evolvability study (issue "Beyond the paper"): for exp1a and exp1b,
# setting NDM, 5 trials each, the paper's GA against K = 3 and K = 5
# evaluations per generation, clonal evaluation, and the blind control BDM.
# Runs go to results/study/<experiment>-<variant>; then `kilobots compare`
# draws docs/evolvability/<experiment>/ (figures and compare.md).
#
#   bash docs/evolvability/run_study.sh            # about 10 min on 2 cores
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --quiet
k=target/release/kilobots
out=results/study
mkdir -p "$out"
for exp in exp1a exp1b; do
  common=(--trials 5 --seed 1 --jobs 2 -q)
  "$k" evolve $exp --setting NDM "${common[@]}" --out "$out/$exp-paper"
  "$k" evolve $exp --setting NDM "${common[@]}" --evaluations-per-generation 3 --out "$out/$exp-k3"
  "$k" evolve $exp --setting NDM "${common[@]}" --evaluations-per-generation 5 --out "$out/$exp-k5"
  "$k" evolve $exp --setting NDM "${common[@]}" --evaluation clonal --generations 60 --out "$out/$exp-clonal"
  "$k" evolve $exp --setting BDM "${common[@]}" --out "$out/$exp-blind"
  "$k" compare --out docs/evolvability/$exp \
    "paper GA (NDM)=$out/$exp-paper" "K=3 (NDM)=$out/$exp-k3" "K=5 (NDM)=$out/$exp-k5" \
    "clonal (NDM)=$out/$exp-clonal" "blind (BDM)=$out/$exp-blind"
done
# exp1b's blind control at K = 5's budget (the K=5 NDM run above
# gives the same generations.csv again).
"$k" evolve exp1b --setting BDM "${common[@]}" --evaluations-per-generation 5 --out "$out/exp1b-k5-blind"
"$k" compare --out docs/evolvability/exp1b-k5-blind \
  "K=5 (NDM)=$out/exp1b-k5" "K=5 blind (BDM)=$out/exp1b-k5-blind"
