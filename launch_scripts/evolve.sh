#!/usr/bin/env bash
# The evolution as a ROS 2 graph of separate processes: the simulator node,
# one process hosting the LUT controller nodes, and the GA node (which also
# records the bag, --record), on DDS (loopback unless --lan). Takes the flags of `kilobots evolve`, with one
# --setting per graph (several: one graph after the other, each into
# OUT/<setting>). Waits for the GA, and stops every process it started when
# it ends or on Ctrl-C.
#
#   launch_scripts/evolve.sh exp1a --setting N --trials 2 --generations 5 --out results/ros
#
# --simulators N starts N simulator workers instead (each a simulator and
# its controllers in namespace /sim_<k>), and the GA dispatches the
# evaluations over them and over any other worker of the same run that
# announces itself (ga_node --workers; README "Many simulators"). Workers on
# other hosts: start them there with the same flags, --namespace NAME and
# --lan (or --lan-address ADDR), as this script does below.
#
# --secure KEYSTORE (or ROS_SECURITY_ENABLE=true with ROS_SECURITY_KEYSTORE,
# as in ROS 2) runs every node secured with its own enclave of the keystore:
# /kilobots/sim, /kilobots/controllers, /kilobots/ga (and /kilobots/recorder
# when the GA records); `kilobots security create-keystore` makes one.
#
# Binaries: $KILOBOTS_BIN (default target/release; build with `cargo build --release`).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${KILOBOTS_BIN:-$root/target/release}
for b in kilobot_sim_node kilobot_controller_node ga_node; do
  [ -x "$bin/$b" ] || { echo "error: $bin/$b not found; run: cargo build --release" >&2; exit 2; }
done

[ $# -ge 1 ] || { echo "usage: $0 <preset|FILE> --setting S [kilobots evolve flags]" >&2; exit 2; }
experiment=$1; shift
settings=""; out=""; robots=""; external=""; lan=(); sec=(); simulators=""; node_args=(); ga_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    -s|--setting) settings=$2; shift 2 ;;
    --setting=*) settings=${1#*=}; shift ;;
    -o|--out) out=$2; shift 2 ;;
    --out=*) out=${1#*=}; shift ;;
    --robots) robots=$2; node_args+=("$1" "$2"); shift 2 ;;
    --external-robots) external=$2; shift 2 ;;
    --record) ga_args+=("$1" "$2"); shift 2 ;;
    --record=*) ga_args+=("$1"); shift ;;
    --lan) lan=(--lan); shift ;;
    --lan-address) lan=(--lan-address "$2"); shift 2 ;;
    --secure) sec=(--secure "$2"); shift 2 ;;
    --secure=*) sec=("$1"); shift ;;
    --simulators) simulators=$2; shift 2 ;;
    --transport|--transport=*) echo "error: evolve.sh is the ros2 transport; drop $1" >&2; exit 2 ;;
    -q|--quiet) node_args+=("$1"); shift ;;
    --*=*) node_args+=("$1"); shift ;;
    --*) node_args+=("$1" "$2"); shift 2 ;;
    *) echo "error: unexpected argument '$1'" >&2; exit 2 ;;
  esac
done
if [ -n "$simulators" ] && ! [[ "$simulators" =~ ^[1-9][0-9]?$ ]]; then
  echo "error: --simulators '$simulators': a number of workers from 1 to 99" >&2; exit 2
fi
[ -n "$settings" ] || { echo "error: --setting: evolve.sh runs one graph per setting; name it (e.g. --setting N)" >&2; exit 2; }
out=${out:-results/$(basename "$experiment" .yaml)}

pids=()
cleanup() {
  for p in "${pids[@]:-}"; do [ -n "$p" ] && kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]:-}"; do [ -n "$p" ] && wait "$p" 2>/dev/null || true; done
  pids=()
}
trap cleanup EXIT
trap 'cleanup; exit 130' INT TERM

# Each worker's simulator and controllers run on one CPU of their own, as
# in `kilobots evolve --transport ros2`: a swarm-path tick is four hand-offs
# between threads, each slow when it wakes a thread on another CPU
# (ARCHITECTURE.md, "Decisions"). Not for --lockstep per-robot, which is
# bound by its CPU time; not without taskset, or with one CPU allowed.
cpus=()
if command -v taskset >/dev/null && [[ " ${node_args[*]} " != *" per-robot "* && " ${node_args[*]} " != *"=per-robot "* ]]; then
  IFS=',' read -r -a ranges <<< "$(taskset -cp $$ 2>/dev/null | sed 's/.*: *//' || true)"
  for r in "${ranges[@]}"; do
    [[ "$r" =~ ^[0-9]+(-[0-9]+)?$ ]] || continue
    for ((c = ${r%-*}; c <= ${r#*-}; c++)); do cpus+=("$c"); done
  done
  # The first worker on the CPU this script runs on now, so that two runs
  # started side by side do not both take the first CPU.
  here=$(ps -o psr= -p $$ 2>/dev/null | tr -d ' ' || true)
  for ((i = 0; i < ${#cpus[@]}; i++)); do [ "${cpus[i]}" = "$here" ] && { first=$i; break; }; done
fi
# The command prefix that puts worker K on its CPU (nothing when not pinning).
on_cpu() {
  [ "${#cpus[@]}" -ge 2 ] && echo taskset -c "${cpus[(${first:-0} + $1) % ${#cpus[@]}]}"
  true
}

IFS=',' read -r -a setting_list <<< "$settings"
for s in "${setting_list[@]}"; do
  dir=$out
  [ "${#setting_list[@]}" -gt 1 ] && dir=$out/$s
  count_args=()
  [ -n "$robots" ] && count_args=(--robot-count "$robots")
  ext_args=()
  [ -n "$external" ] && ext_args=(--external-robots "$external")
  if [ -z "$simulators" ]; then
    # shellcheck disable=SC2046 # on_cpu's words are the prefix
    $(on_cpu 0) "$bin/kilobot_sim_node" "$experiment" --setting "$s" "${node_args[@]}" "${lan[@]}" "${sec[@]}" & pids+=($!)
    # shellcheck disable=SC2046
    $(on_cpu 0) "$bin/kilobot_controller_node" "$experiment" --setting "$s" "${count_args[@]}" ${external:+--except "$external"} "${lan[@]}" "${sec[@]}" & pids+=($!)
    "$bin/ga_node" "$experiment" --setting "$s" "${node_args[@]}" "${ga_args[@]}" "${ext_args[@]}" "${lan[@]}" "${sec[@]}" --out "$dir"
  else
    for ((k = 0; k < simulators; k++)); do
      # One process every 0.3 s: rustdds participants started at the same
      # instant sometimes never discover each other (ARCHITECTURE.md).
      # shellcheck disable=SC2046
      $(on_cpu "$k") "$bin/kilobot_sim_node" "$experiment" --setting "$s" "${node_args[@]}" --namespace "sim_$k" "${lan[@]}" "${sec[@]}" & pids+=($!)
      sleep 0.3
      # shellcheck disable=SC2046
      $(on_cpu "$k") "$bin/kilobot_controller_node" "$experiment" --setting "$s" "${count_args[@]}" ${external:+--except "$external"} \
        --namespace "sim_$k" "${lan[@]}" "${sec[@]}" & pids+=($!)
      sleep 0.3
    done
    "$bin/ga_node" "$experiment" --setting "$s" "${node_args[@]}" "${ga_args[@]}" "${ext_args[@]}" "${lan[@]}" "${sec[@]}" \
      --workers --min-workers "$simulators" --out "$dir"
  fi
  cleanup
done
