//! Hot-path benchmarks: one explicit step of the default beam track (11 041 rail nodes,
//! 70 sleepers, one moving point load), for one and two threads; and one explicit step of each
//! vehicle model (single wheel: 2 DOFs; bogie: 133 DOFs, 64 frame elements); and the
//! irregularity look-up of one wheel's contact (ISO 3095 rail roughness plus a wheel flat),
//! point and patch; and one step of the fast beam schemes' tracks (`modal` at its default 25 µs
//! and `newmark` at 20 µs: the wheel's contact solve and the advance, one wheel rolling at
//! 21 m/s).
//!
//! `cargo bench --bench beam_step`; `RAILVIB_KERNEL=avx2|avx512f|portable` picks the kernel.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use railvib::config::RunConfig;
use railvib::track::beam::explicit::BeamExplicit;
use railvib::track::beam::BeamTrack;
use railvib::track::SecondOrderSystem;

fn beam_step(c: &mut Criterion) {
    let cfg = RunConfig::default_case(&[]).expect("embedded default config");
    let track = BeamTrack::from_run_config(&cfg).expect("default track");
    let dt = 0.9 * 2.0 / track.max_eigenvalue_bound().sqrt();
    let nodes = track.n_nodes() as u64;
    let mut group = c.benchmark_group("beam_step");
    group.throughput(Throughput::Elements(nodes));
    for threads in [1usize, 2] {
        let mut solver = BeamExplicit::new(track.clone(), dt, threads, 0.0);
        let mut x = 20.0;
        group.bench_function(format!("threads_{threads}"), |b| {
            b.iter(|| {
                x += 1.6e-5;
                solver.add_vertical_load(x, -1.0e5);
                solver.advance();
            })
        });
    }
    group.finish();
}

fn irregularity(c: &mut Criterion) {
    let text = format!(
        "{}\n[[excitation]]\nkind = \"roughness\"\n\n[[excitation]]\nkind = \"wheel_flat\"\n\
         shape = \"new\"\nlength = 0.05\n",
        railvib::config::DEFAULT_CONFIG_TOML
    );
    let cfg = RunConfig::from_toml_with_overrides(&text, "bench", &[]).expect("valid excitation");
    let ctx = cfg.excitation_context();
    let starts: Vec<f64> = ctx.paths.iter().map(|p| p.0).collect();
    let mut group = c.benchmark_group("irregularity");
    for (name, patch) in [("point", 0.0), ("patch_12mm", 0.012)] {
        let (surface, _) = railvib::contact::Surface::build(&cfg.excitation, &ctx, &starts, patch)
            .expect("surfaces");
        let mut x = starts[0];
        group.bench_function(name, |b| {
            b.iter(|| {
                x += 1.6e-5;
                if x > starts[0] + 4.0 {
                    x = starts[0];
                }
                std::hint::black_box(surface.height(0, x))
            })
        });
    }
    group.finish();
}

fn vehicle_step(c: &mut Criterion) {
    use railvib::integrate::central_difference::{CentralDifference, ExplicitState};
    use railvib::integrate::stability::critical_step;
    let mut group = c.benchmark_group("vehicle_step");
    for model in ["single_wheel", "bogie"] {
        let cfg = RunConfig::default_case(&[format!("vehicle.model=\"{model}\"")])
            .expect("valid vehicle");
        let v = railvib::vehicle::build(&cfg);
        let cd = CentralDifference {
            dt: 0.9 * critical_step(v.max_eigenvalue_bound()),
        };
        let mut ws = cd.workspace(v.as_ref());
        let mut st = ExplicitState::zeros(v.ndofs());
        let z = vec![-1.3e-3; v.n_wheels()];
        st.u = v.static_state(&z).expect("static state");
        let loads = v.static_wheel_loads();
        let mut f = vec![0.0; v.ndofs()];
        group.throughput(Throughput::Elements(v.ndofs() as u64));
        group.bench_function(model, |b| {
            b.iter(|| {
                v.external_forces_into(&loads, &mut f);
                cd.step(v.as_ref(), &mut st, &f, &mut ws);
            })
        });
    }
    group.finish();
}

fn fast_track_step(c: &mut Criterion) {
    use railvib::track::beam::modal::ModalTimeTrack;
    use railvib::track::beam::newmark::NewmarkTimeTrack;
    use railvib::track::{TimeTrack, WheelContact, WheelStart};
    let mut group = c.benchmark_group("fast_track_step");
    for (scheme, dt) in [("modal", 25e-6), ("newmark", 20e-6)] {
        let cfg = RunConfig::default_case(&[format!("integration.scheme=\"{scheme}\"")])
            .expect("valid scheme");
        let mut track: Box<dyn TimeTrack> = match scheme {
            "modal" => Box::new(ModalTimeTrack::new(&cfg).expect("modal track")),
            _ => Box::new(NewmarkTimeTrack::new(&cfg).expect("newmark track")),
        };
        let (x0, v, load) = (cfg.start_x(), 21.0, 100_000.0);
        let start = [WheelStart {
            x: x0,
            static_load: load,
            interface_mass: 600.0,
        }];
        let mut z = [0.0];
        track.start(&start, dt, v, &mut z).expect("static start");
        let mut out = [WheelContact {
            force: 0.0,
            z_rail: 0.0,
            vz_rail: 0.0,
            in_contact: true,
        }];
        let (mut k, steps) = (0u64, (0.3 / dt) as u64);
        group.bench_function(scheme, |b| {
            b.iter(|| {
                // Back and forth over the default path, so the wheel stays on the rail.
                let t = (k % steps) as f64 * dt;
                k += 1;
                track.contact(&[x0 + v * t], &z, &mut out).expect("contact");
                track.begin_advance();
                track.finish_advance();
                std::hint::black_box(out[0].force)
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(4));
    targets = beam_step, vehicle_step, irregularity, fast_track_step
}
criterion_main!(benches);
