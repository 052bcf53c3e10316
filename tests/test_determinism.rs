//! Determinism: the same config gives bit-identical results, run after run and for any number
//! of solver threads; the CLI writes byte-identical time series and spectra.

mod common;

fn short(threads: usize) -> railvib::config::RunConfig {
    common::case(&[
        "track.mesh.element_size=0.00875",
        "motion.ramp_time=0.01",
        "motion.end_time=0.02",
        &format!("integration.threads={threads}"),
        "output.timeseries_rate=1e9",
    ])
}

fn bits(sim: &railvib::run::Simulated) -> Vec<u64> {
    let vehicle = sim.vehicle.as_ref().expect("in-process vehicle");
    let rec = &sim.recorders[0];
    // The vehicle is sampled at the exchanges (one per communication step).
    assert_eq!(vehicle.len() as u64, sim.summary.run.exchanges);
    rec.rows
        .iter()
        .flat_map(|r| [r.t, r.x, r.force, r.z_wheel, r.z_rail, r.a_rail])
        .chain(vehicle.rows().flat_map(|v| v.iter().copied()))
        .map(f64::to_bits)
        .collect()
}

#[test]
fn two_runs_and_any_thread_count_are_bit_identical() {
    let a = common::simulate(&short(2));
    let b = common::simulate(&short(2));
    let c = common::simulate(&short(1));
    assert!(a.recorders[0].rows.len() > 10_000, "every step is recorded");
    assert_eq!(bits(&a), bits(&b), "two runs differ");
    assert_eq!(bits(&a), bits(&c), "1 and 2 threads differ");
}

#[test]
fn cli_outputs_are_byte_identical_for_every_kernel() {
    // Run 0 uses the best kernel of this CPU; runs 1 and 2 force the AVX2 and the portable
    // kernel (`RAILVIB_KERNEL`), which must give the same bits (no FMA contraction, same
    // operation order).
    let dir = common::temp_dir("det");
    let mut outs = Vec::new();
    for (k, kernel) in [(0, ""), (1, "avx2"), (2, "portable")] {
        let out = dir.join(format!("run{k}"));
        let st = common::railvib()
            .env("RAILVIB_KERNEL", kernel)
            .args(["run", "--quiet", "--out"])
            .arg(&out)
            .args([
                "--set",
                "track.mesh.element_size=0.00875",
                "--set",
                "motion.ramp_time=0.01",
            ])
            .args([
                "--set",
                "motion.end_time=0.02",
                "--set",
                "output.plots=false",
            ])
            .status()
            .unwrap();
        assert!(st.success());
        outs.push(out);
    }
    for f in ["timeseries.csv", "vehicle.csv", "spectrum.csv"] {
        let a = std::fs::read(outs[0].join(f)).unwrap();
        assert!(!a.is_empty());
        for other in &outs[1..] {
            let b = std::fs::read(other.join(f)).unwrap();
            assert_eq!(
                a,
                b,
                "{f} differs between {} and {}",
                outs[0].display(),
                other.display()
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
