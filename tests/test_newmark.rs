//! The beam track's Newmark scheme (`integration.scheme = "newmark"`), the implicit reference
//! on the full mesh: agreement with the explicit solver on the default case (the 600–1200 Hz
//! line included, which the modal scheme's condensation misses), HHT-α, the static start at
//! rest, second-order convergence in the step, and bit-identical reruns in one process and in
//! two.
//!
//! Energy conservation of the undamped average-acceleration rule, to round-off, and the
//! banded solve are unit tests (`integrate::newmark`, `integrate::banded`,
//! `track::beam::newmark`).

mod common;

use common::{case, simulate};
use railvib::output::summary::WheelSummary;

const NEWMARK: &str = "integration.scheme=\"newmark\"";
const IN_PROCESS: &str = "coupling.transport=\"in_process\"";

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn wheel(overrides: &[&str]) -> WheelSummary {
    let s = simulate(&case(overrides));
    s.summary.wheels[0].clone()
}

/// Every figure of `n` against the explicit run `e` within the targets: the mean
/// within 0.01 %, the 30 Hz line and the RMS of the dynamic part within 0.5 %, the wheel's
/// mean within 1e-5 and peak-to-peak within 0.5 %, the ripple-free high-frequency ½ p-p within
/// 5 %, and the strongest line of 600–1200 Hz at the same frequency within 2 %.
fn assert_agrees(n: &WheelSummary, e: &WheelSummary, what: &str) {
    let (ec, nc) = (&e.contact_force, &n.contact_force);
    assert!(
        rel(nc.stats.mean, ec.stats.mean) < 1e-4,
        "{what}: mean {} vs {}",
        nc.stats.mean,
        ec.stats.mean
    );
    let l30 = |w: &WheelSummary| w.contact_force.sleeper_passing_harmonics[0].amplitude;
    assert!(
        rel(l30(n), l30(e)) < 5e-3,
        "{what}: 30 Hz {} vs {}",
        l30(n),
        l30(e)
    );
    assert!(
        rel(nc.stats.rms_dynamic, ec.stats.rms_dynamic) < 5e-3,
        "{what}: RMS dynamic {} vs {}",
        nc.stats.rms_dynamic,
        ec.stats.rms_dynamic
    );
    let (ez, nz) = (&e.wheel_displacement, &n.wheel_displacement);
    assert!(
        rel(nz.mean, ez.mean) < 1e-5,
        "{what}: wheel z {} vs {}",
        nz.mean,
        ez.mean
    );
    assert!(rel(nz.peak_to_peak, ez.peak_to_peak) < 5e-3);
    let er = ec
        .high_frequency
        .below_mesh_passing
        .expect("ripple-free band");
    let nr = nc
        .high_frequency
        .below_mesh_passing
        .expect("ripple-free band");
    assert!(
        rel(nr.amplitude, er.amplitude) < 0.05,
        "{what}: ½ p-p {} vs {}",
        nr.amplitude,
        er.amplitude
    );
    let (ep, np) = (
        ec.high_frequency.band_peak.expect("band line"),
        nc.high_frequency.band_peak.expect("band line"),
    );
    assert_eq!(ep.frequency, np.frequency, "{what}: 600–1200 Hz line moved");
    assert!(
        rel(np.amplitude, ep.amplitude) < 0.02,
        "{what}: 600–1200 Hz line {} vs {}",
        np.amplitude,
        ep.amplitude
    );
}

/// The default case (0.3 s at 21 m/s): Newmark at its default step (20 µs), undamped and with
/// HHT α = −0.05, against the explicit solver at its stable step (0.76 µs).
///
/// Measured (α = 0): mean 1e-8, 30 Hz −0.04 %, RMS dynamic −0.02 %, ripple-free ½ p-p +0.24 %,
/// the 810 Hz line 20.1 N on both.
#[test]
fn the_default_case_agrees_with_the_explicit_solver() {
    let e = wheel(&[IN_PROCESS]);
    let n = wheel(&[IN_PROCESS, NEWMARK]);
    assert_agrees(&n, &e, "α = 0");
    let h = wheel(&[IN_PROCESS, NEWMARK, "integration.hht_alpha=-0.05"]);
    assert_agrees(&h, &e, "α = −0.05");
}

/// A wheel standing still keeps the static start: the first step from the full mesh's static
/// equilibrium under the static load stays there.
#[test]
fn a_wheel_at_rest_keeps_the_static_start() {
    for alpha in ["0.0", "-0.2"] {
        let a = format!("integration.hht_alpha={alpha}");
        let s = simulate(&case(&[
            IN_PROCESS,
            NEWMARK,
            &a,
            "motion.profile=\"constant\"",
            "motion.speed=0.0",
            "motion.end_time=0.05",
            "output.plots=false",
        ]));
        let load = s.summary.wheels[0].static_load;
        let rows = &s.recorders[0].rows;
        assert!(rows.len() > 100);
        let z0 = rows[0].z_rail;
        for r in rows {
            assert!(
                (r.force - load).abs() < 1e-6 * load,
                "α {alpha}, t = {}: F = {}",
                r.t,
                r.force
            );
            assert!(
                (r.z_rail - z0).abs() < 1e-9 * z0.abs(),
                "α {alpha}, t = {}: z = {}",
                r.t,
                r.z_rail
            );
            assert!(
                r.a_rail.abs() < 1e-3,
                "α {alpha}, t = {}: a = {}",
                r.t,
                r.a_rail
            );
        }
    }
}

/// The step converges at second order: the RMS of the dynamic force at 20 and 10 µs against
/// 5 µs, on 0.1 s (the error falls about 4× per halving; asserted: at least 3×).
#[test]
fn the_step_converges_at_second_order() {
    let at = |dt: &str| {
        let step = format!("integration.time_step={dt}");
        wheel(&[
            IN_PROCESS,
            NEWMARK,
            &step,
            "motion.profile=\"constant\"",
            "motion.end_time=0.1",
            "output.plots=false",
        ])
    };
    let (a, b, c) = (at("2e-5"), at("1e-5"), at("5e-6"));
    let f = |w: &WheelSummary| w.contact_force.stats.rms_dynamic;
    let (e20, e10) = ((f(&a) - f(&c)).abs(), (f(&b) - f(&c)).abs());
    // Richardson: with e(h) ∝ h², e20/e10 against the 5 µs run is (16−1)/(4−1) = 5.
    assert!(
        e10 < e20 / 3.0,
        "RMS dynamic: {e20} at 20 µs, {e10} at 10 µs"
    );
    assert!(e20 < 5e-3 * f(&c), "{e20} of {}", f(&c));
}

/// Reruns are bit for bit the same, and so are one process and two (single wheel and bogie,
/// whose two wheels' forces are solved together with their cross flexibilities).
#[test]
fn reruns_and_two_processes_are_bit_identical() {
    for case_name in [None, Some("beam_bogie_21.toml")] {
        let sets = [
            NEWMARK,
            "integration.hht_alpha=-0.1",
            "motion.profile=\"constant\"",
            "motion.end_time=0.02",
            "output.plots=false",
        ];
        let files = |transport: Option<&str>| {
            let out = common::temp_dir("newmark-processes");
            let mut args: Vec<String> = Vec::new();
            if let Some(n) = case_name {
                args.push(
                    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                        .join("launch_configs")
                        .join(n)
                        .display()
                        .to_string(),
                );
            }
            for s in sets.into_iter().chain(transport) {
                args.push("--set".into());
                args.push(s.into());
            }
            args.push("--no-ros".into());
            let argv: Vec<&str> = args.iter().map(String::as_str).collect();
            common::run_ok(&argv, &out);
            let read = |f: &str| std::fs::read(out.join(f)).unwrap();
            let r = (read("timeseries.csv"), read("vehicle.csv"));
            let _ = std::fs::remove_dir_all(&out);
            r
        };
        let one = files(Some(IN_PROCESS));
        let again = files(Some(IN_PROCESS));
        assert!(one == again, "{case_name:?}: rerun differs");
        let two = files(None);
        assert!(one == two, "{case_name:?}: one process and two differ");
        let csv = String::from_utf8(one.0).unwrap();
        assert!(
            csv.lines().count() > 100,
            "{case_name:?}: {} rows",
            csv.lines().count()
        );
    }
}

/// The bogie: both wheels within the targets of the explicit run (0.3 s at 21 m/s).
#[test]
fn the_bogie_agrees_with_the_explicit_solver() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("launch_configs/beam_bogie_21.toml");
    let run = |extra: &[&str]| {
        let mut o: Vec<String> = vec![IN_PROCESS.into(), "output.plots=false".into()];
        o.extend(extra.iter().map(|s| s.to_string()));
        simulate(&railvib::config::RunConfig::from_file_with_overrides(&path, &o).unwrap())
    };
    let (e, n) = (run(&[]), run(&[NEWMARK]));
    for w in 0..2 {
        assert_agrees(
            &n.summary.wheels[w],
            &e.summary.wheels[w],
            &format!("wheel {w}"),
        );
    }
}
