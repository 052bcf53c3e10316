//! The 3:1 transition mesh ("scheme 3", all quadrilaterals): element quality, the patch test on
//! its distorted transition elements, and the Pian–Sumihara cantilever on a graded mesh against
//! a regular mesh of about the same node count.

use railvib::plane::mesh::PlaneMesh;
use railvib::plane::q4::{Integration, Material};

const M: Material = Material {
    youngs_modulus: 1500.0,
    poisson_ratio: 0.25,
    density: 1.0,
};

/// A 27-wide block: 3 layers of 1, a transition of 2, 3 layers of 3, a transition of 6,
/// 3 layers of 9.
fn graded() -> PlaneMesh {
    PlaneMesh::graded_block(
        0.0,
        0.0,
        27.0,
        27,
        &[(3, 1.0), (3, 3.0), (3, 9.0)],
        &[2.0, 6.0],
        1.0,
        M,
    )
    .unwrap()
}

#[test]
fn the_transition_template_has_good_quality_and_the_expected_counts() {
    let mesh = graded();
    let q = mesh.quality();
    // Rectangles 27·3 + 9·3 + 3·3, transitions 9·4 + 3·4.
    assert_eq!(q.elements, 81 + 27 + 9 + 36 + 12);
    // Four rows of 28, 10 and 4 nodes; two interior nodes per template (9 + 3 templates).
    assert_eq!(q.nodes, 4 * 28 + 2 * 9 + 4 * 10 + 2 * 3 + 4 * 4);
    assert!(
        q.min_angle >= 45.0 - 1e-9 && q.max_angle <= 135.0 + 1e-9,
        "{q:?}"
    );
    assert!(q.min_jacobian_ratio > 0.4, "{q:?}");
    eprintln!("graded block: {q:?}");
    // Mass = area.
    let m: f64 = mesh.lumped_mass().unwrap().iter().step_by(2).sum();
    assert!((m / (27.0 * 47.0) - 1.0).abs() < 1e-12, "{m}");
}

#[test]
fn the_graded_mesh_passes_the_patch_test() {
    let mesh = graded();
    let exact = |p: [f64; 2]| [1e-3 * (p[0] + 0.5 * p[1]), 1e-3 * (0.3 * p[0] - p[1])];
    let on_boundary = |p: [f64; 2]| {
        p[0].abs() < 1e-12
            || (p[0] - 27.0).abs() < 1e-12
            || p[1].abs() < 1e-12
            || (p[1] + 47.0).abs() < 1e-12
    };
    let prescribed: Vec<(usize, f64)> = mesh
        .nodes
        .iter()
        .enumerate()
        .filter(|(_, &p)| on_boundary(p))
        .flat_map(|(i, &p)| {
            let e = exact(p);
            [(2 * i, e[0]), (2 * i + 1, e[1])]
        })
        .collect();
    for integ in [Integration::Full, Integration::IncompatibleModes] {
        let u = mesh
            .solve_static(integ, &vec![0.0; mesh.ndofs()], &prescribed)
            .unwrap();
        for (i, &p) in mesh.nodes.iter().enumerate() {
            let e = exact(p);
            for c in 0..2 {
                assert!(
                    (u[2 * i + c] - e[c]).abs() < 1e-12,
                    "{integ:?} node {i} at {p:?}"
                );
            }
        }
    }
}

/// The Pian–Sumihara cantilever (0 ≤ x ≤ 10, −1 ≤ z ≤ 1) on `mesh`: root nodes at the exact
/// displacements, parabolic shear P = 300 on x = 10; returns the mean deflection of the end
/// (exactly 102.625 all along it).
fn cantilever(mesh: &PlaneMesh) -> f64 {
    let (p, l, d, e, nu): (f64, f64, f64, f64, f64) = (300.0, 10.0, 2.0, 1500.0, 0.25);
    let i2 = d.powi(3) / 12.0;
    let exact = |x: f64, z: f64| {
        let u = -p * z / (6.0 * e * i2)
            * ((6.0 * l - 3.0 * x) * x + (2.0 + nu) * (z * z - d * d / 4.0));
        let v = p / (6.0 * e * i2)
            * (3.0 * nu * z * z * (l - x)
                + (4.0 + 5.0 * nu) * d * d * x / 4.0
                + (3.0 * l - x) * x * x);
        [u, v]
    };
    let tau = |z: f64| p / (2.0 * i2) * (d * d / 4.0 - z * z);
    let mut end: Vec<usize> = (0..mesh.nodes.len())
        .filter(|&i| (mesh.nodes[i][0] - l).abs() < 1e-9)
        .collect();
    end.sort_by(|&a, &b| mesh.nodes[a][1].total_cmp(&mesh.nodes[b][1]));
    let mut f = vec![0.0; mesh.ndofs()];
    for w in end.windows(2) {
        let (za, zb) = (mesh.nodes[w[0]][1], mesh.nodes[w[1]][1]);
        let h = zb - za;
        let zm = 0.5 * (za + zb);
        f[2 * w[0] + 1] += h / 6.0 * (tau(za) + 2.0 * tau(zm));
        f[2 * w[1] + 1] += h / 6.0 * (2.0 * tau(zm) + tau(zb));
    }
    let prescribed: Vec<(usize, f64)> = (0..mesh.nodes.len())
        .filter(|&i| mesh.nodes[i][0].abs() < 1e-9)
        .flat_map(|i| {
            let [u, v] = exact(0.0, mesh.nodes[i][1]);
            [(2 * i, u), (2 * i + 1, v)]
        })
        .collect();
    let u = mesh
        .solve_static(Integration::IncompatibleModes, &f, &prescribed)
        .unwrap();
    end.iter().map(|&i| u[2 * i + 1]).sum::<f64>() / end.len() as f64
}

#[test]
fn the_cantilever_on_a_transition_mesh_converges_and_beats_the_studys_scheme_3_error() {
    let exact = 102.625;
    // 18 fine columns on top (two layers), one 3:1 transition, 6 columns below (83 nodes, the
    // study's cantilever meshes have 21–23), against a regular mesh of 84 nodes.
    let graded =
        PlaneMesh::graded_block(0.0, 1.0, 10.0, 18, &[(2, 0.4), (1, 0.6)], &[0.6], 1.0, M).unwrap();
    let finer =
        PlaneMesh::graded_block(0.0, 1.0, 10.0, 36, &[(4, 0.2), (2, 0.3)], &[0.6], 1.0, M).unwrap();
    let regular = PlaneMesh::grid(0.0, -1.0, 10.0, 20, &[(2.0 / 3.0, 1.0); 3], M);
    let err = |m: &PlaneMesh| cantilever(m) / exact - 1.0;
    let (eg, ef, er) = (err(&graded), err(&finer), err(&regular));
    let (qg, qf, qr) = (graded.quality(), finer.quality(), regular.quality());
    eprintln!(
        "cantilever: transition mesh {} nodes, error {:.3} %; refined {} nodes, {:.3} %; regular {} nodes, {:.3} %",
        qg.nodes,
        eg * 100.0,
        qf.nodes,
        ef * 100.0,
        qr.nodes,
        er * 100.0
    );
    assert!(
        qg.nodes.abs_diff(qr.nodes) <= 2,
        "{} vs {} nodes",
        qg.nodes,
        qr.nodes
    );
    // Rectangles bend exactly (incompatible modes); the distorted transition elements do not,
    // and the 6 coarse columns carry the bottom fibre: the graded mesh is the less accurate,
    // but within the study's 7 % for its scheme 3, and it converges.
    assert!(er.abs() < 1e-3, "{er}");
    assert!(eg.abs() < 0.07, "{eg}");
    assert!(ef.abs() < 0.5 * eg.abs(), "{ef} vs {eg}");
}
