#!/usr/bin/env bash
# SHA-256 of every CSV output of short versions of the launch configs: beam single and bogie
# (in one process and two), both plane smoke cases, and beam and plane receptance over a
# reduced band. Run it with the binary before and after a change of structure: the lists must
# be identical.
# Usage: tools/hash_outputs.sh RAILVIB_BINARY OUT_DIR   (runs in a loopback-only namespace)
set -uo pipefail
cd "$(dirname "$0")/.."
bin=$(realpath "$1"); out=$2
source tools/netns.sh
in_loopback_netns "$0" "$@"
rm -rf "$out"; mkdir -p "$out"
lc=launch_configs
run() {
    local name=$1; shift
    "$bin" "$@" --out "$out/$name" --quiet > "$out/$name.log" 2>&1 || {
        echo "tools/hash_outputs.sh: $name failed (see $out/$name.log)" >&2; exit 1; }
}
short=(--set motion.end_time=0.02 --set motion.ramp_time=0.01)
ip=(--set 'coupling.transport="in_process"')
run beam_single_ip run --no-ros "$lc/beam_single_21.toml" "${short[@]}" "${ip[@]}"
run beam_single_2p run --no-ros "$lc/beam_single_21.toml" "${short[@]}"
run beam_bogie_ip run --no-ros "$lc/beam_bogie_21.toml" "${short[@]}" "${ip[@]}"
run beam_bogie_2p run --no-ros "$lc/beam_bogie_21.toml" "${short[@]}"
run plane_smoke_single_ip run --no-ros "$lc/plane_smoke_single.toml" "${ip[@]}"
run plane_smoke_single_2p run --no-ros "$lc/plane_smoke_single.toml"
run plane_smoke_bogie_2p run --no-ros "$lc/plane_smoke_bogie.toml"
run beam_rec receptance "$lc/beam_receptance_mid_span.toml" --set receptance.frequency_max=200.0 \
    --set receptance.frequency_step=5.0 --set 'receptance.shape_frequencies=[65.0]'
run plane_rec receptance "$lc/plane_receptance_mid_span.toml" --set receptance.frequency_max=100.0 \
    --set receptance.frequency_step=10.0 --set 'receptance.shape_frequencies=[79.0]'
(cd "$out" && find . -name '*.csv' | sort | xargs sha256sum)
