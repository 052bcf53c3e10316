//! ParaView files: a `.vtu` is binary, zlib-compressed inline data that the independent reader
//! tools/check_vtu.py (standard library only) decodes to the very doubles written; a `.pvd`
//! collection groups several; a corrupted or truncated file is rejected.

mod common;

use std::path::Path;

use railvib::output::vtk::{write_pvd, write_vtu, COMPRESSOR};
use railvib::track::plane::element::Material;
use railvib::track::plane::mesh::PlaneMesh;

/// A 1 m × 0.5 m block of 400 × 10 quads (4 411 nodes: 106 kB of points, four blocks).
fn mesh() -> PlaneMesh {
    PlaneMesh::grid(
        0.0,
        -0.5,
        1.0,
        400,
        &[(0.05, 0.15); 10],
        Material {
            youngs_modulus: 210e9,
            poisson_ratio: 0.3,
            density: 7850.0,
        },
    )
}

fn write(path: &Path, mesh: &PlaneMesh, amplitude: f64) -> f64 {
    let u: Vec<[f64; 2]> = mesh
        .nodes
        .iter()
        .map(|p| {
            [
                amplitude * (7.0 * p[0]).sin(),
                -amplitude * p[0] * p[1] / 3.0,
            ]
        })
        .collect();
    let e: Vec<f64> = (0..mesh.elements.len()).map(|k| k as f64 * 1e-3).collect();
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    write_vtu(mesh, &[("displacement", &u)], &[("energy", &e)], &mut f).unwrap();
    drop(f);
    u.iter()
        .flat_map(|v| [v[0].abs(), v[1].abs()])
        .fold(0.0, f64::max)
}

/// Equal to a couple of units in the last place.
fn ulp_close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs())
}

/// Runs tools/check_vtu.py on `path`: success, its report, its stderr.
fn check(path: &Path) -> (bool, serde_json::Value, String) {
    let o = std::process::Command::new(common::python())
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/check_vtu.py"))
        .arg(path)
        .output()
        .unwrap();
    let report = serde_json::from_slice(&o.stdout).unwrap_or(serde_json::Value::Null);
    (
        o.status.success(),
        report,
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn a_binary_compressed_vtu_reads_back_and_a_pvd_collects_them() {
    let dir = common::temp_dir("vtu");
    let m = mesh();
    let a = dir.join("shape_100Hz.vtu");
    let b = dir.join("shape_250Hz.vtu");
    let max_a = write(&a, &m, 1e-4);
    write(&b, &m, 3e-5);
    let text = std::fs::read_to_string(&a).unwrap();
    assert!(text.contains(&format!(r#"compressor="{COMPRESSOR}""#)));
    assert!(!text.contains(r#"format="ascii""#));
    let (ok, rep, err) = check(&a);
    assert!(ok, "{err}");
    assert_eq!(rep["points"], m.nodes.len());
    assert_eq!(rep["cells"], m.elements.len());
    assert_eq!(rep["formats"], serde_json::json!(["binary"]));
    // The bounds of the mesh's own doubles (to the last digit serde_json's float parser keeps:
    // it may round the reader's shortest decimal to a neighbouring double).
    let lo_hi = |k: usize| {
        m.nodes
            .iter()
            .map(|p| p[k])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            })
    };
    let ((x0, x1), (z0, z1)) = (lo_hi(0), lo_hi(1));
    for (got, want) in rep["bounds"]
        .as_array()
        .unwrap()
        .iter()
        .zip([x0, x1, z0, z1])
    {
        assert!(ulp_close(got.as_f64().unwrap(), want), "{got} vs {want}");
    }
    // The largest displacement, decoded by an independent reader: the same double.
    assert_eq!(
        rep["point_fields_max_abs"]["displacement"]
            .as_f64()
            .unwrap(),
        max_a
    );
    assert_eq!(
        rep["cell_fields"],
        serde_json::json!(["thickness", "material", "energy"])
    );

    let pvd = dir.join("shapes.pvd");
    let mut f = std::fs::File::create(&pvd).unwrap();
    write_pvd(
        &[(100.0, "shape_100Hz.vtu"), (250.0, "shape_250Hz.vtu")],
        &mut f,
    )
    .unwrap();
    drop(f);
    let (ok, rep, err) = check(&pvd);
    assert!(ok, "{err}");
    assert_eq!(rep["datasets"], 2);
    assert_eq!(rep["timesteps"], serde_json::json!([100.0, 250.0]));
    assert_eq!(rep["files"][1]["points"], m.nodes.len());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_corrupted_or_truncated_vtu_is_rejected() {
    let dir = common::temp_dir("vtu-bad");
    let m = mesh();
    let good = dir.join("good.vtu");
    write(&good, &m, 1e-4);
    let text = std::fs::read_to_string(&good).unwrap();

    // One base64 character changed in the middle of the compressed points: still valid
    // base64, but the block no longer inflates (zlib's Adler-32).
    let start = text.find("<Points>").unwrap();
    let body = start + text[start..].find("format=\"binary\">\n").unwrap() + 18;
    let end = body + text[body..].find('\n').unwrap();
    let k = body + (end - body) * 2 / 3;
    let c = text.as_bytes()[k];
    let swapped = if c == b'A' { 'B' } else { 'A' };
    let mut bad = text.clone();
    bad.replace_range(k..k + 1, &swapped.to_string());
    let p = dir.join("flipped.vtu");
    std::fs::write(&p, &bad).unwrap();
    let (ok, _, err) = check(&p);
    assert!(!ok, "a changed byte passed");
    assert!(
        err.contains("Points") || err.contains("Float64") || err.contains("block"),
        "{err}"
    );

    // Cut off in the middle.
    let p = dir.join("truncated.vtu");
    std::fs::write(&p, &text[..text.len() / 2]).unwrap();
    let (ok, _, err) = check(&p);
    assert!(!ok && err.contains("not XML"), "{err}");

    // A block missing from the points (the header promises more bytes than follow).
    let mut short = text.clone();
    short.replace_range(end - 8..end, "");
    let p = dir.join("short.vtu");
    std::fs::write(&p, &short).unwrap();
    let (ok, _, err) = check(&p);
    assert!(!ok, "a shortened array passed: {err}");

    // A collection naming a file that is not there.
    let pvd = dir.join("missing.pvd");
    let mut f = std::fs::File::create(&pvd).unwrap();
    write_pvd(&[(1.0, "good.vtu"), (2.0, "gone.vtu")], &mut f).unwrap();
    drop(f);
    let (ok, _, err) = check(&pvd);
    assert!(!ok && err.contains("gone.vtu"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
