//! Frequency-domain response of the beam track (study §4.1).
//!
//! TEST GOALS:
//! 1. The block-tridiagonal solver with condensed sleepers equals a direct sparse LU (faer) of
//!    the full complex system `(K + iωC − ω²M) u = f`, with and without the wheel attached.
//! 2. The quasi-static end of the receptance is the static compliance of the time-domain model's
//!    static solve.
//! 3. On rigid supports the pinned-pinned frequency is that of a simply supported Timoshenko span
//!    (`railvib::analytical::timoshenko_span`, Timoshenko 1921).
//! 4. The pinned-pinned peak of the real track converges under mesh refinement.
//! 5. The explicit time-domain solver driven by a harmonic force reaches the steady-state
//!    amplitude and phase the frequency-domain solver predicts.

mod common;

use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use rustfft::num_complex::Complex64 as C;

use railvib::analytical::timoshenko_span::simply_supported_omega;
use railvib::config::{RunConfig, TrackConfig};
use railvib::track::beam::explicit::BeamExplicit;
use railvib::track::beam::harmonic::HarmonicSolver;
use railvib::track::beam::BeamTrack;
use railvib::track::harmonic::wheel_stiffness;
use railvib::track::{SecondOrderSystem, TrackModel};

const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

fn track(h: f64, f: impl FnOnce(&mut TrackConfig)) -> BeamTrack {
    let mut cfg = TrackConfig::default();
    cfg.mesh.element_size = h;
    f(&mut cfg);
    BeamTrack::new(&cfg).unwrap()
}

fn load_x() -> f64 {
    RunConfig::default().receptance_load_x()
}

/// Direct solve of the uncondensed system with faer's sparse LU.
fn direct(track: &BeamTrack, omega: f64, x: f64, attached: C) -> Vec<C> {
    let n = track.ndofs();
    let mut t: Vec<(usize, usize, C)> = Vec::new();
    for (i, j, k) in track.stiffness_triplets() {
        t.push((i, j, C::new(k, 0.0)));
    }
    for (i, j, c) in track.damping_triplets() {
        t.push((i, j, C::new(0.0, omega * c)));
    }
    for (i, &m) in track.lumped_mass().iter().enumerate() {
        t.push((i, i, C::new(-omega * omega * m, 0.0)));
    }
    let mut f = vec![0.0; n];
    track.scatter_vertical_load_into(x, 1.0, &mut f);
    let loaded: Vec<(usize, f64)> = f
        .iter()
        .enumerate()
        .filter(|p| *p.1 != 0.0)
        .map(|(i, &v)| (i, v))
        .collect();
    for &(i, a) in &loaded {
        for &(j, b) in &loaded {
            t.push((i, j, attached * (a * b)));
        }
    }
    t.sort_by_key(|a| (a.1, a.0));
    let mut merged: Vec<Triplet<usize, usize, C>> = Vec::new();
    for (r, c, v) in t {
        match merged.last_mut() {
            Some(l) if l.row == r && l.col == c => l.val += v,
            _ => merged.push(Triplet::new(r, c, v)),
        }
    }
    let a = SparseColMat::<usize, C>::try_new_from_triplets(n, n, &merged).unwrap();
    let lu = a.sp_lu().unwrap();
    let mut rhs = faer::Mat::<C>::from_fn(n, 1, |i, _| C::new(f[i], 0.0));
    lu.solve_in_place(rhs.as_mut());
    (0..n).map(|i| rhs[(i, 0)]).collect()
}

#[test]
fn block_tridiagonal_solver_equals_a_direct_sparse_lu() {
    let tr = track(8.75e-3, |_| {});
    let x = load_x();
    let mut load = Vec::new();
    tr.contact_weights_into(x, 0.0, &mut load);
    let mut s = HarmonicSolver::new(&tr);
    let nn = tr.n_nodes();
    for f in [0.5, 65.0, 340.0, 837.0, 1200.0] {
        let omega = TWO_PI * f;
        for wheel in [
            None,
            Some(wheel_stiffness(omega, 561.0, None)),
            Some(wheel_stiffness(omega, 561.0, Some(1.4e9))),
        ] {
            let z = wheel.unwrap_or_default();
            s.solve(omega, &load, z);
            let d = direct(&tr, omega, x, z);
            let scale = d[..nn].iter().fold(0.0f64, |a, v| a.max(v.norm()));
            for (i, (a, b)) in s.rail_deflection().iter().zip(&d[..nn]).enumerate() {
                let e = (a - b).norm();
                assert!(
                    e <= 1e-9 * scale,
                    "f = {f} Hz, node {i}: {e:e} of {scale:e}"
                );
            }
            for (k, z) in s.sleeper_displacement().iter().enumerate() {
                assert!((z - d[2 * nn + k]).norm() <= 1e-9 * scale);
            }
        }
    }
}

#[test]
fn quasi_static_end_is_the_static_compliance() {
    let tr = track(4.375e-3, |_| {});
    let x = load_x();
    let mut f = vec![0.0; tr.ndofs()];
    tr.scatter_vertical_load_into(x, 1.0, &mut f);
    let u = tr.static_solve(&f).unwrap();
    let statik = tr.rail_kinematics_at(x, &u, &u).z;
    let mut load = Vec::new();
    tr.contact_weights_into(x, 0.0, &mut load);
    let mut s = HarmonicSolver::new(&tr);
    s.solve(0.0, &load, C::new(0.0, 0.0));
    let a = s.displacement(&load);
    println!("static compliance {statik:.9e} m/N, receptance at 0 Hz {a:.9e}");
    assert!((a.re / statik - 1.0).abs() < 1e-10);
    assert!(a.im.abs() < 1e-12 * statik.abs());
    // The wheel mass adds nothing at 0 Hz, and little at 1 Hz.
    s.solve(TWO_PI, &load, wheel_stiffness(TWO_PI, 561.0, None));
    assert!((s.displacement(&load).re / statik - 1.0).abs() < 1e-3);
}

/// |receptance| at the loading point of `tr` at `f` [Hz], track alone.
fn magnitude(s: &mut HarmonicSolver<'_>, load: &[(usize, f64)], f: f64) -> f64 {
    s.solve(TWO_PI * f, load, C::new(0.0, 0.0));
    s.displacement(load).norm()
}

/// Frequency of the first local maximum of |α| above `from` [Hz], scanning at `step` and
/// refining by golden-section search.
fn first_peak(tr: &BeamTrack, from: f64, step: f64) -> f64 {
    let mut load = Vec::new();
    tr.contact_weights_into(load_x(), 0.0, &mut load);
    let mut s = HarmonicSolver::new(tr);
    let mut f = from;
    let (mut a, mut b) = (
        magnitude(&mut s, &load, f),
        magnitude(&mut s, &load, f + step),
    );
    loop {
        let c = magnitude(&mut s, &load, f + 2.0 * step);
        if b > a && b >= c {
            break;
        }
        (a, b) = (b, c);
        f += step;
        assert!(f < 2.0 * from, "no peak found");
    }
    // The peak lies in [f, f + 2·step].
    let (mut lo, mut hi) = (f, f + 2.0 * step);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let x1 = hi - g * (hi - lo);
        let x2 = lo + g * (hi - lo);
        if magnitude(&mut s, &load, x1) > magnitude(&mut s, &load, x2) {
            hi = x2;
        } else {
            lo = x1;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn pinned_pinned_frequency_on_rigid_supports_is_the_simply_supported_span() {
    let tr = track(4.375e-3, |c| {
        c.support.pad_stiffness = 1e15;
        c.support.ballast_stiffness = 1e15;
    });
    let r = TrackConfig::default().rail;
    let s = tr.section();
    let f_an = simply_supported_omega(s.ei, s.kga, s.rho_a, s.rho_i, 0.7, 1) / TWO_PI;
    let f_fe = first_peak(&tr, 0.95 * f_an, 0.25);
    println!(
        "pinned-pinned on rigid supports: FE {f_fe:.3} Hz, Timoshenko span {f_an:.3} Hz (κ = {})",
        r.shear_coefficient
    );
    assert!((f_fe / f_an - 1.0).abs() < 1e-3, "{f_fe} vs {f_an}");
}

#[test]
fn pinned_pinned_peak_converges_with_the_mesh() {
    let peaks: Vec<f64> = [8.75e-3, 4.375e-3, 0.875e-3]
        .iter()
        .map(|&h| first_peak(&track(h, |_| {}), 780.0, 1.0))
        .collect();
    println!(
        "pinned-pinned peak: {:.5} / {:.5} / {:.5} Hz at 8.75 / 4.375 / 0.875 mm",
        peaks[0], peaks[1], peaks[2]
    );
    let (c, d, f) = (peaks[0], peaks[1], peaks[2]);
    assert!((d - f).abs() < (c - f).abs(), "no convergence: {peaks:?}");
    assert!(
        (d / f - 1.0).abs() < 2e-3,
        "default mesh off by {}",
        d / f - 1.0
    );
    // Faster than first order: the error falls by more than 3 from 8.75 to 4.375 mm (second
    // order gives about 4).
    let ratio = (c - f).abs() / (d - f).abs();
    assert!(ratio > 3.0, "error ratio {ratio}");
}

#[test]
fn harmonic_time_domain_run_reaches_the_frequency_domain_amplitude() {
    let tr = track(8.75e-3, |_| {});
    let x = load_x();
    let mut load = Vec::new();
    tr.contact_weights_into(x, 0.0, &mut load);
    let mut fd = HarmonicSolver::new(&tr);
    let dt = 0.9 * 2.0 / tr.max_eigenvalue_bound().sqrt();
    let f0 = 1.0e4;
    for f in [100.0, 340.0, 600.0] {
        let omega = TWO_PI * f;
        fd.solve(omega, &load, C::new(0.0, 0.0));
        let alpha = fd.displacement(&load);
        // Force F0·sin(ωt), switched on smoothly over 20 ms; steady state measured over whole
        // periods after 0.15 s by a least-squares fit of a·sin + b·cos.
        let mut s = BeamExplicit::new(tr.clone(), dt, 2, 0.0);
        let t_on = 0.02;
        let t_fit = 0.15;
        let periods = (0.05 * f).round();
        let t_end = t_fit + periods / f;
        let n_end = (t_end / dt).round() as u64;
        let (mut ss, mut cc, mut sc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for n in 0..n_end {
            let t = n as f64 * dt;
            if t >= t_fit {
                let y = s.rail_point(x).z;
                let (sn, cs) = ((omega * t).sin(), (omega * t).cos());
                ss += sn * sn;
                cc += cs * cs;
                sc += sn * cs;
                ys += y * sn;
                yc += y * cs;
            }
            let ramp = if t < t_on {
                (0.5 * std::f64::consts::PI * t / t_on).sin().powi(2)
            } else {
                1.0
            };
            s.add_vertical_load(x, f0 * ramp * (omega * t).sin());
            s.advance();
        }
        let det = ss * cc - sc * sc;
        let a = (ys * cc - yc * sc) / det;
        let b = (yc * ss - ys * sc) / det;
        // Force Im[F0·e^{iωt}] gives Im[α·F0·e^{iωt}] = F0·(Re α·sin + Im α·cos): α·F0 = a + i·b.
        let td = C::new(a, b);
        let expected = alpha * f0;
        let rel = (td.norm() / expected.norm() - 1.0).abs();
        let phase = (td.arg() - expected.arg()).to_degrees();
        println!("{f} Hz: time domain {:.5e} m, frequency domain {:.5e} m ({:.3} %), phase difference {phase:.2}°", td.norm(), expected.norm(), rel * 100.0);
        assert!(rel < 0.02, "{f} Hz: amplitude off by {:.2} %", rel * 100.0);
        assert!(phase.abs() < 2.0, "{f} Hz: phase off by {phase}°");
    }
}
