#!/usr/bin/env bash
# The evolved setups on master seed 11, which chose no setup, 10 trials
# each, beside their blind controls (BDM) at the same budget and seeds:
# exp1a-evolved (CMA-ES, clonal evaluation, NDM, 160 generations),
# exp1b-evolved (the same with negP's linear light term), exp2a-evolved
# (300 generations) and exp2b-evolved (300 generations, the last fifth of
# the evaluation scored); and `optimisers`: the optimiser ranking on exp1a
# (the GA's operators, the (mu/mu, lambda)-ES and CMA-ES, clonal, NDM,
# 100 generations each). Each run is written into the repository with its
# data (docs/evolvability/evolved-EXP-seed11 and ...-seed11-blind, or
# docs/evolvability/optimisers-exp1a-seed11/OPTIMISER: config.yaml,
# generations.csv, final populations, report and figures, from which
# `kilobots plot` regenerates them; the populations zstd-compressed), then
# `kilobots compare` tests them against each other in
# docs/evolvability/held-out-EXP. A stopped run goes on where it stopped
# (--resume); a run whose data is in the repository is not run again.
#
#   bash docs/evolvability/run_held_out.sh [exp1a] [exp1b] [exp2a] [exp2b] [optimisers]
#
# On 2 cores: about 21 min each for exp1a and exp1b, 25 min for the
# optimisers, 60 min for exp2a and 120 min for exp2b.
. "$(dirname "$0")/study.sh"
out=results/held-out
docs=docs/evolvability

# held_out RUN DEST ARGS...: evolves `kilobots evolve ARGS...` with 10
# trials on seed 11 into RUN (or goes on with it), then copies its data,
# report and figures to DEST; not again once DEST holds them (delete DEST
# to rerun).
held_out() {
  local run=$1 dest=$2
  shift 2
  [ -f "$dest/report.md" ] && return
  finish "$run" "$@" --trials 10 --seed 11
  rm -rf "$dest"
  mkdir -p "$dest"
  cp -r "$run"/{config.yaml,generations.csv,report.md,figures,populations} "$dest/"
  zstd -q -19 --rm "$dest"/populations/*.json # read as they are by plot, compare and evaluate
}

[ $# -gt 0 ] || set -- exp1a exp1b exp2a exp2b optimisers
for exp in "$@"; do
  case $exp in
    exp1a | exp1b | exp2a | exp2b)
      held_out "$out/$exp-NDM" "$docs/evolved-$exp-seed11" "$exp-evolved" --setting NDM
      held_out "$out/$exp-BDM" "$docs/evolved-$exp-seed11-blind" "$exp-evolved" --setting BDM
      "$k" compare --out "$docs/held-out-$exp" \
        "CMA-ES clonal (NDM)=$docs/evolved-$exp-seed11" "blind control (BDM)=$docs/evolved-$exp-seed11-blind"
      ;;
    optimisers)
      d=$docs/optimisers-exp1a-seed11
      for opt in ga es cmaes; do
        held_out "$out/optimisers-$opt" "$d/$opt" exp1a --setting NDM --evaluation clonal --generations 100 --optimizer $opt
      done
      "$k" compare --out "$docs/held-out-optimisers" \
        "GA clonal (NDM)=$d/ga" "ES clonal (NDM)=$d/es" "CMA-ES clonal (NDM)=$d/cmaes"
      ;;
    *)
      echo "run_held_out.sh: '$exp' is not one of exp1a, exp1b, exp2a, exp2b, optimisers" >&2
      exit 2
      ;;
  esac
done
