//! The exit status says what went wrong: 2 for a usage or config error (change the command
//! line or the config), 1 for a runtime failure (the same command may work elsewhere), 130
//! for an interruption (tested with the runs it interrupts: `test_processes.rs`,
//! `test_cli_run_folder.rs`, `test_study.rs`). The error is one line, each cause once.

mod common;

fn status_and_stderr(args: &[&str]) -> (Option<i32>, String) {
    let out = common::railvib().args(args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

#[test]
fn usage_and_config_errors_exit_2() {
    let missing = "/nonexistent/railvib-case.toml";
    for args in [
        // clap's own usage errors
        &["no-such-command"][..],
        &["run", "--no-such-flag"],
        // config errors: a range, an unknown key, a missing file, a malformed override
        &["config", "--set", "track.rail.density=1"],
        &["config", "--set", "track.rail.densty=7850"],
        &["config", missing],
        &["config", "--set", "motion.speed"],
        &["run", "--quiet", "--set", "motion.speed=-1"],
        // a config error only the model finds: a time step above the stable limit
        &["config", "--set", "integration.time_step=1e-3"],
        // a run too long for the step limit, refused at the handshake
        &[
            "run",
            "--quiet",
            "--no-ros",
            "--set",
            "coupling.transport=\"in_process\"",
            "--set",
            "integration.time_step=1e-9",
        ],
        // an argument out of range
        &["contact", "--friction", "5"],
        &["compare", "--max-frequency", "-1", "a", "b"],
    ] {
        let (code, err) = status_and_stderr(args);
        assert_eq!(code, Some(2), "railvib {args:?}: {err}");
        assert!(!err.contains("panicked"), "railvib {args:?}: {err}");
    }
}

#[test]
fn runtime_failures_exit_1_and_print_each_cause_once() {
    // Writing into /proc fails whatever the config: a runtime failure.
    let (code, err) = status_and_stderr(&[
        "receptance",
        "launch_configs/beam_receptance_mid_span.toml",
        "--quiet",
        "--set",
        "receptance.frequency_step=50.0",
        "--out",
        "/proc/railvib-test-exit-codes",
    ]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("railvib: error: "), "{err}");
    // The OS error appears once, not once per layer that quotes it.
    let os = err.matches("(os error").count();
    assert_eq!(os, 1, "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}

#[test]
fn a_pad_stiffness_no_pad_height_reaches_is_a_config_error_naming_what_to_set() {
    // 50 GN/m is in the field's range, but a bonded 60 MPa pad reaches only ≈ 2.6 GN/m at
    // the thinnest allowed height (1 mm): the pad-height search fails before any stepping,
    // in one process and in two.
    let dir = common::temp_dir("pad-search");
    for transport in ["in_process", "processes"] {
        let out = dir.join(transport);
        let (code, err) = status_and_stderr(&[
            "run",
            "launch_configs/plane_smoke_single.toml",
            "--quiet",
            "--no-ros",
            "--out",
            out.to_str().unwrap(),
            "--set",
            "track.support.pad_stiffness=5e10",
            "--set",
            &format!("coupling.transport=\"{transport}\""),
        ]);
        assert_eq!(code, Some(2), "{transport}: {err}");
        assert!(
            err.contains("no pad height in [1, 50] mm") && err.contains("track.plane.pad_height"),
            "{transport}: {err}"
        );
        assert!(!err.contains("panicked"), "{transport}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_plane_mesh_beyond_the_set_up_limit_is_refused_before_it_is_assembled() {
    // The finest contact element (0.1 mm, in range) makes 667 112 elements with the default
    // sizes: ≈ 7 GB and half a minute of set-up before the limit; refused from the mesh's
    // element count instead, by `config` and by `run`, naming the sizes to coarsen.
    for cmd in ["config", "run"] {
        let dir = common::temp_dir("plane-limit");
        let out = dir.join("run");
        let mut args = vec![
            cmd,
            "launch_configs/plane_single_21.toml",
            "--set",
            "track.plane.contact_element_size=1e-4",
        ];
        if cmd == "run" {
            args.extend(["--quiet", "--no-ros", "--out", out.to_str().unwrap()]);
        }
        let (code, err) = status_and_stderr(&args);
        assert_eq!(code, Some(2), "{cmd}: {err}");
        assert!(
            err.contains("667112 elements")
                && err.contains(&railvib::config::ranges::MAX_PLANE_ELEMENTS.to_string())
                && err.contains("track.plane.contact_element_size"),
            "{cmd}: {err}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
    // A wheel without coarsening steps (the fuzzer's `config` that ran past 120 s): 2.7 M
    // wheel elements, refused from the count, naming the field.
    let (code, err) = status_and_stderr(&[
        "config",
        "launch_configs/plane_wheel_flat_21.toml",
        "--set",
        "track.plane.wheel.transitions=0",
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("track.plane.wheel.transitions, now 0"),
        "{err}"
    );
}
