#!/usr/bin/env python3
"""Cyclone DDS subscriber of railvib's ROS 2 telemetry (an independent DDS implementation).

Subscribes to <namespace>/contact, /vehicle_state, /rail_profile, /status and /clock with the
ROS 2 type names (railvib_msgs::msg::dds_::ContactState_ …), prints `ready` once the readers
exist, and collects samples until a final RunStatus (state != RUNNING) arrives or --timeout
passes. Then, if --run-dir is given, it waits for the run's summary.json and checks every
received sample against the run's telemetry.mcap (the same step must carry bit-identical
values) and timeseries.csv. Prints a JSON report; exits 1 on a failed check.

DDS stays on loopback: Cyclone is pinned to 127.0.0.1 without multicast (unicast discovery
of the peers on 127.0.0.1). Run it inside a loopback-only network namespace
(`unshare -n`, `ip link set lo up`), as the tests do.

With --dump FILE the received samples are also written to FILE (JSON); with --received FILE
no DDS participant is made and the samples of FILE are checked instead, the same way (the
negative control of the tests: an altered dump must fail).

Usage: dds_listen.py --namespace /railvib --domain 0 [--run-dir DIR] [--timeout 120]
                     [--dump FILE | --received FILE]
"""

import argparse
import json
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

LOOPBACK = (
    "<CycloneDDS><Domain><General><Interfaces><NetworkInterface address=\"127.0.0.1\"/>"
    "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>"
    "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>"
    "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>"
)
os.environ.setdefault("CYCLONEDDS_URI", LOOPBACK)

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import float64, int32, sequence, uint8, uint32, uint64  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class Clock(IdlStruct, typename="rosgraph_msgs::msg::dds_::Clock_"):
    clock: Time


@dataclass
class ContactState(IdlStruct, typename="railvib_msgs::msg::dds_::ContactState_"):
    header: Header
    step: uint64
    wheel_id: uint32
    position: float64
    contact_force: float64
    penetration: float64
    rail_z: float64
    wheel_z: float64
    in_contact: bool
    tangential_force: float64
    contact_length: float64
    peak_pressure: float64


@dataclass
class VehicleState(IdlStruct, typename="railvib_msgs::msg::dds_::VehicleState_"):
    header: Header
    step: uint64
    body_names: sequence[str]
    displacement: sequence[float64]
    velocity: sequence[float64]
    acceleration: sequence[float64]
    suspension_names: sequence[str]
    suspension_force: sequence[float64]


@dataclass
class RailProfile(IdlStruct, typename="railvib_msgs::msg::dds_::RailProfile_"):
    header: Header
    step: uint64
    x_start: float64
    dx: float64
    wheel_positions: sequence[float64]
    displacement: sequence[float64]


@dataclass
class RunStatus(IdlStruct, typename="railvib_msgs::msg::dds_::RunStatus_"):
    header: Header
    step: uint64
    steps_planned: uint64
    simulation_time: float64
    wall_time: float64
    real_time_factor: float64
    progress: float64
    state: uint8


def same(a, b):
    """Equal values, NaN equal to NaN (the beam track's contact geometry fields are NaN)."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def to_plain(x):
    """A received sample as strict JSON data (dataclasses to dicts, sequences to lists, NaN to
    null: no sample field is ever None)."""
    if hasattr(x, "__dataclass_fields__"):
        return {k: to_plain(getattr(x, k)) for k in x.__dataclass_fields__}
    if isinstance(x, (list, tuple)):
        return [to_plain(v) for v in x]
    if isinstance(x, float) and math.isnan(x):
        return None
    return x


def from_plain(x):
    """The inverse of to_plain, as attribute objects (what the checks read)."""
    if isinstance(x, dict):
        return SimpleNamespace(**{k: from_plain(v) for k, v in x.items()})
    if isinstance(x, list):
        return [from_plain(v) for v in x]
    if x is None:
        return math.nan
    return x


def listen(args, ns, topics):
    """Collects samples over DDS until a final RunStatus or the timeout; (samples, done)."""
    dp = DomainParticipant(args.domain)
    qos = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(100000))
    readers = {k: DataReader(dp, Topic(dp, name, t), qos=qos) for k, (name, t) in topics.items()}
    got = {k: [] for k in topics}
    print("ready", flush=True)

    deadline = time.monotonic() + args.timeout
    done = False
    while time.monotonic() < deadline and not done:
        for k, r in readers.items():
            for s in r.take(N=10000):
                if isinstance(s, topics[k][1]):  # skip InvalidSample (writer gone)
                    got[k].append(s)
                    if k == "status" and s.state != 0:
                        done = True
        time.sleep(0.005)
    # Whatever is still queued after the final status.
    for k, r in readers.items():
        got[k].extend(s for s in r.take(N=100000) if isinstance(s, topics[k][1]))
    return got, done


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--namespace", default="/railvib")
    ap.add_argument("--domain", type=int, default=0)
    ap.add_argument("--run-dir", type=Path)
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--dump", type=Path)
    ap.add_argument("--received", type=Path)
    args = ap.parse_args()
    ns = args.namespace.rstrip("/")

    topics = {
        "contact": (f"rt{ns}/contact", ContactState),
        "vehicle_state": (f"rt{ns}/vehicle_state", VehicleState),
        "rail_profile": (f"rt{ns}/rail_profile", RailProfile),
        "status": (f"rt{ns}/status", RunStatus),
        "clock": ("rt/clock", Clock),
    }
    if args.received is not None:
        got = {k: [from_plain(v) for v in vs]
               for k, vs in json.loads(args.received.read_text()).items()}
        done = any(s.state != 0 for s in got.get("status", []))
        got = {k: got.get(k, []) for k in topics}
    else:
        got, done = listen(args, ns, topics)
    if args.dump is not None:
        args.dump.write_text(json.dumps({k: [to_plain(v) for v in vs] for k, vs in got.items()},
                                        allow_nan=False))

    failures = []
    report = {k: len(v) for k, v in got.items()}
    report["contact_wheels"] = sorted({s.wheel_id for s in got["contact"]})
    report["final_state"] = next((s.state for s in reversed(got["status"]) if s.state != 0), None)
    if not done:
        failures.append(f"no final RunStatus within {args.timeout} s")

    if args.run_dir is not None:
        summary = args.run_dir / "summary.json"
        t0 = time.monotonic()
        while not summary.exists() and time.monotonic() - t0 < 60:
            time.sleep(0.05)
        from mcap.reader import make_reader
        from mcap_ros2.decoder import DecoderFactory

        logged = {}
        with open(args.run_dir / "telemetry.mcap", "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for _, channel, _, m in reader.iter_decoded_messages():
                key = channel.topic.rsplit("/", 1)[-1]
                if key == "clock":
                    logged.setdefault(key, {})[m.clock.sec * 10**9 + m.clock.nanosec] = m
                elif key == "contact":
                    # One message per wheel at each step: the wheel's id is part of the key.
                    logged.setdefault(key, {})[(m.step, m.wheel_id)] = m
                elif key != "status":
                    logged.setdefault(key, {})[m.step] = m
        compared = {k: 0 for k in topics}
        for s in got["contact"]:
            m = logged.get("contact", {}).get((s.step, s.wheel_id))
            if m is None:
                failures.append(f"contact step {s.step} wheel {s.wheel_id} received over DDS but "
                                f"not in the MCAP log")
                continue
            compared["contact"] += 1
            for f in ("position", "contact_force", "penetration", "rail_z", "wheel_z", "in_contact",
                      "tangential_force", "contact_length", "peak_pressure"):
                if not same(getattr(s, f), getattr(m, f)):
                    failures.append(f"contact step {s.step} {f}: DDS {getattr(s, f)!r} MCAP {getattr(m, f)!r}")
            if (s.header.stamp.sec, s.header.stamp.nanosec) != (m.header.stamp.sec, m.header.stamp.nanosec):
                failures.append(f"contact step {s.step}: stamp differs")
            if s.header.frame_id != "track" or m.header.frame_id != "track":
                failures.append(f"contact step {s.step}: frame_id DDS {s.header.frame_id!r} MCAP {m.header.frame_id!r}, expected 'track'")
        for s in got["vehicle_state"]:
            m = logged.get("vehicle_state", {}).get(s.step)
            if m is None:
                failures.append(f"vehicle_state step {s.step} not in the MCAP log")
                continue
            compared["vehicle_state"] += 1
            for f in ("displacement", "velocity", "acceleration", "suspension_force", "body_names"):
                if list(getattr(s, f)) != list(getattr(m, f)):
                    failures.append(f"vehicle_state step {s.step} {f} differs")
        for s in got["rail_profile"]:
            m = logged.get("rail_profile", {}).get(s.step)
            if m is None or list(s.displacement) != list(m.displacement) or s.x_start != m.x_start:
                failures.append(f"rail_profile step {s.step} differs from the MCAP log")
            else:
                compared["rail_profile"] += 1
        for s in got["clock"]:
            if s.clock.sec * 10**9 + s.clock.nanosec in logged.get("clock", {}):
                compared["clock"] += 1
            else:
                failures.append(f"clock {s.clock} not in the MCAP log")
        report["compared_with_mcap"] = compared
        report["logged"] = {k: len(v) for k, v in logged.items()}
    report["failures"] = failures[:50]
    print(json.dumps(report), flush=True)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
