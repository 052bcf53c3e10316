#!/usr/bin/env bash
# Wall time of the plane rolling model on the study mesh (launch_configs/plane_single_21.toml):
# runs its first T seconds of simulated time (default 0.003 s, ~21 000 steps; the speed profile
# kept at 0.3 m/s so that the wheel stays near its start) N times (default 1) through
# `railvib run` (two processes, default settings) and extrapolates to the full 0.3 s case.
# Prints CSV: element updates per second and the projected wall time of the full case.
# Usage: tools/bench_plane_rolling.sh [N] [T]
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-1}
t=${2:-0.003}
cargo build --release --quiet
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "run,steps,elements,wall_s,element_updates_per_s,full_case_projected_min"
for i in $(seq 1 "$n"); do
  ./target/release/railvib run launch_configs/plane_single_21.toml --quiet --out "$out/r$i" \
    --set "motion.end_time=$t" --set "motion.ramp_time=$(python3 -c "print($t*0.95)")" \
    --set motion.speed=0.3 --set output.plots=false
  python3 - "$out/r$i/summary.json" "$i" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
per_step = s["wall_time"] / s["steps"]
el = s["track"]["elements"]
full = 0.3 / s["time_step"] * per_step / 60
print(f"{sys.argv[2]},{s['steps']},{el},{s['wall_time']:.2f},{el / per_step:.4e},{full:.1f}")
PY
done
