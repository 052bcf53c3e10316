//! Hot-path benchmarks: one explicit step of the default beam track (11 041 rail nodes,
//! 70 sleepers, one moving point load), for one and two threads; and one lockstep step of the
//! coupled default case (track + vehicle + contact).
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

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(4));
    targets = beam_step
}
criterion_main!(benches);
