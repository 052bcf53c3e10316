#!/usr/bin/env python3
"""Config fuzzer: mutates every launch config, field by field, and runs the mutants through
`railvib config` and, when accepted, a short `railvib run`. Any panic, abort, signal or exit
status outside the documented ones (config: 0, 2; run: 0, 1, 2) is a finding.

Each mutant is one `--set key=value` on a launch config: a numeric field scaled by 10^±k up to
the limits of f64, zeroed, negated, made NaN or infinite; an integer made 0, -1 or huge; a
string or enum made unknown or empty; a value of the wrong type; an array emptied. The fields
are those of the resolved config (`railvib config`), so every field is reachable.

Usage:
  tools/fuzz_configs.py RAILVIB_BINARY [--seed N] [--per-config N] [--runs-per-config N]
                        [--configs a,b] [--jobs N] [--out DIR] [--end-time S]
Prints the counts and writes DIR/findings.json (the findings, the mutants that ran past
--config-timeout or --run-timeout, and the runs that failed cleanly with exit 1, each with its
settings); exits 1 on any finding.
"""

import argparse
import json
import math
import os
import random
import subprocess
import sys
import tempfile
import tomllib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CONFIG_OK = {0, 2}
RUN_OK = {0, 1, 2}
# A short run: 5 ms of simulated time by default (--end-time; the mutation wins where it sets
# the same key).
def short_run(end_time):
    return [f"motion.end_time={end_time!r}", f"motion.ramp_time={end_time / 2!r}",
            "output.plots=false"]
# Keys whose mutation says nothing about the physics and only slows the corpus down or
# touches the machine outside the run folder.
SKIP = ("telemetry.ros.", "coupling.placement", "name", "description")


def flatten(table, prefix=""):
    for k, v in table.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            yield from flatten(v, key + ".")
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            continue  # [[excitation]] entries: not reachable by --set
        else:
            yield key, v


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return json.dumps(str(v))


def mutations(rng, key, v):
    """Candidate replacement values for field `key` of value `v`."""
    out = []
    if isinstance(v, bool):
        out += [not v, "yes", 1]
    elif isinstance(v, float):
        base = v if v != 0.0 else 1.0
        for k in (-308, -100, -30, -12, -6, -3, -1, 1, 3, 6, 12, 30, 100, 308):
            try:
                x = base * 10.0**k
            except OverflowError:
                x = math.copysign(1e308, base)
            if math.isfinite(x):
                out.append(x)
        out += [0.0, -v, -1.0, 1e308, -1e308, 5e-324, float("nan"), float("inf"),
                float("-inf"), v * (1 + rng.uniform(-0.999, 9.0)), "text"]
    elif isinstance(v, int):
        out += [0, -1, 1, 2**31, 2**53, 2**63 - 1, v * 1000, v + 1, 0.5, "text"]
    elif isinstance(v, str):
        out += ["", "bogus", v.upper(), 3.0]
    elif isinstance(v, list):
        out += [[], [float("nan")] * max(1, len(v)), [1e308] * max(1, len(v)), "text"]
        if v and all(isinstance(x, (int, float)) for x in v):
            out.append(list(reversed(v)))
            out.append([-x for x in v])
    return out


def run(cmd, timeout):
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                           errors="replace")
        return p.returncode, p.stderr
    except subprocess.TimeoutExpired:
        return "timeout", ""


def last_line(text):
    lines = text.strip().splitlines()
    return lines[-1][:300] if lines else ""


def bad(code, stderr, allowed):
    return code != "timeout" and (code not in allowed or "panicked" in stderr
                                  or "RUST_BACKTRACE" in stderr)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary")
    ap.add_argument("--seed", type=int, default=27)
    ap.add_argument("--per-config", type=int, default=500)
    ap.add_argument("--runs-per-config", type=int, default=1000,
                    help="short runs of accepted mutants per config (plane runs cost seconds)")
    ap.add_argument("--configs", default="")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default="")
    ap.add_argument("--config-timeout", type=float, default=120.0)
    ap.add_argument("--run-timeout", type=float, default=300.0)
    ap.add_argument("--end-time", type=float, default=0.005,
                    help="simulated time of the short runs [s] (the plane's step is 0.15 us: "
                         "2e-4 s there is 1400 steps)")
    a = ap.parse_args()
    binary = str(Path(a.binary).resolve())
    rng = random.Random(a.seed)
    out = Path(a.out or tempfile.mkdtemp(prefix="railvib-fuzz-"))
    out.mkdir(parents=True, exist_ok=True)
    names = sorted(p.stem for p in (ROOT / "launch_configs").glob("*.toml"))
    if a.configs:
        names = [n for n in names if n in a.configs.split(",")]
    counts = {"mutants": 0, "config_accepted": 0, "config_refused": 0, "config_timeouts": 0,
              "runs": 0, "run_ok": 0, "run_failed_cleanly": 0, "run_refused": 0,
              "run_timeouts": 0, "findings": 0}
    findings = []
    timeouts = []  # slow, not wrong: kept with their mutation so that they can be timed again
    failed_cleanly = []  # runtime failures (exit 1) with their cause: allowed, but worth a look
    for name in names:
        path = ROOT / "launch_configs" / f"{name}.toml"
        code, _ = run([binary, "config", str(path)], a.config_timeout)
        resolved = subprocess.run([binary, "config", str(path)], capture_output=True,
                                  text=True).stdout
        table = tomllib.loads("\n".join(l for l in resolved.splitlines()
                                        if not l.startswith("#")))
        fields = [(k, v) for k, v in flatten(table) if not k.startswith(SKIP)]
        pool = [(k, m) for k, v in fields for m in mutations(rng, k, v)]
        rng.shuffle(pool)
        picked = pool[: a.per_config]
        while len(picked) < a.per_config:  # small configs: draw again
            picked.append(rng.choice(pool))

        def config_one(item):
            k, m = item
            sets = [f"{k}={toml_value(m)}"]
            code, err = run([binary, "config", str(path), "--set", sets[0]], a.config_timeout)
            return k, m, sets, code, err

        with ThreadPoolExecutor(a.jobs) as ex:
            results = list(ex.map(config_one, picked))
        accepted = []
        for k, m, sets, code, err in results:
            counts["mutants"] += 1
            if code == "timeout":
                counts["config_timeouts"] += 1
                timeouts.append({"case": name, "command": "config", "set": sets,
                                 "limit_s": a.config_timeout})
                print(f"  timeout: config {sets} took over {a.config_timeout} s", flush=True)
            elif bad(code, err, CONFIG_OK):
                counts["findings"] += 1
                findings.append({"case": name, "command": "config", "set": sets,
                                 "status": code, "stderr": err[-2000:]})
                print(f"  finding: config {sets} -> {code}: {last_line(err)}", flush=True)
            elif code == 0:
                counts["config_accepted"] += 1
                accepted.append(sets)
            else:
                counts["config_refused"] += 1
        accepted = accepted[: a.runs_per_config]

        def run_one(i_sets):
            i, sets = i_sets
            transport = '"in_process"' if i % 2 else '"processes"'
            cmd = [binary, "run", str(path), "--quiet", "--no-ros", "--out",
                   str(out / f"{name}-{i}")]
            for s in short_run(a.end_time) + [f"coupling.transport={transport}"] + sets:
                cmd += ["--set", s]
            code, err = run(cmd, a.run_timeout)
            return sets, code, err

        with ThreadPoolExecutor(max(1, a.jobs // 2)) as ex:
            for sets, code, err in ex.map(run_one, enumerate(accepted)):
                counts["runs"] += 1
                if code == "timeout":
                    counts["run_timeouts"] += 1
                    timeouts.append({"case": name, "command": "run", "set": sets,
                                     "limit_s": a.run_timeout})
                    print(f"  timeout: run {sets} took over {a.run_timeout} s", flush=True)
                elif bad(code, err, RUN_OK):
                    counts["findings"] += 1
                    findings.append({"case": name, "command": "run", "set": sets,
                                     "status": code, "stderr": err[-2000:]})
                    print(f"  finding: run {sets} -> {code}: {last_line(err)}", flush=True)
                elif code == 0:
                    counts["run_ok"] += 1
                elif code == 2:
                    counts["run_refused"] += 1
                else:
                    counts["run_failed_cleanly"] += 1
                    failed_cleanly.append({"case": name, "set": sets, "status": code,
                                           "error": last_line(err)})
                    print(f"  failed cleanly: run {sets} -> {code}: {last_line(err)}", flush=True)
        subprocess.run(["rm", "-rf", *[str(p) for p in out.glob(f"{name}-*")]])
        print(f"{name}: {len(results)} mutants, {len(accepted)} runs; totals {counts}",
              flush=True)
    (out / "findings.json").write_text(json.dumps({"seed": a.seed, "counts": counts,
                                                   "findings": findings,
                                                   "timeouts": timeouts,
                                                   "failed_cleanly": failed_cleanly}, indent=1))
    print(json.dumps(counts))
    for f in findings[:20]:
        print(f"FINDING {f['case']} {f['command']} {f['set']}: status {f['status']}\n"
              f"  {f['stderr'].strip().splitlines()[-1] if f['stderr'].strip() else ''}")
    sys.exit(1 if findings else 0)


if __name__ == "__main__":
    main()
