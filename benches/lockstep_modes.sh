#!/usr/bin/env bash
# Lockstep ticks per second of the in-process graph (`kilobots evolve
# --transport ros2`) in each of MODES, in a network namespace holding only
# lo: plain (DDS), secure (--secure KEYSTORE, SROS2's governance: discovery
# and data encrypted, every message signed) or zenoh (--rmw zenoh, the
# router served by the run itself); or of a graph of separate processes
# (kilobot_sim_node, kilobot_controller_node and ga_node, the time ga_node
# takes): plain-apart (DDS) or zenoh-apart (the simulator serving the
# router). Marginal: 2 generations of T1 and of T2
# ticks, 2 (T2 - T1) / (t2 - t1) over the medians of the runs, so that
# start-up (and the secure handshakes) cancel. Prints one line per run and
# the medians.
#
#   benches/lockstep_modes.sh RUNS MODE...   (BENCHMARKS.md, "ROS 2 lockstep, secured" and "ROS 2 lockstep over Zenoh")
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
k=$root/target/release/kilobots
runs=${1:-3}
shift || true
modes=("$@")
[ ${#modes[@]} -gt 0 ] || modes=(plain secure)
for m in "${modes[@]}"; do
  case $m in plain | secure | zenoh | plain-apart | zenoh-apart) ;;
    *) echo "lockstep_modes.sh: '$m' is not one of plain, secure, zenoh, plain-apart, zenoh-apart" >&2; exit 2 ;;
  esac
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$k" security create-keystore "$work/ks" >/dev/null
"$k" security create-enclave "$work/ks" /kilobots/sim /kilobots/controllers /kilobots/ga /kilobots/recorder >/dev/null

# seconds of ga_node's run against a simulator and a controller process: LOCKSTEP ROBOTS TICKS MODE
apart() {
  local bin=$root/target/release z="" router=""
  [ "$4" = zenoh-apart ] && z="--rmw zenoh --zenoh-connect tcp/127.0.0.1:7447" && router=--zenoh-router
  local run="--setting N --ticks $3"
  unshare -n sh -c "ip link set lo up;     $bin/kilobot_sim_node exp1a $run --robots $2 $z $router 2>/dev/null & sim=\$!; sleep 1;     $bin/kilobot_controller_node exp1a --setting N --robot-count $2 --lockstep $1 $z 2>/dev/null & ctl=\$!; sleep 1;     s=\$(date +%s.%N);     $bin/ga_node exp1a $run --robots $2 --trials 1 --generations 2 --record none -q --force --out $work/out $z >/dev/null 2>$work/err       || { cat $work/err >&2; kill \$sim \$ctl; exit 1; };     e=\$(date +%s.%N); kill \$sim \$ctl; wait; echo \"\$e - \$s\" | bc"
}

# seconds of one run: LOCKSTEP ROBOTS TICKS MODE
one() {
  case $4 in *-apart) apart "$@"; return ;; esac
  local sec=()
  [ "$4" = secure ] && sec=(--secure "$work/ks")
  [ "$4" = zenoh ] && sec=(--rmw zenoh --zenoh-router)
  unshare -n sh -c "ip link set lo up; \
    s=\$(date +%s.%N); \"$k\" evolve exp1a --setting N --transport ros2 --lockstep $1 --trials 1 --generations 2 \
      --ticks $3 --robots $2 --record none -q --force --out $work/out ${sec[*]} >/dev/null 2>$work/err || { cat $work/err >&2; exit 1; }; \
    e=\$(date +%s.%N); echo \"\$e - \$s\" | bc"
}

median() { sort -g | awk '{ a[NR] = $1 } END { print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2 }'; }

# The modes alternate run by run, so that the machine's drift falls on all alike.
for cfg in "swarm 50 1000 20000" "per-robot 25 300 3000" "per-robot 50 300 3000"; do
  set -- $cfg
  declare -A t1s=() t2s=()
  for ((r = 0; r < runs; r++)); do
    for mode in "${modes[@]}"; do
      if t1=$(one "$1" "$2" "$3" "$mode") && t2=$(one "$1" "$2" "$4" "$mode"); then
        printf '%s %s robots %s: T%s %.2f s, T%s %.2f s\n' "$1" "$2" "$mode" "$3" "$t1" "$4" "$t2"
        t1s[$mode]+="$t1 "; t2s[$mode]+="$t2 "
      else
        echo "$1 $2 robots $mode: failed (above)"
      fi
    done
  done
  for mode in "${modes[@]}"; do
    [ -n "${t1s[$mode]:-}" ] || continue
    m1=$(printf '%s\n' ${t1s[$mode]} | median); m2=$(printf '%s\n' ${t2s[$mode]} | median)
    printf '%s %s robots %s: medians T%s %.2f s, T%s %.2f s: %.0f lockstep ticks/s\n' "$1" "$2" "$mode" \
      "$3" "$m1" "$4" "$m2" "$(echo "2 * ($4 - $3) / ($m2 - $m1)" | bc -l)"
  done
  unset t1s t2s
done
