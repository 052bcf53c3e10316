#!/usr/bin/env bash
# Wall time of the plane rolling model on a study case (default launch_configs/plane_single_21.toml;
# its own mesh and speed profile, two processes, default settings): starts `railvib run`,
# interrupts it with SIGINT after S seconds of wall time (default 240; the run folder is
# finalised and marked incomplete), and extrapolates the stepping rate to the full 0.3 s case.
# Repeats N times (default 1). Telemetry stays on as in the launch config; ROS 2 is off
# (--no-ros), so no DDS participant is started.
# Prints CSV: steps done, elements, stepping wall time, element updates per second, projected
# wall time of the full case (set-up plus all steps).
# Usage: tools/bench_plane_rolling.sh [N] [S] [CONFIG]
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-1}
secs=${2:-240}
config=${3:-launch_configs/plane_single_21.toml}
cargo build --release --quiet
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "run,steps,steps_planned,elements,setup_s,stepping_s,ms_per_step,element_updates_per_s,full_case_projected_min"
for i in $(seq 1 "$n"); do
  ./target/release/railvib run "$config" --quiet --no-ros \
    --out "$out/r$i" --set output.plots=false &
  pid=$!
  sleep "$secs"
  kill -INT "$pid" 2>/dev/null || true
  wait "$pid" || true
  python3 - "$out/r$i/summary.json" "$i" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
per_step = s["wall_time"] / s["steps"]
el = s["track"]["elements"]
full = (s["setup_time"] + s["steps_planned"] * per_step) / 60
print(f"{sys.argv[2]},{s['steps']},{s['steps_planned']},{el},{s['setup_time']:.1f},"
      f"{s['wall_time']:.1f},{per_step * 1e3:.3f},{el / per_step:.4e},{full:.1f}")
PY
done
