//! The plane-stress Q4 element: rigid-body modes, the patch test on a distorted patch (both
//! integrations), exact pure bending with incompatible modes against locking with full
//! integration, masses, and refusal of folded elements.

use nalgebra::{DMatrix, DVector};
use railvib::track::plane::element::{Integration, Material, Q4};

const STEEL: Material = Material {
    youngs_modulus: 2.1e11,
    poisson_ratio: 0.3,
    density: 7850.0,
};

fn element(nodes: [[f64; 2]; 4], material: Material, t: f64) -> Q4 {
    Q4 {
        nodes,
        thickness: t,
        material,
    }
}

#[test]
fn a_distorted_element_has_exactly_three_rigid_body_modes() {
    let q = element(
        [[0.0, 0.0], [2.0, 0.3], [2.4, 1.7], [-0.2, 1.1]],
        STEEL,
        0.01,
    );
    for integ in [Integration::Full, Integration::IncompatibleModes] {
        let k = q.stiffness(integ).unwrap();
        assert!((k - k.transpose()).norm() <= 1e-14 * k.norm());
        let mut ev: Vec<f64> = k.symmetric_eigen().eigenvalues.iter().copied().collect();
        ev.sort_by(f64::total_cmp);
        let top = ev[7];
        assert!(
            ev[..3].iter().all(|l| l.abs() < 1e-10 * top),
            "{integ:?}: {ev:?}"
        );
        assert!(
            ev[3] > 1e-4 * top,
            "{integ:?}: a spurious zero-energy mode: {ev:?}"
        );
    }
}

/// Assembles the elements (`conn` in node indices) densely.
fn assemble(
    nodes: &[[f64; 2]],
    conn: &[[usize; 4]],
    m: Material,
    t: f64,
    integ: Integration,
) -> DMatrix<f64> {
    let n = 2 * nodes.len();
    let mut k = DMatrix::zeros(n, n);
    for c in conn {
        let q = element(std::array::from_fn(|i| nodes[c[i]]), m, t);
        let ke = q.stiffness(integ).unwrap();
        for a in 0..8 {
            for b in 0..8 {
                k[(2 * c[a / 2] + a % 2, 2 * c[b / 2] + b % 2)] += ke[(a, b)];
            }
        }
    }
    k
}

/// Solves K u = f with the DOFs `fixed` prescribed to `u` (their entries of `u` are kept).
fn solve(k: &DMatrix<f64>, f: &DVector<f64>, fixed: &[usize], u: &mut DVector<f64>) {
    let free: Vec<usize> = (0..k.nrows()).filter(|d| !fixed.contains(d)).collect();
    let kff = DMatrix::from_fn(free.len(), free.len(), |r, c| k[(free[r], free[c])]);
    let rhs = DVector::from_fn(free.len(), |r, _| {
        f[free[r]] - fixed.iter().map(|&d| k[(free[r], d)] * u[d]).sum::<f64>()
    });
    let x = kff.lu().solve(&rhs).expect("regular");
    for (r, &d) in free.iter().enumerate() {
        u[d] = x[r];
    }
}

#[test]
fn the_macneal_harder_patch_reproduces_a_linear_field_exactly() {
    let nodes = [
        [0.0, 0.0],
        [0.24, 0.0],
        [0.24, 0.12],
        [0.0, 0.12],
        [0.04, 0.02],
        [0.18, 0.03],
        [0.16, 0.08],
        [0.08, 0.08],
    ];
    let conn = [
        [0, 1, 5, 4],
        [1, 2, 6, 5],
        [2, 3, 7, 6],
        [3, 0, 4, 7],
        [4, 5, 6, 7],
    ];
    let m = Material {
        youngs_modulus: 1.0e6,
        poisson_ratio: 0.25,
        density: 1.0,
    };
    let exact = |p: [f64; 2]| [1e-3 * (p[0] + 0.5 * p[1]), 1e-3 * (p[1] + 0.5 * p[0])];
    for integ in [Integration::Full, Integration::IncompatibleModes] {
        let k = assemble(&nodes, &conn, m, 0.001, integ);
        let mut u = DVector::zeros(16);
        let fixed: Vec<usize> = (0..8).collect(); // the four corner nodes
        for i in 0..4 {
            let e = exact(nodes[i]);
            u[2 * i] = e[0];
            u[2 * i + 1] = e[1];
        }
        solve(&k, &DVector::zeros(16), &fixed, &mut u);
        for i in 4..8 {
            let e = exact(nodes[i]);
            for c in 0..2 {
                assert!(
                    (u[2 * i + c] - e[c]).abs() < 1e-12 * 1e-3,
                    "{integ:?}: node {i}: {} vs {}",
                    u[2 * i + c],
                    e[c]
                );
            }
        }
    }
}

/// Tip deflection at the neutral axis of a cantilever (L = 10, h = 2, t = 1, E = 1500,
/// Poisson's ratio `nu`) under an end couple M, `nx` × `nz` rectangles.
fn cantilever_couple(nx: usize, nz: usize, integ: Integration, nu: f64) -> (f64, f64) {
    let (l, h, t, moment) = (10.0, 2.0, 1.0, 3000.0);
    let m = Material {
        youngs_modulus: 1500.0,
        poisson_ratio: nu,
        density: 1.0,
    };
    let id = |i: usize, j: usize| j * (nx + 1) + i;
    let nodes: Vec<[f64; 2]> = (0..=nz)
        .flat_map(|j| {
            (0..=nx).map(move |i| {
                [
                    l * i as f64 / nx as f64,
                    -0.5 * h + h * j as f64 / nz as f64,
                ]
            })
        })
        .collect();
    let conn: Vec<[usize; 4]> = (0..nz)
        .flat_map(|j| {
            (0..nx).map(move |i| [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)])
        })
        .collect();
    let k = assemble(&nodes, &conn, m, t, integ);
    let inertia = t * h.powi(3) / 12.0;
    // σx = M z / I on the end: consistent nodal forces of the linear traction.
    let mut f = DVector::zeros(2 * nodes.len());
    for j in 0..nz {
        let (a, b) = (id(nx, j), id(nx, j + 1));
        let (za, zb) = (nodes[a][1], nodes[b][1]);
        let (pa, pb) = (moment * za / inertia, moment * zb / inertia);
        let len = zb - za;
        f[2 * a] += t * len * (2.0 * pa + pb) / 6.0;
        f[2 * b] += t * len * (pa + 2.0 * pb) / 6.0;
    }
    // Root: u = 0 everywhere, v = 0 on the axis (the exact solution's supports).
    let mut fixed: Vec<usize> = (0..=nz).map(|j| 2 * id(0, j)).collect();
    assert!(nz.is_multiple_of(2));
    fixed.push(2 * id(0, nz / 2) + 1);
    let mut u = DVector::zeros(2 * nodes.len());
    solve(&k, &f, &fixed, &mut u);
    let tip = u[2 * id(nx, nz / 2) + 1];
    let exact = -moment * l * l / (2.0 * m.youngs_modulus * inertia);
    (tip, exact)
}

#[test]
fn incompatible_modes_bend_exactly_where_full_integration_locks() {
    // Incompatible modes: exact on every mesh of rectangles (ν = 0.25: the section's z² term
    // is a bubble mode too). Full integration: too stiff by parasitic shear, an error that
    // falls as the square of the element aspect ratio (ν = 0 isolates it: the exact field is
    // then bilinear in z).
    for nx in [5, 10, 20] {
        let (tip, exact) = cantilever_couple(nx, 2, Integration::IncompatibleModes, 0.25);
        assert!(
            (tip / exact - 1.0).abs() < 1e-9,
            "{nx}: incompatible modes {tip} vs {exact}"
        );
    }
    let (locked, exact) = cantilever_couple(5, 2, Integration::Full, 0.25);
    assert!(
        locked / exact < 0.75,
        "full integration at aspect 2: {locked} vs {exact}"
    );
    let errors: Vec<f64> = [5, 10, 20, 40]
        .iter()
        .map(|&nx| {
            let (locked, exact) = cantilever_couple(nx, 2, Integration::Full, 0.0);
            1.0 - locked / exact
        })
        .collect();
    eprintln!("end couple, full integration, ν = 0: relative tip error at aspect 2, 1, 1/2, 1/4: {errors:?}");
    for w in errors.windows(2) {
        let rate = w[0] / w[1];
        assert!(
            (2.5..4.2).contains(&rate),
            "aspect² convergence: {errors:?}"
        );
    }
    assert!(errors[3] < 0.01, "{errors:?}");
}

#[test]
fn masses_add_up_and_folded_elements_are_refused() {
    let q = element(
        [[0.0, 0.0], [0.3, 0.05], [0.35, 0.2], [0.02, 0.25]],
        STEEL,
        0.016_5,
    );
    let lumped = q.lumped_mass().unwrap();
    assert!(lumped.iter().all(|&m| m > 0.0));
    let total: f64 = lumped.iter().sum();
    assert!(
        (total / q.mass() - 1.0).abs() < 1e-12,
        "{total} vs {}",
        q.mass()
    );
    let cm = q.consistent_mass().unwrap();
    let v_total: f64 = (0..4)
        .flat_map(|a| (0..4).map(move |b| (a, b)))
        .map(|(a, b)| cm[(2 * a + 1, 2 * b + 1)])
        .sum();
    assert!((v_total / q.mass() - 1.0).abs() < 1e-12);
    let quality = q.quality();
    assert!(
        quality.min_angle > 0.0 && quality.max_angle < 180.0 && quality.min_jacobian_ratio > 0.0
    );
    let square = element([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], STEEL, 1.0).quality();
    assert!((square.aspect_ratio - 1.0).abs() < 1e-12 && (square.min_angle - 90.0).abs() < 1e-9);
    assert!((square.min_jacobian_ratio - 1.0).abs() < 1e-12);
    // Clockwise nodes: refused with the Jacobian in the message.
    let cw = element([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]], STEEL, 1.0);
    let e = cw.stiffness(Integration::IncompatibleModes).unwrap_err();
    assert!(e.to_string().contains("non-positive Jacobian"), "{e}");
}
