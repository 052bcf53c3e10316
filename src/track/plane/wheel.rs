//! The plane wheel: a disc of Q4 elements graded from the tread inwards by transition layers
//! (`track.plane.transition_scheme`), with radial thickness bands (rim, web, hub) and a rigid axle circle at the centre.
//!
//! The axle is a rigid body with three DOFs (u, w, θ about y, in the model's x–z plane)
//! appended after the mesh DOFs; the nodes of the axle circle follow it exactly
//! (`u = u_a − θ (z − z_a)`, `w = w_a + θ (x − x_a)`). The axle carries the axle mass.

use std::f64::consts::PI;

use super::constraint::ConstraintSet;
use super::element::Material;
use super::mesh::{Band, GradedPlan, PlaneMesh};
use super::track::{Part, PartReport, PlaneError};
use crate::config::RunConfig;

/// The plane wheel model.
#[derive(Debug, Clone)]
pub struct PlaneWheel {
    /// The disc.
    pub mesh: PlaneMesh,
    /// Axle centre (x, z) [m].
    pub centre: [f64; 2],
    /// Rolling radius [m].
    pub radius: f64,
    /// Tread nodes, clockwise from the bottom (the first is the lowest point).
    pub tread: Vec<usize>,
    /// Nodes on the axle circle.
    pub axle_ring: Vec<usize>,
    /// Axle mass [kg].
    pub axle_mass: f64,
    /// Element size along the tread [m].
    pub tread_element_size: f64,
    /// Layers from the tread inwards.
    pub plan: GradedPlan,
}

impl PlaneWheel {
    /// Builds the wheel of `cfg` with its axle at `centre` [m].
    pub fn build(cfg: &RunConfig, centre: [f64; 2]) -> Result<Self, PlaneError> {
        let w = &cfg.track.plane.wheel;
        let h0 = cfg.track.plane.contact_element_size;
        let steel = Material {
            youngs_modulus: cfg.track.rail.youngs_modulus,
            poisson_ratio: cfg.track.plane.steel_poisson_ratio,
            density: cfg.track.rail.density,
        };
        let r = w.radius;
        let scheme = cfg.track.plane.transition_scheme;
        let factor = scheme.ratio().pow(w.transitions as u32);
        let coarse = ((2.0 * PI * r / h0 / factor as f64).round() as usize).max(3);
        let columns = coarse * factor;
        let tread_element_size = 2.0 * PI * r / columns as f64;
        let bands: [Band; 3] = [
            (w.rim_depth, w.rim_thickness, 0),
            (r - w.rim_depth - w.hub_radius, w.web_thickness, 0),
            (w.hub_radius - w.axle_radius, w.hub_thickness, 0),
        ];
        let plan = GradedPlan::fit(tread_element_size, w.transitions, &bands, scheme, |depth| {
            (r - depth) / r
        })?;
        let [xc, zc] = centre;
        let mesh = PlaneMesh::graded(columns, &plan, scheme, vec![steel], true, |s, depth| {
            let theta = -0.5 * PI - 2.0 * PI * s;
            let rr = r - depth;
            [xc + rr * theta.cos(), zc + rr * theta.sin()]
        })?;
        let tread = (0..columns).collect();
        let ring_radius = w.axle_radius;
        let axle_ring = (0..mesh.nodes.len())
            .filter(|&n| {
                let [x, z] = mesh.nodes[n];
                ((x - xc).hypot(z - zc) - ring_radius).abs() < 1e-9 * r
            })
            .collect();
        Ok(Self {
            mesh,
            centre,
            radius: r,
            tread,
            axle_ring,
            axle_mass: w.axle_mass,
            tread_element_size,
            plan,
        })
    }

    /// Mass of the disc (elements) [kg].
    pub fn disc_mass(&self) -> f64 {
        (0..self.mesh.elements.len())
            .map(|e| self.mesh.element(e).mass())
            .sum()
    }

    /// Lumped (row-summed) mass of each node [kg].
    pub fn node_masses(&self) -> Result<Vec<f64>, PlaneError> {
        let m = self.mesh.lumped_mass()?;
        Ok((0..self.mesh.nodes.len()).map(|n| m[2 * n]).collect())
    }

    /// Mass the disc lumps on the axle circle's nodes [kg]: in a rolling run it moves with the
    /// rigid axle, so the vehicle's axle body carries it (with `axle_mass`).
    pub fn ring_mass(&self) -> Result<f64, PlaneError> {
        let m = self.node_masses()?;
        Ok(self.axle_ring.iter().map(|&n| m[n]).sum())
    }

    /// Index of the axle's first DOF (u; then w, θ).
    pub fn axle_dof(&self) -> usize {
        self.mesh.ndofs()
    }

    /// DOFs of the wheel model: mesh plus the axle's three.
    pub fn ndofs(&self) -> usize {
        self.mesh.ndofs() + 3
    }

    /// The rigid-axle ties over [`PlaneWheel::ndofs`] DOFs.
    pub fn constraints(&self) -> Result<ConstraintSet, PlaneError> {
        let mut c = ConstraintSet::new(self.ndofs());
        let a = self.axle_dof();
        let [xc, zc] = self.centre;
        for &n in &self.axle_ring {
            let [x, z] = self.mesh.nodes[n];
            c.tie(2 * n, vec![(a, 1.0), (a + 2, -(z - zc))])?;
            c.tie(2 * n + 1, vec![(a + 1, 1.0), (a + 2, x - xc)])?;
        }
        Ok(c)
    }

    /// Counts, quality and mass of the disc.
    pub fn report(&self) -> PartReport {
        let parts = vec![Part::Wheel; self.mesh.elements.len()];
        super::track::part_reports(&self.mesh, &parts).remove(0)
    }
}
