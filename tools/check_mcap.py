#!/usr/bin/env python3
"""Independent reader of a railvib run folder's telemetry.mcap.

Decodes every message with the `mcap` and `mcap-ros2-support` packages (which parse the
ros2msg schemas stored in the file, so nothing of railvib's own code is used), then checks:
  * schemas, encodings, zstd chunks, the stored config (attachment = config.toml of the folder);
  * message counts against the config's telemetry rates, sampled as railvib's SAMPLING_RULE
    says (the step nearest to each k/rate), and the metadata record railvib.sample_rates;
  * stamps and log times (simulation time, whole nanoseconds of step * time_step) and each
    std_msgs/Header frame_id ("track", empty for the status);
  * ContactState values against timeseries.csv, VehicleState against vehicle.csv (same step,
    the vehicle's counted in exchanges,
    to the 10 significant digits of the CSV), RailProfile under the wheel against the contact's
    rail_z, the last RunStatus state. The contact geometry (tangential_force, contact_length,
    peak_pressure) is compared with the plane track's timeseries.csv columns when they are
    there (NaN equals NaN); without them (beam track) the message must carry NaN.
Prints a JSON report on stdout; exits 1 with the failures on stderr.

Usage: check_mcap.py RUN_DIR [--expect-state complete|interrupted]
"""

import argparse
import bisect
import csv
import json
import math
import sys
import tomllib
from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

STATES = {"running": 0, "complete": 1, "interrupted": 2, "failed": 3}
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
    return cond


def rel_close(a, b, rtol=1e-9):
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= rtol * max(abs(a), abs(b)) + 1e-300


def due(n, p):
    """Whether step n is a sample of a stream of p = rate * step samples per step: the step
    nearest to each k/rate (railvib's telemetry::SAMPLING_RULE, the same float operations)."""
    return p >= 1.0 or math.floor((n + 0.5) * p) > math.floor((n - 0.5) * p)


def samples(steps, p):
    """Steps n in 0..steps that are samples at p samples per step."""
    if steps <= 0 or not p > 0.0:
        return 0
    if p >= 1.0:
        return steps
    return min(math.floor(((steps - 1) + 0.5) * p) + 1, steps)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(x) for x in r] for r in rows[1:]]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--expect-state", default="complete", choices=list(STATES))
    args = ap.parse_args()
    run = args.run_dir
    cfg_text = (run / "config.toml").read_text()
    cfg = tomllib.loads(cfg_text)
    summary = json.loads((run / "summary.json").read_text())
    dt = summary["time_step"]
    steps = summary["steps"]
    # The communication step and the exchanges (the solver step and the steps without one).
    h = summary.get("communication_step", dt)
    exchanges = summary.get("exchanges", steps)
    tel = cfg["telemetry"]
    ns = tel["ros"]["namespace"]

    decoded = {}
    schemas = {}
    log_times_ok = True
    with open(run / "telemetry.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        check(header.profile == "ros2", f"profile {header.profile!r} != 'ros2'")
        summ = reader.get_summary()
        compressions = sorted({c.compression for c in summ.chunk_indexes.values()} if isinstance(summ.chunk_indexes, dict) else {c.compression for c in summ.chunk_indexes})
        check(compressions == ["zstd"], f"chunk compression {compressions} != ['zstd']")
        for ch in summ.channels.values():
            sc = summ.schemas[ch.schema_id]
            schemas[ch.topic] = [sc.name, sc.encoding, ch.message_encoding]
        for schema, channel, message, msg in reader.iter_decoded_messages(log_time_order=True):
            decoded.setdefault(channel.topic, []).append(msg)
            stamp = getattr(msg, "clock", None) or msg.header.stamp
            if not hasattr(msg, "clock"):
                # std_msgs/Header: the frame of the spatial messages, none for the status.
                want = "" if channel.topic.endswith("/status") else "track"
                if msg.header.frame_id != want:
                    failures.append(f"{channel.topic}: frame_id {msg.header.frame_id!r}, expected {want!r}")
            ns_stamp = stamp.sec * 1_000_000_000 + stamp.nanosec
            if message.log_time != ns_stamp:
                log_times_ok = False
        attachments = {a.name: a.data for a in reader.iter_attachments()}
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    check(log_times_ok, "a log_time differs from its message stamp")
    check(attachments.get("config.toml", b"").decode() == cfg_text,
          "attachment config.toml differs from the run folder's config.toml")
    check(metadata.get("railvib", {}).get("config_toml") == cfg_text,
          "metadata railvib.config_toml differs from config.toml")

    expect_schema = {
        f"{ns}/contact": "railvib_msgs/msg/ContactState",
        f"{ns}/vehicle_state": "railvib_msgs/msg/VehicleState",
        f"{ns}/rail_profile": "railvib_msgs/msg/RailProfile",
        f"{ns}/status": "railvib_msgs/msg/RunStatus",
        "/clock": "rosgraph_msgs/msg/Clock",
    }
    for topic, name in expect_schema.items():
        check(schemas.get(topic) == [name, "ros2msg", "cdr"],
              f"{topic}: schema {schemas.get(topic)} != {[name, 'ros2msg', 'cdr']}")

    counts = {t: len(v) for t, v in decoded.items()}
    n_wheels = len(summary["wheels"])
    labels = [w["label"] for w in summary["wheels"]]

    def col(header, label, stem):
        name = f"{label}_{stem}" if label else stem
        check(name in header, f"column {name!r} missing in {header}")
        return header.index(name) if name in header else 0
    # Rail profiles and status are due after step n, at n + 1 = 1 ... steps.
    expect = {
        f"{ns}/contact": n_wheels * samples(steps, tel["contact_rate"] * dt),
        # The vehicle is sampled at the exchanges (every solver step when H is the step).
        f"{ns}/vehicle_state": samples(exchanges, tel["vehicle_rate"] * h),
        f"{ns}/rail_profile": samples(steps + 1, tel["rail_profile_rate"] * dt) - 1,
        f"{ns}/status": samples(steps + 1, tel["status_rate"] * dt) - 1 + 1,
        "/clock": samples(steps, tel["clock_rate"] * dt),
    }
    # The sampling stored in the log: the rule and, per topic, its rates and step.
    rates = metadata.get("railvib.sample_rates", {})
    check("k/rate" in rates.get("rule", ""), f"metadata railvib.sample_rates has no rule: {rates}")
    topic_rate = {
        f"{ns}/contact": (tel["contact_rate"], dt),
        f"{ns}/vehicle_state": (tel["vehicle_rate"], h),
        f"{ns}/rail_profile": (tel["rail_profile_rate"], dt),
        f"{ns}/status": (tel["status_rate"], dt),
        "/clock": (tel["clock_rate"], dt),
    }
    rates_checked = 0
    for topic, (rate, step) in topic_rate.items():
        if not check(topic in rates, f"metadata railvib.sample_rates lacks {topic}"):
            continue
        r = json.loads(rates[topic])
        check(r["configured_rate"] == rate, f"{topic}: configured rate {r['configured_rate']} != {rate}")
        check(rel_close(r["step"], step, 1e-12), f"{topic}: step {r['step']} != {step}")
        check(rel_close(r["actual_rate"], min(rate, 1.0 / step), 1e-12),
              f"{topic}: actual rate {r['actual_rate']} != min({rate}, 1/{step})")
        rates_checked += 1
    if args.expect_state != "complete":
        # The vehicle process stops at its own step; its count is not the track's.
        expect.pop(f"{ns}/vehicle_state")
    for topic, n in expect.items():
        check(counts.get(topic, 0) == n, f"{topic}: {counts.get(topic, 0)} messages, expected {n}")

    # Contact against timeseries.csv (same step).
    ts_header, ts = read_csv(run / "timeseries.csv")
    by_step = {round(r[0] / dt): r for r in ts}
    # Per wheel: wheel_x, contact_force, wheel_z, rail_z, in_contact columns.
    wcols = [[col(ts_header, l, stem) for stem in
              ["wheel_x [m]", "contact_force [N]", "wheel_z [m]", "rail_z [m]", "in_contact [-]"]]
             for l in labels]
    # The contact geometry: columns of the plane track only (the beam's point contact has none).
    plane = cfg["track"]["model"] == "plane"
    geometry_fields = [("tangential_force", "tangential_force [N]"),
                       ("contact_length", "contact_length [m]"),
                       ("peak_pressure", "peak_pressure [Pa]")]
    geometry_names = [[f"{l}_{stem}" if l else stem for _, stem in geometry_fields] for l in labels]
    has_geometry = all(n in ts_header for names in geometry_names for n in names)
    check(has_geometry == plane,
          f"timeseries.csv {'lacks' if plane else 'has'} the contact geometry columns "
          f"of a {cfg['track']['model']} track")
    gcols = [[ts_header.index(n) for n in names] for names in geometry_names] if has_geometry else None
    geometry_checked = 0
    matched = 0
    worst = 0.0
    for m in decoded.get(f"{ns}/contact", []):
        check(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec == round(m.step * dt * 1e9),
              f"contact step {m.step}: stamp is not step * time_step")
        r = by_step.get(m.step)
        if r is None:
            continue
        matched += 1
        if not check(m.wheel_id < n_wheels, f"contact wheel id {m.wheel_id} of {n_wheels} wheels"):
            continue
        cx, cf, cw, cr, cc = wcols[m.wheel_id]
        for a, b, what in [(m.position, r[cx], "position"), (m.contact_force, r[cf], "contact_force"),
                           (m.wheel_z, r[cw], "wheel_z"), (m.rail_z, r[cr], "rail_z")]:
            if not rel_close(a, b):
                failures.append(f"contact step {m.step} {what}: mcap {a!r} csv {b!r}")
            worst = max(worst, abs(a - b) / max(abs(a), abs(b), 1e-300))
        check(bool(m.in_contact) == (r[cc] != 0), f"contact step {m.step}: in_contact differs")
        if plane:
            # The largest nodal penetration left by the kinematic contact (stated bound 1e-11 m).
            check(0.0 <= m.penetration <= 1e-11,
                  f"contact step {m.step}: plane penetration {m.penetration!r} outside [0, 1e-11] m")
        else:
            check(abs(m.penetration - (m.rail_z - m.wheel_z)) <= 1e-15 * max(1.0, abs(m.rail_z)),
                  f"contact step {m.step}: penetration != rail_z - wheel_z")
        if gcols is not None:
            for (field, _), c in zip(geometry_fields, gcols[m.wheel_id]):
                a, b = getattr(m, field), r[c]
                if not rel_close(a, b):
                    failures.append(f"contact step {m.step} {field}: mcap {a!r} csv {b!r}")
                elif not math.isnan(a):
                    worst = max(worst, abs(a - b) / max(abs(a), abs(b), 1e-300))
            geometry_checked += 1
        else:
            for field, _ in geometry_fields:
                check(math.isnan(getattr(m, field)),
                      f"contact step {m.step} {field}: {getattr(m, field)!r}, expected NaN on a "
                      f"track without contact geometry")
    # Contact messages and timeseries.csv rows share the steps due on both schedules (every
    # contact message at 10 kHz with rows at 20 kHz: twice the rate takes every step of it).
    p_c = tel["contact_rate"] * dt
    p_t = cfg["output"]["timeseries_rate"] * dt
    shared = n_wheels * sum(1 for n in range(steps) if due(n, p_c) and due(n, p_t))
    check(matched == shared and matched > 0,
          f"{matched} contact messages fall on timeseries.csv rows, expected {shared}")

    # Vehicle against vehicle.csv.
    vmatched = 0
    if (run / "vehicle.csv").exists() and decoded.get(f"{ns}/vehicle_state"):
        vs_header, vs = read_csv(run / "vehicle.csv")
        vby = {round(r[0] / h): r for r in vs}
        # vehicle.csv: time, one <body>_z per body, one <suspension>_force per suspension, then
        # the contact forces; the single wheel's csv stems differ from its telemetry names.
        n_bodies = len(decoded[f"{ns}/vehicle_state"][0].body_names)
        n_susp = len(decoded[f"{ns}/vehicle_state"][0].suspension_names)
        check(len(vs_header) == 1 + n_bodies + n_susp + n_wheels,
              f"vehicle.csv has {len(vs_header)} columns for {n_bodies} bodies, {n_susp} suspensions, {n_wheels} wheels")
        if n_wheels == 1:
            expect_bodies, expect_susp = ["wheel_0", "sprung_mass"], ["primary_0"]
        else:
            expect_bodies = [h[:-len("_z [m]")] for h in vs_header[1:1 + n_bodies]]
            expect_susp = [h[:-len("_force [N]")] for h in vs_header[1 + n_bodies:1 + n_bodies + n_susp]]
        for m in decoded[f"{ns}/vehicle_state"]:
            check(list(m.body_names) == expect_bodies, f"body names {m.body_names} != {expect_bodies}")
            check(list(m.suspension_names) == expect_susp, f"suspension names {m.suspension_names}")
            r = vby.get(m.step)
            if r is None:
                continue
            vmatched += 1
            pairs = [(m.displacement[k], r[1 + k], vs_header[1 + k]) for k in range(n_bodies)]
            pairs += [(m.suspension_force[k], r[1 + n_bodies + k], vs_header[1 + n_bodies + k])
                      for k in range(n_susp)]
            for a, b, what in pairs:
                if not rel_close(a, b):
                    failures.append(f"vehicle step {m.step} {what}: mcap {a!r} csv {b!r}")
        check(vmatched > 0, "no vehicle_state message falls on a vehicle.csv row")

    # Rail profile under the wheel against the contact's rail_z of the same step.
    rail_checked = 0
    steps_ts = sorted(by_step)
    for m in decoded.get(f"{ns}/rail_profile", []):
        check(len(m.displacement) == tel["rail_profile_points"], "rail profile length")
        # The nearest timeseries row (the wheel moves ~1 mm between rows).
        j = bisect.bisect_left(steps_ts, m.step)
        near = [s for s in steps_ts[max(j - 1, 0):j + 1]]
        if not near:
            continue
        r = by_step[min(near, key=lambda s: abs(s - m.step))]
        check(len(m.wheel_positions) == n_wheels, f"rail profile: {len(m.wheel_positions)} wheel positions")
        for wi, x in enumerate(m.wheel_positions[:n_wheels]):
            k = (x - m.x_start) / m.dx
            i = min(max(int(k), 0), len(m.displacement) - 2)
            w = k - i
            z = (1 - w) * m.displacement[i] + w * m.displacement[i + 1]
            zr = r[wcols[wi][3]]
            check(abs(z - zr) <= 0.02 * abs(zr) + 1e-9,
                  f"rail profile step {m.step}: {z!r} under wheel {wi}, contact rail_z {zr!r}")
        rail_checked += 1
    # The Foxglove 3D view: one SceneUpdate per rail profile, the line strip = the profile.
    view_checked = 0
    view = run / "rail_view.mcap"
    if tel.get("mcap", True) and tel.get("rail_view", True):
        check(view.exists(), "rail_view.mcap missing")
    if view.exists():
        profiles = {m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec: m
                    for m in decoded.get(f"{ns}/rail_profile", [])}
        scale = tel.get("rail_view_scale", 1000.0)
        with open(view, "rb") as f:
            vr = make_reader(f)
            for sc, ch, msg in vr.iter_messages():
                check(sc.name == "foxglove.SceneUpdate" and sc.encoding == "jsonschema"
                      and ch.message_encoding == "json", f"rail view schema {sc.name}/{sc.encoding}")
                scene = json.loads(msg.data)
                ent = scene["entities"][0]
                line = ent["lines"][0]
                check(line["type"] == 0, "rail view: not a LINE_STRIP")
                p = profiles.get(msg.log_time)
                if p is None:
                    failures.append(f"rail view at {msg.log_time} ns has no RailProfile")
                    continue
                zs = [pt["z"] / scale for pt in line["points"]]
                xs = [pt["x"] for pt in line["points"]]
                # The view rounds to 6 decimals of the scaled deflection.
                if len(zs) != len(p.displacement) or any(
                        abs(a - b) > 0.51e-6 / scale for a, b in zip(zs, p.displacement)):
                    failures.append(f"rail view at {msg.log_time} ns: line strip != profile")
                check(abs(xs[0] - p.x_start) < 1e-6 and abs(xs[-1] - (p.x_start + (len(xs) - 1) * p.dx)) < 1e-6,
                      "rail view x range")
                check(len(ent["spheres"]) == len(p.wheel_positions), "rail view: one sphere per wheel")
                view_checked += 1
        check(view_checked == len(profiles), f"rail view has {view_checked} scenes for {len(profiles)} profiles")

    status = decoded.get(f"{ns}/status", [])
    last_state = status[-1].state if status else None
    check(last_state == STATES[args.expect_state],
          f"last RunStatus state {last_state}, expected {STATES[args.expect_state]}")
    if status:
        check(status[-1].step == steps, f"last RunStatus step {status[-1].step} != {steps}")

    report = {
        "counts": counts,
        "expected_counts": expect,
        "schemas": schemas,
        "compression": compressions,
        "contact_rows_matched": matched,
        "contact_geometry_rows_checked": geometry_checked,
        "vehicle_rows_matched": vmatched,
        "rail_profiles_checked": rail_checked,
        "rail_view_scenes_checked": view_checked,
        "sample_rates_checked": rates_checked,
        "contact_worst_relative_difference": worst,
        "last_state": last_state,
        "failures": failures,
    }
    print(json.dumps(report, indent=1))
    if failures:
        for f in failures[:20]:
            print("check_mcap:", f, file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
