//! Vehicle models: bodies and suspensions above the wheels, and the prescribed travel.
//!
//! A vehicle is a small linear system integrated with the same central-difference scheme as the
//! track. It sees the track only through the contact forces of the step protocol: each wheel
//! DOF takes its wheel's contact force, every other DOF its constant loads.

pub mod bogie;
pub mod bogie_frame;
pub mod independent;
pub mod single_wheel;

pub use bogie::BogieVehicle;
pub use independent::IndependentWheels;
pub use single_wheel::SingleWheelVehicle;

use nalgebra::{DMatrix, DVector};

use crate::config::{RunConfig, VehicleModelKind};
use crate::integrate::SecondOrderSystem;
use crate::integrate::StaticSolveError;

/// A point of the vehicle that telemetry and `vehicle.csv` report: a weighted sum of DOFs (a
/// body's DOF, or the frame deflection at a suspension seat).
#[derive(Debug, Clone, PartialEq)]
pub struct Observed {
    /// Name in the telemetry (`VehicleState.body_names`).
    pub name: String,
    /// Column stem in `vehicle.csv` (`<label>_z [m]`).
    pub label: String,
    /// `(dof, weight)` pairs.
    pub weights: Vec<(usize, f64)>,
}

impl Observed {
    /// Σ wᵢ xᵢ over the DOF vector `x`.
    #[inline]
    pub fn of(&self, x: &[f64]) -> f64 {
        self.weights.iter().map(|&(d, w)| w * x[d]).sum()
    }
}

/// A vehicle model as the vehicle node drives it.
pub trait VehicleModel: SecondOrderSystem + Send {
    /// Model name in the handshake's model id, e.g. `"single_wheel"`.
    fn model_name(&self) -> &'static str;
    /// Number of wheels.
    fn n_wheels(&self) -> usize;
    /// The wheels' offsets along the track from the point the motion prescribes, leading wheel
    /// (wheel 0) first [m].
    fn wheel_offsets(&self) -> &[f64];
    /// DOF of wheel `i`'s contact point.
    fn wheel_dof(&self, i: usize) -> usize;
    /// External forces [N] on every DOF for the contact forces `contact` [N] of the wheels
    /// (compressive, pushing the wheels up); overwrites `f`.
    fn external_forces_into(&self, contact: &[f64], f: &mut [f64]);
    /// Static wheel loads [N], one per wheel: the contact forces that hold the vehicle still.
    fn static_wheel_loads(&self) -> Vec<f64> {
        static_wheel_loads(self)
    }
    /// Static displacements of every DOF given the static wheel contact-point displacements
    /// `z_contact` [m] (one per wheel).
    fn static_state(&self, z_contact: &[f64]) -> Result<Vec<f64>, StaticSolveError> {
        static_state(self, z_contact)
    }
    /// Points reported in telemetry and `vehicle.csv`.
    fn observed(&self) -> Vec<Observed>;
    /// `(telemetry name, csv label)` of each suspension element.
    fn suspensions(&self) -> Vec<(String, String)>;
    /// Suspension forces [N] (compression positive) for displacements `u` and velocities `v`,
    /// one per [`suspensions`](Self::suspensions) entry, into `out`.
    fn suspension_forces_into(&self, u: &[f64], v: &[f64], out: &mut [f64]);
}

/// Builds the vehicle of a validated configuration (`vehicle.wheel_mass` is the wheel's mass;
/// the coupling sets it to the axle body's for the plane track).
pub fn build(cfg: &RunConfig) -> Box<dyn VehicleModel> {
    let g = cfg.gravity();
    let v = &cfg.vehicle;
    match v.model {
        VehicleModelKind::SingleWheel => Box::new(SingleWheelVehicle::new(v, g)),
        VehicleModelKind::Bogie => Box::new(BogieVehicle::new(v, g)),
        VehicleModelKind::TwoSingleWheels => {
            Box::new(IndependentWheels::new(v, v.wheel_offsets(), g))
        }
    }
}

/// Dense `K` of a system from its triplets.
fn dense_stiffness<S: SecondOrderSystem + ?Sized>(sys: &S) -> DMatrix<f64> {
    let n = sys.ndofs();
    let mut k = DMatrix::zeros(n, n);
    for (r, c, v) in sys.stiffness_triplets() {
        k[(r, c)] += v;
    }
    k
}

/// Solves for the DOFs other than the wheels with the wheels held at `z_wheels`; returns the
/// full displacement vector and `K u − f_ext(contact = 0)` (the wheels' reactions in their
/// rows).
fn solve_with_wheels_held<V: VehicleModel + ?Sized>(
    model: &V,
    z_wheels: &[f64],
) -> Result<(Vec<f64>, DVector<f64>), StaticSolveError> {
    let n = model.ndofs();
    let nw = model.n_wheels();
    let k = dense_stiffness(model);
    let mut f = vec![0.0; n];
    model.external_forces_into(&vec![0.0; nw], &mut f);
    let wheels: Vec<usize> = (0..nw).map(|i| model.wheel_dof(i)).collect();
    let free: Vec<usize> = (0..n).filter(|d| !wheels.contains(d)).collect();
    let mut u = vec![0.0; n];
    for (i, &d) in wheels.iter().enumerate() {
        u[d] = z_wheels[i];
    }
    let kff = DMatrix::from_fn(free.len(), free.len(), |r, c| k[(free[r], free[c])]);
    let rhs = DVector::from_fn(free.len(), |r, _| {
        f[free[r]] - wheels.iter().map(|&d| k[(free[r], d)] * u[d]).sum::<f64>()
    });
    let chol = kff.clone().cholesky().ok_or_else(|| {
        StaticSolveError::Vehicle(
            "its stiffness with the wheels held is not positive definite".into(),
        )
    })?;
    let mut uf = chol.solve(&rhs);
    // The frame's shear stiffness dwarfs the suspensions (condition ~1e8): two steps of
    // iterative refinement bring the reactions to rounding.
    for _ in 0..2 {
        let r = &rhs - &kff * &uf;
        uf += chol.solve(&r);
    }
    for (r, &d) in free.iter().enumerate() {
        u[d] = uf[r];
    }
    let uv = DVector::from_vec(u.clone());
    let residual = &k * uv - DVector::from_vec(f);
    Ok((u, residual))
}

/// Static wheel loads of any linear vehicle: hold the wheels, solve the rest under the
/// constant loads, read the wheels' reactions.
pub fn static_wheel_loads<V: VehicleModel + ?Sized>(model: &V) -> Vec<f64> {
    let nw = model.n_wheels();
    match solve_with_wheels_held(model, &vec![0.0; nw]) {
        Ok((_, r)) => (0..nw).map(|i| r[model.wheel_dof(i)]).collect(),
        Err(_) => vec![f64::NAN; nw],
    }
}

/// Static state of any linear vehicle with its wheels at `z_contact`.
pub fn static_state<V: VehicleModel + ?Sized>(
    model: &V,
    z_contact: &[f64],
) -> Result<Vec<f64>, StaticSolveError> {
    solve_with_wheels_held(model, z_contact).map(|(u, _)| u)
}

/// The diagonal entries at each wheel's DOF of a triplet list (duplicates add, in list order):
/// the primary suspension's stiffness or damping in the wheel's own displacement.
pub fn wheel_diagonals<V: VehicleModel + ?Sized>(
    model: &V,
    triplets: &[(usize, usize, f64)],
) -> Vec<f64> {
    let dofs: Vec<usize> = (0..model.n_wheels()).map(|i| model.wheel_dof(i)).collect();
    let mut out = vec![0.0; dofs.len()];
    for &(r, c, v) in triplets {
        if r != c {
            continue;
        }
        if let Some(i) = dofs.iter().position(|&d| d == r) {
            out[i] += v;
        }
    }
    out
}

/// Gershgorin bound of the largest eigenvalue of `M⁻¹K` from `K`'s triplets [1/s²].
pub fn gershgorin_bound<S: SecondOrderSystem + ?Sized>(sys: &S) -> f64 {
    let m = sys.lumped_mass();
    let mut rows = vec![0.0; sys.ndofs()];
    for (r, _, v) in sys.stiffness_triplets() {
        rows[r] += v.abs();
    }
    rows.iter().zip(m).map(|(s, m)| s / m).fold(0.0, f64::max)
}

/// The vehicle's dynamic stiffness at its wheels, `D(ω) = K + iωC − ω²M` condensed onto the
/// wheel DOFs (`D_ww − D_wf D_ff⁻¹ D_fw`, an `n_wheels × n_wheels` matrix [N/m]): the force
/// each wheel's contact must apply for a unit harmonic displacement of one wheel with the other
/// wheels held. Off-diagonal terms are the wheels' coupling through the vehicle. `None` if the
/// condensed system is singular at `omega` [rad/s] (an undamped resonance with wheels held).
pub fn wheel_dynamic_stiffness<V: VehicleModel + ?Sized>(
    model: &V,
    omega: f64,
) -> Option<DMatrix<nalgebra::Complex<f64>>> {
    use nalgebra::Complex;
    let n = model.ndofs();
    let nw = model.n_wheels();
    let mut d = DMatrix::<Complex<f64>>::zeros(n, n);
    for (r, c, v) in model.stiffness_triplets() {
        d[(r, c)] += Complex::new(v, 0.0);
    }
    for (r, c, v) in model.damping_triplets() {
        d[(r, c)] += Complex::new(0.0, omega * v);
    }
    for (i, m) in model.lumped_mass().iter().enumerate() {
        d[(i, i)] -= Complex::new(omega * omega * m, 0.0);
    }
    let wheels: Vec<usize> = (0..nw).map(|i| model.wheel_dof(i)).collect();
    let free: Vec<usize> = (0..n).filter(|x| !wheels.contains(x)).collect();
    let sub = |rows: &[usize], cols: &[usize]| {
        DMatrix::from_fn(rows.len(), cols.len(), |r, c| d[(rows[r], cols[c])])
    };
    let dww = sub(&wheels, &wheels);
    let dwf = sub(&wheels, &free);
    let dfw = sub(&free, &wheels);
    let dff = sub(&free, &free);
    let x = dff.lu().solve(&dfw)?;
    Some(dww - dwf * x)
}
