#!/usr/bin/env bash
# The test command of the README: installs what the tests need, then runs every test.
#   - a Python venv (target/pyenv) with the pinned packages of tools/requirements.txt, for the
#     external vehicle and the protocol-layout checks (tools/python_env.sh; needs PyPI once);
#   - a C compiler (cc) for the C header check.
# Usage: tools/test.sh [extra cargo test arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
command -v cargo >/dev/null || { echo "tools/test.sh: cargo is required (install Rust via rustup)" >&2; exit 1; }
command -v cc >/dev/null || { echo "tools/test.sh: a C compiler (cc) is required for the protocol header test" >&2; exit 1; }
# shellcheck source=tools/python_env.sh
source tools/python_env.sh || { echo "tools/test.sh: cannot set up the Python venv" >&2; exit 1; }
echo "tools/test.sh: Python for the tests: $RAILVIB_PYTHON" >&2
# The physics tests step 10^5..10^6 explicit steps: the test profile is optimised (Cargo.toml).
cargo test --all-targets --no-fail-fast "$@"
