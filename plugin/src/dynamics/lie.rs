//! Poses and velocities of rigid bodies, and the rotation-group maps the integrators use.
//!
//! An orientation evolves as `dQ/dt = W^ Q` with the world-frame angular velocity `W`
//! (thesis A.4). Near a base point `Q0` write `Q = exp(Omega) Q0`; then
//! `dOmega/dt = dexp^-1_Omega(W)` (Iserles, Munthe-Kaas, Norsett & Zanna 2000, Acta
//! Numerica 9:215, eq. 2.44 and section 4.4), the Lie-algebra ODE on which the Runge-Kutta-Munthe-Kaas and
//! the Lie-group Adams-Bashforth methods take classical steps.

use nalgebra::{UnitQuaternion, Vector3};

/// Position of a body's reference point and its orientation (body frame to world).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Reference point, units of `a`.
    pub x: Vector3<f64>,
    /// Orientation.
    pub q: UnitQuaternion<f64>,
}

/// Velocity of a body's reference point and its angular velocity (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Twist {
    /// Translational velocity, `u0`.
    pub v: Vector3<f64>,
    /// Angular velocity, `u0/a`.
    pub w: Vector3<f64>,
}

impl Twist {
    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.v.iter().chain(self.w.iter()).all(|c| c.is_finite())
    }
}

/// `exp(w)` of a rotation vector (angle `|w|` about `w / |w|`).
pub fn exp(w: Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(w)
}

/// The rotation vector of `q` with angle in `[0, pi]` (the inverse of [`exp`] there).
pub fn log(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = if q.w < 0.0 {
        UnitQuaternion::new_unchecked(-q.into_inner())
    } else {
        *q
    };
    q.scaled_axis()
}

/// `dexp^-1_Omega(w) = w - (1/2) Omega x w + (1/12) Omega x (Omega x w) + O(|Omega|^4 |w|)`:
/// the Bernoulli series `sum_k B_k / k! ad_Omega^k` (Iserles et al. 2000, eq. 2.44) with
/// `ad_Omega = Omega x` on so(3). The next non-zero term is fourth order in `Omega`
/// (`B_3 = 0`), enough for methods up to order 4 with `|Omega| = O(h)`.
pub fn dexp_inv(omega: &Vector3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
    let c = omega.cross(w);
    w - c * 0.5 + omega.cross(&c) / 12.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_inverts_exp_and_dexp_inv_inverts_the_exponential_derivative() {
        let w = Vector3::new(0.3, -0.2, 0.5);
        assert!((log(&exp(w)) - w).norm() < 1e-15);
        assert!((log(&UnitQuaternion::new_unchecked(-exp(w).into_inner())) - w).norm() < 1e-15);
        // d/dt exp(Omega + t dexp^-1(w)) exp(Omega)^-1 at t = 0 must be w (to O(|Omega|^4)).
        let omega = Vector3::new(0.02, 0.01, -0.03);
        let u = dexp_inv(&omega, &w);
        let eps = 1e-6;
        let d = log(&(exp(omega + u * eps) * exp(omega - u * eps).inverse())) / (2.0 * eps);
        assert!((d - w).norm() < 1e-8, "{}", (d - w).norm());
    }
}
