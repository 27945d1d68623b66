#!/usr/bin/env bash
# exp2b (the moving light): the share of the swarm within 0.2 m of the light
# at the end and averaged over the evaluation (`kilobots evaluate`'s
# phototaxis_over_time: every 100th tick and the end), for the best setup's
# final populations (CMA-ES, clonal, NDM, 3 trials x 100 generations: the
# run of run_evolved.sh), the same LUTs with the light sensor blinded (BDM),
# the blind control evolved at the same budget, the hand-made static-light
# LUT and five random LUTs; 5 placements each. The two runs' data go to
# docs/evolvability/runs/evolved/ (study.sh); a stopped run goes on where it
# stopped.
#
#   bash docs/evolvability/run_exp2b_over_time.sh      # about 15 min on 2 cores
. "$(dirname "$0")/study.sh"
short=(--trials 3 --seed 1 --evaluation clonal --generations 100 --optimizer cmaes)
evolve evolved/exp2b exp2b --setting NDM "${short[@]}"
for t in 00 01 02; do
  p=$runs/evolved/exp2b/populations/NDM_trial$t.json.zst
  echo "trial $t, swarm:      $("$k" evaluate exp2b --setting NDM --lut "$p" --evaluations 5 | tail -1)"
  echo "trial $t, best clone: $("$k" evaluate exp2b --setting NDM --lut "$p" --best --evaluations 5 | tail -1)"
  echo "trial $t, blinded:    $("$k" evaluate exp2b --setting BDM --lut "$p" --evaluations 5 | tail -1)"
done
# The blind control evolved at the same budget (BDM), evaluated blind.
evolve evolved/exp2b-blind exp2b --setting BDM "${short[@]}"
for t in 00 01 02; do
  echo "trial $t, evolved blind: $("$k" evaluate exp2b --setting BDM \
    --lut "$runs/evolved/exp2b-blind/populations/BDM_trial$t.json.zst" --evaluations 5 | tail -1)"
done
echo "hand-made: $("$k" evaluate exp2b --setting NDM --lut examples/luts/hand_made_phototaxis.yaml --evaluations 5 | tail -1)"
for s in 1 2 3 4 5; do
  genes=$(python3 -c "import random; random.seed($s); print(', '.join('%.4f' % random.random() for _ in range(20)))")
  f=$(mktemp --suffix=.yaml)
  echo "genes: [$genes]" > "$f"
  echo "random LUT $s: $("$k" evaluate exp2b --setting NDM --lut "$f" --evaluations 5 | tail -1)"
  rm -f "$f"
done
