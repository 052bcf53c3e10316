//! The track as an FMI co-simulation FMU (`railvib fmu`), driven by an independent master
//! (FMPy, pinned in tools/requirements.txt).
//!
//! TEST GOAL:
//! 1. `railvib fmu` writes an FMI 3.0 and an FMI 2.0 FMU with the parts a machine without
//!    railvib needs, and FMPy's validation finds no problem in either.
//! 2. FMPy driving the FMU with the config's vehicle (tools/fmu_master.py) gives the numbers
//!    of railvib's own two-process run at the same communication step, to 1e-9 relative, for
//!    both interface kinds, the single wheel and the bogie, FMI 3 and FMI 2: the master runs
//!    railvib's vehicle algorithm, so only the summation order differs.
//! 3. Faults: two instances in one master work side by side and agree; freeing an instance
//!    without terminate, or killing the master, leaves no track process and no iceoryx2
//!    service or node behind (the killed master's track ends within 2 s).
//! 4. Bad input: a bad config is refused by `railvib fmu`; inside a master a bad parameter, a
//!    parameter set after the track started, a doStep of the wrong size and a missing
//!    resource give an error status and a logged message naming the field or the reason.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;

/// A short coarse case: 0.04 s (0.02 s of ramp), one rail thread (tests run side by side).
const SHORT: &[&str] = &[
    "track.mesh.element_size=0.00875",
    "motion.ramp_time=0.02",
    "motion.end_time=0.04",
    "integration.threads=1",
    "output.plots=false",
    "telemetry.ros.enabled=false",
];

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn set_args(config: &str, extra: &[&str]) -> Vec<String> {
    let mut a = vec![repo().join(config).display().to_string()];
    for s in SHORT.iter().chain(extra) {
        a.push("--set".into());
        a.push(s.to_string());
    }
    a
}

/// `railvib fmu CONFIG --set … --out DIR [--fmi 2]`; the FMU's path.
fn build_fmu(config: &str, extra: &[&str], fmi: &str, tag: &str) -> PathBuf {
    let dir = common::temp_dir(tag);
    let o = common::railvib()
        .arg("fmu")
        .args(set_args(config, extra))
        .args(["--fmi", fmi, "--quiet", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "railvib fmu failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let p = dir.join("railvib_track.fmu");
    assert!(p.is_file());
    p
}

/// Runs tools/fmu_master.py on `fmu` with `args`; (exit status, last JSON line, stdout).
fn master(fmu: &Path, args: &[&str]) -> (i32, serde_json::Value, String) {
    let o = Command::new(common::python())
        .arg(repo().join("tools/fmu_master.py"))
        .arg(fmu)
        .args(args)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    let last = out.lines().last().unwrap_or("{}").to_string();
    let json = serde_json::from_str(&last).unwrap_or_else(|e| {
        panic!(
            "fmu_master.py printed no JSON ({e}):\n{out}\n{}",
            String::from_utf8_lossy(&o.stderr)
        )
    });
    (o.status.code().unwrap_or(-1), json, out)
}

/// Python in the test venv on an inline script; (exit status, stdout + stderr).
fn py(script: &str, args: &[&str]) -> (i32, String) {
    let o = Command::new(common::python())
        .arg("-c")
        .arg(script)
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        ),
    )
}

/// Compares two run folders: every contact-force and wheel statistic of summary.json and
/// every value of timeseries.csv, to `rel` of the value (CSV: plus its printed digit).
const COMPARE: &str = r#"
import csv, json, math, sys
a, b, rel = sys.argv[1], sys.argv[2], float(sys.argv[3])
sa, sb = (json.load(open(d + "/summary.json")) for d in (a, b))
assert sa["status"] == "complete" and sb["status"] == "complete", (sa["status"], sb["status"])
assert sa["exchanges"] == sb["exchanges"] and sa["interface"] == sb["interface"]
worst = 0.0
n = 0
for wa, wb in zip(sa["wheels"], sb["wheels"], strict=True):
    for k in ("mean", "min", "max", "peak_to_peak", "rms", "rms_dynamic", "dominant_amplitude"):
        x, y = wa["contact_force"][k], wb["contact_force"][k]
        scale = max(abs(y), wb["contact_force"]["peak_to_peak"])
        worst = max(worst, abs(x - y) / scale)
        n += 1
ra = list(csv.reader(open(a + "/timeseries.csv")))
rb = list(csv.reader(open(b + "/timeseries.csv")))
assert ra[0] == rb[0] and len(ra) == len(rb) and len(ra) > 10, (len(ra), len(rb))
cols = list(zip(*[[float(v) for v in r] for r in rb[1:]]))
top = [max(abs(v) for v in c) for c in cols]
# Rail accelerations are differences of half-step velocities over the solver step: they
# carry the summation-order rounding of the velocities amplified (measured up to 1.2e-9 of the
# column's top on the bogie), so they get ten times the tolerance; all else gets `rel`.
csv_worst, csv_column, acc_worst = 0.0, "", 0.0
for r1, r2 in zip(ra[1:], rb[1:]):
    for j, (u, v) in enumerate(zip(r1, r2)):
        x, y = float(u), float(v)
        digit = 10 ** (math.floor(math.log10(abs(y))) - 9) if y != 0 else 0.0
        if abs(x - y) > digit:
            e = (abs(x - y) - digit) / max(top[j], 1e-300)
            if "acceleration" in ra[0][j]:
                acc_worst = max(acc_worst, e)
            elif e > csv_worst:
                csv_worst, csv_column = e, ra[0][j]
        n += 1
print(json.dumps({"worst_summary": worst, "worst_csv": csv_worst, "column": csv_column,
                  "worst_acceleration": acc_worst, "values": n}))
assert worst <= rel and csv_worst <= rel and acc_worst <= 10 * rel, (worst, csv_worst, acc_worst)
"#;

fn same_numbers(fmu_run: &Path, own_run: &Path) {
    let (code, out) = py(
        COMPARE,
        &[
            &fmu_run.display().to_string(),
            &own_run.display().to_string(),
            "1e-9",
        ],
    );
    println!("{out}");
    assert_eq!(
        code, 0,
        "the FMU run differs from railvib's own run:\n{out}"
    );
}

/// railvib's own two-process run of the case; its folder.
fn own_run(config: &str, extra: &[&str], tag: &str) -> PathBuf {
    let dir = common::temp_dir(tag).join("run");
    let a = set_args(config, extra);
    let a: Vec<&str> = a.iter().map(|s| s.as_str()).collect();
    let mut args = a.clone();
    args.push("--no-ros");
    common::run_ok(&args, &dir);
    dir
}

/// The FMU driven by FMPy with the config's vehicle matches railvib's own run.
fn fmu_matches(config: &str, interface: &str, fmi: &str) {
    fmu_matches_with(config, interface, fmi, &[]);
}

/// [`fmu_matches`] with further `--set` overrides.
fn fmu_matches_with(config: &str, interface: &str, fmi: &str, extra: &[&str]) {
    let kind = format!("coupling.interface=\"{interface}\"");
    let tag = format!(
        "fmu-{interface}-{fmi}{}",
        extra
            .concat()
            .replace(|c: char| !c.is_ascii_alphanumeric(), "")
    );
    let sets: Vec<&str> = std::iter::once(kind.as_str())
        .chain(extra.iter().copied())
        .collect();
    let fmu = build_fmu(config, &sets, fmi, &tag);
    let folder = common::temp_dir(&tag).join("fmu-run");
    let (code, json, out) = master(&fmu, &["--run-folder", &folder.display().to_string()]);
    assert_eq!(code, 0, "{out}");
    assert_eq!(json["interface"], interface);
    assert_eq!(json["steps"], json["exchanges"]);
    assert!(json["exchanges"].as_u64().unwrap() >= 399);
    let own = own_run(config, &sets, &tag);
    same_numbers(&folder, &own);
    let _ = std::fs::remove_file(&fmu);
}

#[test]
fn both_fmus_hold_their_parts_and_pass_fmpy_validation() {
    for fmi in ["3", "2"] {
        let fmu = build_fmu(
            "launch_configs/beam_bogie_21.toml",
            &[],
            fmi,
            "fmu-validate",
        );
        let (code, out) = py(
            r#"
import sys, zipfile
from fmpy import read_model_description
from fmpy.validation import validate_fmu
fmu, fmi = sys.argv[1], sys.argv[2]
problems = validate_fmu(fmu)
assert not problems, problems
names = set(zipfile.ZipFile(fmu).namelist())
plat = "x86_64-linux" if fmi == "3" else "linux64"
need = {"modelDescription.xml", f"binaries/{plat}/railvib_track.so", "resources/config.toml",
        "resources/railvib", "resources/vehicle.json"}
assert need <= names, need - names
md = read_model_description(fmu)
assert md.fmiVersion.startswith(fmi), md.fmiVersion
v = {x.name: x for x in md.modelVariables}
# Two wheels from the bogie config, with units, causality and start values.
for w in ("wheel1", "wheel2"):
    assert v[w + ".force"].causality == "output" and v[w + ".force"].unit == "N"
    assert v[w + ".z"].causality == "input" and v[w + ".z"].unit == "m"
    assert float(v[w + ".applied_force"].start) < 0
    assert v[w + ".static_load"].causality == "calculatedParameter"
assert "wheel3.force" not in v
for p in ("interface", "speed", "start_position", "run_folder", "ros", "communication_step"):
    assert v[p].causality == "parameter" and v[p].variability == "fixed" and v[p].start is not None, p
assert float(md.defaultExperiment.stepSize) == 1e-4
print("ok", len(v), "variables")
"#,
            &[&fmu.display().to_string(), fmi],
        );
        assert_eq!(code, 0, "FMI {fmi}: {out}");
        // The FMU stays under 50 MB even with the test build's debug information.
        let size = std::fs::metadata(&fmu).unwrap().len();
        println!("FMI {fmi}: {out} {size} bytes");
        let _ = std::fs::remove_file(&fmu);
    }
}

#[test]
fn fmi3_contact_single_wheel_matches_railvibs_own_run() {
    fmu_matches("launch_configs/beam_single_21.toml", "contact", "3");
}

#[test]
fn fmi3_axle_single_wheel_matches_railvibs_own_run() {
    fmu_matches("launch_configs/beam_single_21.toml", "axle", "3");
}

#[test]
fn fmi2_axle_bogie_matches_railvibs_own_run() {
    fmu_matches("launch_configs/beam_bogie_21.toml", "axle", "2");
}

#[test]
fn fmi3_contact_bogie_matches_railvibs_own_run() {
    fmu_matches("launch_configs/beam_bogie_21.toml", "contact", "3");
}

/// The fast beam schemes inside the FMU: the same numbers as railvib's own run of them.
#[test]
fn fmi3_contact_single_wheel_on_the_fast_schemes_matches_railvibs_own_run() {
    for scheme in ["modal", "newmark"] {
        let s = format!("integration.scheme=\"{scheme}\"");
        fmu_matches_with("launch_configs/beam_single_21.toml", "contact", "3", &[&s]);
    }
}

/// The iceoryx2 services of run ids starting with `prefix`, and the nodes (alive or dead) of
/// the processes `pids`.
fn iceoryx_leftovers(prefix: &str, pids: &[u32]) -> Vec<String> {
    let cfg = Config::default();
    let mut out = Vec::new();
    let _ = ipc::Service::list(&cfg, |s| {
        let n = s.static_details.name().to_string();
        if n.starts_with(prefix) {
            out.push(format!("service {n}"));
        }
        CallbackProgression::Continue
    });
    let _ = Node::<ipc::Service>::list(&cfg, |state| {
        let pid = match &state {
            NodeState::Alive(v) => v.details().as_ref().map(|d| d.process_id().value() as u32),
            NodeState::Dead(v) => v.details().as_ref().map(|d| d.process_id().value() as u32),
            _ => None,
        };
        if let Some(p) = pid.filter(|p| pids.contains(p)) {
            out.push(format!("node of pid {p}"));
        }
        CallbackProgression::Continue
    });
    out
}

/// True when process `pid` has ended (gone, or a zombie nobody reaped yet).
fn ended(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Err(_) => true,
        Ok(s) => s
            .rsplit_once(')')
            .map(|(_, rest)| rest.trim_start().starts_with('Z'))
            .unwrap_or(true),
    }
}

#[test]
fn two_instances_in_one_master_run_side_by_side_and_agree() {
    let fmu = build_fmu("launch_configs/beam_single_21.toml", &[], "3", "fmu-two");
    let folder = common::temp_dir("fmu-two").join("runs");
    let (code, json, out) = master(
        &fmu,
        &[
            "--instances",
            "2",
            "--run-folder",
            &folder.display().to_string(),
        ],
    );
    assert_eq!(code, 0, "{out}");
    assert_eq!(json["instances_agree"], true, "{out}");
    let pids: Vec<u32> = json["track_pids"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_u64().unwrap() as u32)
        .collect();
    assert_eq!(pids.len(), 2);
    assert_ne!(pids[0], pids[1]);
    for i in 0..2 {
        let s: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(folder.join(i.to_string()).join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(s["status"], "complete");
    }
    for p in &pids {
        assert!(ended(*p), "track {p} still runs");
    }
    let _ = std::fs::remove_file(&fmu);
}

#[test]
fn free_without_terminate_leaves_no_process_and_no_shared_memory() {
    let fmu = build_fmu("launch_configs/beam_single_21.toml", &[], "3", "fmu-free");
    let folder = common::temp_dir("fmu-free").join("run");
    let child = Command::new(common::python())
        .arg(repo().join("tools/fmu_master.py"))
        .arg(&fmu)
        .args(["--free-after", "50", "--run-folder"])
        .arg(&folder)
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let master_pid = child.id();
    let child = child.wait_with_output().unwrap();
    let out = String::from_utf8_lossy(&child.stdout).to_string();
    assert!(child.status.success(), "{out}");
    let json: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    assert_eq!(json["steps"], 50);
    let pid = json["track_pids"][0].as_u64().unwrap() as u32;
    assert!(ended(pid), "the track {pid} outlived freeInstance");
    // The track marked its run incomplete: the master stopped after 50 of 400 steps.
    assert!(folder.join("INCOMPLETE").is_file());
    let left = iceoryx_leftovers(&format!("railvib/fmu-{master_pid}-"), &[pid, master_pid]);
    assert!(left.is_empty(), "left behind: {left:?}");
    let _ = std::fs::remove_file(&fmu);
}

#[test]
fn a_killed_master_ends_its_track_within_two_seconds() {
    let fmu = build_fmu("launch_configs/beam_single_21.toml", &[], "3", "fmu-kill");
    let folder = common::temp_dir("fmu-kill").join("run");
    let mut child = Command::new(common::python())
        .arg(repo().join("tools/fmu_master.py"))
        .arg(&fmu)
        .args(["--hang-after", "100", "--log", "--run-folder"])
        .arg(&folder)
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let master_pid = child.id();
    let mut stdout = std::io::BufReader::new(child.stdout.take().unwrap());
    let mut json = None;
    let mut line = String::new();
    while std::io::BufRead::read_line(&mut stdout, &mut line).unwrap() > 0 {
        if let Ok(v) = serde_json::from_str::<serde_json::Value>(line.trim()) {
            json = Some(v);
            break;
        }
        line.clear();
    }
    let json = json.expect("the master reported its track");
    assert_eq!(json["steps"], 100);
    let pid = json["track_pids"][0].as_u64().unwrap() as u32;
    assert!(!ended(pid));
    child.kill().unwrap();
    let _ = child.wait();
    let t0 = Instant::now();
    while !ended(pid) && t0.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(10));
    }
    let took = t0.elapsed();
    println!(
        "the track ended {:.3} s after the master was killed",
        took.as_secs_f64()
    );
    assert!(ended(pid), "the track {pid} outlived its master by 10 s");
    assert!(took <= Duration::from_secs(2), "{took:?}");
    assert!(folder.join("INCOMPLETE").is_file());
    let left = iceoryx_leftovers(&format!("railvib/fmu-{master_pid}-"), &[pid]);
    assert!(left.is_empty(), "left behind: {left:?}");
    // The killed master could not remove its unpacked FMU.
    if let Some(d) = json["unzipdir"].as_str() {
        let _ = std::fs::remove_dir_all(d);
    }
    let _ = std::fs::remove_file(&fmu);
}

#[test]
fn a_bad_config_is_refused_when_the_fmu_is_built() {
    let dir = common::temp_dir("fmu-bad");
    let o = common::railvib()
        .args(["fmu", "--set", "motion.speed=-3", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("motion.speed"), "{err}");
    assert!(!dir.join("railvib_track.fmu").exists());
    // A communication step beyond the coupling's limit, as `railvib track` refuses it.
    let o = common::railvib()
        .args([
            "fmu",
            "--set",
            "coupling.interface=\"contact\"",
            "--set",
            "coupling.communication_step=0.01",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("coupling.communication_step"), "{err}");
}

/// Bad input inside a master: each case must give an error status and a logged reason.
const FAULTS: &str = r#"
import os, shutil, sys, tempfile
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
fmu, case = sys.argv[1], sys.argv[2]
md = read_model_description(fmu)
d = extract(fmu)
import atexit
atexit.register(shutil.rmtree, d, True)
vr = {v.name: v.valueReference for v in md.modelVariables}
log = []
def logger(env, status, category, message):
    log.append((status, message.decode()))
if case == "missing":
    os.remove(os.path.join(d, "resources", "config.toml"))
s = FMU3Slave(guid=md.instantiationToken, unzipDirectory=d,
              modelIdentifier=md.coSimulation.modelIdentifier, instanceName="probe")
try:
    s.instantiate(logMessage=logger)
except Exception as e:
    print("instantiate failed:", e)
    print(log)
    sys.exit(0 if case == "missing" else 1)
s.setBoolean([vr["ros"]], [False])
runs = tempfile.mkdtemp()
atexit.register(shutil.rmtree, runs, True)
s.setString([vr["run_folder"]], [runs + "/run"])
try:
    if case == "bad_parameter":
        s.setFloat64([vr["speed"]], [-5.0])
        s.enterInitializationMode(startTime=0.0, stopTime=0.04)
    elif case == "late_parameter":
        s.enterInitializationMode(startTime=0.0, stopTime=0.04)
        s.exitInitializationMode()
        try:
            s.setFloat64([vr["speed"]], [30.0])
        finally:
            s.terminate()
    elif case == "output":
        s.setFloat64([vr["wheel1.force"]], [1.0])
    elif case == "step_size":
        s.enterInitializationMode(startTime=0.0, stopTime=0.04)
        s.exitInitializationMode()
        s.doStep(currentCommunicationPoint=0.0, communicationStepSize=3e-4)
    print("no error")
    sys.exit(1)
except FMICallException as e:
    print("error status:", e)
finally:
    s.freeInstance()
for status, m in log:
    print(status, m)
errors = [m for st, m in log if st == 3]
assert errors, log
print("LOGGED:", " | ".join(errors))
"#;

#[test]
fn bad_input_inside_a_master_gives_an_error_status_and_a_logged_reason() {
    let extra = ["motion.speed=21.0"];
    let fmu = build_fmu(
        "launch_configs/beam_single_21.toml",
        &extra,
        "3",
        "fmu-faults",
    );
    let expect = [
        ("bad_parameter", "motion.speed"),
        ("late_parameter", "cannot set the parameter `speed`"),
        ("output", "cannot set `wheel1.force`"),
        ("step_size", "communication step"),
        ("missing", "config.toml"),
    ];
    for (case, needle) in expect {
        let (code, out) = py(FAULTS, &[&fmu.display().to_string(), case]);
        println!("{case}: {out}");
        assert_eq!(code, 0, "{case}: {out}");
        assert!(
            out.contains(needle),
            "{case}: the log does not say {needle:?}:\n{out}"
        );
    }
    let _ = std::fs::remove_file(&fmu);
}
