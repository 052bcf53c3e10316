//! The short version of the config fuzzer (`tools/fuzz_configs.py`; the full corpus is 500
//! mutants of every launch config, see the README): mutants of the default case go through
//! `railvib config` and the accepted ones through short runs, with no panic, no signal and
//! no exit status outside the documented ones.

mod common;

#[test]
fn fuzzed_mutants_of_the_default_case_neither_panic_nor_exit_outside_the_documented_codes() {
    let dir = common::temp_dir("fuzz");
    let o = std::process::Command::new(common::python())
        .arg("tools/fuzz_configs.py")
        .arg(env!("CARGO_BIN_EXE_railvib"))
        .args([
            "--seed",
            "27",
            "--per-config",
            "60",
            "--runs-per-config",
            "4",
            "--configs",
            "beam_single_21",
            "--jobs",
            "2",
            "--end-time",
            "0.002",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "findings:\n{out}\n{err}");
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("findings.json")).unwrap()).unwrap();
    let c = &report["counts"];
    assert_eq!(c["mutants"], 60, "{c}");
    assert_eq!(c["findings"], 0, "{c}");
    // Both outcomes are exercised: refused mutants and accepted ones that ran.
    assert!(c["config_refused"].as_u64().unwrap() > 10, "{c}");
    assert!(c["config_accepted"].as_u64().unwrap() >= 4, "{c}");
    assert_eq!(c["runs"], 4, "{c}");
    let _ = std::fs::remove_dir_all(&dir);
}
