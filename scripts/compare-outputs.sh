#!/usr/bin/env bash
# Before/after check of hexamap's outputs: two builds run the same jobs and every output
# must be the same. For refactors that must not change behaviour.
#
# Usage: scripts/compare-outputs.sh [--against REV] [--new REV] [--keep]
#   --against REV  the "old" side: a commit, built in a git worktree (default 841379e)
#   --new REV      the "new" side: a commit too (default: this working tree, as it is)
#   --keep         leave the worktrees and both output folders, and say where
# Environment: CARGO_TARGET_DIR (default target/ of this repository) is shared by every
# build, so dependencies compile once; COMPARE_DIR (default target/compare) holds the
# worktrees, the built binaries (a commit's is kept and reused by later runs) and the
# outputs. Exit 0 when everything is the same, 1 when something differs or fails, 2 on
# a usage or build error.
#
# What runs (through each binary, with the same absolute paths on both sides, so paths
# printed or written into the outputs compare equal):
# - every study of studies/*.toml, as its kind says: `kind = "dynamics"` (or a
#   [trajectory]) runs `dynamics <study>`, an [atlas] table `atlas`, a [sampler] `map`,
#   `kind = "design"` nothing (see below where the kinds are read); anything else is an
#   error. `--output DIR --force --quiet` and `--threads 2` (map and
#   atlas). A study too long to run whole runs one shard of itself instead (table
#   `shards` below: the same writers on a few seconds' worth of rows); any other study
#   stopping after $STUDY_TIMEOUT s is a failure;
# - a few extra studies written here for what the shipped ones leave out (random, Sobol
#   and list samplers, the stewartjs preset, elbow-in, f32, selected columns, split CSV,
#   a reduced map with HDF5), and a shard run + `merge`;
# - the other commands with fixed arguments: pose (text, --json, an unreachable pose),
#   fk (one that does not converge), robot show/list, dynamics of one state and of a --to
#   motion, plot, plot-fig3, plot-dynamics.
# What is compared, per job: its exit status, stdout and stderr, and the list of files it
#   wrote (hidden ones included); every file byte for byte (cmp: CSV, JSON, the copied
#   study.toml, report.html, PNG, SVG), except:
# - HDF5 files (.h5), which are compared by scripts/compare_h5.py (h5py + numpy, an
#   independent reader): the same groups and datasets, each with the same datatype,
#   shape, chunking, filters (shuffle, deflate level) and fill value, and bitwise the same
#   values (NaN equals NaN, -0 differs from +0), and every attribute bit for bit but those
#   of IGNORED_H5_ATTRIBUTES below;
# - shard.json, compared without its start_time_unix_s value (the time the shard started);
# - dynamics CSVs (dynamics.csv, a --to motion's file and stdout), compared as values by
#   scripts/compare_csv_values.py: since the one CSV writer (c83200c) their floats are
#   written in the shortest round-trip form like every other CSV (`0.0` for `0`), the one
#   intended change; every value must still read back with the same bits.
# What is ignored, and why (found by running one binary twice, and two builds of one
# commit: nothing else differed; pictures and reports are drawn with a compiled-in font
# and come out byte-identical run after run, and no report embeds a time):
# - start_time_unix_s, end_time_unix_s (HDF5 root attributes, and the former in
#   shard.json): the wall-clock time of the run;
# - git_revision (HDF5 root attribute): the commit the binary was built from, different
#   by construction between two commits. Nothing hexamap writes names the host.
# Not compared: timings printed without --quiet (every job here runs quiet), and the
# stored bytes of compressed HDF5 chunks (the values they hold are).
set -euo pipefail

BASELINE=841379e
STUDY_TIMEOUT=300
# HDF5 attributes whose values depend on the run or the build, not on the behaviour.
IGNORED_H5_ATTRIBUTES=(
    start_time_unix_s # when the run started (also in shard.json, stripped there)
    end_time_unix_s   # when the run ended
    git_revision      # the commit the binary was built from
)
# Studies too long to run whole (overnight-6d: 8.5 h): the shard run instead. Shard k of
# N holds chunks [k-1, k)*C/N of the C chunks; overnight-6d has C = 15139 chunks of 64
# positions (each over 68,921 orientations), so 5370/15139 is chunk 5369: x from -450 to
# 180 mm at y = 0, z = -450 mm, all reachable at some orientation; about 6 s here.
declare -A shards=(
    [overnight-6d]=5370/15139
)

usage() { # EXIT_CODE: the usage lines of the header, on stdout for --help, else stderr
    if (($1 == 0)); then sed -n '5,13s/^# \{0,1\}//p' "$0"; else sed -n '5,13s/^# \{0,1\}//p' "$0" >&2; fi
    exit "$1"
}
against=$BASELINE new="" keep=false
while (($#)); do
    case $1 in
        --against) (($# >= 2)) || usage 2; against=$2; shift 2 ;;
        --new) (($# >= 2)) || usage 2; new=$2; shift 2 ;;
        --keep) keep=true; shift ;;
        -h | --help) usage 0 ;;
        *) echo "compare-outputs.sh: unknown argument '$1'" >&2; usage 2 ;;
    esac
done

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
compare_h5=$repo/scripts/compare_h5.py
compare_csv=$repo/scripts/compare_csv_values.py
target=${CARGO_TARGET_DIR:-$repo/target}
cache=${COMPARE_DIR:-$repo/target/compare}
work=$cache/run
mkdir -p "$cache"
cache=$(cd "$cache" && pwd) work=$cache/run
python3 -c 'import h5py, numpy' 2>/dev/null ||
    { echo "compare-outputs.sh: needs h5py and numpy (bash scripts/setup.sh)" >&2; exit 2; }

worktrees=()
cleanup() {
    if ! $keep; then
        for wt in "${worktrees[@]}"; do git -C "$repo" worktree remove --force "$wt" || true; done
        rm -rf "$work"
    fi
}
trap cleanup EXIT

# build SIDE [REV]: builds REV (in a worktree) or this working tree, release profile, and
# copies the binary out of the shared target dir at once, to $built (named hexamap, as
# the name shows in messages).
build() {
    local side=$1 rev=${2-} hash short dir bin
    if [[ -n $rev ]]; then
        hash=$(git -C "$repo" rev-parse --verify --quiet "$rev^{commit}") ||
            { echo "compare-outputs.sh: no commit '$rev'" >&2; exit 2; }
        short=$(git -C "$repo" rev-parse --short=12 "$hash")
        bin=$cache/bin/$side-$hash/hexamap
        if [[ -x $bin ]]; then
            echo "$side: $rev = $short, built before: $bin"
            built=$bin
            return
        fi
        dir=$cache/worktree-$side-$short
        if [[ -e $dir ]]; then git -C "$repo" worktree remove --force "$dir" || rm -rf "$dir"; fi
        git -C "$repo" worktree prune
        git -C "$repo" worktree add --detach --quiet "$dir" "$hash"
        worktrees+=("$dir")
        echo "$side: building $rev = $short in $dir"
    else
        dir=$repo
        short=$(git -C "$repo" rev-parse --short=12 HEAD)
        bin=$cache/bin/$side-worktree/hexamap
        echo "$side: building this working tree ($dir, HEAD $short)"
    fi
    (cd "$dir" && CARGO_TARGET_DIR=$target cargo build --release --quiet) ||
        { echo "compare-outputs.sh: the build of $side failed" >&2; exit 2; }
    mkdir -p "$(dirname "$bin")"
    cp "$target/release/hexamap" "$bin.partial"
    # Another build into the shared target dir could have replaced the binary since.
    local revision
    revision=$(revision_of "$bin.partial")
    if [[ $revision == unknown ]]; then
        echo "warning: cannot tell which commit $target/release/hexamap was built from (no git_revision in its maps)" >&2
    elif [[ $revision != "$short" ]]; then
        echo "compare-outputs.sh: $target/release/hexamap was built from '$revision', not $short (another build into $target since?): run again" >&2
        exit 2
    fi
    mv "$bin.partial" "$bin"
    built=$bin
}

# revision_of BINARY: the git revision it was built from, as its HDF5 maps record it.
revision_of() {
    local dir=$cache/probe
    rm -rf "$dir"
    mkdir -p "$dir"
    printf '%s\n' 'version = 1' '[robot]' 'use = "paper"' '[sampler]' 'kind = "path"' \
        'from = [0, 0, -450, 0, 0, 0]' 'to = [10, 0, -450, 0, 0, 0]' 'points = 2' \
        '[output]' 'formats = ["hdf5"]' >"$dir/probe.toml"
    "$1" map "$dir/probe.toml" --output "$dir/out" --quiet --no-plots --threads 1 >/dev/null 2>&1 &&
        python3 -c 'import sys, h5py; print(h5py.File(sys.argv[1], "r").attrs["git_revision"])' \
            "$dir/out/map.h5" 2>/dev/null || echo "unknown"
    rm -rf "$dir"
}

# The kind of a study file: map, atlas or dynamics (from its keys), or unknown.
study_kind() {
    python3 - "$1" <<'PY'
import sys, tomllib
with open(sys.argv[1], "rb") as f:
    study = tomllib.load(f)
if study.get("kind") == "dynamics" or "trajectory" in study:
    print("dynamics")
elif study.get("kind") == "design":
    print("design")
elif "kind" in study:
    print(f"unknown (kind = {study['kind']!r})")
elif "atlas" in study:
    print("atlas")
elif "sampler" in study:
    print("map")
else:
    print("unknown (no [sampler], [atlas] or kind)")
PY
}

# The extra studies, written into $work/extra (the same absolute path for both sides).
write_extra_studies() {
    local dir=$work/extra
    mkdir -p "$dir"
    cat >"$dir/random-f32.toml" <<'TOML'
version = 1
name = "random-f32"
[robot]
use = "paper"
[sampler]
kind = "random"
low = [-300, -300, -700, -10, -10, -10]
high = [300, 300, -300, 10, 10, 10]
count = 10000
seed = 7
[output]
formats = ["csv", "hdf5"]
precision = "f32"
columns = ["cond", "det_jx_n", "fe_min", "singularity"]
[output.csv]
split = true
part_rows = 3000
TOML
    cat >"$dir/sobol-stewartjs.toml" <<'TOML'
version = 1
name = "sobol-stewartjs"
[robot]
use = "stewartjs"
[sampler]
kind = "sobol"
low = [-40, -40, 90, -10, -10, -10]
high = [40, 40, 150, 10, 10, 10]
count = 5000
seed = 3
[output]
formats = ["csv", "hdf5"]
TOML
    printf '%s\n' x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg 0,0,-450,0,0,0 150,0,-350,0,0,0 \
        0,0,-1200,0,0,0 20,-10,-440,3,-2,5 >"$dir/poses.csv"
    cat >"$dir/list-elbow-in.toml" <<'TOML'
version = 1
name = "list-elbow-in"
[robot]
use = "paper"
mode = "elbow-in"
[sampler]
kind = "list"
file = "poses.csv"
[output]
formats = ["csv", "hdf5"]
TOML
}

# step JOB ARGS...: runs the side's binary with ARGS in the job's folder, appending its
# stdout, stderr and exit status to the job's files.
step() {
    local job=$1
    shift
    if [[ ! -d $stage/$job ]]; then
        mkdir -p "$stage/$job"
        [[ -n ${listed[$job]-} ]] || { listed[$job]=1; order+=("$job"); }
    fi
    local rc=0
    (cd "$stage/$job" && timeout "$STUDY_TIMEOUT" "$bin" "$@" >>stdout 2>>stderr) || rc=$?
    echo "$* -> exit $rc" >>"$stage/$job/status"
}

# The jobs, in order (later ones read earlier outputs of the same side).
jobs_of_side() {
    local study name kind
    for study in "$repo"/studies/*.toml; do
        name=$(basename "$study" .toml)
        kind=${kinds[$name]}
        case $kind in
            map) step "$name" map "$study" --output "$stage/$name/out" --force --quiet --threads 2 \
                ${shards[$name]:+--shard "${shards[$name]}"} ;;
            atlas) step "$name" atlas "$study" --output "$stage/$name/out" --force --quiet --threads 2 ;;
            dynamics) step "$name" dynamics "$study" --output "$stage/$name/out" --force --quiet ;;
        esac
    done
    local extra=$work/extra
    for study in "$extra"/*.toml; do
        name=extra-$(basename "$study" .toml)
        step "$name" map "$study" --output "$stage/$name/out" --force --quiet --threads 2
    done
    step extra-paper-dexterous-hdf5 map "$repo/studies/paper-dexterous.toml" --formats csv,hdf5 \
        --output "$stage/extra-paper-dexterous-hdf5/out" --force --quiet --threads 2
    local dm=$repo/studies/paper-dynamic-map.toml out=$stage/merge/out
    step merge map "$dm" --shard 1/3 --output "$out" --force --quiet --threads 2
    step merge map "$dm" --shard 3/3 --output "$out" --force --quiet --threads 2
    step merge map "$dm" --shard 2/3 --output "$out" --force --quiet --threads 2
    step merge merge "$dm" --output "$out" --force --quiet

    local home=0,0,-450,0,0,0 off=150,0,-350,0,0,0 tilted=20,-10,-440,3,-2,5 far=0,0,-1200,0,0,0
    step pose-home pose --robot paper --pose "$home"
    step pose-home-json pose --robot paper --pose "$home" --json
    step pose-offset pose --robot paper --pose "$off"
    step pose-offset-json pose --robot paper --pose "$off" --json
    step pose-tilted-options pose --robot paper --pose "$tilted" --mode elbow-in --length 250 \
        --band 0.2,5 --ti-threshold 0.01 --det-threshold 1e-5 --cond-threshold 1e4
    step pose-unreachable pose --robot paper --pose "$far"
    step pose-unreachable-json pose --robot paper --pose "$far" --json
    step pose-stewartjs-json pose --robot stewartjs --pose 5,-3,125,2,1,-4 --json
    local theta=35.49,35.49,35.49,35.49,35.49,35.49
    step fk fk --robot paper --theta "$theta"
    step fk-json fk --robot paper --theta "$theta" --json
    step fk-guess fk --robot paper --theta 30,40,35,38,33,36 --guess 10,0,-440,1,0,0 --json
    step fk-no-convergence fk --robot paper --theta "$theta" --max-iterations 1
    step robot-show-paper robot show paper
    step robot-show-paper-toml robot show paper --toml
    step robot-show-stewartjs-toml robot show stewartjs --toml
    step robot-list robot list
    local twist=500,-300,200,30,-20,40 accel=8000,5000,-3000,500,300,-400
    step dynamics-rest dynamics --robot paper --pose "$home"
    step dynamics-state dynamics --robot paper --pose "$tilted" --twist "$twist" --accel "$accel" --check
    step dynamics-state-json dynamics --robot paper --pose "$tilted" --twist "$twist" --accel "$accel" \
        --check --json
    step dynamics-wrench-json dynamics --robot paper --pose "$home" --wrench 0,0,-20,0,1,0 --json
    step dynamics-unreachable dynamics --robot paper --pose "$far"
    step dynamics-to dynamics --robot paper --pose "$home" --to 150,0,-400,0,0,20 --duration 0.3 \
        --samples 301 --check
    step dynamics-to dynamics --robot paper --pose "$home" --to 50,0,-400,0,0,0 --duration 0.5 \
        --output t.csv
    local slice=$stage/paper-slice/out
    step plot plot "$slice" --metric cond --axes x,z --at y=0 \
        --atlas "$stage/paper-atlas/out/atlas.csv" --output cond.svg
    step plot plot "$slice/map.h5" --metric eig1 --output eig1.png
    step plot plot "$stage/paper-dynamic-map/out/map.csv" --metric tau_hold_max_nm --output tau.png
    step plot plot "$stage/paper-dexterous/out" --metric in_band_fraction --output dexterous.svg \
        --size 640x480
    step plot-fig3 plot-fig3 "$repo/studies/paper-fig3.toml" --at 0,150,193 --view -75,22 \
        --formats png,svg --output fig3
    step plot-dynamics plot-dynamics "$stage/dynamics-to/t.csv" --formats png,svg --output to
    step plot-dynamics plot-dynamics "$stage/paper-dynamics/out/dynamics.csv" --formats svg \
        --output study --torques-size 800x500
}

run_side() { # SIDE BINARY: all the jobs, in $work/stage, then moved to $work/SIDE
    local side=$1
    bin=$2 stage=$work/stage
    rm -rf "$stage"
    mkdir -p "$stage"
    jobs_of_side
    mv "$stage" "$work/$side"
}

# compare_file OLD NEW: prints why they differ (nothing when they are the same).
compare_file() {
    local a=$1 b=$2 ignore=() name out rc=0
    name=$(basename "$a")
    case $name in
        *.h5)
            for attr in "${IGNORED_H5_ATTRIBUTES[@]}"; do ignore+=(--ignore-attr "$attr"); done
            out=$(python3 "$compare_h5" "$a" "$b" "${ignore[@]}" 2>&1) || rc=$?
            ((rc == 0)) || echo "${out:-compare_h5.py failed with exit $rc}"
            ;;
        dynamics.csv | t.csv | stdout)
            # Dynamics CSVs (a study's dynamics.csv, a --to motion's file or stdout) are
            # written by the one CSV writer since the column table (c83200c): floats in
            # the shortest round-trip form, `0.0` where the older to_string() wrote `0`.
            # Against a build before it they are compared as values, bitwise.
            if cmp -s "$a" "$b"; then return; fi
            if [[ $(head -c 4 "$a") == "t_s," ]]; then
                python3 "$compare_csv" "$a" "$b" || true
                return
            fi
            compare_bytes "$a" "$b"
            ;;
        shard.json)
            local strip='s/"start_time_unix_s":[-+0-9.eE]*/"start_time_unix_s":_/'
            cmp -s <(sed "$strip" "$a") <(sed "$strip" "$b") || echo "differs (start time aside)"
            ;;
        *)
            compare_bytes "$a" "$b"
            ;;
    esac
}

# compare_bytes OLD NEW: where two files differ, with the lines, or nothing.
compare_bytes() {
    local a=$1 b=$2 where line
    if where=$(cmp "$a" "$b" 2>&1); then return; fi
    where=${where//"$a"/old}
    echo "${where//"$b"/new}"
    line=$(grep -o 'line [0-9]*' <<<"$where" | grep -o '[0-9]*' || true)
    if [[ -n $line ]] && grep -Iq . "$a"; then
        echo "old: $(sed -n "${line}p" "$a" | cut -c1-160)"
        echo "new: $(sed -n "${line}p" "$b" | cut -c1-160)"
    fi
}

compare_job() { # JOB MUST_SUCCEED: prints its line; returns 1 when it is not the same
    local job=$1 must_succeed=$2 old=$work/old/$1 new=$work/new/$1 files=() details=""
    local f why
    if ! diff -q <(cd "$old" && find . \( -type f -o -type l \) | sort) \
        <(cd "$new" && find . \( -type f -o -type l \) | sort) >/dev/null; then
        while read -r f; do files+=("${f#./} (only old)"); done < <(cd "$old" && find . \( -type f -o -type l \) | sort |
            comm -23 - <(cd "$new" && find . \( -type f -o -type l \) | sort))
        while read -r f; do files+=("${f#./} (only new)"); done < <(cd "$new" && find . \( -type f -o -type l \) | sort |
            comm -23 - <(cd "$old" && find . \( -type f -o -type l \) | sort))
    fi
    while read -r f; do
        [[ -e $new/$f ]] || continue
        why=$(compare_file "$old/$f" "$new/$f")
        if [[ -n $why ]]; then
            files+=("${f#./}")
            details+=$(sed "s|^|      ${f#./}: |" <<<"$why")$'\n'
        fi
    done < <(cd "$old" && find . -type f | sort)
    local label=$job
    if [[ -n ${kinds[$job]-} ]]; then
        label="$job (${kinds[$job]}${shards[$job]:+, shard ${shards[$job]} only: too long whole})"
    fi
    if ((${#files[@]})); then
        local joined
        printf -v joined '%s, ' "${files[@]}"
        printf '%-34s DIFFERENT: file %s\n' "$label" "${joined%, }"
        printf '%s' "$details"
        return 1
    fi
    if $must_succeed && grep -qv ' -> exit 0$' "$old/status"; then
        local failed
        failed=$(grep -v ' -> exit 0$' "$old/status" | head -1)
        [[ $failed == *' -> exit 124' ]] && failed+=" (timed out after $STUDY_TIMEOUT s: give it a shard in the table)"
        printf '%-34s FAILED on both sides: %s\n' "$label" "$failed"
        sed -n '1,3s/^/      stderr: /p' "$old/stderr"
        return 1
    fi
    printf '%-34s same\n' "$label"
}

# The kinds of the shipped studies, before building anything.
declare -A kinds=()
for study in "$repo"/studies/*.toml; do
    name=$(basename "$study" .toml)
    kinds[$name]=$(study_kind "$study")
    case ${kinds[$name]} in
        map | atlas | dynamics) ;;
        # Its run times and thread count are in its summary, and builds before 74a5599 have
        # no `design`: its determinism is tested instead (tests/it/design.rs).
        design) echo "compare-outputs.sh: $name: a design study, not compared" ;;
        *) echo "compare-outputs.sh: $study: ${kinds[$name]}: cannot tell how to run it" >&2; exit 2 ;;
    esac
done

build old "$against"
old_bin=$built
if [[ -n $new ]]; then build new "$new"; else build new; fi
new_bin=$built

declare -A listed=()
order=()
started=$SECONDS
rm -rf "$work"
mkdir -p "$work"
write_extra_studies
run_side old "$old_bin"
run_side new "$new_bin"
echo "ran both sides in $((SECONDS - started)) s; comparing old = ${against} and new = ${new:-the working tree}"

status=0
for job in "${order[@]}"; do
    if [[ ! -d $work/old/$job || ! -d $work/new/$job ]]; then
        printf '%-34s DIFFERENT: the job ran on one side only\n' "$job"
        status=1
        continue
    fi
    must_succeed=false
    [[ -n ${kinds[$job]-} || $job == extra-* || $job == merge ]] && must_succeed=true
    compare_job "$job" "$must_succeed" || status=1
done
echo "done in $((SECONDS - started)) s after the builds: $( ((status == 0)) && echo "everything is the same" || echo "some outputs DIFFER")"
if $keep; then
    echo "kept: old outputs $work/old, new outputs $work/new${worktrees[*]:+, worktrees ${worktrees[*]}}"
fi
exit $status
