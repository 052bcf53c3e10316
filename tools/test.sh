#!/usr/bin/env bash
# The test command of the README: installs what the tests need, then runs every test inside a
# loopback-only network namespace (the telemetry tests start DDS participants, which must never
# reach a real network).
#   - a Python venv (target/pyenv) with the pinned packages of tools/requirements.txt: the
#     external vehicle, the protocol-layout checks, the independent MCAP readers and Cyclone
#     DDS (tools/python_env.sh; needs PyPI once);
#   - a C compiler (cc) for the C header check;
#   - unshare and ip (util-linux, iproute2) and the right to make a network namespace (root,
#     or unprivileged user namespaces).
# Usage: tools/test.sh [extra cargo test arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
need() { command -v "$1" >/dev/null || { echo "tools/test.sh: $1 is required ($2)" >&2; exit 1; }; }
need cargo "install Rust via rustup"
need cc "a C compiler, for the protocol header test"
need unshare "util-linux, for the loopback-only network namespace"
need ip "iproute2, to bring up lo in that namespace"
# shellcheck source=tools/python_env.sh
source tools/python_env.sh || { echo "tools/test.sh: cannot set up the Python venv" >&2; exit 1; }
echo "tools/test.sh: Python for the tests: $RAILVIB_PYTHON" >&2
# Build (and fetch) with the network; the tests themselves run without it.
# The tests run on the release profile, what the README's first command builds and ships: every
# dependency and the railvib library built by `cargo run --release` are reused, and only the
# test binaries are compiled (Cargo.toml, [profile.release]). The physics tests step 10^5..10^6
# explicit steps, so they want optimised code anyway.
cargo test --release --all-targets --no-run "$@"
# The FMU library (a cdylib, which cargo test does not link) for tests/test_fmu.rs, beside the
# release railvib binary that the tests run.
cargo build --release -p railvib-fmu
netns=(unshare -n)
if [ "$(id -u)" != 0 ]; then
    netns=(unshare -r -n)
fi
"${netns[@]}" true 2>/dev/null || {
    echo "tools/test.sh: cannot create a network namespace ('${netns[*]}' failed); run as root or enable unprivileged user namespaces" >&2
    exit 1
}
export RAILVIB_PYTHON
exec "${netns[@]}" bash -c 'set -euo pipefail
ip link set lo up
cargo test --release --offline --all-targets --no-fail-fast "$@"' railvib-tests "$@"
