//! Writing the `.fmu` archive, and `resources/vehicle.json`.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::description::model_description;
use super::variables::variables;
use super::{
    token, FmiVersion, FMU_FILE, MODEL_IDENTIFIER, RESOURCE_BINARY, RESOURCE_CONFIG,
    RESOURCE_VEHICLE,
};
use crate::config::RunConfig;

/// Why an FMU could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    /// A file the FMU needs could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The FMU could not be written.
    #[error("cannot write {path}: {message}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
    /// The vehicle is not the linear system `vehicle.json` describes.
    #[error("the vehicle of the config cannot be written as matrices: {0}")]
    Vehicle(String),
}

/// The config's vehicle as matrices: M ü + C u̇ + K u = f₀ + Σᵢ Fᵢ e_{dᵢ}, Fᵢ the contact force
/// of wheel i (compressive, pushes the wheel up) and dᵢ its degree of freedom.
#[derive(Debug, Clone, Serialize)]
pub struct VehicleMatrices {
    /// Vehicle model name.
    pub model: String,
    /// Degrees of freedom.
    pub ndofs: usize,
    /// Lumped (diagonal) mass [kg or kg·m²].
    pub lumped_mass: Vec<f64>,
    /// Stiffness triplets (row, column, value) [N/m …]; duplicates add.
    pub stiffness: Vec<(usize, usize, f64)>,
    /// Damping triplets (row, column, value) [N·s/m …]; duplicates add.
    pub damping: Vec<(usize, usize, f64)>,
    /// Constant loads f₀ (weights, dead loads) [N], z up.
    pub loads: Vec<f64>,
    /// Degree of freedom of each wheel.
    pub wheel_dofs: Vec<usize>,
    /// Position of each wheel relative to the first along the track [m].
    pub wheel_offsets: Vec<f64>,
    /// Static wheel loads [N], compressive.
    pub static_wheel_loads: Vec<f64>,
    /// The vehicle's stable central-difference step alone, times the config's safety factor
    /// [s].
    pub stable_step: f64,
}

/// The matrices of `cfg`'s vehicle, checked against the model: the internal force of random
/// states must be K u + C v, and the contact force must enter at the wheel's degree of
/// freedom alone.
pub fn vehicle_matrices(cfg: &RunConfig) -> Result<VehicleMatrices, PackageError> {
    let v = crate::vehicle::build(cfg);
    let n = v.ndofs();
    let nw = v.n_wheels();
    let k = v.stiffness_triplets();
    let c = v.damping_triplets();
    let wheel_dofs: Vec<usize> = (0..nw).map(|i| v.wheel_dof(i)).collect();
    let zeros = vec![0.0; nw];
    let mut loads = vec![0.0; n];
    v.external_forces_into(&zeros, &mut loads);
    // Linearity checks on a deterministic pseudo-random state.
    let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let u: Vec<f64> = (0..n).map(|_| 1e-3 * rnd()).collect();
    let vel: Vec<f64> = (0..n).map(|_| 1e-2 * rnd()).collect();
    let mut f_int = vec![0.0; n];
    v.internal_force_into(&u, &vel, &mut f_int);
    let mut f_lin = vec![0.0; n];
    for &(r, col, x) in &k {
        f_lin[r] += x * u[col];
    }
    for &(r, col, x) in &c {
        f_lin[r] += x * vel[col];
    }
    let scale = f_lin.iter().fold(0.0f64, |a, b| a.max(b.abs())).max(1e-300);
    for d in 0..n {
        if (f_int[d] - f_lin[d]).abs() > 1e-9 * scale {
            return Err(PackageError::Vehicle(format!(
                "its internal force at dof {d} is {} and K u + C v is {}: the model is not linear",
                f_int[d], f_lin[d]
            )));
        }
    }
    for (i, &dof) in wheel_dofs.iter().enumerate() {
        let mut unit = vec![0.0; nw];
        unit[i] = 1.0;
        let mut f = vec![0.0; n];
        v.external_forces_into(&unit, &mut f);
        for d in 0..n {
            let want = loads[d] + if d == dof { 1.0 } else { 0.0 };
            if (f[d] - want).abs() > 1e-12 * (1.0 + want.abs()) {
                return Err(PackageError::Vehicle(format!(
                    "wheel {i}'s contact force does not enter at its own degree of freedom alone (dof {d})"
                )));
            }
        }
    }
    let stable_step = crate::integrate::stability::critical_step(v.max_eigenvalue_bound())
        * cfg.integration.safety_factor;
    Ok(VehicleMatrices {
        model: v.model_name().to_string(),
        ndofs: n,
        lumped_mass: v.lumped_mass().to_vec(),
        stiffness: k,
        damping: c,
        loads,
        wheel_dofs,
        wheel_offsets: v.wheel_offsets().to_vec(),
        static_wheel_loads: v.static_wheel_loads(),
        stable_step,
    })
}

/// Writes `out_dir/railvib_track.fmu` for `cfg` (validated by the caller) and FMI `version`,
/// from the FMU library `library` and the railvib binary `binary`; returns its path.
pub fn write_fmu(
    cfg: &RunConfig,
    version: FmiVersion,
    out_dir: &Path,
    library: &Path,
    binary: &Path,
) -> Result<PathBuf, PackageError> {
    let read = |p: &Path| {
        std::fs::read(p).map_err(|source| PackageError::Read {
            path: p.to_path_buf(),
            source,
        })
    };
    let lib = read(library)?;
    let bin = read(binary)?;
    let config = cfg.to_toml();
    let vars = variables(cfg);
    let xml = model_description(cfg, &vars, version, &token(&config, version));
    let vehicle = serde_json::to_string_pretty(&vehicle_matrices(cfg)?)
        .map_err(|e| PackageError::Vehicle(e.to_string()))?;
    let path = out_dir.join(FMU_FILE);
    let werr = |message: String| PackageError::Write {
        path: path.clone(),
        message,
    };
    std::fs::create_dir_all(out_dir).map_err(|e| werr(e.to_string()))?;
    // Written beside and renamed, so that a master never sees half an FMU.
    let part = out_dir.join(format!(".{FMU_FILE}.part"));
    let file = std::fs::File::create(&part).map_err(|e| werr(e.to_string()))?;
    let mut zip = zip::ZipWriter::new(std::io::BufWriter::new(file));
    let deflate = |mode: u32| {
        zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .compression_level(Some(1))
            .unix_permissions(mode)
    };
    let so = format!("binaries/{}/{MODEL_IDENTIFIER}.so", version.platform_dir());
    let entries: [(&str, &[u8], u32); 5] = [
        ("modelDescription.xml", xml.as_bytes(), 0o644),
        (&so, &lib, 0o755),
        (
            &format!("resources/{RESOURCE_CONFIG}")[..],
            config.as_bytes(),
            0o644,
        ),
        (&format!("resources/{RESOURCE_BINARY}")[..], &bin, 0o755),
        (
            &format!("resources/{RESOURCE_VEHICLE}")[..],
            vehicle.as_bytes(),
            0o644,
        ),
    ];
    for (name, data, mode) in entries {
        zip.start_file(name, deflate(mode))
            .map_err(|e| werr(e.to_string()))?;
        zip.write_all(data).map_err(|e| werr(e.to_string()))?;
    }
    let mut w = zip.finish().map_err(|e| werr(e.to_string()))?;
    w.flush().map_err(|e| werr(e.to_string()))?;
    drop(w);
    std::fs::rename(&part, &path).map_err(|e| werr(e.to_string()))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::vehicle_matrices;
    use crate::config::RunConfig;

    /// Every vehicle model is the linear system vehicle.json describes (the check inside
    /// `vehicle_matrices` compares K u + C v with the model's own internal force), and its
    /// static wheel loads balance its weight and dead loads.
    #[test]
    fn every_vehicle_model_writes_as_matrices() {
        for model in ["single_wheel", "bogie", "two_single_wheels"] {
            let cfg = RunConfig::default_case(&[format!("vehicle.model=\"{model}\"")])
                .expect("valid case");
            let m = vehicle_matrices(&cfg).unwrap_or_else(|e| panic!("{model}: {e}"));
            assert_eq!(m.lumped_mass.len(), m.ndofs);
            assert_eq!(m.wheel_dofs.len(), m.static_wheel_loads.len());
            let loads: f64 = m.static_wheel_loads.iter().sum();
            // Translational dofs carry weights; rotations carry no load in these models.
            let down: f64 = -m.loads.iter().sum::<f64>();
            assert!(
                (loads - down).abs() <= 1e-9 * loads,
                "{model}: wheel loads {loads} N, loads on the vehicle {down} N"
            );
            assert!(m.stable_step > 0.0 && m.stable_step.is_finite());
        }
    }
}
