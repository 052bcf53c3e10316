//! Gap functions: how far a wheel is from the rail, per contact kind, and the surface term an
//! irregularity adds.
//!
//! Sign conventions: z up. The beam track works with the *penetration* δ = z_rail − z_wheel
//! (positive in contact, the Hertz spring's compression); the plane model with the *gap*
//! g = z_node − z_surface (negative in contact).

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
    use crate::contact::Surface;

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
        let s = Surface::smooth();
        for (zr, zw) in [(1e-4, 2e-5), (-0.0, 0.0), (0.0, -0.0), (-3e-4, -3e-4)] {
            let d = s.point_penetration(0, 0.3, zr, zw);
            assert_eq!(d.to_bits(), (zr - zw).to_bits());
            assert_eq!(s.node_gap(0, 0.3, 0.0, d).to_bits(), d.to_bits());
        }
        assert_eq!(s.height(0, 12.0), 0.0);
    }
}
