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
maps=() atlases=() refinements=()
for run in 1 2 3; do
    maps+=("$(seconds "$bin" map "$study" --output "$out/map" --force --quiet --no-plots)")
    atlases+=("$(seconds "$bin" atlas "$study" --output "$out/atlas" --force --quiet --no-plots)")
    # The atlas's own split: "done in T s (nodes N s, refinement R s)".
    refinements+=("$("$bin" atlas "$study" --output "$out/atlas" --force --no-plots 2>&1 >/dev/null |
        sed -n 's/.*refinement \([0-9.]*\) s.*/\1/p')")
done
m=$(median "${maps[@]}")
a=$(median "${atlases[@]}")
r=$(median "${refinements[@]}")
printf 'map         runs: %s s, median %.3f s\n' "${maps[*]}" "$m"
printf 'atlas       runs: %s s, median %.3f s\n' "${atlases[*]}" "$a"
printf 'refinement  runs: %s s, median %.3f s\n' "${refinements[*]}" "$r"
awk -v a="$a" -v m="$m" -v r="$r" 'BEGIN {
    printf "ratio atlas/map = %.3f (whole atlas run), refinement/map = %.3f\n", a / m, r / m }'
