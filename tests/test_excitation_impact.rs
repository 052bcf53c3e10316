//! Wheel flats on the beam track: the impact converges in the time step and the element size,
//! the raw profile hits harder than the rigid wheel's centre trajectory, through loss of
//! contact and re-impact the undamped system gains no energy beyond the work the moving
//! surface does on the contact, and the fast schemes (Newmark, modal) follow the explicit
//! impact.
//!
//! A new (sharp-edged) 50 mm flat on the 0.46 m wheel, 0.68 mm deep, at a constant 42 m/s on a
//! 30-bay track: the flat reaches the rail 0.8 m after the start (t ≈ 19 ms), and the wheel
//! leaves the rail over it.

mod common;

use std::sync::atomic::AtomicBool;

use railvib::config::{RunConfig, DEFAULT_CONFIG_TOML};
use railvib::coupling::in_process::{connect, InProcess};
use railvib::coupling::lockstep::run_track;
use railvib::coupling::{TrackNode, VehicleNode};
use railvib::run::Prepared;

const SPEED: f64 = 42.0;
/// Rolled distance to the flat's centre [m].
const HIT: f64 = 0.8;
const RADIUS: f64 = 0.46;

fn flat(method: &str) -> String {
    format!(
        "[[excitation]]\nkind = \"wheel_flat\"\nshape = \"new\"\nlength = 0.05\n\
         angle = {:.17e}\nmethod = \"{method}\"\nwheel_radius = {RADIUS}\n",
        HIT / RADIUS
    )
}

fn case(entries: &str, extra: &[&str]) -> RunConfig {
    let text = format!("{DEFAULT_CONFIG_TOML}\n{entries}");
    let mut overrides: Vec<String> = [
        "name=\"flat\"",
        "track.support.bays=30",
        "motion.profile=\"constant\"",
        &format!("motion.speed={SPEED}"),
        "motion.end_time=0.03",
        "analysis.window_start=0.005",
        "analysis.window_end=0.03",
        "integration.threads=1",
        "coupling.transport=\"in_process\"",
        "output.plots=false",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    overrides.extend(extra.iter().map(|s| s.to_string()));
    RunConfig::from_toml_with_overrides(&text, "test", &overrides).expect("valid case")
}

/// The impact figures of a run: peak force [N], total time without contact [s], first
/// re-impact's position [m].
fn impact(cfg: &RunConfig) -> (f64, f64, f64) {
    let sim = Prepared::new(cfg)
        .expect("set-up")
        .run(&(), &AtomicBool::new(false))
        .expect("run");
    let imp = sim.summary.wheels[0]
        .impacts
        .clone()
        .expect("a run with an excitation reports impacts");
    let lost: f64 = imp.losses.iter().map(|l| l.duration).sum();
    let first = imp.losses.first().map_or(f64::NAN, |l| l.impact_position);
    assert_eq!(
        imp.features.len(),
        1,
        "one passage of the flat in the window"
    );
    let p = &imp.features[0];
    assert!((p.position - (cfg.start_x() + HIT)).abs() < 1e-9);
    (imp.peak_force, lost, first)
}

#[test]
fn the_flat_impact_converges_in_the_time_step_and_the_element_size() {
    let trajectory = flat("trajectory");
    // Time step: the stable step × 0.9, × 0.45, × 0.225 on the default mesh.
    let mut by_dt = Vec::new();
    for sf in ["0.9", "0.45", "0.225"] {
        let (peak, lost, at) = impact(&case(
            &trajectory,
            &[&format!("integration.safety_factor={sf}")],
        ));
        println!("safety factor {sf}: peak {peak:.1} N, {lost:.3e} s without contact, re-impact at {at:.4} m");
        assert!(
            lost > 0.0,
            "the wheel leaves the rail over the flat at 42 m/s"
        );
        by_dt.push(peak);
    }
    let (d1, d2) = ((by_dt[0] - by_dt[1]).abs(), (by_dt[1] - by_dt[2]).abs());
    println!("time step: successive differences {d1:.1} N, {d2:.1} N");
    assert!(
        d2 < d1 || d2 < 1e-4 * by_dt[2],
        "no convergence in Δt: {by_dt:?}"
    );
    assert!(
        d2 < 0.01 * by_dt[2],
        "peak still changes by {d2:.1} N at the finest step"
    );
    // Element size: 8.75, 4.375, 2.1875 mm (each step at 0.9 of its own limit).
    let mut by_h = Vec::new();
    for h in ["8.75e-3", "4.375e-3", "2.1875e-3"] {
        let (peak, _, _) = impact(&case(
            &trajectory,
            &[&format!("track.mesh.element_size={h}")],
        ));
        println!("element {h} m: peak {peak:.1} N");
        by_h.push(peak);
    }
    let (e1, e2) = ((by_h[0] - by_h[1]).abs(), (by_h[1] - by_h[2]).abs());
    println!("element size: successive differences {e1:.1} N, {e2:.1} N");
    assert!(e2 < e1, "no convergence in the element size: {by_h:?}");
    assert!(
        e2 < 0.03 * by_h[2],
        "peak still changes by {e2:.1} N at 2.19 mm"
    );
}

#[test]
fn the_raw_profile_hits_harder_than_the_rigid_wheel_trajectory() {
    let (p_traj, lost_traj, _) = impact(&case(&flat("trajectory"), &[]));
    let (p_prof, lost_prof, _) = impact(&case(&flat("profile"), &[]));
    println!(
        "trajectory: peak {p_traj:.1} N, {lost_traj:.3e} s off; profile: peak {p_prof:.1} N, \
         {lost_prof:.3e} s off"
    );
    // The raw chord has a kink at each edge that a rigid wheel rounds off (it pivots on the
    // edge): the raw profile forces the contact through a sharper drop and a harder landing.
    assert!(
        p_prof > p_traj,
        "profile peak {p_prof:.1} N not above trajectory peak {p_traj:.1} N"
    );
    assert!(lost_traj > 0.0 && lost_prof > 0.0);
}

/// The energy balance of the undamped run at `safety_factor`: (time, E − E₀ − W) at every
/// step, the largest |W| and the steps without contact.
fn balance(safety_factor: f64) -> (Vec<(f64, f64)>, f64, u64) {
    // No damping anywhere, the contact interface exchanging every step (the lockstep).
    let cfg = case(
        &flat("trajectory"),
        &[
            "track.support.pad_damping=0.0",
            "track.support.ballast_damping=0.0",
            "vehicle.primary_damping=0.0",
            "coupling.interface=\"contact\"",
            "coupling.communication_step=0.0",
            &format!("integration.safety_factor={safety_factor}"),
        ],
    );
    let mut track = TrackNode::new(&cfg).expect("track");
    let mut vehicle = VehicleNode::new(&cfg);
    connect(&mut track, &mut vehicle).expect("handshake");
    let e0 = track.energy().expect("the beam reports its energy") + vehicle.energy();
    let interrupt = AtomicBool::new(false);
    let mut port = InProcess::new(&mut vehicle, &interrupt);
    // What the prescribed motion puts in through the contact, dW = F dδ_kin, by the
    // trapezoidal rule between steps: δ_kin is the part of the penetration's change that the
    // bodies' velocities do not make, the irregularity under the wheel and the rail's height
    // as the contact point slides along the deflected rail.
    let (mut work, mut last): (f64, Option<(f64, f64, f64)>) = (0.0, None);
    let mut out = Vec::new();
    let mut max_work: f64 = 0.0;
    let mut lost = 0u64;
    run_track(
        &mut track,
        &mut port,
        |s| {
            let c = s.track.samples()[0];
            let x = s.wheel.x[0];
            if let Some((f, r, xp)) = last {
                let model = s.track.model();
                let slide = model.rail_z(x) - model.rail_z(xp);
                work += 0.5 * (f + c.force) * (c.irregularity - r + slide);
            }
            last = Some((c.force, c.irregularity, x));
            if !c.in_contact {
                lost += 1;
            }
            let e = s.track.energy().unwrap_or(f64::NAN) + s.peer.vehicle().energy();
            max_work = max_work.max(work.abs());
            out.push((s.wheel.time, e - e0 - work));
        },
        |_| {},
    )
    .expect("run");
    (out, max_work, lost)
}

/// Least-squares line through `p`: (intercept, slope), and the largest deviation from it.
fn trend(p: &[(f64, f64)]) -> (f64, f64, f64) {
    let n = p.len() as f64;
    let (st, sy) = p.iter().fold((0.0, 0.0), |a, q| (a.0 + q.0, a.1 + q.1));
    let (mt, my) = (st / n, sy / n);
    let (mut stt, mut sty) = (0.0, 0.0);
    for &(t, y) in p {
        stt += (t - mt) * (t - mt);
        sty += (t - mt) * (y - my);
    }
    let slope = sty / stt;
    let c = my - slope * mt;
    let dev = p
        .iter()
        .map(|&(t, y)| (y - c - slope * t).abs())
        .fold(0.0, f64::max);
    (c, slope, dev)
}

#[test]
fn through_loss_of_contact_and_re_impact_the_undamped_system_gains_no_energy() {
    // E − E₀ − W, the energy not accounted for by the work the moving surface and the moving
    // contact point do, has a drift from the first-order (end-of-step) estimate of that work,
    // and nothing else: no jump where the flat passes, the wheel leaves the rail and lands.
    let mut drifts = Vec::new();
    for sf in [0.9, 0.45] {
        let (res, max_work, lost) = balance(sf);
        let (_, slope, dev) = trend(&res);
        let span = res.last().unwrap().0 - res[0].0;
        println!(
            "safety factor {sf}: {lost} steps without contact, surface work up to {max_work:.2} J, \
             residual drift {:.3e} J over the run, largest departure from the drift {dev:.3e} J",
            slope * span
        );
        assert!(lost > 0, "the wheel must leave the rail for this test");
        assert!(
            dev < 2e-3 * max_work,
            "the energy balance jumps by {dev:.3e} J against {max_work:.2} J of surface work"
        );
        assert!(
            (slope * span).abs() < 1e-2 * max_work,
            "drift {:.3e} J against {max_work:.2} J of surface work",
            slope * span
        );
        drifts.push(slope * span);
    }
    let ratio = drifts[0] / drifts[1];
    println!("drift ratio for half the step: {ratio:.2}");
    assert!(
        (1.6..2.4).contains(&ratio),
        "the drift does not halve with the step (ratio {ratio:.2}): not the work estimate's first-order error"
    );
}

/// The fast schemes through the flat's impact, loss of contact and re-impact: the Newmark
/// reference at 5 µs and at its default 20 µs, and the modal scheme at its default 25 µs,
/// against the explicit run (0.76 µs). The peak within 1 %; the time without contact and the
/// re-impact's position within what the step resolves (one step, and the distance rolled in
/// one step). Measured: peaks +0.02 %, +0.02 %, +0.39 %; without contact +3.0, +13.0,
/// +3.0 µs; re-impact +0.18, +0.60, +0.60 mm.
#[test]
fn the_fast_schemes_follow_the_explicit_impact() {
    let trajectory = flat("trajectory");
    let (p0, lost0, at0) = impact(&case(&trajectory, &[]));
    println!("explicit: peak {p0:.1} N, {lost0:.4e} s without contact, re-impact at {at0:.5} m");
    for (label, sets, dt) in [
        (
            "newmark 5 µs",
            vec![
                "integration.scheme=\"newmark\"",
                "integration.time_step=5e-6",
            ],
            5e-6,
        ),
        (
            "newmark 20 µs",
            vec!["integration.scheme=\"newmark\""],
            20e-6,
        ),
        ("modal 25 µs", vec!["integration.scheme=\"modal\""], 25e-6),
    ] {
        let (p, lost, at) = impact(&case(&trajectory, &sets));
        println!(
            "{label}: peak {p:.1} N ({:+.2} %), {lost:.4e} s without contact ({:+.2} %), re-impact at {at:.5} m ({:+.2} mm)",
            (p / p0 - 1.0) * 100.0,
            (lost / lost0 - 1.0) * 100.0,
            (at - at0) * 1e3
        );
        assert!((p / p0 - 1.0).abs() < 0.01, "{label}: peak {p} vs {p0}");
        assert!(
            (lost - lost0).abs() <= dt + 1e-6,
            "{label}: {lost} s without contact vs {lost0} s"
        );
        assert!(
            (at - at0).abs() <= SPEED * dt + 1e-4,
            "{label}: re-impact at {at} vs {at0}"
        );
    }
}
