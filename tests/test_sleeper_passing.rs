//! Sleeper passing: over the constant-speed window of the study profile the contact force
//! oscillates at V/d (study §4.2: 30 Hz at 21 m/s, 60 Hz at 42 m/s) about a mean equal to the
//! static wheel load (the vehicle does not accelerate on average).
//!
//! On the default 4.375 mm mesh. (On the 8.75 mm mesh the mesh-passing ripple at V/h = 2.4 kHz
//! is as large as the sleeper-passing line at 21 m/s, see `test_mesh_convergence.rs`.)

mod common;

fn check(speed: f64, expected_hz: f64) {
    let cfg = common::case(&[&format!("motion.speed={speed}"), "output.plots=false"]);
    let sim = common::simulate(&cfg);
    let s = &sim.summary;
    let cf = &s.wheels[0].contact_force;
    let df = s.run.spectrum_resolution;
    println!(
        "V = {speed} m/s: dominant {:.2} Hz ({:.1} N), mean {:.2} N, resolution {df:.2} Hz",
        cf.dominant_frequency, cf.dominant_amplitude, cf.stats.mean
    );
    assert!((s.run.sleeper_passing_frequency - expected_hz).abs() < 1e-6);
    assert!(
        (cf.dominant_frequency - expected_hz).abs() <= 0.5 * df,
        "dominant {} Hz, expected {expected_hz} Hz",
        cf.dominant_frequency
    );
    assert!(
        cf.mean_relative_to_static.abs() < 1e-3,
        "mean off by {}",
        cf.mean_relative_to_static
    );
    // The line at V/d is the largest dynamic component and clearly above the noise.
    let first = &cf.sleeper_passing_harmonics[0];
    assert_eq!(first.amplitude, cf.dominant_amplitude);
    assert!(
        first.amplitude > 100.0,
        "sleeper-passing amplitude {} N",
        first.amplitude
    );
    assert_eq!(cf.lost_contact_steps, 0);
}

#[test]
fn contact_force_oscillates_at_the_sleeper_passing_frequency_at_21_m_s() {
    check(21.0, 30.0);
}

#[test]
fn contact_force_oscillates_at_the_sleeper_passing_frequency_at_42_m_s() {
    check(42.0, 60.0);
}
