//! Gap functions: how far a wheel is from the rail, per contact kind, and the surface term an
//! irregularity adds.
//!
//! Sign conventions: z up. The beam track works with the *penetration* δ = z_rail − z_wheel
//! (positive in contact, the Hertz spring's compression); the plane model with the *gap*
//! g = z_node − z_surface (negative in contact).

/// The running surfaces' irregularity, the term a rail or wheel irregularity adds to the gap.
///
/// Today the only surface is [`Surface::Smooth`]: it adds no term at all, so the smooth gap is
/// computed exactly as the plain geometry gives it (bit for bit). An irregularity is a new
/// variant here with its height r(x) [m] (positive up, i.e. towards the wheel), which enters
/// the penetration as `+ r(x)` and the gap as `− r(x)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Surface {
    /// Ideal, smooth running surfaces.
    #[default]
    Smooth,
}

impl Surface {
    /// The irregularity height r(x) [m] at track position `x` [m].
    #[inline]
    pub fn height(&self, _x: f64) -> f64 {
        match self {
            Surface::Smooth => 0.0,
        }
    }

    /// Penetration δ [m] of a point or patch contact at `x` [m]: the rail height under the
    /// wheel `z_rail` [m] (the shape-function weighted mean over the patch) minus the wheel's
    /// contact point `z_wheel` [m], plus the irregularity.
    #[inline]
    pub fn point_penetration(&self, x: f64, z_rail: f64, z_wheel: f64) -> f64 {
        match self {
            Surface::Smooth => {
                let _ = x;
                z_rail - z_wheel
            }
        }
    }

    /// Gap g [m] of a wheel node at `x` [m] against the rail surface, from the geometric gap
    /// `geometric` [m] (e.g. [`segment_gap`]), less the irregularity.
    #[inline]
    pub fn node_gap(&self, x: f64, geometric: f64) -> f64 {
        match self {
            Surface::Smooth => {
                let _ = x;
                geometric
            }
        }
    }
}

/// Position t ∈ [0, 1] of `x` on the rail segment from `x0` to `x1` (node-to-segment contact:
/// the segment's linear interpolation parameter; outside [0, 1] off the segment).
#[inline]
pub fn segment_parameter(x: f64, x0: f64, x1: f64) -> f64 {
    (x - x0) / (x1 - x0)
}

/// Geometric gap [m] of a node at height `z` above the linear rail segment whose ends are at
/// heights `z0` and `z1`, at the segment parameter `t`: z − ((1 − t) z0 + t z1).
#[inline]
pub fn segment_gap(z: f64, z0: f64, z1: f64, t: f64) -> f64 {
    z - ((1.0 - t) * z0 + t * z1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_to_segment_gap_interpolates_the_rail_surface_linearly() {
        let t = segment_parameter(0.25, 0.0, 1.0);
        assert_eq!(t, 0.25);
        // Surface from −1 mm to +3 mm: at t = 1/4 it is at 0 mm.
        assert_eq!(segment_gap(0.0, -1e-3, 3e-3, t), 0.0);
        assert!(segment_gap(-2e-4, -1e-3, 3e-3, t) < 0.0);
        assert_eq!(segment_parameter(1.0, 0.0, 1.0), 1.0);
    }

    #[test]
    fn a_smooth_surface_adds_nothing_bit_for_bit() {
        let s = Surface::Smooth;
        for (zr, zw) in [(1e-4, 2e-5), (-0.0, 0.0), (0.0, -0.0), (-3e-4, -3e-4)] {
            let d = s.point_penetration(0.3, zr, zw);
            assert_eq!(d.to_bits(), (zr - zw).to_bits());
            assert_eq!(s.node_gap(0.3, d).to_bits(), d.to_bits());
        }
        assert_eq!(s.height(12.0), 0.0);
    }
}
