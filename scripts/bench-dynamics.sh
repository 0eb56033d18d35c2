#!/usr/bin/env bash
# newton_euler_in side by side: the working tree against REV, in CPU time.
#
# Usage: scripts/bench-dynamics.sh [--against REV] [--rounds N] [--repeats M]
#   Builds scripts/nebench/main.rs twice, against REV (default 65a4c7c, where issue 16
#   started; built in the worktree scripts/bench.sh keeps, with REV's Cargo.lock and the
#   x86-64-v3 flags REV shipped with if its .cargo/config.toml sets them) and against the
#   working tree (its Cargo.lock, no flags: the portable release build), then
#   runs the two interleaved N rounds (default 25), each M passes (default 200) over 1024
#   states of the `paper` preset. Prints each build's median µs for the 1024 states and
#   the median of the per-round ratios REV/ours (above 1: the working tree is faster).
#   The thread's CPU time is measured, not wall time: on a VM the host's steal time shows
#   in wall time only. Both builds must print the same checksum (a torque's bits).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
target=${CARGO_TARGET_DIR:-target}
case $target in /*) ;; *) target="$root/$target" ;; esac
against=65a4c7c rounds=25 repeats=200
while [ $# -gt 0 ]; do
    case $1 in
        --against) against=$2; shift ;;
        --rounds) rounds=$2; shift ;;
        --repeats) repeats=$2; shift ;;
        -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
        *) echo "bench-dynamics.sh: unknown argument $1" >&2; exit 2 ;;
    esac
    shift
done
sha=$(git rev-parse --short=7 "$against")
tree=$target/against-$sha/src
if [ ! -d "$tree" ]; then
    mkdir -p "$target/against-$sha"
    git worktree add --detach "$tree" "$sha" >/dev/null
fi
work=$target/nebench
build() { # $1 = hexamap source dir, $2 = name
    local dir=$work/$2
    mkdir -p "$dir/src"
    cp scripts/nebench/main.rs "$dir/src/main.rs"
    # The revision's own dependency versions (cargo adds the harness to its lock file).
    cp "$1/Cargo.lock" "$dir/Cargo.lock"
    cat >"$dir/Cargo.toml" <<TOML
[package]
name = "nebench"
version = "0.1.0"
edition = "2024"
[dependencies]
hexamap = { path = "$1" }
[profile.release]
codegen-units = 1
lto = "thin"
[workspace]
TOML
    local flags=""
    if grep -qs 'target-cpu=x86-64-v3' "$1/.cargo/config.toml"; then flags="-C target-cpu=x86-64-v3"; fi
    (cd "$dir" && CARGO_TARGET_DIR=$work/target-$2 RUSTFLAGS="$flags" cargo build --release --quiet)
    cp "$work/target-$2/release/nebench" "$work/bin-$2"
}
echo "building against $sha and the working tree ..." >&2
build "$tree" base
build "$root" ours
for r in $(seq "$rounds"); do
    for b in base ours; do echo "$r $b $("$work/bin-$b" "$repeats")"; done
done | python3 -c '
import sys, statistics as st, collections
rows = collections.defaultdict(dict); sums = set()
for line in sys.stdin:
    r, name, us, checksum = line.split()
    rows[r][name] = float(us); sums.add(checksum)
for name in ("base", "ours"):
    print(f"{name}: median {st.median(r[name] for r in rows.values()):.1f} us per 1024 states")
ratios = [r["base"] / r["ours"] for r in rows.values()]
print(f"speed-up base/ours: median of {len(ratios)} per-round ratios {st.median(ratios):.3f}")
if len(sums) != 1:
    sys.exit(f"the builds disagree: checksums {sorted(sums)}")
'
