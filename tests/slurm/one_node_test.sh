#!/bin/bash
# A Monte-Carlo validation on a real one-node Slurm cluster, compared byte for byte with the
# same run on this machine.
#
# The test starts its own munged (generated key), slurmctld and slurmd on 127.0.0.1 with a
# generated slurm.conf in a fresh temporary folder (free ports asked from the kernel, so that
# parallel CTest runs and other clusters do not collide), submits `validate --samples` as a job
# array of shards plus the dependent merge job, waits (bounded), compares, and stops everything it
# started (by pid). If the daemons cannot be started it prints "SKIPPED: <why>" (CTest reports
# the test as skipped).
#
# Then the same for `fleet`: four robots simulated with `omnitune simulate` (the fleet tests' short
# plan, the two robot descriptions of plant/robots), identified locally and as a job array of two
# shards plus a merge job.
#
# usage: one_node_test.sh OMNITUNE_BIN DATA_DIR [SAMPLES] [SHARDS]
set -u
BIN=$(readlink -f "$1")
DATA=$(readlink -f "$2")
SAMPLES=${3:-300}
SHARDS=${4:-4}
BOUND=180  # seconds for the Slurm jobs to finish

skip() {
  echo "SKIPPED: $*"
  exit 0
}
fail() {
  echo "FAILED: $*"
  exit 1
}

# Inside a Slurm job of a real cluster, its variables would point our clients at it.
for v in $(env | sed -n 's/^\(SLURM_[A-Za-z0-9_]*\)=.*/\1/p'); do unset "$v"; done

for tool in munged mungekey slurmctld slurmd sbatch squeue sinfo scontrol scancel python3 cmp; do
  command -v "$tool" >/dev/null 2>&1 || skip "'$tool' not found (scripts/setup installs slurm-wlm, munge, python3)"
done
[ "$(id -u)" = 0 ] || skip "needs root (slurmd and slurmctld run as SlurmUser=root here)"

T=$(mktemp -d /tmp/omnitune_slurm.XXXXXX) || fail "mktemp"
chmod 755 "$T"  # munged wants its socket's folder traversable
MUNGE_PID="" CTLD_PID="" SLURMD_PID=""
cleanup() {
  if [ -n "$CTLD_PID" ]; then
    scancel --quiet --user=root >/dev/null 2>&1 || true
    scontrol shutdown >/dev/null 2>&1 || true
  fi
  for p in $SLURMD_PID $CTLD_PID; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -TERM "$p" 2>/dev/null && sleep 0.5
    kill -KILL "$p" 2>/dev/null || true
  done
  if [ -n "$MUNGE_PID" ]; then
    munged -s -S "$T/munge.sock" >/dev/null 2>&1 || kill -TERM "$MUNGE_PID" 2>/dev/null || true
  fi
  [ -n "${KEEP:-}" ] && echo "kept $T" || rm -rf "$T"
}
trap cleanup EXIT

wait_for() {  # wait_for SECONDS COMMAND...: polls every 0.2 s
  local limit=$(($1 * 5))
  shift
  for _ in $(seq "$limit"); do
    "$@" >/dev/null 2>&1 && return 0
    sleep 0.2
  done
  return 1
}
read_pid() { [ -s "$1" ] && cat "$1"; }

# munge, with a key of its own.
mungekey -c -k "$T/munge.key" >/dev/null 2>&1 || skip "mungekey could not create a key"
munged -f --key-file="$T/munge.key" --socket="$T/munge.sock" --pid-file="$T/munged.pid" \
  --log-file="$T/munged.log" --seed-file="$T/munged.seed" >"$T/munged.out" 2>&1 ||
  skip "munged did not start: $(tail -n 3 "$T/munged.out" "$T/munged.log" 2>/dev/null | tr '\n' ' ')"
wait_for 10 test -s "$T/munged.pid" || skip "munged wrote no pid file"
MUNGE_PID=$(read_pid "$T/munged.pid")

# Two free ports from the kernel.
read -r CTLD_PORT SLURMD_PORT < <(python3 -c '
import socket
socks = [socket.socket() for _ in range(2)]
for s in socks: s.bind(("127.0.0.1", 0))
print(*[s.getsockname()[1] for s in socks])')
[ -n "${SLURMD_PORT:-}" ] || skip "no free port"
HOST=$(hostname)
NODE=omnitune-ci
mkdir -p "$T/state" "$T/spool" "$T/job"
cat >"$T/slurm.conf" <<EOF
ClusterName=omnitune-ci
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$T/munge.sock
CredType=cred/munge
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$NODE NodeAddr=127.0.0.1 NodeHostname=$HOST CPUs=2 State=UNKNOWN
PartitionName=ci Nodes=$NODE Default=YES MaxTime=10 State=UP
EOF
export SLURM_CONF=$T/slurm.conf

slurmctld -f "$SLURM_CONF" >"$T/slurmctld.out" 2>&1 ||
  skip "slurmctld did not start: $(tail -n 3 "$T/slurmctld.out" "$T/slurmctld.log" 2>/dev/null | tr '\n' ' ')"
wait_for 15 test -s "$T/slurmctld.pid" || skip "slurmctld wrote no pid file: $(tail -n 3 "$T/slurmctld.log" | tr '\n' ' ')"
CTLD_PID=$(read_pid "$T/slurmctld.pid")
slurmd -f "$SLURM_CONF" -N "$NODE" >"$T/slurmd.out" 2>&1 ||
  skip "slurmd did not start: $(tail -n 3 "$T/slurmd.out" "$T/slurmd.log" 2>/dev/null | tr '\n' ' ')"
wait_for 15 test -s "$T/slurmd.pid" || skip "slurmd wrote no pid file: $(tail -n 3 "$T/slurmd.log" | tr '\n' ' ')"
SLURMD_PID=$(read_pid "$T/slurmd.pid")
node_idle() { sinfo -h -n "$NODE" -o %t | grep -q idle; }
wait_for 30 node_idle || skip "the node did not come up: $(sinfo -h -o '%n %t' 2>&1) $(tail -n 3 "$T/slurmd.log" | tr '\n' ' ')"
echo "cluster up: slurmctld on 127.0.0.1:$CTLD_PORT, slurmd on :$SLURMD_PORT, in $T"

# The same job twice: here, then as a Slurm array of shards and a merge job.
cp "$DATA/controller.yaml" "$DATA/models.json" "$DATA/deadzone.json" "$T/"
cd "$T" || fail "cd $T"
ARGS=(validate --controller controller.yaml --models models.json --deadzone deadzone.json
      --trajectory square,eight --speeds 0.5,1.0 --horizon 1.0 --samples "$SAMPLES" --seed 3)
start=$(date +%s.%N)
"$BIN" -q "${ARGS[@]}" -j 2 -o local.json >local.out 2>&1
code=$?
[ "$code" -le 1 ] || fail "local run exited $code: $(tail -n 5 local.out)"
local_done=$(date +%s.%N)
"$BIN" -q "${ARGS[@]}" --slurm job --shards "$SHARDS" --submit -o slurm.json >submit.out 2>&1 ||
  fail "submission failed: $(cat submit.out)"
cat submit.out
queue_empty() { [ -z "$(squeue -h -o %i 2>/dev/null)" ]; }
wait_for "$BOUND" queue_empty || fail "jobs still queued after $BOUND s: $(squeue 2>&1 | tr '\n' ' ')"
slurm_done=$(date +%s.%N)
[ -s slurm.json ] || fail "the merge job wrote no slurm.json: $(cat job/merge.log job/task_*.log 2>/dev/null | tail -n 10)"
cmp local.json slurm.json || fail "the merged Slurm result differs from the local run"
for i in $(seq 0 $((SHARDS - 1))); do [ -s "job/shard_$i.json" ] || fail "shard $i missing"; done
python3 - "$SAMPLES" <<'EOF' || fail "the merged document is not what was asked"
import json, sys
d = json.load(open("slurm.json"))
assert d["format"] == "omnitune-montecarlo/1", d["format"]
assert len(d["runs"]) == int(sys.argv[1]), len(d["runs"])
assert [r["sample"] for r in d["runs"]] == list(range(int(sys.argv[1])))
EOF
# The fleet: local and on Slurm.
SRC=$(readlink -f "$DATA/../../..")  # the source tree (DATA is tests/slurm/data)
robot_files=("$SRC/plant/robots/5dpo-msl.yaml" "$SRC/plant/robots/5dpo-msl-real.yaml")
for i in 0 1 2 3; do
  "$BIN" -q simulate --robot "${robot_files[$((i % 2))]}" --plan "$SRC/tests/apps/data/fleet_plan.yaml" \
    -o "robot_$i" >simulate.out 2>&1 || fail "simulate robot $i: $(tail -n 3 simulate.out)"
done
FLEET=(fleet robot_0/dataset.yaml robot_1/dataset.yaml robot_2/dataset.yaml robot_3/dataset.yaml)
"$BIN" -q "${FLEET[@]}" -j 2 -o fleet_local.json >fleet_local.out 2>&1 || fail "local fleet: $(tail -n 5 fleet_local.out)"
"$BIN" -q "${FLEET[@]}" --slurm fleet_job --shards 2 --submit -o fleet_slurm.json >fleet_submit.out 2>&1 ||
  fail "fleet submission failed: $(cat fleet_submit.out)"
cat fleet_submit.out
wait_for "$BOUND" queue_empty || fail "fleet jobs still queued after $BOUND s: $(squeue 2>&1 | tr '\n' ' ')"
[ -s fleet_slurm.json ] || fail "the fleet merge job wrote nothing: $(cat fleet_job/*.log 2>/dev/null | tail -n 10)"
cmp fleet_local.json fleet_slurm.json || fail "the merged Slurm fleet report differs from the local one"
echo "fleet of 4 robots: Slurm array of 2 tasks + merge, byte-identical to the local report"

awk -v a="$start" -v b="$local_done" -v c="$slurm_done" -v n="$SAMPLES" -v s="$SHARDS" 'BEGIN {
  printf "local run %.1f s (2 workers); Slurm array of %d tasks + merge %.1f s; %d samples; byte-identical\n", b - a, s, c - b, n }'
echo "PASSED"
