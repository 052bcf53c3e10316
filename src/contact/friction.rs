//! Coulomb friction: the tangential contact force is capped at μ times the normal force.

/// The tangential force [N] that Coulomb's law allows for the trial (sticking) force `trial`
/// [N], the friction coefficient `mu` [-] and the normal force `normal` [N] ≥ 0: the trial
/// force while |trial| ≤ μ·normal (stick), else ±μ·normal (slip).
#[inline]
pub fn coulomb(trial: f64, mu: f64, normal: f64) -> f64 {
    let cap = mu * normal;
    trial.clamp(-cap, cap)
}

/// Whether the tangential force `tangential` [N] sticks under the normal force `normal` [N]:
/// strictly inside the Coulomb cone, with a relative margin of 1e-12 for round-off.
#[inline]
pub fn sticks(tangential: f64, mu: f64, normal: f64) -> bool {
    tangential.abs() < mu * normal * (1.0 - 1e-12)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coulomb_caps_the_trial_force_at_mu_times_normal() {
        assert_eq!(coulomb(10.0, 0.3, 100.0), 10.0);
        assert_eq!(coulomb(50.0, 0.3, 100.0), 30.0);
        assert_eq!(coulomb(-50.0, 0.3, 100.0), -30.0);
        assert_eq!(coulomb(5.0, 0.0, 100.0), 0.0);
        assert!(sticks(10.0, 0.3, 100.0));
        assert!(!sticks(30.0, 0.3, 100.0));
    }
}
