#!/usr/bin/env bash
# Two processes vs one: wall time of the default case's stepping loop (summary.json) for the
# in-process transport (default threads and one thread) and the iceoryx2 two-process run with
# each waiting strategy (default placement) and with separate cores, N runs each (default 3, interleaved so that machine drift hits all
# variants alike), then the median per variant and its ratio to the in-process default.
# Then the transport's own per-step round trip (cargo bench --bench ipc_latency).
# Usage: tools/bench_processes.sh [N]
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-3}
cargo build --release --quiet
# A run publishes ROS 2 telemetry: stay on loopback.
source "$(dirname "$0")/netns.sh"
in_loopback_netns "$0" "$@"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
variants=(
  "in_process|--set coupling.transport=\"in_process\""
  "in_process_1thread|--set coupling.transport=\"in_process\" --set integration.threads=1"
  "processes_hybrid|--set coupling.wait=\"hybrid\""
  "processes_separate|--set coupling.placement=\"separate_cores\""
  "processes_busy|--set coupling.wait=\"busy\""
  "processes_event|--set coupling.wait=\"event\""
)
for i in $(seq 1 "$n"); do
  for v in "${variants[@]}"; do
    name=${v%%|*}
    args=${v#*|}
    eval ./target/release/railvib run --quiet --out "$out/$name-$i" --set output.plots=false $args
    python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['wall_time'])" \
      "$out/$name-$i/summary.json" >> "$out/$name.txt"
  done
done
python3 - "$out" "${variants[@]}" <<'PY'
import statistics, sys
out, variants = sys.argv[1], [v.split("|")[0] for v in sys.argv[2:]]
med = {v: statistics.median(float(x) for x in open(f"{out}/{v}.txt")) for v in variants}
runs = {v: [float(x) for x in open(f"{out}/{v}.txt")] for v in variants}
# The host drifts between rounds: the ratio within each round, then its median, is the
# steadier figure.
paired = {
    v: statistics.median(a / b for a, b in zip(runs[v], runs["in_process"])) for v in variants
}
print(f"{'variant':<22} {'median wall [s]':>16} {'× in_process':>13} {'median × per round':>19}  runs")
for v in variants:
    r = " ".join(f"{x:.2f}" for x in runs[v])
    print(f"{v:<22} {med[v]:>16.2f} {med[v] / med['in_process']:>13.2f} {paired[v]:>19.2f}  {r}")
PY
cargo bench --quiet --bench ipc_latency -- 100000
