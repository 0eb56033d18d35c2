#!/usr/bin/env bash
# End-to-end throughput of `hexamap map` on the `paper` preset, with 1 and 2 threads:
# compute only, CSV (every column, and 8 metrics), HDF5 uncompressed and compressed (per
# pose), and a reduced 6-D study.
# Prints wall time, poses/s, output MB/s, CPU time (user + system, all threads) and peak
# resident memory for each, and first the rate at which one thread writes the output
# filesystem (4 MB blocks through the page cache, as the map writer does): the most any
# output path can reach there.
# Usage: scripts/bench.sh [poses-per-axis]   (default 100: 1e6 poses per-pose runs)
#   BENCH_OUT=/dev/shm scripts/bench.sh     writes the outputs to tmpfs (RAM), taking
#                                           the disk out of the figures
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-100}
cargo build --release --quiet
bin=target/release/hexamap
work=$(mktemp -d "${BENCH_OUT:-${TMPDIR:-/tmp}}/hexamap-bench.XXXXXX")
trap 'rm -rf "$work"' EXIT

grid() { # $1 = formats line, $2 = extra sections (optional)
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
steps = $n
[[sampler.axis]]
coordinate = "y"
from = -250
to = 250
steps = $n
[[sampler.axis]]
coordinate = "x"
from = -250
to = 250
steps = $n
${2:-}
[output]
$1
TOML
}

dd if=/dev/zero of="$work/dd" bs=4M count=256 2>&1 | tail -1 | sed 's/^/filesystem write, one thread: /'
rm -f "$work/dd"
printf '%-22s %7s %9s %12s %9s %9s %9s\n' case threads seconds poses/s MB/s CPU_s RSS_MB
run() { # $1 = name, $2 = study text, $3 = poses
    echo "$2" > "$work/$1.toml"
    for threads in 1 2; do
        rm -rf "$work/out"
        /usr/bin/time -f '%e %M %U %S' -o "$work/time" "$bin" map "$work/$1.toml" --output "$work/out" --threads "$threads" --quiet --no-plots
        read -r seconds rss_kb user system < "$work/time"
        bytes=$(du -sb "$work/out" | cut -f1)
        awk -v n="$1" -v t="$threads" -v s="$seconds" -v p="$3" -v b="$bytes" -v r="$rss_kb" -v c="$user" -v y="$system" \
            'BEGIN { printf "%-22s %7d %9.2f %12.0f %9.1f %9.2f %9.1f\n", n, t, s, p / s, b / s / 1e6, c + y, r / 1024 }'
    done
}

poses=$((n * n * n))
run compute-only "$(grid 'formats = []')" "$poses"
run csv "$(grid 'formats = ["csv"]')" "$poses"
run csv-8-metrics "$(grid $'formats = ["csv"]\ncolumns = ["det_jx_n", "cond", "in_band", "in_band_t", "in_band_r", "fe_min", "fcap_z", "stiff_z"]')" "$poses"
run hdf5-uncompressed "$(grid $'formats = ["hdf5"]\ndeflate_level = 0')" "$poses"
run hdf5-deflate-1 "$(grid $'formats = ["hdf5"]\ndeflate_level = 1')" "$poses"
m=$((n * 3 / 10))
reduced=$(grid 'formats = ["csv"]' $'[orientations]\nroll = [-15, 15, 5]\npitch = [-15, 15, 5]\nyaw = [-15, 15, 5]' | sed "s/steps = $n/steps = $m/")
run reduced-6d-125 "$reduced" $((m * m * m * 125))
