#!/usr/bin/env bash
# Benchmark of the plane model's commands on the default plane track (0.875 mm contact zone):
# `railvib mesh` (generation and assembly times from mesh.json), `railvib contact` (six static
# contact solves) and the full `railvib receptance` sweep (0–1200 Hz at 1 Hz, all three cases,
# deflection shapes included), N times each (default 1). Prints CSV.
# Usage: tools/bench_plane.sh [N]
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-1}
cargo build --release --quiet
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
plane=(--set 'track.model="plane"')
echo "run,what,seconds"
for i in $(seq 1 "$n"); do
  ./target/release/railvib mesh "${plane[@]}" --quiet --out "$out/mesh$i"
  python3 -c "import json; s=json.load(open('$out/mesh$i/mesh.json')); print(f\"$i,mesh_generation,{s['generation_time']:.3f}\"); print(f\"$i,mesh_assembly,{s['assembly_time']:.3f}\")"
  t0=$(date +%s.%N)
  ./target/release/railvib contact "${plane[@]}" --quiet --out "$out/contact$i"
  t1=$(date +%s.%N)
  python3 -c "print(f\"$i,contact_six_solves_wall,{$t1 - $t0:.3f}\")"
  t0=$(date +%s.%N)
  ./target/release/railvib receptance "${plane[@]}" --quiet --out "$out/rec$i"
  t1=$(date +%s.%N)
  python3 -c "import json; s=json.load(open('$out/rec$i/summary.json')); print(f\"$i,receptance_sweep_1201_frequencies,{s['wall_time']:.3f}\"); print(f\"$i,receptance_command_wall,{$t1 - $t0:.3f}\")"
done
