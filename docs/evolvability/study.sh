# Sourced by the scripts that run the studies of docs/evolvability (it
# builds the release binary and moves to the repository root).
#
# `evolve NAME ARGS...` runs `kilobots evolve ARGS...` into results/NAME,
# goes on where a stopped run stopped (--resume), and keeps the run's data
# in docs/evolvability/runs/NAME: its config.yaml, generations.csv.zst and
# final populations (populations/*.json.zst), which `kilobots compare`,
# `kilobots plot` and `kilobots evaluate --lut` read as they are, so every
# table and figure of the study is redrawn from the repository without a
# simulation. A run whose data is kept already is not run again: delete
# its folder under runs/ to rerun it. `$runs/NAME` is where to read a run.
# (`finish`, below, is the part that runs or resumes.)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
cargo build --release --quiet
k=${KILOBOTS:-target/release/kilobots}
runs=docs/evolvability/runs

# `finish RUN ARGS...` runs `kilobots evolve ARGS... --out RUN`, or goes on
# with RUN where it stopped, or leaves it as it is when it has finished.
# RUN.args holds the ARGS that RUN was started with: a RUN started with
# other arguments (or by hand) is run again from scratch.
finish() {
  local run=$1
  shift
  if [ "$(cat "$run.args" 2>/dev/null)" != "$*" ]; then
    rm -rf "$run"
    mkdir -p "$(dirname "$run")"
    echo "$*" >"$run.args"
  fi
  if [ -d "$run/checkpoints" ]; then
    # Goes on with a stopped run (a stop signal writes its report.md too);
    # leaves a finished one as it is, in a second.
    "$k" evolve --resume "$run" --jobs 2 -q
  else
    "$k" evolve "$@" --jobs 2 -q --record none --force --out "$run"
  fi
}

evolve() {
  local name=$1
  shift
  local run=results/$name dest=$runs/$name f
  [ -f "$dest/generations.csv.zst" ] && return
  finish "$run" "$@"
  rm -rf "$dest"
  mkdir -p "$dest/populations"
  cp "$run/config.yaml" "$dest/"
  zstd -q -19 -f "$run/generations.csv" -o "$dest/generations.csv.zst"
  for f in "$run"/populations/*.json; do
    zstd -q -19 -f "$f" -o "$dest/populations/$(basename "$f").zst"
  done
}
