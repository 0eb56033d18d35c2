#!/usr/bin/env bash
# What a design run costs beyond the poses it evaluates: `hexamap design` on
# studies/paper-design.toml against `hexamap map` of a reduced study of the same robot
# and orientations (about 1 M poses, one small CSV column written), interleaved, 1 and
# 2 threads.
# Prints, per thread count, the medians over the rounds of: design evaluations per
# second, the poses per second inside the design run (design-summary.json's
# `poses_evaluated` over its wall time), the map's poses per second, and their ratio: 1
# means the search, the study building and the folds cost nothing beside the kernel.
# Usage: scripts/bench-design.sh [rounds]   (default 3)
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-3}
cargo build --release --quiet
bin=${CARGO_TARGET_DIR:-target}/release/hexamap
work=$(mktemp -d "${TMPDIR:-/tmp}/hexamap-bench-design.XXXXXX")
trap 'rm -rf "$work"' EXIT
cat > "$work/map.toml" <<'TOML'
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
steps = 63
[[sampler.axis]]
coordinate = "y"
from = -150
to = 150
steps = 63
[[sampler.axis]]
coordinate = "x"
from = -150
to = 150
steps = 63
[orientations]
roll = [-5, 5, 2]
pitch = [-5, 5, 2]
[output]
formats = ["csv"]
columns = ["cond_max"]   # one small column: the time is the evaluation's
TOML
map_poses=$((63 * 63 * 63 * 4))
printf '%-8s %5s %12s %16s %14s %7s\n' threads round designs/s design_poses/s map_poses/s ratio
for threads in 1 2; do
    for round in $(seq "$rounds"); do
        "$bin" design studies/paper-design.toml --output "$work/design" --force --quiet --threads "$threads"
        read -r seconds poses designs < <(python3 -c "import json,sys; s=json.load(open(sys.argv[1])); print(s['seconds'], s['poses_evaluated'], s['evaluations'])" "$work/design/design-summary.json")
        start=$(date +%s.%N)
        "$bin" map "$work/map.toml" --output "$work/map" --force --quiet --no-plots --threads "$threads"
        end=$(date +%s.%N)
        awk -v t="$threads" -v r="$round" -v s="$seconds" -v p="$poses" -v d="$designs" -v m="$map_poses" -v a="$start" -v b="$end" \
            'BEGIN { mp = m / (b - a); dp = p / s; printf "%-8d %5d %12.1f %16.0f %14.0f %7.3f\n", t, r, d / s, dp, mp, dp / mp }'
    done
done | tee "$work/rows"
echo "medians:"
for threads in 1 2; do
    awk -v t="$threads" 'BEGIN { n = 0 } $1 == t { d[n] = $3; p[n] = $4; m[n] = $5; r[n] = $6; n++ }
        function median(a, n,   i, j, x) { for (i = 0; i < n; i++) for (j = i + 1; j < n; j++) if (a[j] < a[i]) { x = a[i]; a[i] = a[j]; a[j] = x }; return a[int(n / 2)] }
        END { printf "%-8d %5s %12.1f %16.0f %14.0f %7.3f\n", t, "med", median(d, n), median(p, n), median(m, n), median(r, n) }' "$work/rows"
done
