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

/// The rail kernels this CPU can run, best first, detected here independently of the library.
fn kernels_of_this_cpu() -> Vec<&'static str> {
    let mut k = Vec::new();
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            k.push("avx512f");
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            k.push("avx2");
        }
    }
    k.push("portable");
    k
}

#[test]
fn cli_outputs_are_byte_identical_for_every_kernel() {
    // Run 0 uses the default (the best kernel of this CPU); the others force each kernel the CPU
    // has (`RAILVIB_KERNEL`), which must give the same bits (no FMA contraction, same operation
    // order). The kernel that actually ran is read from each run's summary: the library falls
    // back silently when the CPU lacks a requested ISA, so the request alone proves nothing.
    let dir = common::temp_dir("det");
    let have = kernels_of_this_cpu();
    let missing: Vec<&str> = ["avx512f", "avx2", "portable"]
        .into_iter()
        .filter(|k| !have.contains(k))
        .collect();
    if !missing.is_empty() {
        eprintln!("kernels this CPU cannot run, not exercised: {missing:?}");
    }
    let mut runs: Vec<(Option<&str>, std::path::PathBuf)> = vec![(None, dir.join("default"))];
    runs.extend(have.iter().map(|k| (Some(*k), dir.join(k))));
    for (kernel, out) in &runs {
        let mut cmd = common::railvib();
        match kernel {
            Some(k) => cmd.env("RAILVIB_KERNEL", k),
            None => cmd.env_remove("RAILVIB_KERNEL"),
        };
        let st = cmd
            .args(["run", "--quiet", "--out"])
            .arg(out)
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
        let summary: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
        let ran = summary["track"]["kernel"]
            .as_str()
            .expect("summary names the kernel");
        assert_eq!(
            ran,
            kernel.unwrap_or(have[0]),
            "{}: the kernel that ran is not the one asked for (or, by default, the best)",
            out.display()
        );
    }
    let outs: Vec<_> = runs.iter().map(|(_, o)| o).collect();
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
