#!/usr/bin/env bash
# The communication-step study (tools/coupling_study.py): accuracy against the per-step
# lockstep and the two-process cost, for both interface kinds. Runs in a loopback-only
# network namespace like every railvib run.
# Usage: tools/coupling_study.sh [--quick] [--out DIR] [--bin PATH] [--no-processes] [--no-growth]
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/netns.sh
in_loopback_netns "$0" "$@"
exec python3 tools/coupling_study.py "$@"
