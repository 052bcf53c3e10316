#!/usr/bin/env bash
# Telemetry cost: wall time of the default case's stepping loop (summary.json) with telemetry
# on at the default rates (MCAP log + ROS 2 publishing) and off (--no-ros, no MCAP), for the
# default two-process run and the in-process run; N runs each (default 5), interleaved so
# that machine drift hits all variants alike; then the median per variant and the cost.
# A Cyclone DDS subscriber can be attached to the "on" runs with SUBSCRIBER=1 (then every
# sample really goes out on the wire).
# Runs inside a loopback-only network namespace (DDS must never reach a real network).
# Usage: tools/bench_telemetry.sh [N]
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-5}
cargo build --release --quiet
source "$(dirname "$0")/netns.sh"
in_loopback_netns "$0" "$@"
out=$(mktemp -d)
trap 'rm -rf "$out"; [ -n "${lp:-}" ] && kill "$lp" 2>/dev/null || true' EXIT
if [ "${SUBSCRIBER:-0}" = 1 ]; then
    # shellcheck source=tools/python_env.sh
    source tools/python_env.sh
    "$RAILVIB_PYTHON" tools/dds_listen.py --timeout 100000 > "$out/listen.out" &
    lp=$!
    until grep -q ready "$out/listen.out" 2>/dev/null; do sleep 0.1; done
fi
variants=(
  "processes_on|"
  "processes_off|--no-ros --set telemetry.mcap=false"
  "in_process_on|--set coupling.transport=\"in_process\""
  "in_process_off|--set coupling.transport=\"in_process\" --no-ros --set telemetry.mcap=false"
)
for i in $(seq 1 "$n"); do
  for v in "${variants[@]}"; do
    name=${v%%|*}
    args=${v#*|}
    eval ./target/release/railvib run --quiet --out "$out/$name-$i" --set output.plots=false $args
    python3 - "$out/$name-$i/summary.json" >> "$out/$name.txt" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
t = s.get("telemetry") or {}
print(s["wall_time"], t.get("records", 0), t.get("dropped", 0))
PY
  done
done
python3 - "$out" "${variants[@]}" <<'PY'
import statistics, sys
out, variants = sys.argv[1], [v.split("|")[0] for v in sys.argv[2:]]
rows = {v: [line.split() for line in open(f"{out}/{v}.txt")] for v in variants}
med = {v: statistics.median(float(r[0]) for r in rows[v]) for v in variants}
low = {v: min(float(r[0]) for r in rows[v]) for v in variants}
print(f"{'variant':<16} {'median [s]':>10} {'min [s]':>8} {'records':>8} {'dropped':>8}  runs")
for v in variants:
    runs = " ".join(f"{float(r[0]):.2f}" for r in rows[v])
    rec = rows[v][0][1]
    dropped = max(int(r[2]) for r in rows[v])
    print(f"{v:<16} {med[v]:>10.3f} {low[v]:>8.3f} {rec:>8} {dropped:>8}  {runs}")
for t in ("processes", "in_process"):
    print(f"telemetry cost, {t}: median {100 * (med[t + '_on'] / med[t + '_off'] - 1):+.1f} %, "
          f"min {100 * (low[t + '_on'] / low[t + '_off'] - 1):+.1f} %")
PY
