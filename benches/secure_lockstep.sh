#!/usr/bin/env bash
# Lockstep ticks per second of the in-process graph (`kilobots evolve
# --transport ros2`), plain against secured (--secure KEYSTORE, SROS2's
# governance: discovery and data encrypted, every message signed), in a
# network namespace holding only lo. Marginal: 2 generations of T1 and of T2
# ticks, 2 (T2 - T1) / (t2 - t1) over the medians of the runs, so that start-up (and the secure
# handshakes) cancel. Prints one line per run and the medians.
#
#   benches/secure_lockstep.sh [RUNS]        (BENCHMARKS.md, "ROS 2 lockstep, secured")
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
k=$root/target/release/kilobots
runs=${1:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$k" security create-keystore "$work/ks" >/dev/null
"$k" security create-enclave "$work/ks" /kilobots/sim /kilobots/controllers /kilobots/ga /kilobots/recorder >/dev/null

# seconds of one run: LOCKSTEP ROBOTS TICKS MODE
one() {
  local sec=()
  [ "$4" = secure ] && sec=(--secure "$work/ks")
  unshare -n sh -c "ip link set lo up; \
    s=\$(date +%s.%N); \"$k\" evolve exp1a --setting N --transport ros2 --lockstep $1 --trials 1 --generations 2 \
      --ticks $3 --robots $2 --record none -q --force --out $work/out ${sec[*]} >/dev/null 2>$work/err || { cat $work/err >&2; exit 1; }; \
    e=\$(date +%s.%N); echo \"\$e - \$s\" | bc"
}

median() { sort -g | awk '{ a[NR] = $1 } END { print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2 }'; }

for cfg in "swarm 50 1000 20000" "per-robot 25 300 3000" "per-robot 50 300 3000"; do
  set -- $cfg
  for mode in plain secure; do
    n=$runs
    t1s=(); t2s=()
    for ((r = 0; r < n; r++)); do
      if t1=$(one "$1" "$2" "$3" "$mode") && t2=$(one "$1" "$2" "$4" "$mode"); then
        printf '%s %s robots %s: T%s %.2f s, T%s %.2f s\n' "$1" "$2" "$mode" "$3" "$t1" "$4" "$t2"
        t1s+=("$t1"); t2s+=("$t2")
      else
        echo "$1 $2 robots $mode: failed (above)"
      fi
    done
    if [ ${#t1s[@]} -gt 0 ]; then
      m1=$(printf '%s\n' "${t1s[@]}" | median); m2=$(printf '%s\n' "${t2s[@]}" | median)
      printf '%s %s robots %s: medians T%s %.2f s, T%s %.2f s: %.0f lockstep ticks/s\n' "$1" "$2" "$mode" \
        "$3" "$m1" "$4" "$m2" "$(echo "2 * ($4 - $3) / ($m2 - $m1)" | bc -l)"
    fi
  done
done
