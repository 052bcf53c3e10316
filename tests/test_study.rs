//! `railvib study`: the quick study end to end, its report read by an independent HTML parser
//! (tools/check_report.py, lxml), the study-values file against the study's figure list, reuse
//! of earlier runs by config hash, the refusal of another study's folder, and resumption after
//! an interruption.
//!
//! One quick study with `--plane` (short runs, coarse meshes, the plane smoke cases; about three
//! minutes on two cores) is made once and shared by the tests of this file.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;

use serde_json::Value as Json;

fn values_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/study_values.toml")
}

fn study(args: &[&str], out: &Path) -> Output {
    common::railvib()
        .args(["study", "--quick", "--out"])
        .arg(out)
        .args(args)
        .output()
        .unwrap()
}

/// The shared quick study with `--plane`.
fn quick() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = common::temp_dir("study-quick").join("study");
        let o = study(&["--plane"], &dir);
        assert!(
            o.status.success(),
            "railvib study --quick --plane failed: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        dir
    })
}

fn record(dir: &Path) -> Json {
    serde_json::from_str(&std::fs::read_to_string(dir.join("study.json")).unwrap()).unwrap()
}

/// Part id → its state (`ran`, `reused`, `missing`).
fn states(dir: &Path) -> Vec<(String, String)> {
    record(dir)["parts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["id"].as_str().unwrap().to_string(),
                p["state"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

fn check_report(dir: &Path) -> Json {
    let v = values_file();
    common::python_check("check_report.py", dir, &[v.to_str().unwrap()])
}

/// The number of `[[item.value]]` entries of the values file, read with the toml crate.
fn value_count() -> usize {
    let t: toml::Table = std::fs::read_to_string(values_file())
        .unwrap()
        .parse()
        .unwrap();
    t["item"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| {
            i.get("value")
                .and_then(|v| v.as_array())
                .map_or(0, Vec::len)
        })
        .sum()
}

#[test]
fn values_file_holds_the_studys_figures_and_tables_in_order() {
    // The study's figures and tables as its text numbers them: Figs. 1–29 without 12 (the
    // track model of the steady-state analysis, a schematic) and 26 (the vehicle's structure,
    // a schematic), which the study's comparison does not need, then Tables 1–5.
    let mut want: Vec<String> = (1..=29)
        .filter(|n| *n != 12 && *n != 26)
        .map(|n| format!("fig{n}"))
        .collect();
    want.extend((1..=5).map(|n| format!("table{n}")));
    let t: toml::Table = std::fs::read_to_string(values_file())
        .unwrap()
        .parse()
        .unwrap();
    let items = t["item"].as_array().unwrap();
    let ids: Vec<&str> = items.iter().map(|i| i["id"].as_str().unwrap()).collect();
    assert_eq!(ids, want, "docs/study_values.toml items");
    for i in items {
        let id = i["id"].as_str().unwrap();
        let label = i["label"].as_str().unwrap();
        let n = id.trim_start_matches(char::is_alphabetic);
        let expect = if id.starts_with("fig") {
            format!("Fig. {n}")
        } else {
            format!("Table {n}")
        };
        assert_eq!(label, expect, "{id}: label");
        assert!(
            !i["section"].as_str().unwrap().is_empty(),
            "{id}: no section"
        );
        for v in i
            .get("value")
            .and_then(|v| v.as_array())
            .into_iter()
            .flatten()
        {
            assert!(
                v.get("quantity").is_some() && v.get("study").is_some(),
                "{id}: {v:?}"
            );
        }
    }
    // And the library's own check: every source parses and names a planned part or a metric.
    railvib::study::values::StudyValues::embedded().unwrap();
}

#[test]
fn quick_study_report_has_every_figure_and_every_table_row() {
    let dir = quick();
    let r = check_report(dir);
    assert_eq!(r["sections"], 32, "{r}");
    assert_eq!(
        r["value_rows"].as_u64().unwrap() as usize,
        value_count(),
        "{r}"
    );
    // Every figure of the study has at least one railvib picture; the tables have none.
    assert_eq!(
        r["sections_without_images"],
        serde_json::json!(["table1", "table2", "table3", "table4", "table5"]),
        "{r}"
    );
    assert_eq!(r["images"], r["md_images"], "{r}");
    assert_eq!(r["missing_shown"], serde_json::json!([]), "{r}");
    // With every part present, every value of the file resolves, but one: the quick runs'
    // 10 ms window has no one-third-octave band at or below 160 Hz (its spectrum's resolution
    // is 100 Hz). The full study resolves it (0.1 s window, bands from 20 Hz).
    let unresolved: Vec<&str> = r["unresolved"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(unresolved.len(), 1, "{r}");
    assert!(
        unresolved[0].starts_with("fig5 row 3: — (no bands at or below 160 Hz"),
        "{r}"
    );
    for (id, state) in states(dir) {
        assert_eq!(state, "ran", "part {id}");
        assert!(dir.join("runs").join(&id).is_dir(), "runs/{id}");
    }
    // Overlays where the study compares the models: both models in the accelerance and the
    // run figures (each drawn only when both parts are present).
    for f in [
        "fig13_track.png",
        "fig22_force.png",
        "fig22_spectrum.png",
        "fig23_wheel_z.png",
        "fig27_force.png",
        "fig29_wheel_z.png",
        "fig5_force.png",
    ] {
        assert!(common::is_png(&dir.join("figures").join(f)), "{f}");
    }
    // Model sizes and wall times of every part, from the runs.
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for p in record(dir)["parts"].as_array().unwrap() {
        let wall = p["wall_time"].as_f64().unwrap();
        assert!(wall > 0.0, "{p}");
        assert!(md.contains(&format!("| {} |", p["id"].as_str().unwrap())));
    }
}

#[test]
fn report_checker_rejects_a_lost_figure_and_a_lost_row() {
    let dir = quick();
    let bad = common::temp_dir("study-bad");
    for f in ["report.html", "report.md", "study.json"] {
        std::fs::copy(dir.join(f), bad.join(f)).unwrap();
    }
    std::fs::create_dir_all(bad.join("figures")).unwrap();
    for e in std::fs::read_dir(dir.join("figures")).unwrap() {
        let p = e.unwrap().path();
        if p.file_name().unwrap() != "fig3_speed.png" {
            std::fs::copy(&p, bad.join("figures").join(p.file_name().unwrap())).unwrap();
        }
    }
    // Drop the first value row of Fig. 22's table.
    let html = std::fs::read_to_string(bad.join("report.html")).unwrap();
    let at = html.find("data-item=\"fig22\"").unwrap();
    let row = at + html[at..].find("<tr><td>").unwrap();
    let end = row + html[row..].find("</tr>").unwrap() + "</tr>".len();
    std::fs::write(
        bad.join("report.html"),
        format!("{}{}", &html[..row], &html[end..]),
    )
    .unwrap();
    let o = std::process::Command::new(common::python())
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/check_report.py"))
        .arg(&bad)
        .arg(values_file())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "the checker passed a damaged report");
    assert!(err.contains("fig3_speed.png does not exist"), "{err}");
    assert!(err.contains("fig22: "), "{err}");
}

#[test]
fn earlier_runs_are_reused_by_config_hash_and_a_mismatch_is_reported() {
    let a = quick().join("runs");
    let base = common::temp_dir("study-reuse");
    // The beam parts alone (no plane runs), and a beam_single_21 with another pad stiffness.
    let beam = base.join("beam");
    let other = base.join("other");
    std::fs::create_dir_all(&beam).unwrap();
    for (id, _) in states(quick()) {
        if !id.starts_with("plane_single") && !id.starts_with("plane_bogie") {
            let o = std::process::Command::new("cp")
                .args(["-r"])
                .arg(a.join(&id))
                .arg(beam.join(&id))
                .status()
                .unwrap();
            assert!(o.success());
        }
    }
    std::fs::create_dir_all(&other).unwrap();
    let mutated = other.join("beam_single_21");
    assert!(std::process::Command::new("cp")
        .arg("-r")
        .arg(a.join("beam_single_21"))
        .arg(&mutated)
        .status()
        .unwrap()
        .success());
    let cfg = std::fs::read_to_string(mutated.join("config.toml")).unwrap();
    let changed = cfg.replacen(
        "pad_stiffness = 200000000.0",
        "pad_stiffness = 300000000.0",
        1,
    );
    assert_ne!(cfg, changed, "pad_stiffness not found in config.toml");
    std::fs::write(mutated.join("config.toml"), changed).unwrap();

    let out = base.join("study");
    let o = study(
        &[
            "--runs",
            other.to_str().unwrap(),
            "--runs",
            beam.to_str().unwrap(),
        ],
        &out,
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // The mismatch is said on the console and in the report, naming the differing key.
    assert!(
        err.contains("not reusing") && err.contains("track.support.pad_stiffness"),
        "{err}"
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("<ul id=\"rejected\">") && html.contains("track.support.pad_stiffness"));
    for (id, state) in states(&out) {
        let plane_run = id.starts_with("plane_single") || id.starts_with("plane_bogie");
        assert_eq!(
            state,
            if plane_run { "missing" } else { "reused" },
            "part {id}"
        );
    }
    let folder = record(&out)["parts"][1]["folder"]
        .as_str()
        .unwrap()
        .to_string();
    assert_eq!(
        Path::new(&folder),
        std::fs::canonicalize(beam.join("beam_single_21")).unwrap()
    );
    // The missing plane runs appear as missing, with the command that makes each.
    let r = check_report(&out);
    let shown: Vec<&str> = r["missing_shown"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(
        shown,
        ["plane_bogie_21", "plane_single_21", "plane_single_42"],
        "{r}"
    );
    assert!(html.contains("railvib run launch_configs/plane_smoke_single.toml"));
}

#[test]
fn another_studys_folder_is_refused_without_resume() {
    let base = common::temp_dir("study-refuse");
    // A folder with other files.
    let foreign = base.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let o = study(&[], &foreign);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("is not empty") && err.contains("--resume"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(foreign.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(!foreign.join("runs").exists());
    // The quick study's folder, asked for the full study.
    let o = common::railvib()
        .args(["study", "--out"])
        .arg(quick())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("it is a quick study"), "{err}");
    // With --resume, the foreign folder is used (here entirely from the quick study's runs).
    let runs = quick().join("runs");
    let o = study(
        &["--resume", "--plane", "--runs", runs.to_str().unwrap()],
        &foreign,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(states(&foreign).iter().all(|(_, s)| s == "reused"));
    assert_eq!(
        std::fs::read_to_string(foreign.join("notes.txt")).unwrap(),
        "mine"
    );
}

#[test]
fn an_interrupted_study_resumes_with_what_it_finished() {
    let runs = quick().join("runs");
    let out = common::temp_dir("study-interrupt").join("study");
    // The beam runs only from scratch: the cheap parts before them come from the quick study.
    let child = common::railvib()
        .args(["study", "--quick", "--quiet", "--out"])
        .arg(&out)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until a part has finished, then interrupt.
    let t0 = std::time::Instant::now();
    loop {
        std::thread::sleep(std::time::Duration::from_millis(50));
        let ran = std::fs::read_to_string(out.join("study.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<Json>(&t).ok())
            .is_some_and(|r| {
                r["parts"]
                    .as_array()
                    .is_some_and(|ps| ps.iter().any(|p| p["state"] == "ran"))
            });
        if ran {
            break;
        }
        assert!(t0.elapsed().as_secs() < 300, "no part finished in 300 s");
    }
    unsafe_sigint(child.id());
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let finished: Vec<String> = states(&out)
        .into_iter()
        .filter(|(_, s)| s == "ran")
        .map(|(id, _)| id)
        .collect();
    assert!(!finished.is_empty());
    // The report exists and shows the rest as missing.
    check_report(&out);
    // Rerun: what finished is reused from the study's own runs/, the rest from the quick study.
    let o = study(&["--plane", "--runs", runs.to_str().unwrap()], &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rec = record(&out);
    for p in rec["parts"].as_array().unwrap() {
        let id = p["id"].as_str().unwrap();
        assert_eq!(p["state"], "reused", "{id}");
        let folder = p["folder"]
            .as_str()
            .unwrap_or_else(|| panic!("{id} not reused: {p}"));
        let own = std::fs::canonicalize(out.join("runs").join(id)).ok();
        if finished.iter().any(|f| f == id) {
            assert_eq!(Some(PathBuf::from(folder)), own, "{id}");
        }
    }
}

/// Sends SIGINT to a child process (the way Ctrl-C reaches it).
fn unsafe_sigint(pid: u32) {
    let s = std::process::Command::new("kill")
        .args(["-INT", &pid.to_string()])
        .status()
        .unwrap();
    assert!(s.success());
}
