#!/usr/bin/env bash
# Benchmark of the full receptance sweep (0–1200 Hz at 1 Hz, default 4.375 mm mesh): runs
# `railvib receptance` N times (default 3) for one case and for all three, printing the sweep
# wall time from summary.json.
# Usage: tools/bench_receptance.sh [N]
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-3}
cargo build --release --quiet
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "run,cases,threads,sweep_wall_s"
for i in $(seq 1 "$n"); do
  for cases in '["track"]' '["track","wheel_mass","hertz"]'; do
    for threads in 1 2; do
      d="$out/r$i-$threads-${#cases}"
      ./target/release/railvib receptance launch_configs/beam_receptance_mid_span.toml --quiet --out "$d" \
        --set "receptance.cases=$cases" --set "integration.threads=$threads" --set "receptance.shape_frequencies=[]"
      python3 -c "import json,sys; s=json.load(open('$d/summary.json')); print(f\"$i,{len(s['cases'])},$threads,{s['wall_time']:.3f}\")"
    done
  done
done
