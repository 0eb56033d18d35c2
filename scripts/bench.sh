#!/usr/bin/env bash
# End-to-end throughput of `hexamap map` on the `paper` preset, with 1 and 2 threads.
#
# Usage:
#   scripts/bench.sh [poses-per-axis]
#       One build (the working tree), one run of each case: compute only, CSV (every
#       column, and 8 metrics), HDF5 uncompressed and compressed (per pose), and a reduced
#       6-D study. Prints wall time, poses/s, output MB/s, CPU time (user + system, all
#       threads) and peak resident memory for each, and first the rate at which one thread
#       writes the output filesystem (4 MB blocks through the page cache, as the map writer
#       does): the most any output path can reach there. Default 100 poses per axis (1e6
#       poses a per-pose case, 30³ × 125 reduced).
#   scripts/bench.sh --against [REV] [--rounds N] [--cases LIST]
#       Side by side: builds REV (default 65a4c7c, the commit issue 16 starts from) in a git
#       worktree and the working tree, then runs REV's binary and this one interleaved
#       (A B, then B A, ...), N rounds (default 3, at least 3), on the cases of LIST
#       (comma-separated, default reduced,per-pose,hdf5-deflate-1,csv-8-metrics,dynamic):
#         reduced          24³ positions (x, y ±150 mm, z −550…−350 mm) × 125 orientations
#                          within ±10° (1.728 M poses), the reduced row's metrics only
#         per-pose         100³ poses (x, y ±250 mm, z −700…−300 mm), compute only
#         hdf5-deflate-1   the same poses, every column to map.h5 at deflate level 1
#         csv-8-metrics    the same poses, 8 metric columns to map.csv
#         dynamic          50³ poses of the same box with the dynamic map columns
#                          (tau_hold_max, tau_accel_max, tau_hold), compute only
#       each with 1 and 2 threads. Prints every run, then per case and thread count the
#       medians of wall and user CPU time for REV (A) and the working tree (B), peak RSS,
#       and the speed-ups A/B. The load average is printed before and after: the machine
#       should be quiet; compare ratios, not absolute times.
#
# "Compute only": a study may not have `formats = []` (refused since 4694fb2), so those
# cases write a CSV with the columns that are always there and no metric column
# (`columns = []`): every metric is still evaluated (the summary reads them), the file
# holds the pose, `reachable` and `status` (the reduced study: x, y, z).
#
# Environment:
#   BENCH_OUT=/dev/shm        writes the outputs to tmpfs (RAM), taking the disk out
#   CARGO_TARGET_DIR          where the working tree is built (default: target); REV is
#                             built in $CARGO_TARGET_DIR/against-<sha>/target from a
#                             worktree in $CARGO_TARGET_DIR/against-<sha>/src, both kept
#                             for the next run (the first build of a REV seeds its target
#                             dir with a copy of the working tree's dependencies)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
target=${CARGO_TARGET_DIR:-target}
case $target in /*) ;; *) target="$root/$target" ;; esac

against=""
rounds=3
cases="reduced,per-pose,hdf5-deflate-1,csv-8-metrics,dynamic"
n=100
while [ $# -gt 0 ]; do
    case $1 in
        --against)
            against=65a4c7c
            if [ $# -gt 1 ] && [ "${2#--}" = "$2" ]; then against=$2; shift; fi
            ;;
        --rounds) rounds=$2; shift ;;
        --cases) cases=$2; shift ;;
        -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
        *) n=$1 ;;
    esac
    shift
done
if [ -n "$against" ] && [ "$rounds" -lt 3 ]; then
    echo "bench.sh: --rounds $rounds: use at least 3 (medians of fewer say little)" >&2
    exit 2
fi

CARGO_TARGET_DIR=$target cargo build --release --quiet
bin=$target/release/hexamap
work=$(mktemp -d "${BENCH_OUT:-${TMPDIR:-/tmp}}/hexamap-bench.XXXXXX")
trap 'rm -rf "$work"' EXIT

grid() { # $1 = formats line, $2 = extra sections (optional), $3 = steps (default $n)
    local s=${3:-$n}
    cat <<TOML
version = 1
[robot]
use = "paper"
[sampler]
kind = "grid"
fixed = [0, 0, 0, 0, 0, 0]
[[sampler.axis]]
coordinate = "z"
from = -700
to = -300
steps = $s
[[sampler.axis]]
coordinate = "y"
from = -250
to = 250
steps = $s
[[sampler.axis]]
coordinate = "x"
from = -250
to = 250
steps = $s
${2:-}
[output]
$1
TOML
}

compute_only=$'formats = ["csv"]\ncolumns = []'
eight_metrics=$'formats = ["csv"]\ncolumns = ["det_jx_n", "cond", "in_band", "in_band_t", "in_band_r", "fe_min", "fcap_z", "stiff_z"]'
dynamics=$'[dynamics]\nmetrics = ["tau_hold_max", "tau_accel_max", "tau_hold"]\naccel_mps2 = 10.0'

# The reduced study of issue 16: 24³ positions, 125 orientations within ±10°.
reduced_issue16() {
    cat <<TOML
version = 1
[robot]
use = "paper"
[sampler]
kind = "grid"
fixed = [0, 0, 0, 0, 0, 0]
[[sampler.axis]]
coordinate = "z"
from = -550
to = -350
steps = 24
[[sampler.axis]]
coordinate = "y"
from = -150
to = 150
steps = 24
[[sampler.axis]]
coordinate = "x"
from = -150
to = 150
steps = 24
[orientations]
roll = [-10, 10, 5]
pitch = [-10, 10, 5]
yaw = [-10, 10, 5]
[output]
$compute_only
TOML
}

# One run: $1 = binary, $2 = study file, $3 = threads; prints "wall user system rss_kb bytes".
run_once() {
    rm -rf "$work/out"
    /usr/bin/time -f '%e %U %S %M' -o "$work/time" "$1" map "$2" --output "$work/out" --threads "$3" --quiet --no-plots
    local bytes
    bytes=$(du -sb "$work/out" | cut -f1)
    echo "$(cat "$work/time") $bytes"
}

if [ -z "$against" ]; then
    dd if=/dev/zero of="$work/dd" bs=4M count=256 2>&1 | tail -1 | sed 's/^/filesystem write, one thread: /'
    rm -f "$work/dd"
    printf '%-22s %7s %9s %12s %9s %9s %9s\n' case threads seconds poses/s MB/s CPU_s RSS_MB
    run() { # $1 = name, $2 = study text, $3 = poses
        echo "$2" > "$work/$1.toml"
        for threads in 1 2; do
            result=$(run_once "$bin" "$work/$1.toml" "$threads")
            read -r seconds user system rss_kb bytes <<< "$result"
            awk -v n="$1" -v t="$threads" -v s="$seconds" -v p="$3" -v b="$bytes" -v r="$rss_kb" -v c="$user" -v y="$system" \
                'BEGIN { printf "%-22s %7d %9.2f %12.0f %9.1f %9.2f %9.1f\n", n, t, s, p / s, b / s / 1e6, c + y, r / 1024 }'
        done
    }
    poses=$((n * n * n))
    run compute-only "$(grid "$compute_only")" "$poses"
    run csv "$(grid 'formats = ["csv"]')" "$poses"
    run csv-8-metrics "$(grid "$eight_metrics")" "$poses"
    run hdf5-uncompressed "$(grid $'formats = ["hdf5"]\ndeflate_level = 0')" "$poses"
    run hdf5-deflate-1 "$(grid $'formats = ["hdf5"]\ndeflate_level = 1')" "$poses"
    m=$((n * 3 / 10))
    reduced=$(grid "$compute_only" $'[orientations]\nroll = [-15, 15, 5]\npitch = [-15, 15, 5]\nyaw = [-15, 15, 5]' "$m")
    run reduced-6d-125 "$reduced" $((m * m * m * 125))
    exit 0
fi

# --against REV: build REV in its own worktree and target dir, then interleave.
sha=$(git rev-parse --verify --quiet "$against^{commit}") || {
    echo "bench.sh: --against $against: not a commit of this repository" >&2
    exit 2
}
short=${sha:0:7}
place=$target/against-$short
if ! git -C "$place/src" rev-parse --verify --quiet HEAD > /dev/null 2>&1 ||
    [ "$(git -C "$place/src" rev-parse HEAD)" != "$sha" ]; then
    rm -rf "$place/src"
    mkdir -p "$place"
    # --force: the folder may still be registered from an earlier run.
    git worktree add --quiet --force --detach "$place/src" "$sha"
fi
if [ ! -d "$place/target/release" ] && [ -d "$target/release/deps" ]; then
    mkdir -p "$place/target/release"
    cp -a "$target/release/deps" "$target/release/build" "$target/release/.fingerprint" "$place/target/release/"
fi
echo "building $short in $place/src ..." >&2
(cd "$place/src" && CARGO_TARGET_DIR=$place/target cargo build --release --quiet)
rev_bin=$place/target/release/hexamap

declare -A text
text[reduced]=$(reduced_issue16)
text[per-pose]=$(grid "$compute_only")
text[hdf5-deflate-1]=$(grid $'formats = ["hdf5"]\ndeflate_level = 1')
text[csv-8-metrics]=$(grid "$eight_metrics")
text[dynamic]=$(grid "$compute_only" "$dynamics" 50)
IFS=, read -r -a chosen <<< "$cases"
for c in "${chosen[@]}"; do
    if [ -z "${text[$c]+x}" ]; then
        echo "bench.sh: --cases: unknown case \"$c\" (use: ${!text[*]})" >&2
        exit 2
    fi
    echo "${text[$c]}" > "$work/$c.toml"
done

echo "A = $short ($rev_bin)"
echo "B = working tree ($(git describe --always --dirty), $bin)"
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
log=$work/runs
: > "$log"
printf '%-16s %7s %5s %3s %8s %8s %8s %8s\n' case threads round bin wall_s user_s sys_s RSS_MB
for round in $(seq 1 "$rounds"); do
    for c in "${chosen[@]}"; do
        for threads in 1 2; do
            # Alternate which binary goes first, so a drift in load favours neither.
            if [ $((round % 2)) -eq 1 ]; then order="A B"; else order="B A"; fi
            for which in $order; do
                if [ "$which" = A ]; then b=$rev_bin; else b=$bin; fi
                result=$(run_once "$b" "$work/$c.toml" "$threads")
                read -r wall user system rss_kb _ <<< "$result"
                echo "$c $threads $which $wall $user $system $rss_kb" >> "$log"
                printf '%-16s %7d %5d %3s %8.2f %8.2f %8.2f %8.1f\n' "$c" "$threads" "$round" "$which" \
                    "$wall" "$user" "$system" "$(awk -v r="$rss_kb" 'BEGIN { print r / 1024 }')"
            done
        done
    done
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
echo
echo "medians of $rounds rounds; speed-up = A / B (above 1: the working tree is faster)"
printf '%-16s %7s %8s %8s %8s %8s %8s %8s %8s %8s\n' case threads wall_A wall_B speedup user_A user_B speedup RSS_A RSS_B
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
for c in "${chosen[@]}"; do
    for threads in 1 2; do
        pick() { awk -v c="$c" -v t="$threads" -v w="$1" -v f="$2" '$1 == c && $2 == t && $3 == w { print $f }' "$log" | median; }
        wa=$(pick A 4) wb=$(pick B 4) ua=$(pick A 5) ub=$(pick B 5) ra=$(pick A 7) rb=$(pick B 7)
        awk -v c="$c" -v t="$threads" -v wa="$wa" -v wb="$wb" -v ua="$ua" -v ub="$ub" -v ra="$ra" -v rb="$rb" \
            'BEGIN { printf "%-16s %7d %8.2f %8.2f %7.2fx %8.2f %8.2f %7.2fx %8.1f %8.1f\n", c, t, wa, wb, wa / wb, ua, ub, ua / ub, ra / 1024, rb / 1024 }'
    done
done
