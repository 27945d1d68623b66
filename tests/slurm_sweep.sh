#!/usr/bin/env bash
# A real Slurm cluster of one node for tests/sweep.rs, run inside the
# caller's network namespace (only lo): munged, slurmctld and slurmd
# configured in WORK, a `kilobots sweep --emit slurm` of RUN's flags
# submitted with its own submit.sh, one task requeued while it runs
# (`scontrol requeue`), and the wait for the array and the merge.
#
#   tests/slurm_sweep.sh KILOBOTS WORK FLAGS...   (as root)
#
# Leaves the merged run in WORK/run and prints, last, "requeued slice 1".
set -euo pipefail
kilobots=$1
work=$2
shift 2
# Slurm's daemons look their listening address up with AI_ADDRCONFIG,
# which finds none where the namespace holds only lo: a veth pair of the
# namespace's own with a link-local address gives them one (it goes with
# the namespace).
ip link add kbslurm0 type veth peer name kbslurm1
ip addr add 169.254.77.1/32 dev kbslurm0
ip link set kbslurm0 up
ip link set kbslurm1 up

mkdir -p "$work"/{state,spool,munge,log}
chmod 700 "$work/munge"
pids=()
trap 'kill "${pids[@]}" 2>/dev/null; wait 2>/dev/null' EXIT

mungekey --create --keyfile="$work/munge/munge.key"
munged --foreground --force --key-file="$work/munge/munge.key" --socket="$work/munge/sock" \
  --pid-file="$work/munge/pid" --log-file="$work/munge/log" --seed-file="$work/munge/seed" &
pids+=($!)
for _ in $(seq 100); do [ -S "$work/munge/sock" ] && break; sleep 0.1; done

cat >"$work/slurm.conf" <<CONF
ClusterName=kilobots
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge/sock
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
NodeName=kbnode NodeAddr=127.0.0.1 NodeHostname=$(hostname) CPUs=2 State=UNKNOWN
PartitionName=debug Nodes=kbnode Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$work/slurm.conf
slurmctld -D -i &
pids+=($!)
slurmd -D -N kbnode &
pids+=($!)
for _ in $(seq 300); do sinfo -h -o %t 2>/dev/null | grep -q idle && break; sleep 0.1; done
sinfo -h -o %t | grep -q idle || { echo "slurm did not come up:" >&2; tail -5 "$work"/log/*.log >&2; exit 1; }

"$kilobots" sweep "$@" --slices 3 --emit slurm --out "$work/run"
submitted=$("$work/run/sweep/submit.sh")
echo "$submitted"
array=$(echo "$submitted" | sed -n 's/.*slices as job \([0-9]*\) .*/\1/p')
# Requeue slice 1 once it has finished a generation and while it still runs.
log=$work/run/sweep/logs/slice-1.log
for _ in $(seq 600); do grep -q " generation " "$log" 2>/dev/null && break; sleep 0.1; done
[ "$(squeue -h -j "${array}_1" -o %t)" = R ] || { echo "slice 1 was not running when it was to be requeued" >&2; exit 1; }
scontrol requeue "${array}_1"
# A requeued job, once its old run has ended, waits a while before it is
# eligible again (pending for its BeginTime); sooner, rather, but not
# within the second of the requeue: slurmd refuses a launch whose
# credential is no newer than the revocation the requeue made ("Job
# credential revoked"), and the task would end failed.
for _ in $(seq 600); do
  if [ "$(squeue -h -j "${array}_1" -o '%t %r')" = "PD BeginTime" ]; then
    scontrol update JobId="${array}_1" StartTime=now+3
    break
  fi
  sleep 0.1
done
for _ in $(seq 3000); do [ -z "$(squeue -h)" ] && break; sleep 0.1; done
[ -z "$(squeue -h)" ] || { echo "the jobs did not end within 5 minutes:" >&2; squeue >&2; exit 1; }
grep -q "resuming:" "$log" || { echo "the requeued slice did not resume:" >&2; cat "$log" >&2; exit 1; }
echo "requeued slice 1"
