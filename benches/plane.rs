//! Plane-model benchmarks on the default plane track (0.875 mm contact zone; about 53 000
//! nodes, 96 000 free DOFs) and wheel (23 000 nodes): mesh generation, assembly of the reduced
//! operators, a static solve (sparse Cholesky), one harmonic frequency (complex sparse LU and
//! solve), the static wheel-rail contact solve, and explicit steps of the track (element
//! updates per second). The full 0–1200 Hz sweep is timed by `tools/bench_plane.sh`.
//!
//! `cargo bench --bench plane`

use criterion::{criterion_group, criterion_main, Criterion};
use railvib::config::RunConfig;
use railvib::integrate::static_solve::solve_spd;
use railvib::track::plane::harmonic::{HarmonicSolver, PlaneHarmonic};
use railvib::track::plane::track::PlaneTrack;
use railvib::track::plane::wheel::PlaneWheel;
use rustfft::num_complex::Complex64 as C;

fn cfg() -> RunConfig {
    RunConfig::default_case(&["track.model=\"plane\"".to_string()]).expect("plane config")
}

fn plane(c: &mut Criterion) {
    let cfg = cfg();
    let mut g = c.benchmark_group("plane");
    g.sample_size(10);
    g.bench_function("generate_track", |b| {
        b.iter(|| PlaneTrack::build(&cfg).expect("track"))
    });
    g.bench_function("generate_wheel", |b| {
        b.iter(|| PlaneWheel::build(&cfg, [24.15, 0.46]).expect("wheel"))
    });
    let track = PlaneTrack::build(&cfg).expect("track");
    g.bench_function("assemble_track", |b| {
        b.iter(|| track.assemble().expect("assembly"))
    });
    let sys = track.assemble().expect("assembly");
    let n = sys.reduction.n_free();
    let node = track.surface_node_near(24.15);
    let mut f = vec![0.0; sys.reduction.n_full()];
    f[2 * node + 1] = -1.0e5;
    let rhs = sys.reduction.reduce_vector(&f);
    g.bench_function("static_solve_track", |b| {
        b.iter(|| solve_spd(n, &sys.stiffness, &rhs).expect("solve"))
    });
    let h = PlaneHarmonic::new(track.clone()).expect("operator");
    let load = h.surface_load(24.15).expect("load");
    let mut solver = HarmonicSolver::new(&h.operator);
    g.bench_function("harmonic_one_frequency", |b| {
        b.iter(|| {
            solver
                .solve(2.0 * std::f64::consts::PI * 500.0, &load, C::new(0.0, 0.0))
                .expect("solve")[0]
        })
    });
    g.bench_function("static_contact_0p875mm_frictionless", |b| {
        b.iter(|| railvib::track::plane::contact::solve(&cfg, 1.0e5, 0.0, 0.01).expect("contact"))
    });
    g.finish();
}

/// Explicit steps of the default plane track: 45 760 element updates per step.
fn plane_explicit(c: &mut Criterion) {
    use criterion::Throughput;
    use railvib::track::plane::explicit::PlaneExplicit;
    let cfg = cfg();
    let track = PlaneTrack::build(&cfg).expect("track");
    let sys = track.assemble().expect("assembly");
    let mut g = c.benchmark_group("plane_explicit");
    g.sample_size(20);
    for threads in [1usize, 2] {
        let mut ex = PlaneExplicit::new(&track, &sys, 0.9, threads).expect("solver");
        g.throughput(Throughput::Elements(10 * ex.elements() as u64));
        g.bench_function(format!("10_steps_threads_{threads}"), |b| {
            b.iter(|| ex.advance(10))
        });
    }
    g.finish();
}

/// One rolling step (forces + advance with contact) of the default `plane_single_21` mesh:
/// 0.875 mm contact zone, the fine middle part over the 4.2 m path, the deformable wheel.
fn plane_rolling(c: &mut Criterion) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("launch_configs/plane_single_21.toml");
    let cfg = RunConfig::from_file_with_overrides(&path, &[]).expect("launch config");
    let mut g = c.benchmark_group("plane_rolling");
    g.sample_size(10);
    for threads in [1, 2] {
        let x0 = cfg.start_x();
        let mut r =
            railvib::track::plane::rolling::PlaneRolling::new(&cfg, &[x0], &[1.0e5], threads)
                .expect("rolling model");
        let dt = 0.9 * r.stable_dt();
        r.set_dt(dt);
        r.set_rolling_speed(21.0);
        let z = -r.static_approach(0);
        let mut n = 0u64;
        eprintln!(
            "plane_rolling: {} elements ({:?}), {} distinct, {} state entries",
            r.elements(),
            r.element_kinds(),
            r.distinct_elements(),
            r.dofs()
        );
        g.bench_function(format!("10_steps_threads_{threads}"), |b| {
            b.iter(|| {
                for _ in 0..10 {
                    r.forces(&[x0 + 21.0 * n as f64 * dt], &[z]);
                    r.advance();
                    n += 1;
                }
            })
        });
        if threads == 1 {
            element_kinds(&mut g, &r);
            step_levels(&cfg, dt);
        }
        drop(r);
        // Multi-rate stepping: 64 steps, a whole number of the top level's steps.
        for levels in [3, 4] {
            let cfg = RunConfig::from_file_with_overrides(
                &path,
                &[format!("integration.subcycling_levels={levels}")],
            )
            .expect("launch config");
            let mut r =
                railvib::track::plane::rolling::PlaneRolling::new(&cfg, &[x0], &[1.0e5], threads)
                    .expect("rolling model");
            r.set_dt(dt);
            r.set_subcycling().expect("levels");
            r.set_rolling_speed(21.0);
            if threads == 1 {
                let (dofs, elements, gain) = r.subcycling().expect("multi-rate");
                eprintln!(
                    "plane_rolling: {levels} levels: track DOFs {dofs:?}, elements {elements:?}, \
                     {gain:.3} single-rate element updates per update"
                );
            }
            let mut n = 0u64;
            g.bench_function(format!("64_steps_levels_{levels}_threads_{threads}"), |b| {
                b.iter(|| {
                    for _ in 0..64 {
                        r.forces(&[x0 + 21.0 * n as f64 * dt], &[z]);
                        r.advance();
                        n += 1;
                    }
                })
            });
        }
    }
    g.finish();
}

/// One pass of each kind of element loop alone, single-threaded, over a fixed state (the
/// per-kind costs of a step's profile; the output buffer's zeroing, about 14 µs, included).
fn element_kinds(
    g: &mut criterion::BenchmarkGroup<criterion::measurement::WallTime>,
    r: &railvib::track::plane::rolling::PlaneRolling,
) {
    use railvib::track::plane::kernel::ElementKind;
    let t = r.element_table();
    let n = t.n();
    let s: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() * 1e-6).collect();
    let v: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos() * 1e-3).collect();
    let mut out = vec![0.0; n];
    for kind in ElementKind::ALL {
        g.bench_function(format!("elements_{kind:?}").to_lowercase(), |b| {
            b.iter(|| t.force_of(kind, &s, &v, &mut out))
        });
    }
}

/// Prints the elements of track and wheel by level of their own stable step against the
/// run's step `dt` (what a multi-rate step could skip), and the element updates per step
/// that a power-of-two multi-rate step would leave.
fn step_levels(cfg: &RunConfig, dt: f64) {
    use railvib::track::plane::element::Integration;
    use railvib::track::plane::mesh::step_levels;
    let track = PlaneTrack::build(cfg).expect("track");
    let wheel =
        PlaneWheel::build(cfg, [cfg.start_x(), cfg.track.plane.wheel.radius]).expect("wheel");
    let mut total = 0.0;
    let mut all = 0;
    for (name, mesh) in [("track", &track.mesh), ("wheel", &wheel.mesh)] {
        let steps = mesh
            .element_stable_steps(Integration::IncompatibleModes)
            .expect("element steps");
        let levels = step_levels(&steps, dt);
        total += levels
            .iter()
            .enumerate()
            .map(|(l, &c)| c as f64 / 2f64.powi(l as i32))
            .sum::<f64>();
        all += steps.len();
        let min = steps.iter().fold(f64::INFINITY, |a, &b| a.min(b));
        eprintln!(
            "plane_rolling: {name}: {} elements, smallest own step {min:.4e} s; by level \
             (step ≥ 2^l Δt, Δt = {dt:.4e} s): {levels:?}",
            steps.len()
        );
    }
    eprintln!(
        "plane_rolling: a power-of-two multi-rate step would update {total:.0} of {all} \
         elements per step ({:.2}×)",
        all as f64 / total
    );
}

criterion_group!(benches, plane, plane_explicit, plane_rolling);
criterion_main!(benches);
