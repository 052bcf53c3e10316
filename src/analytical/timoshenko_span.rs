//! Natural frequencies of a simply supported Timoshenko beam.
//!
//! With w = W sin(kx), θ = Θ cos(kx), k = nπ/L, the Timoshenko equations
//! `ρA ẅ = κGA (w'' − θ')`, `ρI θ̈ = EI θ'' + κGA (w' − θ)` give
//! `(κGA k² − ω²ρA)(EI k² + κGA − ω²ρI) = (κGA k)²` (Timoshenko 1921; Han, Benaroya & Wei,
//! J. Sound Vib. 225, 1999). Its lower root is the bending frequency of mode n. On rigid
//! supports the pinned-pinned mode of a periodically supported rail is this mode with L = d.

/// Lower (bending) angular frequency [rad/s] of mode `n` of a simply supported Timoshenko beam
/// of length `l` [m] with bending stiffness `ei`, shear stiffness `kga`, mass per length `rho_a`
/// and rotary inertia per length `rho_i`.
pub fn simply_supported_omega(ei: f64, kga: f64, rho_a: f64, rho_i: f64, l: f64, n: u32) -> f64 {
    let k = f64::from(n) * std::f64::consts::PI / l;
    // a·x² + b·x + c = 0 with x = ω².
    let a = rho_a * rho_i;
    let b = -(rho_a * (ei * k * k + kga) + rho_i * kga * k * k);
    // (κGA k²)(EI k² + κGA) − (κGA k)² simplifies to κGA·EI·k⁴ (no cancellation).
    let c = kga * ei * k.powi(4);
    let disc = (b * b - 4.0 * a * c).sqrt();
    // Lower root, in the cancellation-free form.
    let x = 2.0 * c / (-b + disc);
    x.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tends_to_euler_bernoulli_for_slender_beams() {
        // EB: ω = (nπ/L)²·√(EI/ρA).
        let (ei, rho_a) = (6.6e6, 61.4);
        let l = 20.0;
        let w = simply_supported_omega(ei, 1e20, rho_a, 1e-12, l, 1);
        let eb = (std::f64::consts::PI / l).powi(2) * (ei / rho_a).sqrt();
        assert!((w / eb - 1.0).abs() < 1e-9);
    }
}
