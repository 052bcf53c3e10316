//! The three transition meshes (docs/transition_schemes.md): scheme 1 (3:1, a trapezoid and two
//! triangles), scheme 2 (2:1, three triangles), scheme 3 (3:1, four quadrilaterals, the
//! default). Triangles are collapsed Q4 elements. Element quality and counts, the patch test on
//! each graded mesh, the Pian–Sumihara cantilever on the study's kind of mesh (six elements
//! along the bottom, one transition) and on a graded mesh against a regular mesh, and the
//! default track and wheel built with each scheme.

use railvib::config::RunConfig;
use railvib::run::cantilever;
use railvib::track::plane::element::{Integration, Material, Q4};
use railvib::track::plane::mesh::{PlaneElement, PlaneMesh, TransitionScheme};
use railvib::track::plane::track::{Part, PlaneTrack};
use railvib::track::plane::wheel::PlaneWheel;

const M: Material = Material {
    youngs_modulus: 1500.0,
    poisson_ratio: 0.25,
    density: 1.0,
};

const SCHEMES: [TransitionScheme; 3] = [
    TransitionScheme::Scheme1,
    TransitionScheme::Scheme2,
    TransitionScheme::Scheme3,
];

/// A block graded by two transitions of `scheme`: 3 layers of 1, a transition, 3 layers of r,
/// a transition, 3 layers of r² (r the scheme's ratio), r³ wide, each transition at the
/// scheme's natural height. Returns the mesh, its width and its depth.
fn graded(scheme: TransitionScheme) -> (PlaneMesh, f64, f64) {
    let r = scheme.ratio();
    let rf = r as f64;
    let levels = [(3, 1.0), (3, rf), (3, rf * rf)];
    let transitions = [scheme.transition_height(1.0), scheme.transition_height(rf)];
    let width = (r * r * r) as f64;
    let depth = 3.0 * (1.0 + rf + rf * rf) + transitions.iter().sum::<f64>();
    let mesh = PlaneMesh::graded_block_with(
        0.0,
        0.0,
        width,
        r * r * r,
        &levels,
        &transitions,
        1.0,
        M,
        scheme,
    )
    .unwrap();
    (mesh, width, depth)
}

/// Largest deviation of the solution from a linear displacement field prescribed on the
/// bounding box of `mesh`, under both integrations.
fn patch_test_error(mesh: &PlaneMesh) -> f64 {
    let exact = |p: [f64; 2]| [1e-3 * (p[0] + 0.5 * p[1]), 1e-3 * (0.3 * p[0] - p[1])];
    let lo = |c: usize| {
        mesh.nodes
            .iter()
            .map(|p| p[c])
            .fold(f64::INFINITY, f64::min)
    };
    let hi = |c: usize| {
        mesh.nodes
            .iter()
            .map(|p| p[c])
            .fold(-f64::INFINITY, f64::max)
    };
    let (x0, x1, z0, z1) = (lo(0), hi(0), lo(1), hi(1));
    let on_boundary = |p: [f64; 2]| {
        (p[0] - x0).abs() < 1e-12
            || (p[0] - x1).abs() < 1e-12
            || (p[1] - z0).abs() < 1e-12
            || (p[1] - z1).abs() < 1e-12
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
    let interior = mesh.nodes.len() - prescribed.len() / 2;
    assert!(interior > 0, "a patch test needs interior nodes");
    let mut worst = 0.0f64;
    for integ in [Integration::Full, Integration::IncompatibleModes] {
        let u = mesh
            .solve_static(integ, &vec![0.0; mesh.ndofs()], &prescribed)
            .unwrap();
        for (i, &p) in mesh.nodes.iter().enumerate() {
            let e = exact(p);
            for c in 0..2 {
                worst = worst.max((u[2 * i + c] - e[c]).abs());
            }
        }
    }
    worst
}

/// Total mass over the mesh area.
fn mass_over_area(mesh: &PlaneMesh, area: f64) -> f64 {
    let m: f64 = mesh.lumped_mass().unwrap().iter().step_by(2).sum();
    m / area
}

#[test]
fn a_collapsed_q4_is_the_constant_strain_triangle() {
    // [a, b, c, c]: the bilinear field is the CST's, det J vanishes only on the collapsed edge.
    let p = [[0.0, 0.0], [2.0, 0.3], [0.7, 1.5]];
    let q = Q4 {
        nodes: [p[0], p[1], p[2], p[2]],
        thickness: 0.8,
        material: M,
    };
    let area = 0.5
        * ((p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]));
    assert!((q.area() - area).abs() < 1e-14);
    // CST stiffness t A Bᵀ D B with the triangle's constant B.
    let two_a = 2.0 * area;
    let b: [[f64; 6]; 3] = {
        let (y, x) = (
            [p[1][1] - p[2][1], p[2][1] - p[0][1], p[0][1] - p[1][1]],
            [p[2][0] - p[1][0], p[0][0] - p[2][0], p[1][0] - p[0][0]],
        );
        let mut b = [[0.0; 6]; 3];
        for i in 0..3 {
            b[0][2 * i] = y[i] / two_a;
            b[1][2 * i + 1] = x[i] / two_a;
            b[2][2 * i] = x[i] / two_a;
            b[2][2 * i + 1] = y[i] / two_a;
        }
        b
    };
    let d = M.plane_stress();
    let cst = |r: usize, c: usize| -> f64 {
        let mut s = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                s += b[i][r] * d[(i, j)] * b[j][c];
            }
        }
        s * 0.8 * area
    };
    // Merge the DOFs of nodes 2 and 3 (the same node once assembled).
    let merged = |k: &railvib::track::plane::element::Matrix8, r: usize, c: usize| -> f64 {
        let rows: Vec<usize> = if r < 4 { vec![r] } else { vec![r, r + 2] };
        let cols: Vec<usize> = if c < 4 { vec![c] } else { vec![c, c + 2] };
        rows.iter()
            .flat_map(|&i| cols.iter().map(move |&j| (i, j)))
            .map(|(i, j)| k[(i, j)])
            .sum()
    };
    let scale = (0..6).map(|i| cst(i, i)).fold(0.0, f64::max);
    for integ in [Integration::Full, Integration::IncompatibleModes] {
        let k = q.stiffness(integ).unwrap();
        assert!(k.iter().all(|v| v.is_finite()), "{integ:?}: {k}");
        let worst = (0..6)
            .flat_map(|r| (0..6).map(move |c| (r, c)))
            .map(|(r, c)| (merged(&k, r, c) - cst(r, c)).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "collapsed Q4, {integ:?}: largest difference from the CST {:.2e} (relative)",
            worst / scale
        );
        assert!(worst < 1e-12 * scale, "{integ:?}: {worst:e} vs {scale:e}");
    }
    let m = q.lumped_mass().unwrap();
    assert!(m.iter().all(|&v| v.is_finite() && v >= 0.0), "{m:?}");
    let total: f64 = m.iter().sum();
    assert!((total / (0.8 * area) - 1.0).abs() < 1e-12, "{total}");
    // Q4::quality sees the collapsed edge: zero length (infinite aspect ratio) and a zero
    // Jacobian at the collapsed corner; QualityReport treats such elements as triangles.
    let quality = q.quality();
    eprintln!("collapsed Q4, Q4::quality: {quality:?}");
    assert!(quality.min_jacobian_ratio.abs() < 1e-12 && quality.aspect_ratio.is_infinite());
    let el = PlaneElement {
        nodes: [4, 7, 9, 9],
        thickness: 1.0,
        material: 0,
    };
    assert_eq!(el.triangle(), Some([4, 7, 9]));
    let el = PlaneElement {
        nodes: [9, 4, 7, 9],
        ..el
    };
    assert_eq!(el.triangle(), Some([9, 4, 7]));
    let el = PlaneElement {
        nodes: [1, 2, 3, 4],
        ..el
    };
    assert_eq!(el.triangle(), None);
}

#[test]
fn the_quality_report_counts_triangles_and_inverted_elements() {
    // Unit square 0-1-2-3, and node 4 = (2, 0).
    let nodes = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [2.0, 0.0]];
    let el = |nodes: [usize; 4]| PlaneElement {
        nodes,
        thickness: 1.0,
        material: 0,
    };
    let mesh = |elements: Vec<PlaneElement>| PlaneMesh {
        nodes: nodes.clone(),
        elements,
        materials: vec![M],
    };
    let good = mesh(vec![el([0, 1, 2, 3]), el([1, 4, 2, 2])]);
    let q = good.quality();
    assert_eq!((q.elements, q.triangles, q.inverted), (2, 1, 0), "{q:?}");
    assert_eq!(q.min_jacobian_ratio, 1.0, "quadrilaterals only: {q:?}");
    let t = good.element_quality(1);
    assert!((t.aspect_ratio - 2f64.sqrt()).abs() < 1e-12, "{t:?}");
    assert!((t.min_angle - 45.0).abs() < 1e-9 && (t.max_angle - 90.0).abs() < 1e-9);
    assert_eq!(t.min_jacobian_ratio, 1.0);
    // Clockwise quadrilateral and triangle, and an element with two collapsed edges.
    let bad = mesh(vec![el([0, 3, 2, 1]), el([1, 2, 4, 4]), el([0, 0, 1, 1])]);
    let q = bad.quality();
    assert_eq!((q.triangles, q.inverted), (1, 3), "{q:?}");
    assert_eq!(bad.element_quality(1).min_jacobian_ratio, -1.0);
}

#[test]
fn the_transition_templates_have_the_documented_quality_and_counts() {
    for scheme in SCHEMES {
        let (mesh, width, depth) = graded(scheme);
        let q = mesh.quality();
        eprintln!("{scheme:?} graded block: {q:?}");
        let (rect, rows, templates, per, interior, triangles, angles) = match scheme {
            // Rectangles 27·3 + 9·3 + 3·3; rows of 28, 10 and 4 nodes, four of each;
            // 9 + 3 templates.
            TransitionScheme::Scheme1 => (117, [28, 10, 4], 12, 3, 0, 24, (45.0, 135.0)),
            // Rectangles 8·3 + 4·3 + 2·3; rows of 9, 5 and 3 nodes; 4 + 2 templates.
            TransitionScheme::Scheme2 => (42, [9, 5, 3], 6, 3, 0, 18, (45.0, 90.0)),
            TransitionScheme::Scheme3 => (117, [28, 10, 4], 12, 4, 2, 0, (45.0, 135.0)),
        };
        assert_eq!(q.elements, rect + per * templates, "{scheme:?}");
        assert_eq!(q.triangles, triangles, "{scheme:?}");
        assert_eq!(
            q.nodes,
            4 * rows.iter().sum::<usize>() + interior * templates,
            "{scheme:?}"
        );
        assert_eq!(q.inverted, 0, "{scheme:?}");
        assert!(
            q.min_angle >= angles.0 - 1e-9 && q.max_angle <= angles.1 + 1e-9,
            "{scheme:?}: {q:?}"
        );
        // Quadrilaterals only: 0.5 at the short side of each trapezoid.
        assert!(q.min_jacobian_ratio > 0.4, "{scheme:?}: {q:?}");
        assert!(
            (mass_over_area(&mesh, width * depth) - 1.0).abs() < 1e-12,
            "{scheme:?}"
        );
    }
}

#[test]
fn every_graded_mesh_passes_the_patch_test() {
    for scheme in SCHEMES {
        let (mesh, _, _) = graded(scheme);
        for (what, m) in [
            ("graded block", &mesh),
            (
                "study cantilever mesh",
                &cantilever::study_mesh(scheme, 1).unwrap(),
            ),
            (
                "rail-like cantilever mesh",
                &cantilever::rail_like_mesh(scheme, 1).unwrap(),
            ),
        ] {
            let e = patch_test_error(m);
            eprintln!("{scheme:?} {what}: patch test error {e:.1e}");
            assert!(e < 1e-12, "{scheme:?} {what}: {e:e}");
        }
    }
}

/// Tip errors (bottom corner, relative) of the three schemes at refinements 1, 2, 4 on the
/// meshes of `mesh` (the solves of `railvib cantilever`, `railvib::run::cantilever`), printed
/// as a table (with the study's Table 4 beside the unrefined rows if `with_study`). Checks
/// that no mesh is inverted, every error is negative (too stiff) and falls with refinement at
/// the element's order.
fn scheme_table(
    title: &str,
    mesh: impl Fn(TransitionScheme, usize) -> Result<PlaneMesh, railvib::error::RunError> + Copy,
    with_study: bool,
) -> [[f64; 3]; 3] {
    use std::fmt::Write;
    let exact = cantilever::EXACT_TIP;
    // The study (its own cantilever, analytical 10.23): Mesh 1 14 elements / 21 nodes,
    // 38.2 %; Mesh 2 18 / 22, 15.5 %; Mesh 3 15 / 23, 7.1 % (all too stiff).
    let study = [(14, 21, 38.2), (18, 22, 15.5), (15, 23, 7.1)];
    let mut table = format!(
        "Pian–Sumihara cantilever, {title}; tip deflection v, exact {exact}:\n  scheme   refine  \
         bottom  elements (tri)  nodes  corner v  error %   mean v  error %{}\n",
        if with_study {
            "  [study: elements, nodes, error %]"
        } else {
            ""
        }
    );
    for scheme in SCHEMES {
        for refine in [1, 2, 4] {
            assert_eq!(
                mesh(scheme, refine).unwrap().quality().inverted,
                0,
                "{scheme:?}"
            );
        }
    }
    let rows = cantilever::family(mesh).unwrap();
    let mut errors = [[0.0; 3]; 3];
    for (i, r) in rows.iter().enumerate() {
        let (s, k) = (i / 3, i % 3);
        errors[s][k] = r.corner_error;
        let st = if with_study && r.refine == 1 {
            format!("  [{}, {}, −{}]", study[s].0, study[s].1, study[s].2)
        } else {
            String::new()
        };
        let _ = writeln!(
            table,
            "  {:<8} {:>6}  {:>6}  {:>8} ({:>3})  {:>5}  {:>8.3}  {:>7.2}  {:>7.3}  {:>7.2}{st}",
            r.scheme,
            r.refine,
            r.bottom_elements,
            r.elements,
            r.triangles,
            r.nodes,
            r.tip.corner,
            100.0 * r.corner_error,
            r.tip.mean,
            100.0 * r.mean_error,
        );
    }
    eprint!("{table}");
    for (s, e) in errors.iter().enumerate() {
        let scheme = SCHEMES[s];
        // All too stiff (low): the displacement model's tip deflection is below the exact one.
        assert!(e.iter().all(|&x| x < 0.0), "{scheme:?}: {e:?}");
        // Convergence at the order the element promises: displacements of a bilinear element
        // converge as h², so halving h divides the error by ≥ 4 once asymptotic. The finest
        // pair (refinements 2 → 4) must show an observed order ≥ 2 (measured 2.6–2.9; the
        // incompatible modes make the rectangles exact in bending, which leaves the distorted
        // transition elements' error); the coarse pair is pre-asymptotic on the study's
        // meshes (measured 1.6) and must still show ≥ 1.
        let order = |a: f64, b: f64| (a / b).abs().log2();
        let (p1, p2) = (order(e[0], e[1]), order(e[1], e[2]));
        eprintln!("  {scheme:?}: observed order {p1:.2} (1 → 2), {p2:.2} (2 → 4)");
        assert!(
            p1 >= 1.0,
            "{scheme:?}: order {p1} from refinement 1 to 2: {e:?}"
        );
        assert!(
            (2.0..=3.5).contains(&p2),
            "{scheme:?}: order {p2} from refinement 2 to 4: {e:?}"
        );
    }
    errors
}

#[test]
fn on_the_studys_cantilever_meshes_all_schemes_are_too_stiff_scheme_1_most_and_all_converge() {
    let e = scheme_table(
        "the study's meshes (six fine elements along the bottom, one transition)",
        cantilever::study_mesh,
        true,
    );
    // The study's Table 4 percentages (38.2, 15.5, 7.1 % too stiff) are printed beside the
    // unrefined rows but cannot be asserted: they belong to the study's own cantilever, whose
    // load, dimensions and node positions it does not give (its analytical tip deflection is
    // 10.23 against 102.625 here, and its meshes have 21, 22 and 23 nodes against 20, 22 and
    // 24), so the same schemes on this problem give other numbers. What carries over is the
    // kind of result: all too stiff, scheme 1 the worst, all converging (docs/transition_schemes.md).
    // Scheme 1 (trapezoids of aspect ratio 3, the study's 38 %) is the stiffest at every
    // refinement. Scheme 2 beats scheme 3 on these meshes, unlike the study: its 2:1 step
    // leaves three coarse elements above the transition, not two, and its triangles sit
    // near the neutral axis.
    for k in 0..3 {
        assert!(
            e[0][k].abs() > e[1][k].abs() && e[0][k].abs() > e[2][k].abs(),
            "refinement {k}: {e:?}"
        );
    }
}

#[test]
fn in_the_rails_orientation_scheme_3_is_the_most_accurate_and_scheme_2_the_least() {
    let e = scheme_table(
        "fine edge on top as in the rail (six coarse elements along the bottom)",
        cantilever::rail_like_mesh,
        false,
    );
    // With margins: scheme 3's error is ≤ 0.9 of scheme 1's (measured 0.78–0.80 at every
    // refinement) and scheme 1's ≤ 0.5 of scheme 2's (measured 0.34–0.36).
    for k in 0..3 {
        assert!(
            e[2][k].abs() < 0.9 * e[0][k].abs() && e[0][k].abs() < 0.5 * e[1][k].abs(),
            "refinement {k}: {e:?}"
        );
    }
}

#[test]
fn the_cantilever_on_a_transition_mesh_converges_and_beats_the_studys_scheme_3_error() {
    let exact = 102.625;
    // 18 fine columns on top (two layers), one 3:1 transition, 6 columns below (83 nodes),
    // against a regular mesh of 84 nodes.
    let graded =
        PlaneMesh::graded_block(0.0, 1.0, 10.0, 18, &[(2, 0.4), (1, 0.6)], &[0.6], 1.0, M).unwrap();
    let finer =
        PlaneMesh::graded_block(0.0, 1.0, 10.0, 36, &[(4, 0.2), (2, 0.3)], &[0.6], 1.0, M).unwrap();
    let regular = PlaneMesh::grid(0.0, -1.0, 10.0, 20, &[(2.0 / 3.0, 1.0); 3], M);
    let err = |m: &PlaneMesh| cantilever::tip(m).unwrap().mean / exact - 1.0;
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

#[test]
fn the_default_track_and_wheel_build_with_every_scheme() {
    for scheme in SCHEMES {
        let name = serde_plain(scheme);
        let cfg = RunConfig::default_case(&[
            "track.model=\"plane\"".into(),
            format!("track.plane.transition_scheme=\"{name}\""),
        ])
        .unwrap();
        assert_eq!(cfg.track.plane.transition_scheme, scheme);
        let t0 = std::time::Instant::now();
        let track = PlaneTrack::build(&cfg).unwrap();
        let wheel = PlaneWheel::build(&cfg, [24.15, 0.46]).unwrap();
        let mut reports = track.report();
        reports.push(wheel.report());
        for r in &reports {
            assert_eq!(r.quality.inverted, 0, "{name}: {r:?}");
            assert!(r.quality.min_jacobian_ratio > 0.0, "{name}: {r:?}");
        }
        let mid = &reports
            .iter()
            .find(|r| r.part == Part::RailMiddle)
            .unwrap()
            .quality;
        let w = &reports.last().unwrap().quality;
        eprintln!(
            "{name}: rail middle {} el ({} triangles), {} nodes, angles {:.1}–{:.1}°, aspect ≤ {:.2}; \
             wheel {} el ({} triangles), {} nodes, disc + axle {:.2} kg; built in {:.2?}",
            mid.elements,
            mid.triangles,
            mid.nodes,
            mid.min_angle,
            mid.max_angle,
            mid.max_aspect_ratio,
            w.elements,
            w.triangles,
            w.nodes,
            wheel.disc_mass() + wheel.axle_mass,
            t0.elapsed()
        );
        assert_eq!(mid.triangles == 0, scheme == TransitionScheme::Scheme3);
        assert!(((wheel.disc_mass() + wheel.axle_mass) / 561.0 - 1.0).abs() < 0.02);
        // Element matrices exist for every element (no Jacobian error on the triangles).
        track.assemble().unwrap();
        assert!(track.mesh.lumped_mass().unwrap().iter().all(|&m| m > 0.0));
        assert!(wheel.mesh.lumped_mass().unwrap().iter().all(|&m| m > 0.0));
    }
}

/// The TOML spelling of a scheme.
fn serde_plain(scheme: TransitionScheme) -> &'static str {
    match scheme {
        TransitionScheme::Scheme1 => "scheme1",
        TransitionScheme::Scheme2 => "scheme2",
        TransitionScheme::Scheme3 => "scheme3",
    }
}

#[test]
fn the_default_scheme_is_scheme3_and_an_unknown_one_is_a_config_error_naming_the_field() {
    let cfg = RunConfig::default_case(&["track.model=\"plane\"".into()]).unwrap();
    assert_eq!(cfg.track.plane.transition_scheme, TransitionScheme::Scheme3);
    assert_eq!(TransitionScheme::default(), TransitionScheme::Scheme3);
    assert!(cfg.to_toml().contains("transition_scheme = \"scheme3\""));
    let err = RunConfig::default_case(&[
        "track.model=\"plane\"".into(),
        "track.plane.transition_scheme=\"scheme4\"".into(),
    ])
    .unwrap_err()
    .to_string();
    eprintln!("{err}");
    assert!(err.contains("transition_scheme"), "{err}");
    assert!(err.contains("scheme4") || err.contains("scheme1"), "{err}");
}
