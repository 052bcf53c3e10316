//! What a run does with odd output folders and with processes that die: the folder is checked
//! before any process starts, a non-empty one needs --force, a killed track or launcher leaves
//! a readable log and a marker that says why, a track that dies before the handshake is
//! noticed by the vehicle at once; and what a run prints off a terminal.

mod common;

use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use common::processes::{pids_with, signal, stderr_of, unique, wait_until_stepping, wait_within};
use common::{LONG, SHORT};

fn run(args: &[&str], out: &Path) -> std::process::Output {
    common::railvib()
        .args(["run", "--quiet", "--no-ros", "--out"])
        .arg(out)
        .args(args)
        .output()
        .unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn an_unwritable_folder_fails_before_any_process_starts() {
    let id = unique("unw");
    let t0 = Instant::now();
    let o = common::railvib()
        .args([
            "run",
            "--quiet",
            "--no-ros",
            "--run-id",
            &id,
            "--out",
            "/proc/railvib-x",
        ])
        .args(SHORT)
        .output()
        .unwrap();
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("/proc/railvib-x"), "{err}");
    // Nothing was started: no child to wait for, nothing to mark incomplete.
    assert!(!err.contains("marked incomplete"), "{err}");
    assert!(!err.contains("process"), "no child process is named: {err}");
    assert!(pids_with(&[&id]).is_empty());
    // Before this check the vehicle waited for 5 s and was killed.
    assert!(t0.elapsed() < Duration::from_secs(4), "{:?}", t0.elapsed());
    // A file where the folder should be is a usage error.
    let dir = common::temp_dir("notafolder");
    let file = dir.join("file");
    std::fs::write(&file, b"x").unwrap();
    let o = run(SHORT, &file);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("is not a folder"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_non_empty_folder_needs_force_and_force_removes_the_old_run_files_only() {
    let dir = common::temp_dir("force");
    let out = dir.join("run");
    let mut with_plots = SHORT.to_vec();
    with_plots.extend(["--set", "output.plots=true"]);
    let o = run(&with_plots, &out);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(out.join("contact_force.png").exists());
    std::fs::write(out.join("notes.txt"), b"mine").unwrap();
    // Again into the same folder, without plots: refused, the old run untouched.
    let o = run(SHORT, &out);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("is not empty") && err.contains("--force"),
        "{err}"
    );
    assert!(out.join("contact_force.png").exists());
    // With --force: the old plots are gone, the user's file stays, the run is complete.
    let mut forced = SHORT.to_vec();
    forced.push("--force");
    let o = run(&forced, &out);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let pngs: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .filter(|e| e.path().extension().is_some_and(|x| x == "png"))
        .collect();
    assert!(
        pngs.is_empty(),
        "plots of the earlier run are left: {pngs:?}"
    );
    assert_eq!(std::fs::read(out.join("notes.txt")).unwrap(), b"mine");
    assert!(out.join("summary.json").exists() && !out.join("INCOMPLETE").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

fn spawn_run(id: &str, out: &Path, args: &[&str]) -> std::process::Child {
    common::railvib()
        .args(["run", "--quiet", "--no-ros", "--run-id", id, "--out"])
        .arg(out)
        .args(args)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn a_killed_track_leaves_a_readable_log_and_the_cause_in_the_marker() {
    let dir = common::temp_dir("killtrack");
    let out = dir.join("run");
    let id = unique("kt");
    // Rail profiles and contacts every step fill the log's 1 MiB chunks within a second.
    let mut args = LONG.to_vec();
    args.extend([
        "--set",
        "telemetry.rail_profile_rate=1e6",
        "--set",
        "telemetry.contact_rate=1e7",
    ]);
    let mut run = spawn_run(&id, &out, &args);
    wait_until_stepping(&out);
    // Kill once at least one whole chunk is on disk (the log grows by whole chunks).
    let partial = out.join(".telemetry.mcap.tmp");
    let t0 = Instant::now();
    while std::fs::metadata(&partial).map_or(0, |m| m.len()) < 1 << 16 {
        assert!(t0.elapsed() < Duration::from_secs(60), "the log never grew");
        std::thread::sleep(Duration::from_millis(20));
    }
    let tracks = pids_with(&["track", &id]);
    assert_eq!(tracks.len(), 1, "one track child");
    signal(tracks[0], libc::SIGKILL);
    let (status, _) = wait_within(&mut run, Duration::from_secs(20), "railvib run");
    let err = stderr_of(&mut run);
    assert_eq!(status.code(), Some(1), "{err}");
    let marker = std::fs::read_to_string(out.join("INCOMPLETE")).unwrap();
    assert!(
        marker.contains("the track process was killed by signal 9"),
        "{marker}"
    );
    assert!(!marker.contains("run in progress"), "{marker}");
    // "recovered N messages of the killed track's …"
    let recovered: u64 = err
        .split("recovered ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no recovery reported: {err}"));
    // The log is a complete MCAP file again: railvib's reader and the independent one (the
    // `mcap` package, through the file's summary section) open it and count the same.
    let log = out.join("telemetry.mcap");
    let o = common::railvib().arg("inspect").arg(&log).output().unwrap();
    assert!(o.status.success(), "inspect: {}", text(&o.stderr));
    let script = "import sys\nfrom mcap.reader import make_reader\n\
        r = make_reader(open(sys.argv[1], 'rb'))\n\
        s = r.get_summary()\nassert s is not None, 'no summary section'\n\
        print(sum(1 for _ in r.iter_messages()), s.statistics.message_count)";
    let o = std::process::Command::new(common::python())
        .args(["-c", script])
        .arg(&log)
        .output()
        .unwrap();
    assert!(o.status.success(), "mcap reader: {}", text(&o.stderr));
    let counts: Vec<u64> = text(&o.stdout)
        .split_whitespace()
        .map(|n| n.parse().unwrap())
        .collect();
    // The vehicle's own log (complete) is merged in after the recovery.
    assert_eq!(counts[0], counts[1], "{counts:?}");
    assert!(recovered > 0, "{err}");
    assert!(counts[0] >= recovered, "{counts:?} < {recovered}");
    assert!(
        pids_with(&[&id]).is_empty(),
        "no process of the run is left"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_killed_launcher_takes_its_children_with_it() {
    let dir = common::temp_dir("killrun");
    let out = dir.join("run");
    let id = unique("kr");
    let mut run = spawn_run(&id, &out, LONG);
    wait_until_stepping(&out);
    let children = || {
        let mut p = pids_with(&["track", &id]);
        p.extend(pids_with(&["vehicle", &id]));
        p
    };
    assert_eq!(children().len(), 2, "track and vehicle run");
    signal(run.id(), libc::SIGKILL);
    let _ = run.wait();
    // The children get SIGTERM from the kernel and stop as an interrupted run.
    let t0 = Instant::now();
    while !children().is_empty() {
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "children outlive their launcher: {:?}",
            children()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let marker = std::fs::read_to_string(out.join("INCOMPLETE")).unwrap();
    assert!(marker.contains("interrupted"), "{marker}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_track_killed_before_the_handshake_is_noticed_by_the_vehicle_at_once() {
    let dir = common::temp_dir("earlytrack");
    let out = dir.join("run");
    let id = unique("et");
    // The plane track takes seconds to build before it answers the vehicle's hello.
    let mut run = common::railvib()
        .args(["run", "--quiet", "--no-ros", "--run-id", &id, "--out"])
        .arg(&out)
        .args(["--case", "plane_smoke_single"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let track = loop {
        if let Some(&pid) = pids_with(&["track", &id]).first() {
            break pid;
        }
        assert!(t0.elapsed() < Duration::from_secs(20), "no track started");
        std::thread::sleep(Duration::from_millis(5));
    };
    // Let the vehicle start and say hello, well before the plane is built.
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        !out.join("config.toml").exists(),
        "the handshake was too fast"
    );
    signal(track, libc::SIGKILL);
    let (status, took) = wait_within(&mut run, Duration::from_secs(30), "railvib run");
    let err = stderr_of(&mut run);
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(err.contains("lost the track"), "the vehicle noticed: {err}");
    // Without the check the vehicle waited until the launcher killed it after 5 s (or for
    // the 60 s connect timeout).
    assert!(took < Duration::from_secs(4), "{took:?}");
    let marker = std::fs::read_to_string(out.join("INCOMPLETE")).unwrap();
    assert!(
        marker.contains("the track process was killed by signal 9"),
        "{marker}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn off_a_terminal_a_run_prints_progress_lines_and_no_wait_notice() {
    let dir = common::temp_dir("lines");
    let out = dir.join("run");
    // 0.1 s at 21 m/s: 131 580 steps, reported by the solver every 8192 steps.
    let o = common::railvib()
        .args(["run", "--no-ros", "--out"])
        .arg(&out)
        .args(SHORT)
        .args(["--set", "motion.end_time=0.1"])
        .output()
        .unwrap();
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.contains(" % (")).collect();
    // At each 5 % passed (the run is far shorter than the 60 s interval) up to 100 %: the
    // solver's reports come every 6 %, so each one passes a new 5 % mark.
    let percents: Vec<u64> = lines
        .iter()
        .map(|l| {
            l.trim_start_matches("railvib:")
                .trim()
                .split(' ')
                .next()
                .unwrap()
                .parse()
                .unwrap()
        })
        .collect();
    assert!(percents.len() >= 12 && percents.len() <= 21, "{err}");
    assert!(percents.windows(2).all(|w| w[1] > w[0]), "{percents:?}");
    assert_eq!(percents.last(), Some(&100), "{err}");
    assert!(lines.iter().all(|l| l.contains("steps")), "{err}");
    // The vehicle is railvib's own child: no "waiting for a vehicle" notice.
    assert!(!err.contains("waiting up to"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_disk_too_small_for_the_outputs_fails_before_the_first_step_and_keeps_the_folder() {
    // A 4 MiB tmpfs in a private mount namespace: the run's timeseries.csv alone needs ~13 MB
    // (5 s at 20 kHz), so its reservation fails before any stepping. Before, the whole run was
    // stepped and then lost at the final write.
    let dir = common::temp_dir("fulldisk");
    let mnt = dir.join("small");
    std::fs::create_dir_all(&mnt).unwrap();
    let root = unsafe { libc::geteuid() } == 0;
    let mut script = format!(
        "mount -t tmpfs -o size=4m railvib-test {m} && {bin} run --quiet --no-ros --out {m}/run",
        m = mnt.display(),
        bin = env!("CARGO_BIN_EXE_railvib")
    );
    for a in LONG {
        script.push_str(&format!(" '{a}'"));
    }
    let mut cmd = std::process::Command::new("unshare");
    if !root {
        cmd.arg("-r");
    }
    // The marker and config are read inside the namespace, where the tmpfs is.
    script = format!(
        "{script}; status=$?; echo \"status=$status\"; cat {m}/run/INCOMPLETE; ls -a {m}/run",
        m = mnt.display()
    );
    let t0 = Instant::now();
    let o = cmd
        .args(["-m", "sh", "-c", &script])
        .output()
        .expect("unshare (util-linux) is needed for this test");
    let (out, err) = (text(&o.stdout), text(&o.stderr));
    assert!(o.status.success(), "the namespace could not be made: {err}");
    assert!(out.contains("status=1"), "{out}\n{err}");
    assert!(
        err.contains("not enough space for") && err.contains("timeseries.csv"),
        "{err}"
    );
    // What was written is kept and says why the run did not start.
    assert!(out.contains("run not started: not enough space"), "{out}");
    assert!(out.contains("config.toml"), "{out}");
    assert!(!out.contains("summary.json"), "{out}");
    // No stepping happened: the 5 s case takes minutes to step.
    assert!(t0.elapsed() < Duration::from_secs(60), "{:?}", t0.elapsed());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn plots_come_as_svg_when_asked_and_an_xml_parser_reads_their_curves() {
    let dir = common::temp_dir("svg");
    let out = dir.join("run");
    let mut args = SHORT.to_vec();
    args.extend([
        "--set",
        "output.plots=true",
        "--set",
        "output.plot_format=\"svg\"",
    ]);
    let o = run(&args, &out);
    assert!(o.status.success(), "{}", text(&o.stderr));
    // The time plots draw every sample of timeseries.csv in the analysis window [w0, w1).
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let (w0, w1) = (
        s["analysis_window"][0].as_f64().unwrap(),
        s["analysis_window"][1].as_f64().unwrap(),
    );
    let in_window = std::fs::read_to_string(out.join("timeseries.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse::<f64>().unwrap())
        .filter(|&t| t >= w0 && t < w1)
        .count();
    assert!(in_window > 50, "{in_window} samples in the window");
    for stem in [
        "contact_force",
        "contact_force_spectrum",
        "wheel_displacement",
    ] {
        assert!(!out.join(format!("{stem}.png")).exists(), "{stem}.png");
        let svg = out.join(format!("{stem}.svg"));
        // An independent XML parser: the root is <svg> and the curve is a polyline of many
        // points (the window holds hundreds of samples).
        let script = "import sys, xml.etree.ElementTree as ET\n\
            root = ET.parse(sys.argv[1]).getroot()\n\
            assert root.tag.endswith('svg'), root.tag\n\
            pts = [len(e.get('points', '').split()) for e in root.iter() if e.tag.endswith('polyline')]\n\
            print(max(pts) if pts else 0)";
        let o = std::process::Command::new(common::python())
            .args(["-c", script])
            .arg(&svg)
            .output()
            .unwrap();
        assert!(o.status.success(), "{stem}: {}", text(&o.stderr));
        let points: usize = text(&o.stdout).trim().parse().unwrap();
        if stem == "contact_force_spectrum" {
            // The lines of spectrum.csv above 0 Hz up to the plot's 2 kHz.
            let lines = std::fs::read_to_string(out.join("spectrum.csv"))
                .unwrap()
                .lines()
                .skip(1)
                .map(|l| l.split(',').next().unwrap().parse::<f64>().unwrap())
                .filter(|&f| f > 0.0 && f <= 2000.0)
                .count();
            assert!(lines >= 5, "{lines} spectral lines");
            assert_eq!(points, lines, "{stem}: one polyline point per line");
        } else {
            assert_eq!(points, in_window, "{stem}: one polyline point per sample");
        }
    }
    // A format railvib does not write is refused by name.
    let o = common::railvib()
        .args(["config", "--set", "output.plot_format=\"gif\""])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("plot_format"),
        "{}",
        text(&o.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
