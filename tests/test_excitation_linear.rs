//! A small harmonic rail roughness on the beam track against linear theory, and superposition.
//!
//! A roughness r = a sin(2π x/λ) rolled over at V excites the contact at f = V/λ. Linearised
//! about the static load, the contact force line there is
//!
//! ```text
//!   F(f) = a / |α_rail(f) + α_wheel(f) + α_contact|,   α_contact = 1/k_H, k_H = dF/dδ at the static load
//! ```
//!
//! with α_rail the track's point receptance at the contact (`railvib receptance`'s solver),
//! α_wheel the vehicle's receptance at the wheel, both displacement per force towards the other
//! body. The rail receptance varies over a bay (sleeper against mid-span), and the wheel
//! carries that variation with it: in the quasi-static limit F(t) = a e^{iωt}/α_tot(x(t)), so
//! the line at f is a·|⟨1/α_tot⟩| with ⟨·⟩ the mean over the bay. That is the prediction
//! asserted; a/|⟨α_tot⟩| is printed beside it (at the pinned-pinned resonance, ≈ 1 kHz, the
//! two differ by 15 %, and the simulation follows ⟨1/α_tot⟩ to 0.5 %).
//!
//! Each roughness run is compared with the same run on smooth surfaces: the difference of the
//! contact forces is the roughness response alone (the sleeper-passing lines and the start
//! transient, identical in both, cancel). The frequencies are odd multiples of V/(2d) = 15 Hz,
//! the window is two sleeper periods: the roughness line and the parametric sidebands
//! f ± k·V/d all fall on bins of the window, and none on the line.

mod common;

use std::sync::atomic::AtomicBool;

use railvib::config::{RunConfig, DEFAULT_CONFIG_TOML};
use railvib::run::Prepared;
use rustfft::num_complex::Complex64 as C;

const SPEED: f64 = 21.0;
const D: f64 = 0.7;
const T0: f64 = 0.05;
/// Two sleeper periods at 21 m/s.
const WINDOW: f64 = 2.0 * D / SPEED;

fn case(entries: &str) -> RunConfig {
    let text = format!("{DEFAULT_CONFIG_TOML}\n{entries}");
    let overrides: Vec<String> = [
        "name=\"excitation_linear\"",
        "track.support.bays=30",
        "motion.profile=\"constant\"",
        &format!("motion.speed={SPEED}"),
        &format!("motion.end_time={}", T0 + WINDOW + 0.002),
        &format!("analysis.window_start={T0}"),
        &format!("analysis.window_end={}", T0 + WINDOW),
        "integration.threads=1",
        "coupling.transport=\"in_process\"",
        "output.plots=false",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    RunConfig::from_toml_with_overrides(&text, "test", &overrides).expect("valid case")
}

fn harmonic(a: f64, f: f64) -> String {
    format!(
        "[[excitation]]\nkind = \"harmonic\"\namplitude = {a:e}\nwavelength = {:.17e}\n",
        SPEED / f
    )
}

/// Contact force over the window [N] and the step [s].
fn force(cfg: &RunConfig) -> (Vec<f64>, f64) {
    let sim = Prepared::new(cfg)
        .expect("set-up")
        .run(&(), &AtomicBool::new(false))
        .expect("run");
    (
        sim.recorders[0].window_force.clone(),
        sim.summary.run.time_step,
    )
}

/// Removes the least-squares quadratic (the slow vehicle modes' share of the difference).
fn detrend(y: &mut [f64]) {
    let n = y.len() as f64;
    let t = |k: usize| 2.0 * k as f64 / (n - 1.0) - 1.0;
    // Legendre basis 1, t, (3t² − 1)/2: nearly orthogonal on a uniform grid.
    let basis = |k: usize| [1.0, t(k), 0.5 * (3.0 * t(k) * t(k) - 1.0)];
    let mut g = nalgebra::Matrix3::<f64>::zeros();
    let mut b = nalgebra::Vector3::<f64>::zeros();
    for (k, &v) in y.iter().enumerate() {
        let p = nalgebra::Vector3::from(basis(k));
        g += p * p.transpose();
        b += p * v;
    }
    let c = g.lu().solve(&b).expect("regular");
    for (k, v) in y.iter_mut().enumerate() {
        let p = basis(k);
        *v -= c[0] * p[0] + c[1] * p[1] + c[2] * p[2];
    }
}

/// Amplitude of the line at `f` [Hz] of `y` sampled every `dt` [s].
fn line(y: &[f64], dt: f64, f: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * f * dt;
    let s: C = y
        .iter()
        .enumerate()
        .map(|(k, &v)| C::from_polar(v, -w * k as f64))
        .sum();
    2.0 * s.norm() / y.len() as f64
}

/// The linear prediction a·|⟨1/α_tot⟩| and a/|⟨α_tot⟩| at f [Hz].
fn prediction(cfg: &RunConfig, a: f64, f: f64, x_window: f64) -> (f64, f64) {
    let omega = 2.0 * std::f64::consts::PI * f;
    let track = railvib::track::harmonic::build(cfg).expect("harmonic track");
    let mut solver = track.solver();
    let vehicle = railvib::vehicle::build(cfg);
    let d = railvib::vehicle::wheel_dynamic_stiffness(&*vehicle, omega).expect("wheel");
    let alpha_w = C::new(1.0, 0.0) / C::new(d[(0, 0)].re, d[(0, 0)].im);
    let load = 100.0e3;
    let c_h = cfg.contact.hertz_constant;
    let delta = (load / c_h).powf(2.0 / 3.0);
    let k_h = 1.5 * c_h * delta.sqrt();
    let alpha_c = C::new(1.0 / k_h, 0.0);
    // The bay the window starts in, at 32 points.
    let bay0 = (x_window / D).floor() * D;
    let n = 32;
    let (mut inv, mut mean) = (C::new(0.0, 0.0), C::new(0.0, 0.0));
    for k in 0..n {
        let x = bay0 + (k as f64 + 0.5) / n as f64 * D;
        let w = track.weights(x).expect("weights");
        solver.solve(omega, &w, C::new(0.0, 0.0)).expect("solve");
        let total = solver.displacement(&w) + alpha_w + alpha_c;
        inv += C::new(1.0, 0.0) / total;
        mean += total;
    }
    (a * (inv / n as f64).norm(), a / (mean / n as f64).norm())
}

#[test]
fn harmonic_roughness_force_follows_linear_theory_from_45_hz_to_2_khz() {
    let a = 1.0e-6;
    let smooth_cfg = case("");
    let (smooth, dt) = force(&smooth_cfg);
    let x_window = smooth_cfg.start_x() + SPEED * T0;
    println!("f [Hz]  λ [mm]   F_sim [N]  a<1/α> [N]  a/<α> [N]  error");
    let mut worst_core: f64 = 0.0;
    for f in [
        45.0, 105.0, 195.0, 315.0, 495.0, 705.0, 1005.0, 1395.0, 1995.0,
    ] {
        let cfg = case(&harmonic(a, f));
        let (rough, dt2) = force(&cfg);
        assert_eq!(dt, dt2, "the excitation changed the step");
        assert_eq!(rough.len(), smooth.len());
        let mut diff: Vec<f64> = rough.iter().zip(&smooth).map(|(r, s)| r - s).collect();
        detrend(&mut diff);
        let sim = line(&diff, dt, f);
        let (pred, pred_mean_alpha) = prediction(&cfg, a, f, x_window);
        let err = sim / pred - 1.0;
        println!(
            "{f:6.0}  {:7.2}  {sim:9.3}  {pred:9.3}  {pred_mean_alpha:9.3}  {:+.2} %",
            SPEED / f * 1e3,
            100.0 * err
        );
        if f >= 100.0 {
            if f <= 1000.0 {
                worst_core = worst_core.max(err.abs());
            }
            assert!(
                err.abs() < 0.03,
                "{f} Hz: simulated line {sim:.3} N against linear theory {pred:.3} N ({:+.2} %)",
                100.0 * err
            );
        } else {
            // 45 Hz: the window holds three periods only, and the track's P2 resonance
            // (≈ 50–70 Hz, excited when the roughness starts under the wheel at t = 0) has not
            // died out by the window's start; its tail shares the lowest bins. Checked within
            // 10 % (−5.9 % when written).
            assert!(
                err.abs() < 0.10,
                "{f} Hz: simulated line {sim:.3} N against linear theory {pred:.3} N ({:+.2} %)",
                100.0 * err
            );
        }
    }
    println!("worst error at 100–1000 Hz: {:.2} %", 100.0 * worst_core);
}

#[test]
fn two_harmonics_superpose_within_the_hertz_nonlinearity() {
    // Hertz F = C δ^{3/2} about δ₀: F = F₀ + k e + (k/(4δ₀)) e² + …, so the cross term of two
    // responses e₁, e₂ is (k/(2δ₀)) e₁e₂: relative to the linear response about max|e|/(2δ₀).
    // It is second order: ten times smaller amplitudes give a ten times smaller relative
    // residual.
    let (f1, f2) = (195.0, 705.0);
    let smooth_cfg = case("");
    let (smooth, _) = force(&smooth_cfg);
    let delta0 = (100.0e3 / smooth_cfg.contact.hertz_constant).powf(2.0 / 3.0);
    let mut relative = Vec::new();
    for a in [2.0e-6, 0.2e-6] {
        let resp = |entries: &str| -> Vec<f64> {
            force(&case(entries))
                .0
                .iter()
                .zip(&smooth)
                .map(|(r, s)| r - s)
                .collect()
        };
        let e1 = resp(&harmonic(a, f1));
        let e2 = resp(&harmonic(a, f2));
        let e12 = resp(&format!("{}\n{}", harmonic(a, f1), harmonic(a, f2)));
        let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        let sum: Vec<f64> = e1.iter().zip(&e2).map(|(a, b)| a + b).collect();
        let residual: Vec<f64> = e12.iter().zip(&sum).map(|(a, b)| a - b).collect();
        let rel = rms(&residual) / rms(&sum);
        let bound = a / (2.0 * delta0);
        println!(
            "a = {a:e} m: residual {:.3e} of the summed response (Hertz estimate {bound:.3e})",
            rel
        );
        assert!(
            rel < 2.0 * bound,
            "a = {a}: superposition residual {rel:.3e} above twice the Hertz estimate {bound:.3e}"
        );
        relative.push(rel);
    }
    let ratio = relative[0] / relative[1];
    println!("residual ratio for 10x the amplitude: {ratio:.2}");
    assert!(
        (5.0..20.0).contains(&ratio),
        "the residual scales as {ratio:.2} for 10x the amplitude, not as a second-order term (10)"
    );
}
