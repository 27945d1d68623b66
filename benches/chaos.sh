#!/usr/bin/env bash
# Runs the chaos harness (crates/kilobot_chaos): three simulator workers and
# ga_node in network namespaces of their own, joined by a bridge, under a
# seeded schedule of faults for MINUTES, round after round of one run, each
# round checked against the embedded run's bytes. Prints the schedule, each
# fault with the time the graph took to name it and to work again, and a
# summary; exits non-zero if any round differs, a node died by itself, a
# recovery took longer than the rejoin timeout, or a process was left.
#
#   sudo benches/chaos.sh [MINUTES] [SEED]     (BENCHMARKS.md, "Chaos")
#
# A failed schedule replays with its seed. The binaries are copied aside
# first, so that building while it runs does not change the nodes it
# restarts. Needs root, iproute2 (ip, tc) and nftables (nft).
set -euo pipefail
cd "$(dirname "$0")/.."
minutes=${1:-60}
seed=${2:-1}
cargo build --release -q --workspace --bins
bins=$(mktemp -d)
trap 'rm -rf "$bins"' EXIT
for b in kilobots ga_node kilobot_sim_node kilobot_controller_node kilobot_chaos; do
  cp "target/release/$b" "$bins/"
done
"$bins/kilobot_chaos" --minutes "$minutes" --seed "$seed" --bin-dir "$bins" --out "${CHAOS_OUT:-target/chaos/seed_$seed}"
