//! What the beam track's time tracks share at the contact point: the static start under the
//! wheels' loads, and, for the schemes that know the track's one-step flexibility (modal,
//! Newmark), the implicit Hertz solve and the eigenvalue bound of their explicit parts.

use super::time_track::CONTACT_LOAD_MARGIN;
use super::BeamTrack;
use crate::config::excitation::{Excitation, ExcitationContext};
use crate::config::MAX_WHEELS;
use crate::contact::{Hertz, Surface};
use crate::track::time::WheelStart;
use crate::track::TrackError;

/// The full mesh's static start: the displacement under the track's weight (`gravity` [m/s²])
/// and the wheels' static loads spread over their contact patches (`patch` [m]), and the
/// irregular surface of `excitation` (smooth without). Writes each wheel's static contact-point
/// height into `static_z`: on the rail (and its irregularity) less the Hertz spring's static
/// compression.
#[allow(clippy::too_many_arguments)]
pub(super) fn static_start(
    track: &BeamTrack,
    gravity: f64,
    patch: f64,
    hertz: &Hertz,
    excitation: &[Excitation],
    context: &ExcitationContext,
    wheels: &[WheelStart],
    static_z: &mut [f64],
) -> Result<(Vec<f64>, Surface), TrackError> {
    let mut f = track.gravity_load(gravity);
    let mut weights = Vec::new();
    for w in wheels {
        track.contact_weights_into(w.x, patch, &mut weights);
        for &(node, c) in &weights {
            f[node] -= c * w.static_load;
        }
    }
    let u = track.static_solve(&f)?;
    let mut surface = Surface::smooth();
    if !excitation.is_empty() {
        let starts: Vec<f64> = wheels.iter().map(|w| w.x).collect();
        surface = Surface::build(excitation, context, &starts, patch)
            .map_err(TrackError::Excitation)?
            .0;
    }
    for (i, w) in wheels.iter().enumerate() {
        track.contact_weights_into(w.x, patch, &mut weights);
        let rail: f64 = weights.iter().map(|&(node, c)| c * u[node]).sum();
        // The wheel sits on the irregular surface: δ_static = rail − z + r.
        static_z[i] = if surface.is_smooth() {
            rail - hertz.penetration(w.static_load)
        } else {
            rail + surface.height(i, w.x) - hertz.penetration(w.static_load)
        };
    }
    Ok((u, surface))
}

/// The coupled eigenvalue bound of a beam track whose own scheme is unconditionally stable
/// (modal, Newmark): the vehicle's bound `vehicle` plus the stiffest wheel's Hertz spring (at
/// its static load with [`CONTACT_LOAD_MARGIN`]) on its interface mass, the only explicit
/// parts left.
pub(super) fn implicit_track_bound(hertz: &Hertz, wheels: &[WheelStart], vehicle: f64) -> f64 {
    let mut lambda_contact: f64 = 0.0;
    for w in wheels {
        let load = w.static_load.max(0.0) * CONTACT_LOAD_MARGIN;
        let k = hertz.stiffness(hertz.penetration(load.max(1.0)));
        lambda_contact = lambda_contact.max(k / w.interface_mass);
    }
    vehicle + lambda_contact
}

/// Scalar Hertz contact with its own flexibility: the penetration δ ≥ 0 with
/// `δ + d·C·δ^{3/2} = δ⁰`, by Newton from δ⁰ (monotone: the left side is convex and increasing).
#[inline]
pub(super) fn hertz_with_flexibility(delta0: f64, d: f64, c: f64) -> f64 {
    if delta0 <= 0.0 {
        return 0.0;
    }
    if d <= 0.0 {
        return delta0;
    }
    let dc = d * c;
    let mut x = delta0;
    for _ in 0..60 {
        let s = x.sqrt();
        let g = x + dc * x * s - delta0;
        let step = g / (1.0 + 1.5 * dc * s);
        let next = (x - step).max(0.0);
        if (x - next).abs() <= 1e-15 * delta0 {
            x = next;
            break;
        }
        x = next;
    }
    x
}

/// The wheels' Hertz forces `F_a = C_H max(δ⁰_a − Σ_b D_ab F_b, 0)^{3/2}` for penetrations
/// `delta0` with no force and one-step flexibilities `d` [m/N]: Gauss–Seidel over the wheels
/// around scalar Newton solves, from the forces in `force` (the last step's), written back
/// into it. Loss of contact gives exactly zero force; re-contact is the same equation.
pub(super) fn solve_point_forces(
    hertz: &Hertz,
    delta0: &[f64],
    d: &[[f64; MAX_WHEELS]; MAX_WHEELS],
    force: &mut [f64; MAX_WHEELS],
) {
    let n = delta0.len();
    let c = hertz.constant;
    for _sweep in 0..100 {
        let mut change: f64 = 0.0;
        let mut scale: f64 = 1.0;
        for a in 0..n {
            let mut d0 = delta0[a];
            for b in 0..n {
                if b != a {
                    d0 -= d[a][b] * force[b];
                }
            }
            let delta = hertz_with_flexibility(d0, d[a][a], c);
            let f = hertz.force(delta);
            change = change.max((f - force[a]).abs());
            scale = scale.max(f);
            force[a] = f;
        }
        if n == 1 || change <= 1e-13 * scale {
            break;
        }
    }
}
