#!/usr/bin/env bash
# Sourced by the benchmark scripts: re-executes the calling script inside a loopback-only
# network namespace (`unshare -n`, then `ip link set lo up`), because a railvib run starts DDS
# participants and those must never reach a real network. Call it after the build (cargo may
# need the registry), with the script's own arguments:
#   source "$(dirname "$0")/netns.sh"; in_loopback_netns "$0" "$@"
in_loopback_netns() {
    if [ "${RAILVIB_NETNS:-}" = 1 ]; then
        ip link set lo up
        return 0
    fi
    local ns=(unshare -n)
    if [ "$(id -u)" != 0 ]; then
        ns=(unshare -r -n)
    fi
    "${ns[@]}" true 2>/dev/null || {
        echo "$1: cannot create a network namespace ('${ns[*]}' failed); run as root or enable unprivileged user namespaces" >&2
        exit 1
    }
    exec "${ns[@]}" env RAILVIB_NETNS=1 bash "$@"
}
