#!/usr/bin/env bash
# Times `hexamap map` and `hexamap atlas` on the same study in one run, three times each
# (interleaved), and prints the medians and their ratio atlas / map.
#   scripts/bench-atlas.sh [study.toml] [hexamap binary]
# Defaults: studies/paper-atlas.toml and target/release/hexamap (or $CARGO_TARGET_DIR).
set -euo pipefail
study=${1:-studies/paper-atlas.toml}
bin=${2:-${CARGO_TARGET_DIR:-target}/release/hexamap}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
seconds() {
    local start end
    start=$(date +%s.%N)
    "$@" >/dev/null 2>&1
    end=$(date +%s.%N)
    awk -v a="$start" -v b="$end" 'BEGIN { printf "%.3f", b - a }'
}
median() { printf '%s\n' "$@" | sort -g | sed -n 2p; }
maps=() atlases=()
for run in 1 2 3; do
    maps+=("$(seconds "$bin" map "$study" --output "$out/map" --force --quiet)")
    atlases+=("$(seconds "$bin" atlas "$study" --output "$out/atlas" --force --quiet)")
done
m=$(median "${maps[@]}")
a=$(median "${atlases[@]}")
printf 'map    runs: %s s, median %.3f s\n' "${maps[*]}" "$m"
printf 'atlas  runs: %s s, median %.3f s\n' "${atlases[*]}" "$a"
awk -v a="$a" -v m="$m" 'BEGIN { printf "ratio atlas/map = %.3f\n", a / m }'
