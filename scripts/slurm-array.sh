#!/usr/bin/env bash
# A hexamap study as a Slurm job array: N shards run as array tasks (each one
# `hexamap map <study> --shard i/N`), then one dependent job joins them with
# `hexamap merge`, giving exactly the outputs one unsharded run writes.
#
# Usage (on the cluster's login node, from the repository):
#   scripts/slurm-array.sh <study.toml> <shards> [output-folder] [-- extra sbatch options]
# e.g.
#   scripts/slurm-array.sh studies/overnight-6d.toml 32 /scratch/$USER/overnight -- --partition=short --time=01:00:00
#
# Each task writes into <output-folder>/shard-i-of-N/ with the cores it is given:
# HEXAMAP_CPUS (--cpus-per-task), by default the fewest CPUs a node of the partition has
# (sinfo; the --partition among the extra options, else the default one), at most 8, or 1
# when sinfo cannot tell; a --cpus-per-task among the extra options wins. 120 s before
# the time limit Slurm sends the task SIGUSR1 (--signal=B:USR1@120; another time: pass
# --signal=B:USR1@<seconds>): hexamap checkpoints and exits 3, and the task requeues
# itself (scontrol requeue) to continue with --resume; scancel stops it for good. The
# merge job waits for every task to end (afterany), requeued ones included, and refuses
# to merge while a shard is missing, naming it. Re-running the script reruns only the
# shards without a finished shard.json.
# Logs: <output-folder>/slurm-logs/, one file per job (never overwritten).
# HEXAMAP_BIN: a hexamap binary built elsewhere (default: cargo build --release here).
# HEXAMAP_DRY_RUN=1: print the sbatch commands instead of submitting them.

set -euo pipefail

if [[ $# -lt 2 ]]; then
    awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"
    exit 2
fi
study=$(realpath "$1")
shards=$2
shift 2
output=""
if [[ $# -gt 0 && $1 != "--" ]]; then
    output=$(realpath -m "$1")
    shift
fi
[[ ${1:-} == "--" ]] && shift
extra=("$@")
if ! [[ $shards =~ ^[1-9][0-9]*$ ]]; then
    echo "error: <shards> must be a positive whole number, got '$shards'" >&2
    exit 2
fi
dry=${HEXAMAP_DRY_RUN:-0}

cd "$(dirname "$0")/.."
if [[ -n ${HEXAMAP_BIN:-} ]]; then
    bin=$(realpath "$HEXAMAP_BIN")
else
    cargo build --release --quiet
    bin=$(realpath target/release/hexamap)
fi

# Where the study writes (printed by hexamap; also where the Slurm logs go).
# As hexamap chooses it: [output] folder, else output/<name> (the study's top-level name,
# before any [section]), else output/<file name without .toml>.
folder=${output:-$(sed -n 's/^folder *= *"\(.*\)"/\1/p' "$study" | head -1)}
name=$(awk '/^[[:space:]]*\[/ { exit } match($0, /^name *= *"[^"]*"/) { sub(/^name *= *"/, ""); sub(/".*$/, ""); print; exit }' "$study")
folder=${folder:-output/${name:-$(basename "$study" .toml)}}
[[ $dry == 1 ]] || mkdir -p "$folder/slurm-logs"

# The cores a task asks for: HEXAMAP_CPUS, else what every node of the partition offers
# (a request no node can meet pends forever with reason PartitionConfig).
max_cpus=8
partition=${SBATCH_PARTITION:-}
cpus_given=""
for ((k = 0; k < ${#extra[@]}; k++)); do
    case ${extra[k]} in
    --partition=*) partition=${extra[k]#--partition=} ;;
    -p?*) partition=${extra[k]#-p} ;;
    --partition | -p) partition=${extra[k + 1]:-} ;;
    --cpus-per-task* | -c*) cpus_given=1 ;;
    esac
done
partition=${partition%%,*}
cpus_option=()
if [[ -n $cpus_given ]]; then
    : # the sbatch options say it
elif [[ -n ${HEXAMAP_CPUS:-} ]]; then
    cpus=$HEXAMAP_CPUS
    if ! [[ $cpus =~ ^[1-9][0-9]*$ ]]; then
        echo "error: HEXAMAP_CPUS must be a positive whole number, got '$cpus'" >&2
        exit 2
    fi
else
    if [[ -z $partition ]]; then
        # The default partition is the one sinfo marks with '*'.
        partition=$(sinfo -h -o %P 2>/dev/null | sed -n 's/\*$//p' | head -1) || partition=""
    fi
    offered=""
    if [[ -n $partition ]]; then
        offered=$(sinfo -h -N -p "$partition" -o %c 2>/dev/null | tr -dc '0-9\n' | sort -n | head -1) || offered=""
    fi
    if [[ $offered =~ ^[1-9][0-9]*$ ]]; then
        cpus=$((offered < max_cpus ? offered : max_cpus))
        echo "each task asks for $cpus CPUs (partition '$partition' offers $offered a node; at most $max_cpus; HEXAMAP_CPUS to change)"
    else
        cpus=1
        echo "each task asks for 1 CPU: sinfo could not tell what partition '${partition:-(default)}' offers (HEXAMAP_CPUS to change)"
    fi
fi
[[ -n $cpus_given ]] || cpus_option=(--cpus-per-task="$cpus")

# Dry run: print each sbatch command on stdout (fd 3) and pretend it gave a job id.
exec 3>&1
submit() {
    if [[ $dry == 1 ]]; then
        printf '%q ' "$@" >&3
        echo >&3
        echo "<${2#--job-name=} job id>"
    else
        "$@" | tail -1
    fi
}
# A word quoted for /bin/sh (the --wrap script runs under it): '…' with ' as '\''.
q() { printf "'%s'" "${1//\'/\'\\\'\'}"; }

out_args=""
[[ -n $output ]] && out_args="--output $(q "$output")"

# Shards already finished are not rerun.
todo=()
for ((i = 1; i <= shards; i++)); do
    [[ -f "$folder/shard-$i-of-$shards/shard.json" ]] || todo+=("$i")
done

# One array task. hexamap runs as a child of the batch shell, which Slurm warns with
# SIGUSR1 120 s before the time limit (--signal=B:USR1@120, the batch shell only). The
# shell passes it on as SIGTERM: hexamap checkpoints and exits 3 ("stopped, resumable"),
# and the task requeues itself, to start again with --resume (also when the warning came
# before hexamap could catch it). A plain SIGTERM (scancel; Slurm's own preemption, which
# requeues the job itself) is passed on too, without a requeue: a cancelled task stays
# cancelled. Any other failure ends the task FAILED, and the merge names the shard.
read -r -d '' task <<EOF || true
i=\$SLURM_ARRAY_TASK_ID
if [ -f $(q "$folder")/shard-\$i-of-$shards/.hexamap-checkpoint.json ]; then r=--resume; else r=--force; fi
echo "hexamap-slurm: shard \$i/$shards, job \$SLURM_JOB_ID, restart \${SLURM_RESTART_COUNT:-0}, \$r, on \$(hostname) at \$(date -u +%FT%TZ)"
warned=0
trap 'warned=1; echo "hexamap-slurm: time-limit warning at \$(date -u +%FT%TZ)"; kill -TERM \$pid 2>/dev/null' USR1
trap 'kill -TERM \$pid 2>/dev/null' TERM
$(q "$bin") map $(q "$study") $out_args --shard \$i/$shards --threads \${SLURM_CPUS_PER_TASK:-1} \$r &
pid=\$!
wait \$pid; rc=\$?
while kill -0 \$pid 2>/dev/null; do wait \$pid; rc=\$?; done
if [ \$warned = 1 ] && [ \$rc -ne 0 ]; then
    echo "hexamap-slurm: shard \$i stopped (exit \$rc), requeueing job \$SLURM_JOB_ID at \$(date -u +%FT%TZ)"
    scontrol requeue \$SLURM_JOB_ID && exit 0
    echo "hexamap-slurm: scontrol requeue failed: rerun scripts/slurm-array.sh to resubmit the shard" >&2
fi
exit \$rc
EOF

dependency=()
if [[ ${#todo[@]} -gt 0 ]]; then
    list=$(IFS=,; echo "${todo[*]}")
    array_job=$(submit sbatch --job-name=hexamap-shards --parsable --array="$list" \
        "${cpus_option[@]}" --requeue --signal=B:USR1@120 --open-mode=append \
        --output="$folder/slurm-logs/shard-%a-of-$shards.job-%A_%a.log" "${extra[@]}" \
        --wrap="$task")
    # afterany, not afterok: a task that failed for good must not leave the merge pending
    # forever (DependencyNeverSatisfied); the merge itself refuses missing shards. A task
    # that requeued itself is pending again, not ended, so the merge waits for it.
    dependency=(--dependency="afterany:${array_job%%;*}")
    echo "submitted shards ${list} of $shards as job $array_job"
fi
merge_job=$(submit sbatch --job-name=hexamap-merge --parsable "${dependency[@]}" \
    --output="$folder/slurm-logs/merge.job-%j.log" "${extra[@]}" \
    --wrap="exec $(q "$bin") merge $(q "$study") $out_args --force")
echo "submitted the merge as job $merge_job: outputs in $folder"
