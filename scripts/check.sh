#!/usr/bin/env bash
# The README's test command and CI's: formatting, lints, the layering of the imports, then
# the whole test suite. Run it before every commit.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --check
cargo clippy --all-targets --release -- -D warnings
python3 scripts/layers.py
cargo test --release
# The binary the integration tests ran (cargo test built it).
bash scripts/check-inlining.sh target/release/hexamap
