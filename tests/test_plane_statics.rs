//! Statics of the plane Q4 model: the Pian–Sumihara cantilever on regular meshes converging to
//! the Timoshenko–Goodier tip deflection 102.625, and the bending stiffness of the rail's
//! ladder-shaped strip against the UIC60 EI.

mod common;

use railvib::track::plane::element::{Integration, Material};
use railvib::track::plane::mesh::PlaneMesh;

/// Exact plane-stress displacements of the end-loaded cantilever (0 ≤ x ≤ L, |z| ≤ D/2,
/// thickness 1, shear resultant P at x = L, the root held as in the exact solution).
fn exact(p: f64, l: f64, d: f64, e: f64, nu: f64, x: f64, z: f64) -> [f64; 2] {
    let i = d.powi(3) / 12.0;
    let u = -p * z / (6.0 * e * i) * ((6.0 * l - 3.0 * x) * x + (2.0 + nu) * (z * z - d * d / 4.0));
    let v = p / (6.0 * e * i)
        * (3.0 * nu * z * z * (l - x) + (4.0 + 5.0 * nu) * d * d * x / 4.0 + (3.0 * l - x) * x * x);
    [u, v]
}

/// Tip deflection at the axis of the Pian–Sumihara cantilever on nx × nz rectangles.
fn pian_sumihara(nx: usize, nz: usize, integ: Integration) -> f64 {
    pian_sumihara_solution(nx, nz, integ).0
}

/// The Pian–Sumihara cantilever: tip deflection, mesh and displacements.
fn pian_sumihara_solution(nx: usize, nz: usize, integ: Integration) -> (f64, PlaneMesh, Vec<f64>) {
    let (p, l, d, e, nu) = (300.0, 10.0, 2.0, 1500.0, 0.25);
    let m = Material {
        youngs_modulus: e,
        poisson_ratio: nu,
        density: 1.0,
    };
    let rows = vec![(d / nz as f64, 1.0); nz];
    let mesh = PlaneMesh::grid(0.0, -0.5 * d, l, nx, &rows, m);
    let id = |i: usize, j: usize| j * (nx + 1) + i;
    let i2 = d.powi(3) / 12.0;
    // Parabolic shear τ = P/(2I)(D²/4 − z²) on x = L: Simpson per edge (exact for the cubic
    // integrand N·τ).
    let tau = |z: f64| p / (2.0 * i2) * (d * d / 4.0 - z * z);
    let mut f = vec![0.0; mesh.ndofs()];
    for j in 0..nz {
        let (a, b) = (id(nx, j), id(nx, j + 1));
        let (za, zb) = (mesh.nodes[a][1], mesh.nodes[b][1]);
        let zm = 0.5 * (za + zb);
        let h = zb - za;
        // ∫ N_a τ dz and ∫ N_b τ dz with N_a = 1 at za, 0.5 at zm.
        f[2 * a + 1] += h / 6.0 * (tau(za) + 4.0 * 0.5 * tau(zm));
        f[2 * b + 1] += h / 6.0 * (4.0 * 0.5 * tau(zm) + tau(zb));
    }
    let prescribed: Vec<(usize, f64)> = (0..=nz)
        .flat_map(|j| {
            let n = id(0, j);
            let [u, v] = exact(p, l, d, e, nu, 0.0, mesh.nodes[n][1]);
            [(2 * n, u), (2 * n + 1, v)]
        })
        .collect();
    let u = mesh.solve_static(integ, &f, &prescribed).expect("solves");
    assert!(nz.is_multiple_of(2));
    (u[2 * id(nx, nz / 2) + 1], mesh, u)
}

#[test]
fn the_deformed_cantilever_is_written_as_a_vtu_that_an_xml_reader_accepts() {
    let (tip, mesh, u) = pian_sumihara_solution(20, 8, Integration::IncompatibleModes);
    let disp: Vec<[f64; 2]> = u.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
    let area: Vec<f64> = (0..mesh.elements.len())
        .map(|e| mesh.element(e).area())
        .collect();
    let dir = std::env::temp_dir().join(format!("railvib-vtu-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cantilever.vtu");
    let mut file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    railvib::output::vtk::write_vtu(
        &mesh,
        &[("displacement", &disp)],
        &[("area", &area)],
        &mut file,
    )
    .unwrap();
    drop(file);
    let rep = common::check_vtu(&path);
    assert_eq!(rep["points"], 21 * 9);
    assert_eq!(rep["cells"], 20 * 8);
    assert_eq!(
        rep["cell_fields"],
        serde_json::json!(["thickness", "material", "area"])
    );
    let max = rep["point_fields_max_abs"]["displacement"]
        .as_f64()
        .unwrap();
    assert!(max >= tip && max < 1.01 * tip, "{max} vs tip {tip}");
    let b = &rep["bounds"];
    assert_eq!((b[0].as_f64(), b[1].as_f64()), (Some(0.0), Some(10.0)));
    // A field of the wrong length is refused.
    let short = vec![[0.0; 2]; 3];
    let e =
        railvib::output::vtk::write_vtu(&mesh, &[("d", &short)], &[], &mut Vec::new()).unwrap_err();
    assert!(e.to_string().contains("3 values for 189"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_pian_sumihara_cantilever_converges_to_the_exact_tip_deflection() {
    let exact_tip = 102.625;
    assert!((exact(300.0, 10.0, 2.0, 1500.0, 0.25, 10.0, 0.0)[1] - exact_tip).abs() < 1e-12);
    let errors: Vec<f64> = [(5, 2), (10, 4), (20, 8), (40, 16)]
        .iter()
        .map(|&(nx, nz)| {
            (pian_sumihara(nx, nz, Integration::IncompatibleModes) / exact_tip - 1.0).abs()
        })
        .collect();
    let full = (pian_sumihara(5, 2, Integration::Full) / exact_tip - 1.0).abs();
    eprintln!("Pian–Sumihara tip error, incompatible modes at 5×2 … 40×16: {errors:?}; full 2×2 Gauss at 5×2: {full:.4}");
    assert!(errors[0] < 0.01, "{errors:?}");
    assert!(errors[3] < 2e-4, "{errors:?}");
    // Second order in the element size.
    for w in errors.windows(2) {
        let rate = (w[0] / w[1]).log2();
        assert!((rate - 2.0).abs() < 0.2, "order {rate}: {errors:?}");
    }
    assert!(
        full > 5.0 * errors[0],
        "full integration locks: {full} vs {}",
        errors[0]
    );
}

#[test]
fn the_ladder_rail_strip_bends_with_the_uic60_ei() {
    // Foot 150 mm × 17.1 mm, web 16.5 mm × 106.2 mm, head 72 mm × 48.7 mm: A = 7.8237e-3 m²,
    // I = 3.1540e-5 m⁴ (UIC60: 7.823e-3, 3.155e-5).
    let bands = [(0.0171, 0.150, 2), (0.1062, 0.0165, 6), (0.0487, 0.072, 3)];
    let mut rows = Vec::new();
    for &(h, t, n) in &bands {
        rows.extend(std::iter::repeat_n((h / n as f64, t), n));
    }
    // Section properties of the bands.
    let mut z = 0.0;
    let (mut a, mut s) = (0.0, 0.0);
    for &(h, t) in &rows {
        a += t * h;
        s += t * h * (z + 0.5 * h);
        z += h;
    }
    let zc = s / a;
    let mut i = 0.0;
    z = 0.0;
    for &(h, t) in &rows {
        i += t * h.powi(3) / 12.0 + t * h * (z + 0.5 * h - zc).powi(2);
        z += h;
    }
    assert!(
        (a / 7.823e-3 - 1.0).abs() < 0.02 && (i / 3.155e-5 - 1.0).abs() < 0.02,
        "{a} {i}"
    );
    let steel = Material {
        youngs_modulus: 2.1e11,
        poisson_ratio: 0.3,
        density: 7850.0,
    };
    let (length, nx) = (1.4, 80);
    let mesh = PlaneMesh::grid(0.0, 0.0, length, nx, &rows, steel);
    let nz = rows.len();
    let id = |i: usize, j: usize| j * (nx + 1) + i;
    // End couple M: σx = M (z − zc)/I times each row's thickness, consistent nodal forces.
    let moment = 1.0e4;
    let mut f = vec![0.0; mesh.ndofs()];
    for (j, &(_, t)) in rows.iter().enumerate() {
        let (na, nb) = (id(nx, j), id(nx, j + 1));
        let (za, zb) = (mesh.nodes[na][1], mesh.nodes[nb][1]);
        let (pa, pb) = (moment * (za - zc) / i, moment * (zb - zc) / i);
        f[2 * na] += t * (zb - za) * (2.0 * pa + pb) / 6.0;
        f[2 * nb] += t * (zb - za) * (pa + 2.0 * pb) / 6.0;
    }
    // Root: u = 0 on every node, v = 0 at the foot.
    let mut prescribed: Vec<(usize, f64)> = (0..=nz).map(|j| (2 * id(0, j), 0.0)).collect();
    prescribed.push((2 * id(0, 0) + 1, 0.0));
    let u = mesh
        .solve_static(Integration::IncompatibleModes, &f, &prescribed)
        .unwrap();
    // Tip rotation from the axial displacements of foot and head: θ = M L / EI.
    let theta = (u[2 * id(nx, nz)] - u[2 * id(nx, 0)]) / (mesh.nodes[id(nx, nz)][1]);
    let ei = moment * length / theta;
    let table = 2.1e11 * 3.155e-5;
    eprintln!(
        "ladder strip: EI = {ei:.5e} N·m² (bands {:.5e}, UIC60 {table:.5e})",
        2.1e11 * i
    );
    assert!((ei / table - 1.0).abs() < 0.02, "{ei} vs {table}");
    // Plane sections stay plane: the strip bends as beam theory says for its bands.
    assert!((ei / (2.1e11 * i) - 1.0).abs() < 1e-3, "{ei} vs bands");
    let q = mesh.quality();
    assert!(q.min_jacobian_ratio > 0.0 && q.elements == nx * nz);
}

/// Static vertical stiffness [N/m] of a rail pad (width 0.22 m, height `h`, depth 0.15 m,
/// E = 60 MPa, ν = 0.5) bonded to rigid faces top and bottom, on `nx` × `nz` elements.
fn bonded_pad_stiffness(h: f64, nx: usize, nz: usize) -> f64 {
    let pad = Material {
        youngs_modulus: 60.0e6,
        poisson_ratio: 0.5,
        density: 1200.0,
    };
    railvib::track::plane::track::bonded_pad_stiffness(pad, 0.22, 0.15, h, nx, nz).unwrap()
}

/// The Rayleigh–Ritz bounds of a pad's static stiffness, from its two limiting cases, both of
/// which the Q4 mesh represents exactly (uniform strain): a frictionless pad (free to bulge:
/// uniaxial stress, E·A/t) is softer than the bonded one, and a pad held from any lateral
/// strain (plane stress, E/(1 − ν²)·A/t) is stiffer. Each case adds or removes constraints on
/// the same displacement space, so the FE value lies between them on every mesh.
fn pad_bounds(h: f64) -> (f64, f64) {
    let (e, nu, a) = (60.0e6, 0.5, 0.22 * 0.15);
    (e * a / h, e * a / ((1.0 - nu * nu) * h))
}

#[test]
fn a_bonded_pad_is_stiffer_than_ea_over_t_and_13_mm_gives_200_mn_per_m() {
    // Two heights and three meshes each: within the bounds, and softening on refinement (the
    // displacement model is too stiff and converges from above).
    for h in [0.010, 0.013] {
        let (lower, upper) = pad_bounds(h);
        let ks: Vec<f64> = [(22, 2), (88, 8), (176, 16)]
            .iter()
            .map(|&(nx, nz)| bonded_pad_stiffness(h, nx, nz))
            .collect();
        eprintln!(
            "bonded pad 0.22 m × {:.0} mm: {:.1?} MN/m on 3 meshes; bounds E·A/t {:.1}, \
             E·A/((1 − ν²)t) {:.1} MN/m",
            h * 1e3,
            ks.iter().map(|k| k * 1e-6).collect::<Vec<_>>(),
            lower * 1e-6,
            upper * 1e-6
        );
        for &k in &ks {
            assert!(
                k > lower && k < upper,
                "{h} m pad: {k} N/m outside [{lower}, {upper}]"
            );
        }
        assert!(
            ks[0] > ks[1] && ks[1] > ks[2],
            "{h} m pad: {ks:?} not softening"
        );
        // Bonding matters: a thin wide pad sits well above the frictionless value.
        assert!(ks[2] > lower + 0.5 * (upper - lower), "{h} m: {ks:?}");
    }
    // The height that gives 200 MN/m: bisection on the model, then mesh-converged.
    let (mut lo, mut hi) = (0.010, 0.020);
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        if bonded_pad_stiffness(mid, 44, 4) > 200.0e6 {
            lo = mid
        } else {
            hi = mid
        }
    }
    let h = 0.5 * (lo + hi);
    let fine = bonded_pad_stiffness(h, 176, 16);
    eprintln!(
        "pad height for 200 MN/m: {:.3} mm; on a 4× finer mesh {:.2} MN/m",
        h * 1e3,
        fine * 1e-6
    );
    assert!((fine / 200.0e6 - 1.0).abs() < 0.02, "{fine}");
    // The plane track's pad: 13 mm, mesh-converged.
    let k13 = bonded_pad_stiffness(0.013, 176, 16);
    assert!((k13 / 200.0e6 - 1.0).abs() < 0.01, "{k13}");
}

#[test]
fn a_sleeper_block_weighs_150_kg() {
    // 0.22 m wide, 0.198 m high, 1.25 m deep, ρ = 2753 kg/m³.
    let concrete = Material {
        youngs_modulus: 43.0e9,
        poisson_ratio: 0.15,
        density: 2753.0,
    };
    let mesh = PlaneMesh::grid(0.0, 0.0, 0.22, 8, &[(0.198 / 8.0, 1.25); 8], concrete);
    let m: f64 = mesh.lumped_mass().unwrap().iter().step_by(2).sum();
    assert!((m / 150.0 - 1.0).abs() < 0.002, "{m} kg");
}
