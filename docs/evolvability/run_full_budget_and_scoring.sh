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
# Runs go to results/full/<name>; `kilobots compare` draws
# docs/evolvability/{evolved-exp1b-linear,es-blind-exp1b,scored-exp2a,scored-exp2b,exp2b-evolved,
# blind-controls-exp1a,blind-controls-exp1b}/.
#
#   bash docs/evolvability/run_full_budget_and_scoring.sh   # about 110 min on 2 cores
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --quiet
k=target/release/kilobots
out=results/full
mkdir -p "$out"
c=(--seed 1 --jobs 2 -q --record none --evaluation clonal --optimizer cmaes)
"$k" evolve exp1b-evolved --jobs 2 -q --record none --out "$out/exp1b-evolved-160"
"$k" evolve exp1b-evolved --jobs 2 -q --record none --setting BDM --out "$out/exp1b-blind-160"
"$k" compare --out docs/evolvability/evolved-exp1b-linear \
  "CMA-ES clonal, linear term (NDM)=$out/exp1b-evolved-160" "CMA-ES clonal blind (BDM)=$out/exp1b-blind-160"
"$k" evolve exp1b --setting BDM --trials 3 --seed 1 --jobs 2 -q --record none --evaluation clonal \
  --generations 100 --optimizer es --out "$out/exp1b-es-blind"
"$k" compare --out docs/evolvability/es-blind-exp1b "ES clonal blind (BDM)=$out/exp1b-es-blind"
"$k" evolve exp2a --setting NDM --trials 3 "${c[@]}" --generations 100 --scored-share 0.6 --out "$out/exp2a-late"
"$k" evolve exp2a --setting BDM --trials 3 "${c[@]}" --generations 100 --scored-share 0.6 --out "$out/exp2a-late-blind"
"$k" compare --out docs/evolvability/scored-exp2a \
  "CMA-ES clonal, every tick scored (NDM)=results/evolved/exp2a" \
  "CMA-ES clonal, last 60% scored (NDM)=$out/exp2a-late" "CMA-ES clonal, last 60% scored, blind (BDM)=$out/exp2a-late-blind"
for share in 50 20 10; do
  "$k" evolve exp2b --setting NDM --trials 3 "${c[@]}" --generations 100 --scored-share "0.$share" \
    --out "$out/exp2b-late$share"
done
"$k" evolve exp2b --setting BDM --trials 3 "${c[@]}" --generations 100 --scored-share 0.2 --out "$out/exp2b-late20-blind"
"$k" evolve exp2b-evolved --jobs 2 -q --record none --out "$out/exp2b-evolved"
"$k" evolve exp2b-evolved --jobs 2 -q --record none --setting BDM --out "$out/exp2b-evolved-blind"
"$k" compare --out docs/evolvability/scored-exp2b \
  "CMA-ES clonal, every tick scored (NDM)=results/longer/exp2b-200" \
  "last 50% scored (NDM)=$out/exp2b-late50" "last 20% scored (NDM)=$out/exp2b-late20" \
  "last 10% scored (NDM)=$out/exp2b-late10" "last 20% scored, blind (BDM)=$out/exp2b-late20-blind"
"$k" compare --out docs/evolvability/exp2b-evolved \
  "exp2b-evolved (NDM)=$out/exp2b-evolved" "exp2b-evolved blind (BDM)=$out/exp2b-evolved-blind"
cp "$out/exp2b-evolved/figures/snapshots_NDM.png" docs/evolvability/exp2b-evolved/
# End and over the evaluation, 5 placements a trial: the final populations as swarms.
for run in exp2b-late20 exp2b-evolved exp2b-evolved-blind; do
  for t in 00 01 02; do
    set_name=NDM; [[ $run == *blind ]] && set_name=BDM
    echo "$run trial $t: $("$k" evaluate exp2b --setting $set_name --evaluations 5 \
      --lut "$out/$run/populations/${set_name}_trial$t.json" | tail -1)"
  done
done
# The blind controls of run_study.sh's setups that it did not run, each at
# its setup's budget (5 trials, as run_study.sh).
common=(--trials 5 --seed 1 --jobs 2 -q --record none)
for exp in exp1a exp1b; do
  "$k" evolve $exp --setting BDM "${common[@]}" --evaluations-per-generation 3 --out "$out/$exp-k3-blind"
  "$k" evolve $exp --setting BDM "${common[@]}" --evaluation clonal --generations 60 --out "$out/$exp-clonal-blind"
done
"$k" evolve exp1a --setting BDM "${common[@]}" --evaluations-per-generation 5 --out "$out/exp1a-k5-blind"
"$k" compare --out docs/evolvability/blind-controls-exp1a "K=3 blind (BDM)=$out/exp1a-k3-blind" \
  "K=5 blind (BDM)=$out/exp1a-k5-blind" "clonal blind, 60 generations (BDM)=$out/exp1a-clonal-blind"
"$k" compare --out docs/evolvability/blind-controls-exp1b "K=3 blind (BDM)=$out/exp1b-k3-blind" \
  "clonal blind, 60 generations (BDM)=$out/exp1b-clonal-blind"
