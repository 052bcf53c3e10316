#!/usr/bin/env python3
"""Accuracy and cost of the communication step (coupling.communication_step).

For each case, interface kind and communication step, runs the case in one process (accuracy)
and as two processes (cost), reads each run's summary.json and reports, against the per-step
lockstep (communication_step = 0, interface = contact):
  the contact-force mean, its sleeper-passing lines (1st and 2nd), the RMS of its dynamic part
  and the half peak-to-peak above the high-frequency cut-off; the wheel z mean and
  peak-to-peak; their relative differences; the wall time of the two-process run over the in-process run.

Prints the table and writes it as CSV. Usage (from the repo, after `cargo build --release`):
  tools/coupling_study.sh [--quick] [--out DIR] [--bin PATH]
"""

import argparse
import csv
import json
import os
import subprocess
import sys

CASES = ["beam_single_21", "beam_single_42"]
KINDS = ["contact", "axle"]
# 0: the solver step (the per-step lockstep); then 5, 10, 20, 50, 100 us and 1 ms.
STEPS = [0.0, 5e-6, 1e-5, 2e-5, 5e-5, 1e-4, 1e-3]


def run(bin_, case, out, sets, quiet=True):
    cmd = [bin_, "run", "--no-ros", f"launch_configs/{case}.toml", "--out", out]
    if quiet:
        cmd.append("--quiet")
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        return None, (p.stderr.strip().splitlines() or ["(no message)"])[-1]
    with open(os.path.join(out, "summary.json"), encoding="utf-8") as f:
        return json.load(f), None


def figures(s):
    w = s["wheels"][0]
    cf = w["contact_force"]
    lines = cf["sleeper_passing_harmonics"]
    hf = cf["high_frequency"]
    wz = w["wheel_displacement"]
    return {
        "mean": cf["mean"],
        "line1": lines[0]["amplitude"] if lines else float("nan"),
        "line2": lines[1]["amplitude"] if len(lines) > 1 else float("nan"),
        "rms_dyn": cf["rms_dynamic"],
        "hf_half_pp": 0.5 * hf["peak_to_peak"],
        "z_mean": wz["mean"],
        "z_pp": wz["peak_to_peak"],
    }


def rel(a, b):
    return (a - b) / b if b not in (0.0, None) else float("nan")


def energy(bin_, kind, h, exchanges, out):
    """`railvib energy` on the undamped wheel thrown down at 0.1 m/s on a 10-bay track over
    `exchanges` exchanges: (largest deviation, final drift) over the energy put in."""
    sets = [
        "track.support.bays=10",
        "track.mesh.element_size=0.00875",
        "track.support.pad_damping=0.0",
        "track.support.ballast_damping=0.0",
        "vehicle.primary_damping=0.0",
        'motion.profile="constant"',
        "motion.speed=1e-9",
        f'coupling.interface="{kind}"',
        f"coupling.communication_step={h!r}",
    ]
    if h == 0.0:
        # The solver step of this track: ask for it.
        cmd = [bin_, "config"] + [x for s in sets for x in ("--set", s)]
        p = subprocess.run(cmd, capture_output=True, text=True)
        dt = float(p.stdout.split("# time step ")[1].split()[0])
        end = exchanges * dt
    else:
        end = exchanges * h
    cmd = [bin_, "energy", "--quiet", "--out", out, "--set", f"motion.end_time={end!r}"]
    cmd += [x for s in sets for x in ("--set", s)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        return None, (p.stderr.strip().splitlines() or ["(no message)"])[-1]
    d = json.loads(p.stdout)
    return (d["relative_max_deviation"], d["relative_drift"], d["exchanges"]), None


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bin", default="target/release/railvib")
    p.add_argument("--out", default="runs/coupling_study")
    p.add_argument("--quick", action="store_true", help="the default case, 0/20/100 us only")
    p.add_argument("--no-processes", action="store_true", help="skip the two-process runs")
    p.add_argument("--no-energy", action="store_true", help="skip the energy audits")
    p.add_argument("--exchanges", type=int, default=100_000, help="exchanges of each energy audit")
    a = p.parse_args(argv)
    cases = CASES[:1] if a.quick else CASES
    steps = [0.0, 2e-5, 1e-4] if a.quick else STEPS
    os.makedirs(a.out, exist_ok=True)
    rows = []
    audits = {}
    for case in cases:
        ref = None
        for kind in KINDS:
            for h in steps:
                tag = f"{case}_{kind}_{h:g}"
                sets = [f'coupling.interface="{kind}"', f"coupling.communication_step={h!r}"]
                ip = sets + ['coupling.transport="in_process"']
                s, err = run(a.bin, case, os.path.join(a.out, tag + "_ip"), ip)
                row = {"case": case, "interface": kind, "communication_step [s]": h}
                if s is None:
                    row["note"] = err
                    rows.append(row)
                    print(f"{tag}: refused: {err}", file=sys.stderr)
                    continue
                fig = figures(s)
                if kind == "contact" and h == 0.0:
                    ref = fig
                row.update({k: fig[k] for k in fig})
                if ref is not None:
                    for k in fig:
                        row[f"d_{k}"] = rel(fig[k], ref[k])
                row["exchanges"] = s["exchanges"]
                row["substeps"] = s["substeps_per_exchange"]
                row["wall_in_process [s]"] = s["wall_time"]
                if not a.no_processes:
                    s2, err2 = run(a.bin, case, os.path.join(a.out, tag + "_2p"), sets)
                    if s2 is not None:
                        row["wall_processes [s]"] = s2["wall_time"]
                        row["processes/in_process"] = s2["wall_time"] / s["wall_time"]
                        row["transport_wait_share"] = s2["transport_wait_share"]
                        same = figures(s2) == fig
                        row["2p_identical"] = same
                    else:
                        row["note"] = err2
                if not a.no_energy:
                    key = (kind, h)
                    if key not in audits:
                        audits[key] = energy(
                            a.bin, kind, h, a.exchanges, os.path.join(a.out, f"energy_{kind}_{h:g}.json")
                        )
                    e, err3 = audits[key]
                    if e is not None:
                        row["energy_max_dev"], row["energy_drift"], row["energy_exchanges"] = e
                    else:
                        row["note"] = err3
                rows.append(row)
                print(
                    f"{tag}: mean {fig['mean']:.6e} line1 {fig['line1']:.5e} rms {fig['rms_dyn']:.5e} "
                    f"hf {fig['hf_half_pp']:.5e} | d_mean {row.get('d_mean', 0):+.2e} "
                    f"d_line1 {row.get('d_line1', 0):+.2e} d_rms {row.get('d_rms_dyn', 0):+.2e} "
                    f"d_hf {row.get('d_hf_half_pp', 0):+.2e} | 2p/ip {row.get('processes/in_process', float('nan')):.3f} "
                    f"energy drift {row.get('energy_drift', float('nan')):+.2e}",
                    flush=True,
                )
    keys = []
    for r in rows:
        for k in r:
            if k not in keys:
                keys.append(k)
    path = os.path.join(a.out, "coupling_study.csv")
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
