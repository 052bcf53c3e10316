//! The Hertz force laws: the point contact of the beam track's wheel, and the 2D line contact
//! the plane model's contact is checked against.

/// Hertz point contact F = C_H·δ^{3/2} for δ > 0, zero otherwise (loss of contact).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hertz {
    /// Hertz constant C_H [N/m^1.5].
    pub constant: f64,
}

impl Hertz {
    /// Contact force [N] (compressive, ≥ 0) for the penetration `delta` [m].
    #[inline]
    pub fn force(&self, delta: f64) -> f64 {
        if delta > 0.0 {
            self.constant * delta * delta.sqrt()
        } else {
            0.0
        }
    }

    /// Penetration [m] that carries the force `force` [N] ≥ 0.
    pub fn penetration(&self, force: f64) -> f64 {
        if force > 0.0 {
            (force / self.constant).powf(2.0 / 3.0)
        } else {
            0.0
        }
    }

    /// Tangent stiffness dF/dδ = 1.5·C_H·δ^{1/2} [N/m] at the penetration `delta`.
    pub fn stiffness(&self, delta: f64) -> f64 {
        if delta > 0.0 {
            1.5 * self.constant * delta.sqrt()
        } else {
            0.0
        }
    }

    /// Stored energy ∫F dδ = 0.4·C_H·δ^{5/2} [J].
    pub fn energy(&self, delta: f64) -> f64 {
        if delta > 0.0 {
            0.4 * self.constant * delta * delta * delta.sqrt()
        } else {
            0.0
        }
    }
}

/// 2D Hertz line contact of two equal plane-stress cylinders/half-planes: (a, p₀) for the force
/// `f` [N] over thickness `b` [m], radius `r` [m], Young's modulus `e` [Pa] (E* = E/2).
pub fn hertz_line(f: f64, b: f64, r: f64, e: f64) -> (f64, f64) {
    let q = f / b;
    let e_star = 0.5 * e;
    let a = (4.0 * q * r / (std::f64::consts::PI * e_star)).sqrt();
    (a, 2.0 * q / (std::f64::consts::PI * a))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hertz_compression_of_the_study_contact_under_100_kn() {
        let h = Hertz { constant: 9.37e10 };
        let d = h.penetration(1.0e5);
        // (1e5 / 9.37e10)^(2/3) = 1.044336e-4 m.
        assert!((d - 1.044336e-4).abs() < 1e-10, "{d}");
        assert!((h.force(d) - 1.0e5).abs() < 1e-6);
        assert_eq!(h.force(-1e-6), 0.0);
        assert_eq!(h.force(0.0), 0.0);
        // Tangent stiffness against a central difference.
        let e = 1e-10;
        let fd = (h.force(d + e) - h.force(d - e)) / (2.0 * e);
        assert!((fd / h.stiffness(d) - 1.0).abs() < 1e-6);
        // Energy is the integral of the force.
        let fd = (h.energy(d + e) - h.energy(d - e)) / (2.0 * e);
        assert!((fd / h.force(d) - 1.0).abs() < 1e-6);
    }
}
