#!/usr/bin/env bash
# Fails when a 256- or 512-bit x86 intrinsic (AVX, AVX2, FMA, AVX-512) is left out of
# line in the release binary, or when our code has an AVX masked store (see below). (128-bit ones of dependencies, the deflate's CRC, are not
# the kernels'.)
#
# Usage: scripts/check-inlining.sh [BINARY]   (default target/release/hexamap, built first)
#
# The batch kernels get AVX2 or AVX-512 code only for what is inlined into the function
# compiled for their path (src/linalg/dispatch.rs). An intrinsic LLVM leaves out of line
# (a std `array::map` or `from_fn` closure in a kernel does that) runs as a call, many
# times slower, and the results stay right, so no other test notices.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-}
if [ -z "$bin" ]; then
    cargo build --release --quiet
    bin=target/release/hexamap
fi
left=$(nm -C "$bin" | grep -E 'core_arch::x86(_64)?::[a-z0-9_]+::_mm(256|512)_' || true)
if [ -n "$left" ]; then
    echo "check-inlining.sh: SIMD intrinsics out of line in $bin:" >&2
    echo "$left" >&2
    echo "look for a closure in a kernel that is not #[inline(always)] (see linalg::build_array)" >&2
    exit 1
fi
# LLVM 22 turns `a[i] = select(m, x, a[i])` into a masked store (vmaskmovpd), microcoded
# on AMD Zen 1-3; the AVX2 path's selects are blends in asm! (linalg::ymm::blend) to keep
# it from doing so, and a loop whose length changes with the step can do it too.
# (AVX-512's masked stores, `vmovupd {k}`, are fast and are not counted.)
masked=$(objdump -d --no-show-raw-insn "$bin" | awk '
    /^[0-9a-f]+ <.*>:$/ { fn = $2 }
    /vp?maskmov[a-z]* +%ymm[0-9]+,%ymm[0-9]+,.*\(/ && fn ~ /hexamap/ { print fn; n++ }
    END { exit 0 }' | sort | uniq -c)
if [ -n "$masked" ]; then
    echo "check-inlining.sh: AVX masked stores in $bin (slow on AMD Zen 1-3):" >&2
    echo "$masked" >&2
    echo "look for a select stored back where it was loaded from, outside Lane::select" >&2
    exit 1
fi
if nm -C "$bin" | grep -q 'linalg::ymm::blend'; then
    echo "check-inlining.sh: linalg::ymm::blend is out of line in $bin" >&2
    exit 1
fi
echo "check-inlining.sh: no SIMD intrinsic out of line and no AVX masked store in $bin"
