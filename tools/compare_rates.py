#!/usr/bin/env python3
"""The multi-rate check of the plane track: reads the summary.json of a single-rate run and of
a multi-rate run (`integration.subcycling_levels` > 0) of one case and compares each wheel's
contact force figures over the analysis window against the tolerances multi-rate stepping
must hold to become a default:

- within 0.5 %: the mean, the sleeper-passing line (first harmonic) and the RMS of the
  dynamic part;
- within 2 %: the half peak-to-peak above the high-frequency cut-off and the strongest line
  of the 600-1200 Hz band.

Prints one CSV row per figure and wheel (figure, wheel, single, multi, relative difference,
tolerance, ok) and the wall times; exits 1 if a figure is outside its tolerance.

Usage: compare_rates.py SINGLE_RATE_RUN MULTI_RATE_RUN
"""
import json
import sys


def figures(cf):
    hf = cf["high_frequency"]
    harmonics = cf.get("sleeper_passing_harmonics") or []
    line = harmonics[0]["amplitude"] if harmonics else float("nan")
    return [
        ("mean", cf["mean"], 0.005),
        ("sleeper_passing_line", line, 0.005),
        ("rms_dynamic", cf["rms_dynamic"], 0.005),
        ("half_peak_to_peak_above_cutoff", hf["amplitude"], 0.02),
        ("band_peak_600_1200_hz", hf["band_peak"]["amplitude"], 0.02),
    ]


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    runs = [json.load(open(f"{d}/summary.json")) for d in sys.argv[1:]]
    for s, d in zip(runs, sys.argv[1:]):
        if s.get("status") != "complete":
            print(f"{d}: status {s.get('status')!r}, not a complete run", file=sys.stderr)
            return 1
    print("figure,wheel,single_rate,multi_rate,relative_difference,tolerance,ok")
    bad = 0
    for w0, w1 in zip(runs[0]["wheels"], runs[1]["wheels"]):
        for (name, a, tol), (_, b, _) in zip(
            figures(w0["contact_force"]), figures(w1["contact_force"])
        ):
            rel = abs(b - a) / abs(a) if a != 0 else float("inf")
            ok = rel <= tol
            bad += not ok
            print(f"{name},{w0['id']},{a:.6g},{b:.6g},{rel:.3e},{tol},{ok}")
    for s, label in zip(runs, ["single_rate", "multi_rate"]):
        print(
            f"# {label}: {s['steps']} steps, {s['wall_time']:.1f} s wall, "
            f"kernel: {s['track'].get('kernel', '?')}"
        )
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
