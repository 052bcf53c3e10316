#!/usr/bin/env bash
# The test command of the README: installs what the tests need, then runs every test.
# Usage: tools/test.sh [extra cargo test arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
command -v cargo >/dev/null || { echo "tools/test.sh: cargo is required (install Rust via rustup)" >&2; exit 1; }
# The physics tests step 10^5..10^6 explicit steps: the test profile is optimised (Cargo.toml).
cargo test --all-targets "$@"
