#!/usr/bin/env bash
# Fuzzes every decoder of outside bytes (kilobot_fuzz::TARGETS) under
# libFuzzer, SECONDS each, from the seeds (fuzz/seeds/<target>/, made by
# kilobot_fuzz's `seeds` example) and the corpus so far, growing
# fuzz/corpus/<target>/; then shrinks each corpus to the inputs that
# cover what it and the seeds cover (cargo fuzz cmin)
# and prints, per target, the executions, their rate and what was found.
# A crash, a timeout or an out-of-memory leaves its input under
# fuzz/artifacts/<target>/ and the script goes on to the next target;
# each such input, once fixed, goes under fuzz/regressions/<target>/,
# which tests/fuzz_corpus.rs replays with the corpus.
#
#   benches/fuzz.sh [SECONDS] [TARGET...]     (BENCHMARKS.md, "Fuzzing")
#
# Needs a nightly toolchain (rustup toolchain install nightly) and
# cargo-fuzz (installed here, pinned, when missing).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(cdr rtps foxglove bag config lut scenario)

cargo +nightly --version >/dev/null 2>&1 || { echo "fuzz.sh: needs a nightly toolchain: rustup toolchain install nightly" >&2; exit 2; }
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --version 0.13.1 --locked
cargo run --release -q -p kilobot_fuzz --example seeds fuzz/seeds

cd fuzz
cargo +nightly fuzz build -O
printf '%-9s %12s %10s %8s %s\n' target executions "per second" corpus found
for t in "${targets[@]}"; do
  log=$(mktemp)
  # 2 GB of memory and 10 s per input at most: more is a finding.
  mkdir -p "corpus/$t"
  cargo +nightly fuzz run -O "$t" "corpus/$t" "seeds/$t" -- -max_total_time="$seconds" -print_final_stats=1 \
    -rss_limit_mb=2048 -timeout=10 >"$log" 2>&1 || true
  runs=$(awk '/stat::number_of_executed_units/ { print $NF }' "$log")
  found=$(grep -E -o 'Test unit written to [^ ]+' "$log" | sed 's/Test unit written to //' || true)
  cargo +nightly fuzz cmin -O "$t" "corpus/$t" >/dev/null 2>&1 || echo "fuzz.sh: cmin of $t failed" >&2
  printf '%-9s %12s %10s %8s %s\n' "$t" "${runs:-0}" "$(( ${runs:-0} / seconds ))" \
    "$(ls "corpus/$t" | wc -l)" "${found:-nothing}"
  rm -f "$log"
done
