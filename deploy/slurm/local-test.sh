#!/usr/bin/env bash
# The README's Slurm recipe on a real one-node cluster started on this machine: installs
# Debian's slurm-wlm and munge if absent (apt-get, as root), starts munged, slurmctld and
# slurmd with a generated slurm.conf (state, spool, logs, sockets in a temporary
# directory; proctrack/linuxproc and task/none, so no cgroups or systemd are needed),
# submits deploy/slurm/sweep-array.sh as a 4-task array of a small whatif-bits sweep and
# deploy/slurm/merge.sh with --dependency=afterok, waits for both, and checks that the
# merged directory equals the unsharded run byte for byte (every file, as `imubench merge`
# promises in docs/sweep.md). The daemons it started are stopped by their pid files on
# every exit, failure included.
#
#   deploy/slurm/local-test.sh            # IMUBENCH=path/to/imubench to use another binary
#
# Exit 0 on success, 1 when the result differs, 2 when the cluster cannot be set up (the
# daemon's log is printed). Needs root; TRIALS (default 8) and TIMEOUT_S (default 150)
# may be set.
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/../.." && pwd)
IMUBENCH=${IMUBENCH:-$ROOT/target/release/imubench}
TRIALS=${TRIALS:-8}
TIMEOUT_S=${TIMEOUT_S:-150}
SHARD_COUNT=4
SCENARIO=$ROOT/scenarios/whatif-bits.toml
NAME=whatif-bits
START=$(date +%s)

say() { echo "slurm local test: $*"; }
die() {
    local code=$1
    shift
    echo "slurm local test: FAIL: $*" >&2
    exit "$code"
}

[ "$(id -u)" -eq 0 ] || die 2 "needs root (apt-get, munged and slurmd as root); skip with IMUBENCH_SKIP_SLURM=1"
[ -x "$IMUBENCH" ] || die 2 "no binary at $IMUBENCH (cargo build --release first, or set IMUBENCH)"
IMUBENCH=$(cd "$(dirname "$IMUBENCH")" && pwd)/$(basename "$IMUBENCH")

need_install=0
for tool in munged mungekey slurmctld slurmd sbatch squeue scontrol scancel; do
    command -v "$tool" > /dev/null || need_install=1
done
if [ "$need_install" -eq 1 ]; then
    say "installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq || die 2 "apt-get update failed"
    apt-get install -y -qq --no-install-recommends slurm-wlm munge > /dev/null \
        || die 2 "apt-get install slurm-wlm munge failed"
fi

WORK=$(mktemp -d /tmp/imubench-slurm.XXXXXX)
chmod 755 "$WORK"
mkdir -p "$WORK/munge" "$WORK/state" "$WORK/spool" "$WORK/job"
chmod 700 "$WORK/munge"
JOBS=()

# Stops what this script started, newest first: jobs, slurmd, slurmctld, munged (each by
# its pid file); leaves $WORK for inspection only when the test failed.
cleanup() {
    local rc=$?
    trap - EXIT INT TERM
    set +e
    if [ ${#JOBS[@]} -gt 0 ] && [ -f "$WORK/slurmctld.pid" ]; then
        scancel "${JOBS[@]}" 2> /dev/null || true
    fi
    for daemon in slurmd slurmctld munged; do
        local pidfile=$WORK/$daemon.pid
        [ -f "$pidfile" ] || continue
        local pid
        pid=$(cat "$pidfile" 2> /dev/null || true)
        [ -n "$pid" ] && kill -0 "$pid" 2> /dev/null || continue
        kill -TERM "$pid" 2> /dev/null || true
        for _ in $(seq 50); do
            kill -0 "$pid" 2> /dev/null || break
            sleep 0.1
        done
        kill -0 "$pid" 2> /dev/null && kill -KILL "$pid" 2> /dev/null
    done
    if [ "$rc" -eq 0 ]; then
        rm -rf "$WORK"
    else
        echo "slurm local test: logs and outputs kept in $WORK" >&2
    fi
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# Prints a daemon's log and fails: the daemons did not come up.
daemon_failed() {
    local what=$1 log=$2
    echo "---- $log" >&2
    tail -n 40 "$log" >&2 2> /dev/null || echo "(no log)" >&2
    die 2 "$what"
}

# Two free TCP ports on the loopback, so that a Slurm already running here is not disturbed.
read -r CTLD_PORT SLURMD_PORT < <(python3 -c '
import socket
socks = [socket.socket() for _ in range(2)]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(*[s.getsockname()[1] for s in socks])
')

# munge: a fresh key, its own socket, pid and log files.
MUNGE_SOCKET=$WORK/munge/munge.socket.2
mungekey --create --keyfile="$WORK/munge/munge.key" 2> /dev/null \
    || dd if=/dev/urandom of="$WORK/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$WORK/munge/munge.key"
munged --force --key-file="$WORK/munge/munge.key" --socket="$MUNGE_SOCKET" \
    --pid-file="$WORK/munged.pid" --log-file="$WORK/munged.log" \
    --seed-file="$WORK/munge/munged.seed" 2>> "$WORK/munged.log" \
    || daemon_failed "munged did not start" "$WORK/munged.log"
munge --socket="$MUNGE_SOCKET" -n < /dev/null | unmunge --socket="$MUNGE_SOCKET" > /dev/null \
    || daemon_failed "munged does not encode and decode a credential" "$WORK/munged.log"

CPUS=$(nproc)
# A little under the machine's memory: slurmd drains a node whose RealMemory exceeds it.
MEM_MB=$(free -m | awk '/^Mem:/ { printf "%d", $2 * 0.9 }')
export SLURM_CONF=$WORK/slurm.conf
cat > "$SLURM_CONF" << CONF
ClusterName=imubench-local
SlurmctldHost=localhost
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$MUNGE_SOCKET
StateSaveLocation=$WORK/state
SlurmdSpoolDir=$WORK/spool
SlurmctldPidFile=$WORK/slurmctld.pid
SlurmdPidFile=$WORK/slurmd.pid
SlurmctldLogFile=$WORK/slurmctld.log
SlurmdLogFile=$WORK/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
ReturnToService=2
MinJobAge=600
# A failed array task cancels the merge instead of leaving it pending for ever.
DependencyParameters=kill_invalid_depend
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM_MB State=UNKNOWN
PartitionName=local Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF

slurmctld -f "$SLURM_CONF" 2>> "$WORK/slurmctld.log" \
    || daemon_failed "slurmctld did not start" "$WORK/slurmctld.log"
slurmd -f "$SLURM_CONF" -N localhost 2>> "$WORK/slurmd.log" \
    || daemon_failed "slurmd did not start" "$WORK/slurmd.log"

# Wait for the node to register and become idle.
state=
for _ in $(seq 60); do
    state=$(sinfo -h -n localhost -o %T 2> /dev/null || true)
    case $state in idle*|mixed*|allocated*) break ;; esac
    sleep 0.5
done
case $state in
    idle*|mixed*|allocated*) say "cluster up ($CPUS CPUs, ${MEM_MB} MB, node $state) after $(($(date +%s) - START)) s" ;;
    *)
        echo "---- $WORK/slurmctld.log" >&2
        tail -n 20 "$WORK/slurmctld.log" >&2 || true
        daemon_failed "node did not come up (state '${state:-none}')" "$WORK/slurmd.log"
        ;;
esac

# The README's job script and merge job, as they are in the repository.
export IMUBENCH SCENARIO TRIALS SHARDS=$WORK/job/shards RESULTS=$WORK/job/runs
mkdir -p "$SHARDS"
array=$(sbatch --parsable --chdir="$WORK/job" --array=1-$SHARD_COUNT --cpus-per-task=1 \
    --output="$WORK/job/array-%a.out" "$ROOT/deploy/slurm/sweep-array.sh") \
    || die 2 "sbatch of the array failed"
array=${array%%;*}
JOBS+=("$array")
merge=$(sbatch --parsable --chdir="$WORK/job" --dependency=afterok:"$array" \
    --output="$WORK/job/merge.out" "$ROOT/deploy/slurm/merge.sh") \
    || die 2 "sbatch of the merge job failed"
merge=${merge%%;*}
JOBS+=("$merge")
say "submitted array $array (tasks 1-$SHARD_COUNT) and merge $merge (afterok:$array)"

# The unsharded reference, while the cluster works.
"$IMUBENCH" sweep "$SCENARIO" --trials "$TRIALS" --quiet --out "$WORK/whole"

# Polls squeue until neither job is pending or running, or the deadline passes.
deadline=$((START + TIMEOUT_S))
while squeue -h -j "$array,$merge" -o %i 2> /dev/null | grep -q .; do
    if [ "$(date +%s)" -ge "$deadline" ]; then
        squeue -j "$array,$merge" >&2 || true
        die 1 "jobs still queued or running after ${TIMEOUT_S} s"
    fi
    sleep 1
done

# Every task and the merge job must have completed with exit 0 (kept by MinJobAge).
field() { grep -o "\b$1=[^ ]*" <<< "$2" | head -n 1 | cut -d= -f2 || true; }
bad=0
for j in "$array" "$merge"; do
    while read -r line; do
        [ -n "$line" ] || continue
        id=$(field JobId "$line")
        task=$(field ArrayTaskId "$line")
        jobstate=$(field JobState "$line")
        code=$(field ExitCode "$line")
        say "job $id${task:+ (task $task)}: $jobstate, exit $code"
        [ "$jobstate" = COMPLETED ] && [ "$code" = 0:0 ] || bad=1
    done < <(scontrol -o show job "$j")
done
if [ "$bad" -ne 0 ]; then
    for f in "$WORK"/job/*.out; do
        echo "---- $f" >&2
        cat "$f" >&2
    done
    die 1 "a job did not complete with exit 0"
fi

merged=$RESULTS/sweep-$NAME
[ -d "$merged" ] || die 1 "no merged directory $merged"
count=$(find "$SHARDS" -mindepth 1 -maxdepth 1 -type d | wc -l)
[ "$count" -eq "$SHARD_COUNT" ] || die 1 "$count shard directories, expected $SHARD_COUNT"
# The same file names, and every file the same bytes.
diff <(cd "$WORK/whole" && find . -type f | sort) <(cd "$merged" && find . -type f | sort) \
    || die 1 "the merged directory does not hold the unsharded run's files"
while read -r f; do
    cmp "$WORK/whole/$f" "$merged/$f" || die 1 "$f differs from the unsharded run"
done < <(cd "$WORK/whole" && find . -type f | sort)
files=$(cd "$merged" && find . -type f | wc -l)
say "PASS: $SHARD_COUNT shards merged by Slurm equal the unsharded run ($files files, $TRIALS trials x 9 settings) in $(($(date +%s) - START)) s"
