#!/usr/bin/env bash
# Lockstep ticks per second of the in-process graph (`kilobots evolve
# --transport ros2`), one binary against another, alternated run by run, in
# a network namespace holding only lo. Marginal: 2 generations of T1 and of
# T2 ticks, 2 (T2 - T1) / (t2 - t1) over the medians of the runs, so that
# start-up cancels. Also the datagrams the namespace delivered in one run of
# T2 ticks (/proc/net/snmp). Prints one line per run and the medians.
#
#   benches/lockstep.sh OLD_BIN_DIR NEW_BIN_DIR [RUNS]   (BENCHMARKS.md, "ROS 2 lockstep")
#
# OLD_BIN_DIR: e.g. a build of an older commit (`git worktree add /tmp/old REV`,
# `CARGO_TARGET_DIR=/tmp/old_target cargo build --release -p kilobots`, then
# /tmp/old_target/release); NEW_BIN_DIR: target/release.
set -euo pipefail
old=$1
new=$2
runs=${3:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# seconds of one run, and the datagrams delivered: BIN_DIR LOCKSTEP ROBOTS TICKS
one() {
  unshare -rn sh -c "ip link set lo up; \
    s=\$(date +%s.%N); \"$1/kilobots\" evolve exp1a --setting N --transport ros2 --lockstep $2 --trials 1 \
      --generations 2 --ticks $4 --robots $3 --record none -q --force --out $work/out >/dev/null 2>$work/err \
      || { cat $work/err >&2; exit 1; }; \
    e=\$(date +%s.%N); echo \$(echo \"\$e - \$s\" | bc) \$(awk '/^Udp:/ { n++; if (n == 2) print \$2 }' /proc/net/snmp)"
}

median() { sort -g | awk '{ a[NR] = $1 } END { print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2 }'; }

for cfg in "per-robot 50 300 1300" "per-robot 10 500 2500" "swarm 50 1000 6000"; do
  set -- $cfg
  declare -A t1s=() t2s=() dgs=()
  for ((r = 0; r < runs; r++)); do
    for which in old new; do
      bin=$old
      [ $which = new ] && bin=$new
      read -r t1 _ < <(one "$bin" "$1" "$2" "$3")
      read -r t2 dg < <(one "$bin" "$1" "$2" "$4")
      printf '%s %s robots, %s: T%s %.2f s, T%s %.2f s (%s datagrams)\n' "$1" "$2" "$which" "$3" "$t1" "$4" "$t2" "$dg"
      t1s[$which]+="$t1 "; t2s[$which]+="$t2 "; dgs[$which]+="$dg "
    done
  done
  for which in old new; do
    m1=$(printf '%s\n' ${t1s[$which]} | median); m2=$(printf '%s\n' ${t2s[$which]} | median)
    d=$(printf '%s\n' ${dgs[$which]} | median)
    printf '%s %s robots, %s: medians T%s %.2f s, T%s %.2f s: %.0f lockstep ticks/s, %.0f datagrams a tick\n' \
      "$1" "$2" "$which" "$3" "$m1" "$4" "$m2" "$(echo "2 * ($4 - $3) / ($m2 - $m1)" | bc -l)" \
      "$(echo "$d / (2 * $4)" | bc -l)"
  done
  unset t1s t2s dgs
done
