#!/usr/bin/env bash
# Benchmark of the default case (launch_configs/beam_single_21.toml, 0.3 s, 4.375 mm): builds
# the release binary, runs the case N times (default 5) and prints wall time of the stepping
# loop (from summary.json), total process time and peak memory (from /usr/bin/time if present).
# Usage: tools/bench_default.sh [N] [extra railvib run arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-5}
shift || true
cargo build --release --quiet
# A run publishes ROS 2 telemetry: stay on loopback.
source "$(dirname "$0")/netns.sh"
in_loopback_netns "$0" "$n" "$@"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "run,loop_wall_s,process_wall_s,peak_rss_MB,steps,real_time_factor"
for i in $(seq 1 "$n"); do
  start=$(date +%s.%N)
  if [ -x /usr/bin/time ]; then
    /usr/bin/time -f "%M" -o "$out/mem" ./target/release/railvib run --quiet --out "$out/run$i" --set output.plots=false "$@"
    mem=$(awk '{printf "%.1f", $1/1024}' "$out/mem")
  else
    ./target/release/railvib run --quiet --out "$out/run$i" --set output.plots=false "$@"
    mem=NA
  fi
  end=$(date +%s.%N)
  python3 - "$out/run$i/summary.json" "$i" "$start" "$end" "$mem" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print(f"{sys.argv[2]},{s['wall_time']:.3f},{float(sys.argv[4]) - float(sys.argv[3]):.3f},{sys.argv[5]},{s['steps']},{s['real_time_factor']:.4f}")
PY
done
