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
# Each task uses the cores Slurm gives it (--cpus-per-task, default 8 here) and writes
# into <output-folder>/shard-i-of-N/. A task that is preempted or times out is stopped
# by Slurm with SIGTERM: hexamap checkpoints, and requeued tasks continue with --resume.
# Re-running the script after a partial failure reruns only the shards without a
# finished shard.json. Set HEXAMAP_DRY_RUN=1 to print the sbatch commands instead,
# HEXAMAP_BIN to use a hexamap binary built elsewhere, HEXAMAP_CPUS for the cores a task.
set -euo pipefail

if [[ $# -lt 2 ]]; then
    sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'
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

cd "$(dirname "$0")/.."
if [[ -n ${HEXAMAP_BIN:-} ]]; then
    bin=$(realpath "$HEXAMAP_BIN")
else
    cargo build --release --quiet
    bin=$(realpath target/release/hexamap)
fi
out_args=()
[[ -n $output ]] && out_args=(--output "$output")

# Where the study writes (printed by hexamap; also where the Slurm logs go).
# As hexamap chooses it: [output] folder, else output/<name> (the study's top-level name,
# before any [section]), else output/<file name without .toml>.
folder=${output:-$(sed -n 's/^folder *= *"\(.*\)"/\1/p' "$study" | head -1)}
name=$(awk '/^[[:space:]]*\[/ { exit } match($0, /^name *= *"[^"]*"/) { sub(/^name *= *"/, ""); sub(/".*$/, ""); print; exit }' "$study")
folder=${folder:-output/${name:-$(basename "$study" .toml)}}
mkdir -p "$folder/slurm-logs"

# Shards already finished are not rerun.
todo=()
for ((i = 1; i <= shards; i++)); do
    [[ -f "$folder/shard-$i-of-$shards/shard.json" ]] || todo+=("$i")
done

run() {
    if [[ ${HEXAMAP_DRY_RUN:-0} == 1 ]]; then
        printf '%q ' "$@"
        echo
        echo "<job id>"
    else
        "$@"
    fi
}

dependency=()
if [[ ${#todo[@]} -gt 0 ]]; then
    list=$(IFS=,; echo "${todo[*]}")
    # --requeue and the signal give a preempted task the time to checkpoint; the task
    # resumes when a checkpoint is there and starts fresh otherwise.
    array_job=$(run sbatch --parsable --job-name=hexamap-shards --array="$list" \
        --cpus-per-task="${HEXAMAP_CPUS:-8}" --requeue --signal=B:TERM@120 \
        --output="$folder/slurm-logs/shard-%a.log" "${extra[@]}" \
        --wrap="set -e; s=\$SLURM_ARRAY_TASK_ID/$shards; \
if [ -f '$folder/shard-'\$SLURM_ARRAY_TASK_ID'-of-$shards/.hexamap-checkpoint.json' ]; then r=--resume; else r=--force; fi; \
exec '$bin' map '$study' ${out_args[*]} --shard \$s --threads \${SLURM_CPUS_PER_TASK:-1} \$r" | tail -1)
    dependency=(--dependency="afterok:$array_job")
    echo "submitted shards ${list} of $shards as job $array_job"
fi
merge_job=$(run sbatch --parsable --job-name=hexamap-merge "${dependency[@]}" \
    --output="$folder/slurm-logs/merge.log" "${extra[@]}" \
    --wrap="exec '$bin' merge '$study' ${out_args[*]} --force" | tail -1)
echo "submitted the merge as job $merge_job: outputs in $folder"
