#!/usr/bin/env bash
# scripts/slurm-array.sh on a real Slurm cluster: a one-node cluster on this machine, made
# and removed here. Run as root (CI does it from .ci/run); builds nothing.
#
#   scripts/slurm-selftest.sh            # HEXAMAP_BIN, else target/release/hexamap
#
# 1. Installs slurm-wlm and munge when missing (apt, quiet, idempotent, like setup.sh).
# 2. Writes slurm.conf into a temporary folder (this host's name and CPU count, own ports,
#    proctrack/linuxproc and task/none: no cgroups, so it runs in a container) and starts
#    munged (own key and socket), slurmctld and slurmd in the foreground of this script,
#    each one by its PID, which the EXIT trap stops (also on failure). The system's own
#    munge and Slurm configuration are not touched.
# 3. A small grid study of the paper preset (csv + hdf5) as a 4-shard array plus merge:
#    map.csv and summary.json byte-identical to one unsharded `hexamap map`, map.h5's
#    datasets and attributes by scripts/compare_h5.py (start and end times aside; the
#    merge's own merged_from_shards attribute checked apart).
# 4. A shard stopped by Slurm's time-limit warning (--time=1 --signal=B:USR1@20, on a
#    reduced study of about 60 s of one core): each stop must requeue the task, which
#    resumes, the merge (afterany) must wait for it, and the result must be the bytes of an
#    unsharded run.
# 5. A cancelled shard (scancel) must stay cancelled, and the merge refuse.
# 6. A shard that fails for good: the merge must still run, and refuse naming the shard.
# Every wait polls a job's state against a deadline. Prints one PASS/FAIL line at the end
# and exits non-zero on failure. HEXAMAP_SELFTEST_KEEP=1 keeps the temporary folder.
set -euo pipefail

started=$SECONDS
repo=$(cd "$(dirname "$0")/.." && pwd)
step="start"
say() { echo "slurm-selftest: $*"; }
fail() {
    say "FAIL at '$step': $*" >&2
    exit 1
}

# Daemons started here, stopped by PID on every exit.
pids=()
tmp=""
reference="" # the unsharded run beside the time-limited shard, when running
cleanup() {
    local rc=$?
    trap - EXIT
    if [[ -n $reference ]] && kill -0 "$reference" 2>/dev/null; then
        kill -TERM "$reference" 2>/dev/null || true
        wait "$reference" 2>/dev/null || true
    fi
    # Jobs still there (after a failure) are cancelled first, so that no slurmstepd and
    # no hexamap outlive the daemons.
    local jobs
    if ((${#pids[@]} == 3)) && jobs=$(squeue -h -o %i 2>/dev/null) && [[ -n $jobs ]]; then
        say "cancelling the jobs left: $(echo $jobs)"
        scancel --quiet $jobs 2>/dev/null || true
        for _ in $(seq 150); do
            jobs=$(squeue -h -o %i 2>/dev/null) && [[ -z $jobs ]] && break
            sleep 0.2
        done
    fi
    for ((k = ${#pids[@]} - 1; k >= 0; k--)); do
        kill -TERM "${pids[k]}" 2>/dev/null || true
    done
    for pid in "${pids[@]}"; do
        for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -KILL "$pid" 2>/dev/null || true
        wait "$pid" 2>/dev/null || true
    done
    # A job step's slurmstepd, started by this slurmd, has this cluster's SLURM_CONF in
    # its environment; one that is still there (its job outlived the wait) is stopped.
    if [[ -n ${SLURM_CONF:-} ]]; then
        for pid in $(pgrep -x slurmstepd || true); do
            if { tr '\0' '\n' <"/proc/$pid/environ"; } 2>/dev/null | grep -qxF "SLURM_CONF=$SLURM_CONF"; then
                kill -KILL "$pid" 2>/dev/null || true
            fi
        done
    fi
    if [[ -n $tmp ]]; then
        if ((rc != 0)) && [[ -d $tmp/cluster ]]; then
            for log in "$tmp"/cluster/log/*.log; do
                echo "--- last lines of $log" >&2
                tail -n 15 "$log" >&2 || true
            done
        fi
        if [[ ${HEXAMAP_SELFTEST_KEEP:-0} == 1 ]]; then say "kept $tmp"; else rm -rf "$tmp"; fi
    fi
    local seconds=$((SECONDS - started))
    if ((rc == 0)); then
        echo "slurm-selftest: PASS (4-shard array + merge identical to one run; time-limited shard requeued and resumed identically; cancelled and failed shards refused by the merge) in ${seconds} s"
    else
        echo "slurm-selftest: FAIL at '$step' (exit $rc) after ${seconds} s"
    fi
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

bin=$(realpath "${HEXAMAP_BIN:-$repo/target/release/hexamap}" 2>/dev/null) || bin=""
[[ -x $bin ]] || fail "no hexamap binary at ${HEXAMAP_BIN:-$repo/target/release/hexamap} (cargo build --release, or set HEXAMAP_BIN)"
((EUID == 0)) || fail "run as root: it installs packages and starts slurmd"

step="install"
missing=()
for p in slurm-wlm munge; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
python3 -c 'import h5py, numpy' 2>/dev/null || fail "h5py and numpy are needed (scripts/setup.sh installs them)"
if ((${#missing[@]})); then
    say "installing ${missing[*]}"
    log=$(mktemp)
    export DEBIAN_FRONTEND=noninteractive
    { apt-get update && apt-get install -y "${missing[@]}"; } >"$log" 2>&1 ||
        { cat "$log" >&2; rm -f "$log"; fail "apt-get install ${missing[*]} failed"; }
    rm -f "$log"
fi

step="configure"
tmp=$(mktemp -d /tmp/hexamap-slurm-selftest.XXXXXX)
c=$tmp/cluster
mkdir -p "$c"/{etc,log,state,spool,munge}
chmod 755 "$c/munge"
node=$(hostname -s)
cpus=$(nproc)
# Two free TCP ports (bound and released by the kernel's choice), so that a cluster
# already running here is left alone.
read -r ctld_port slurmd_port < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
dd if=/dev/urandom of="$c/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$c/munge/munge.key"
cat >"$c/etc/slurm.conf" <<EOF
ClusterName=hexamap-selftest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
# cred_expire is also how long a requeued job waits before it may start again (default
# 120 s), and the scheduler looks for startable jobs every sched_interval (default 60 s):
# shortened so that the requeues below take seconds, not minutes.
AuthInfo=socket=$c/munge/munge.socket,cred_expire=5
SchedulerParameters=sched_interval=2,bf_interval=2
CredType=cred/munge
StateSaveLocation=$c/state
SlurmdSpoolDir=$c/spool
SlurmctldPidFile=$c/slurmctld.pid
SlurmdPidFile=$c/slurmd.pid
SlurmctldLogFile=$c/log/slurmctld.log
SlurmdLogFile=$c/log/slurmd.log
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
ReturnToService=2
MinJobAge=600
MailProg=/bin/true
KillWait=10
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=selftest Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$c/etc/slurm.conf
unset SBATCH_PARTITION SLURM_JOB_ID SLURM_ARRAY_TASK_ID

step="start daemons"
munged -F -f --key-file="$c/munge/munge.key" --socket="$c/munge/munge.socket" \
    --pid-file="$c/munge/munged.pid" --log-file="$c/log/munged.log" \
    --seed-file="$c/munge/munged.seed" >>"$c/log/munged.log" 2>&1 &
pids+=($!)
deadline=$((SECONDS + 20))
until [[ -S $c/munge/munge.socket ]]; do
    kill -0 "${pids[0]}" 2>/dev/null || fail "munged exited"
    ((SECONDS < deadline)) || fail "munged did not open its socket within 20 s"
    sleep 0.1
done
slurmctld -D -f "$SLURM_CONF" >>"$c/log/slurmctld.log" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" -N "$node" >>"$c/log/slurmd.log" 2>&1 &
pids+=($!)
deadline=$((SECONDS + 60))
until [[ $(sinfo -h -N -o %T 2>/dev/null) =~ ^(idle|mixed|allocated) ]]; do
    for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null || fail "a daemon exited (PID $pid)"; done
    ((SECONDS < deadline)) || fail "node $node not idle within 60 s: $(sinfo -h -N -o '%T %E' 2>&1)"
    sleep 0.2
done
say "cluster up in $((SECONDS - started)) s: node $node, $cpus CPUs, slurmctld :$ctld_port, slurmd :$slurmd_port"

# The state of a job; wait_job polls it until the job ends or the deadline passes.
job_state() { scontrol -o show job "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -1 | cut -d= -f2; }
wait_job() { # <job id> <seconds> -> prints the final state
    local id=$1 deadline=$((SECONDS + $2)) state
    # and never past 290 s from the start: the whole test stays within 5 minutes.
    ((deadline <= started + 290)) || deadline=$((started + 290))
    while :; do
        state=$(job_state "$id")
        case $state in
        COMPLETED | FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | BOOT_FAIL | DEADLINE | PREEMPTED)
            echo "$state"
            return 0
            ;;
        esac
        if ((SECONDS >= deadline)); then
            echo "job $id still ${state:-unknown} at $((SECONDS - started)) s from the start ($(scontrol -o show job "$id" | grep -o 'Reason=[^ ]*'))" >&2
            squeue >&2 || true
            return 1
        fi
        sleep 0.5
    done
}
# scripts/slurm-array.sh, printing its output; sets merge_job and array_job.
submit() {
    local out
    out=$(HEXAMAP_BIN=$bin bash "$repo/scripts/slurm-array.sh" "$@") || fail "slurm-array.sh $*: exit $?: $out"
    echo "$out" | sed 's/^/  | /'
    merge_job=$(sed -n 's/^submitted the merge as job \([0-9]*\).*/\1/p' <<<"$out")
    array_job=$(sed -n 's/^submitted shards .* as job \([0-9]*\).*/\1/p' <<<"$out")
    [[ -n $merge_job ]] || fail "no merge job id in: $out"
}
same_outputs() { # <unsharded folder> <merged folder> <shards>
    cmp "$1/map.csv" "$2/map.csv" || fail "map.csv differs"
    cmp "$1/summary.json" "$2/summary.json" || fail "summary.json differs"
    # The merge adds merged_from_shards = N to map.h5's root, the one intended difference:
    # checked, then taken out of a copy for compare_h5.py (which compares the rest).
    cp "$2/map.h5" "$2/map-compared.h5"
    python3 -c 'import sys, h5py
with h5py.File(sys.argv[1], "r+") as f:
    n = f.attrs.get("merged_from_shards")
    if n != int(sys.argv[2]): sys.exit(f"merged_from_shards is {n}, not {sys.argv[2]}")
    del f.attrs["merged_from_shards"]' "$2/map-compared.h5" "$3" || fail "map.h5's merged_from_shards"
    python3 "$repo/scripts/compare_h5.py" "$1/map.h5" "$2/map-compared.h5" \
        --ignore-attr start_time_unix_s --ignore-attr end_time_unix_s ||
        fail "map.h5 differs (compare_h5.py above)"
}
study_file() { # <file> <name> <z step> <y step> <x step> [orientation steps]
    {
        printf 'version = 1\nname = "%s"\n[robot]\nuse = "paper"\n' "$2"
        printf '[sampler]\nkind = "grid"\nfixed = [0, 0, 0, 0, 0, 0]\n'
        printf '[[sampler.axis]]\ncoordinate = "z"\nfrom = -1000\nto = 900\nstep = %s\n' "$3"
        printf '[[sampler.axis]]\ncoordinate = "y"\nfrom = -700\nto = 700\nstep = %s\n' "$4"
        printf '[[sampler.axis]]\ncoordinate = "x"\nfrom = -700\nto = 700\nstep = %s\n' "$5"
        if [[ -n ${6:-} ]]; then
            printf '[orientations]\nroll = [-15, 15, %s]\npitch = [-15, 15, %s]\nyaw = [-15, 15, %s]\n' "$6" "$6" "$6"
        fi
        printf '[output]\nformats = ["csv", "hdf5"]\n'
    } >"$1"
}

step="4-shard array + merge"
w=$tmp/work
mkdir -p "$w"
study_file "$w/small.toml" small 100 100 100 # 20 x 15 x 15 = 4,500 poses
"$bin" map "$w/small.toml" --output "$w/small-unsharded" --threads "$cpus" --quiet --no-plots ||
    fail "the unsharded run failed"
submit "$w/small.toml" 4 "$w/small-sharded"
[[ $(wait_job "$merge_job" 120) == COMPLETED ]] ||
    fail "merge job $merge_job did not complete: $(cat "$w"/small-sharded/slurm-logs/merge.* 2>&1)"
for i in 1 2 3 4; do
    [[ $(job_state "${array_job}_$i") == COMPLETED ]] || fail "task $i: $(job_state "${array_job}_$i")"
    ls "$w"/small-sharded/slurm-logs/shard-$i-of-4.job-"${array_job}_$i".log >/dev/null || fail "no log of task $i"
done
same_outputs "$w/small-unsharded" "$w/small-sharded" 4
say "4-shard array + merge: identical to the unsharded run ($((SECONDS - started)) s)"

step="time-limited shards"
# A reduced study (positions x an orientation set) as 1 shard with --time=1 and
# --signal=B:USR1@20: slurmctld sends the warning at its first time-limit check (every
# 30 s) at most 30 s before it is due, so 10–40 s into each run, before the kill at
# 60–90 s. The shard's work is sized from this machine's speed to about 60 s of one
# core, so that at least one warning comes, whatever the machine: each must make the task
# checkpoint, requeue itself and resume, and the merge (afterany) wait for it. The
# unsharded reference runs meanwhile on the other core.
study_file "$w/calibrate.toml" calibrate 100 100 50 9 # 8,700 positions x 729
# The fastest of three runs (about 1 s each here): a busy moment must not make the
# shard's work too short to be stopped.
seconds=()
for k in 1 2 3; do
    t0=$EPOCHREALTIME
    "$bin" map "$w/calibrate.toml" --output "$w/calibrate" --threads 1 --quiet --no-plots --force ||
        fail "the calibration run failed"
    seconds+=("$t0" "$EPOCHREALTIME")
done
steps=$(python3 -c 'import sys; t = sys.argv[1:]
fastest = min(float(t[k + 1]) - float(t[k]) for k in range(0, len(t), 2))
print(max(12, min(80, round(9 * (60 / max(fastest, 0.01)) ** (1 / 3)))))' "${seconds[@]}")
study_file "$w/long.toml" long 100 100 50 "$steps"
say "time-limited shard: 8,700 positions x $steps^3 orientations"
"$bin" map "$w/long.toml" --output "$w/long-unsharded" --threads 1 --quiet --no-plots &
reference=$!
HEXAMAP_CPUS=1 submit "$w/long.toml" 1 "$w/long-sharded" -- --time=1 --signal=B:USR1@20
wait "$reference" || fail "the unsharded run failed"
reference=""
[[ $(wait_job "$merge_job" 240) == COMPLETED ]] ||
    fail "merge job $merge_job did not complete: $(cat "$w"/long-sharded/slurm-logs/merge.* 2>&1)"
t=${array_job}_1
[[ $(job_state "$t") == COMPLETED ]] || fail "the task: $(job_state "$t")"
restarts=$(scontrol -o show job "$t" | grep -o 'Restarts=[0-9]*' | cut -d= -f2)
log=$w/long-sharded/slurm-logs/shard-1-of-1.job-$t.log
stops=$(grep -c "requeueing job" "$log") || fail "the task was never stopped by the time-limit warning (too fast?): $(cat "$log")"
resumes=$(grep -c "restart [1-9][0-9]*, --resume" "$log") || fail "the task never resumed: $(cat "$log")"
((stops == restarts && resumes == restarts)) ||
    fail "$stops stops, $resumes resumes, Slurm counts $restarts restarts: $(cat "$log")"
grep "hexamap-slurm:" "$log" | sed 's/^/  | /'
same_outputs "$w/long-unsharded" "$w/long-sharded" 1
say "time-limited shard: stopped, requeued and resumed $restarts times, identical to the unsharded run ($((SECONDS - started)) s)"

step="cancelled shard"
# scancel stops a task for good: SIGTERM without the time-limit warning checkpoints
# hexamap, and the task must not requeue itself; the merge then refuses.
submit "$w/long.toml" 1 "$w/cancelled"
deadline=$((SECONDS + 60))
until [[ -f $w/cancelled/shard-1-of-1/.hexamap-checkpoint.json ]]; do
    ((SECONDS < deadline)) || fail "no checkpoint of the task within 60 s: $(job_state "${array_job}_1")"
    sleep 0.2
done
scancel "$array_job"
[[ $(wait_job "$merge_job" 60) == FAILED ]] || fail "merge job $merge_job did not fail"
t=${array_job}_1
[[ $(job_state "$t") == CANCELLED ]] || fail "the cancelled task is $(job_state "$t")"
scontrol -o show job "$t" | grep -q 'Restarts=0' || fail "the cancelled task was requeued"
say "cancelled shard: stayed cancelled, the merge refused ($((SECONDS - started)) s)"

step="failed shard"
# Shard 2 cannot make its folder (a file is in the way): it fails for good, and the merge
# (afterany) must run anyway and refuse, naming the shard, instead of pending forever.
mkdir -p "$w/broken"
touch "$w/broken/shard-2-of-2"
submit "$w/small.toml" 2 "$w/broken"
[[ $(wait_job "$merge_job" 60) == FAILED ]] || fail "merge job $merge_job did not fail"
[[ $(job_state "${array_job}_2") == FAILED ]] || fail "task 2: $(job_state "${array_job}_2")"
grep -q "shard 2" "$w"/broken/slurm-logs/merge.job-"$merge_job".log ||
    fail "the merge's refusal does not name shard 2: $(cat "$w"/broken/slurm-logs/merge.job-"$merge_job".log)"
say "failed shard: the merge ran and refused: $(grep -m1 'shard 2' "$w"/broken/slurm-logs/merge.job-"$merge_job".log)"
step="done"
