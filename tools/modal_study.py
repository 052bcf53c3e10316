#!/usr/bin/env python3
"""Accuracy and cost of the beam track's fast schemes (modal, Newmark) against the explicit solver.

For each case, runs the explicit reference (central differences at its stable step), the
modal scheme at each step and frequency limit asked for, and the Newmark scheme at each step
and HHT alpha asked for, all in one process (steps above a scheme's accuracy limit run with
integration.beyond_accuracy_limit = true), and prints one Markdown table of the contact-force
and wheel figures from each run's summary.json:

  mean, 30 and 60 Hz lines, RMS of the dynamic part, half peak-to-peak above 200 Hz (with and
  without the mesh-passing ripple: without it, everything at and above V/(2h) is removed too),
  the strongest line of 600-1200 Hz, the wheel's mean and peak-to-peak, the wall time of the
  step loop and the set-up time (the modal basis: condensation and eigen-solves; Newmark: the
  static solve and the banded factorisation).

Usage: tools/modal_study.py [--bin target/release/railvib] [--out DIR]
                            [--cases beam_single_21,beam_single_42]
                            [--steps 5e-6,1e-5,2e-5,2.5e-5] [--fmax 3000,5000,8000]
                            [--newmark-steps 5e-6,1e-5,2e-5,5e-5] [--alpha 0,-0.05]
                            [--schemes modal,newmark] [--quick]
"""
import argparse
import json
import os
import subprocess
import sys


def run(binary, case, out, sets):
    cmd = [binary, "run", "--case", case, "--quiet", "--no-ros", "--force", "--out", out,
           "--set", 'coupling.transport="in_process"']
    for s in sets:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr}")
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def figures(s):
    rows = []
    for w in s["wheels"]:
        c = w["contact_force"]
        h = {x["order"]: x["amplitude"] for x in c["sleeper_passing_harmonics"]}
        hf = c["high_frequency"]
        rf = hf.get("below_mesh_passing") or {}
        rows.append({
            "mean": c["mean"],
            "l30": h.get(1, float("nan")),
            "l60": h.get(2, float("nan")),
            "rms": c["rms_dynamic"],
            "rms_rf": rf.get("rms_dynamic", float("nan")),
            "hf": hf["amplitude"],
            "hf_rf": rf.get("amplitude", float("nan")),
            "band_f": (hf.get("band_peak") or {}).get("frequency", float("nan")),
            "band_a": (hf.get("band_peak") or {}).get("amplitude", float("nan")),
            "z_mean": w["wheel_displacement"]["mean"],
            "z_pp": w["wheel_displacement"]["peak_to_peak"],
        })
    return rows


def rel(a, b):
    return (a / b - 1.0) * 100.0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", default="target/release/railvib")
    p.add_argument("--out", default="target/modal_study")
    p.add_argument("--cases", default="beam_single_21,beam_single_42")
    p.add_argument("--steps", default="5e-6,1e-5,2e-5,2.5e-5")
    p.add_argument("--fmax", default="3000,5000,8000")
    p.add_argument("--newmark-steps", default="5e-6,1e-5,2e-5,5e-5")
    p.add_argument("--alpha", default="0,-0.05")
    p.add_argument("--schemes", default="modal,newmark")
    p.add_argument("--quick", action="store_true", help="one case, steps 1e-5 and 2.5e-5, 5 kHz")
    a = p.parse_args()
    if a.quick:
        a.cases, a.steps, a.fmax = "beam_single_21", "1e-5,2.5e-5", "5000"
        a.newmark_steps, a.alpha = "2e-5", "0"
    schemes = a.schemes.split(",")
    steps = [float(x) for x in a.steps.split(",")] if "modal" in schemes else []
    fmax = [float(x) for x in a.fmax.split(",")] if "modal" in schemes else []
    nm_steps = [float(x) for x in a.newmark_steps.split(",")] if "newmark" in schemes else []
    alphas = [float(x) for x in a.alpha.split(",")] if "newmark" in schemes else []
    print("| case | scheme | Δt [µs] | f_max [Hz] or α | modes | mean [N] | 30 Hz [N] | 60 Hz [N] | "
          "RMS dyn [N] | RMS dyn < V/2h [N] | ½ p-p > 200 Hz [N] | ½ p-p 200 Hz–V/2h [N] | "
          "600–1200 Hz line | wheel z mean [mm] | wheel z p-p [µm] | step loop [s] | set-up [s] |")
    print("|" + "---|" * 17)
    for case in a.cases.split(","):
        ref = run(a.bin, case, os.path.join(a.out, case, "explicit"), [])
        rf = figures(ref)
        runs = [("explicit", ref["time_step"], None, ref)]
        for f in fmax:
            for dt in steps:
                out = os.path.join(a.out, case, f"modal_{f:.0f}_{dt:.1e}")
                s = run(a.bin, case, out, ['integration.scheme="modal"',
                                           f"integration.time_step={dt!r}",
                                           f"integration.modal_max_frequency={f!r}",
                                           "integration.beyond_accuracy_limit=true"])
                runs.append(("modal", dt, f, s))
        for al in alphas:
            for dt in nm_steps:
                out = os.path.join(a.out, case, f"newmark_{al:g}_{dt:.1e}")
                s = run(a.bin, case, out, ['integration.scheme="newmark"',
                                           f"integration.time_step={dt!r}",
                                           f"integration.hht_alpha={al!r}",
                                           "integration.beyond_accuracy_limit=true"])
                runs.append(("newmark", dt, f"α = {al:g}", s))
        for scheme, dt, f, s in runs:
            for wi, (w, r) in enumerate(zip(figures(s), rf)):
                modes = s["track"]["kernel"].split(" modes")[0].split(": ")[-1] if scheme == "modal" else "—"
                def v(key, fmt="{:.1f}"):
                    if scheme == "explicit":
                        return fmt.format(w[key])
                    return fmt.format(w[key]) + f" ({rel(w[key], r[key]):+.2f} %)"
                mean = f"{w['mean']:.2f}" + ("" if scheme == "explicit" else f" ({rel(w['mean'], r['mean']):+.4f} %)")
                label = case if len(rf) == 1 else f"{case} wheel {wi}"
                print(f"| {label} | {scheme} | {dt * 1e6:.3g} | {f if f is not None else '—'} | {modes} | {mean} | "
                      f"{v('l30')} | {v('l60')} | {v('rms')} | {v('rms_rf')} | {v('hf')} | {v('hf_rf')} | "
                      f"{w['band_a']:.1f} N at {w['band_f']:.0f} Hz | {w['z_mean'] * 1e3:.5f} | "
                      f"{w['z_pp'] * 1e6:.3f} | {s['wall_time']:.3f} | {s['setup_time']:.3f} |")


if __name__ == "__main__":
    main()
