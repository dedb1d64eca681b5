//! Time integrators for a rigid body whose velocities depend on its orientation only
//! (Stokes flow, one body in free space). Orientations are updated by exponentials of
//! angular-velocity increments, so they stay exactly on the rotation group.

use nalgebra::{UnitQuaternion, Vector3};
use std::fmt;
use std::str::FromStr;

/// A time integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// Explicit (Lie-)Euler, order 1: `Q <- exp(h W) Q`.
    Euler,
    /// The commutator-free Lie group method of order 4 of Celledoni, Marthinsen & Owren
    /// (2003, Future Gener. Comput. Syst. 19:341, the "CF4" scheme): classical RK4 stages
    /// with exponentials; on positions it is classical RK4.
    Rk4,
    /// Adams-Bashforth of order 2 on the Lie algebra at the current orientation
    /// (Lie-group Adams method, see [`super::lie`]); RK4 start-up.
    Ab2,
    /// Adams-Bashforth of order 4 (thesis A.2.2), started with RK4 steps as the thesis does.
    Ab4,
    /// Bogacki & Shampine's embedded 3(2) pair (1989, Appl. Math. Lett. 2:321) as a
    /// Runge-Kutta-Munthe-Kaas method, with step-size control on the local error of sphere
    /// positions (translation plus rotation times body radius).
    Bs32,
}

impl Integrator {
    /// The integrator's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Euler => "euler",
            Integrator::Rk4 => "rk4",
            Integrator::Ab2 => "ab2",
            Integrator::Ab4 => "ab4",
            Integrator::Bs32 => "bs32",
        }
    }

    /// Every integrator.
    pub const ALL: [Integrator; 5] = [
        Integrator::Euler,
        Integrator::Rk4,
        Integrator::Ab2,
        Integrator::Ab4,
        Integrator::Bs32,
    ];

    /// The order of the global error.
    pub fn order(self) -> usize {
        match self {
            Integrator::Euler => 1,
            Integrator::Ab2 => 2,
            Integrator::Bs32 => 3,
            Integrator::Rk4 | Integrator::Ab4 => 4,
        }
    }

    /// Velocity evaluations per step, end-of-step evaluation included (once started, for
    /// the Adams methods).
    pub fn evaluations_per_step(self) -> usize {
        match self {
            Integrator::Euler | Integrator::Ab2 | Integrator::Ab4 => 1,
            Integrator::Bs32 => 3,
            Integrator::Rk4 => 4,
        }
    }

    /// One step of size `h` of a single-step method (Euler or RK4; the others take RK4
    /// steps here) from `(x, q)` under `velocities(q) = (V, W)` (world frame), given
    /// `first = velocities(q)` already evaluated by the caller; returns the new position and
    /// orientation.
    pub fn step(
        self,
        x: &Vector3<f64>,
        q: &UnitQuaternion<f64>,
        h: f64,
        first: (Vector3<f64>, Vector3<f64>),
        velocities: impl Fn(&UnitQuaternion<f64>) -> (Vector3<f64>, Vector3<f64>),
    ) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let exp = |w: Vector3<f64>| UnitQuaternion::from_scaled_axis(w);
        let (v1, w1) = first;
        match self {
            Integrator::Euler => (x + v1 * h, exp(w1 * h) * q),
            _ => {
                let q2 = exp(w1 * (h / 2.0)) * q;
                let (v2, w2) = velocities(&q2);
                let q3 = exp(w2 * (h / 2.0)) * q;
                let (v3, w3) = velocities(&q3);
                let q4 = exp((w3 * 2.0 - w1) * (h / 2.0)) * q2;
                let (v4, w4) = velocities(&q4);
                let first = exp((w1 * 3.0 + w2 * 2.0 + w3 * 2.0 - w4) * (h / 12.0)) * q;
                let q_new = exp((-w1 + w2 * 2.0 + w3 * 2.0 + w4 * 3.0) * (h / 12.0)) * first;
                let x_new = x + (v1 + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0);
                (x_new, q_new)
            }
        }
    }
}

impl fmt::Display for Integrator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown integrator name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown integrator {0:?}; known integrators: euler, rk4, ab2, ab4, bs32")]
pub struct UnknownIntegrator(pub String);

impl FromStr for Integrator {
    type Err = UnknownIntegrator;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Integrator::ALL
            .into_iter()
            .find(|i| i.name() == s)
            .ok_or_else(|| UnknownIntegrator(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth orientation-dependent field: the body's axis `b = Q e_x` turns towards
    /// `-y` like a settling dumbbell, `W = k b x (-y)`, and translates with `V = Q (1,2,3)`.
    fn field(q: &UnitQuaternion<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let b = q * Vector3::x();
        (
            q * Vector3::new(1.0, 2.0, 3.0),
            b.cross(&-Vector3::y()) * 0.8 + q * Vector3::new(0.0, 0.0, 0.3),
        )
    }

    fn integrate(integrator: Integrator, h: f64, t: f64) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let mut x = Vector3::zeros();
        let mut q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.2);
        for _ in 0..(t / h).round() as usize {
            let (xn, qn) = integrator.step(&x, &q, h, field(&q), field);
            x = xn;
            q = qn;
        }
        (x, q)
    }

    #[test]
    fn measured_orders_match_the_theory() {
        // Errors against a fine RK4 solution at halving steps; measured order within 0.3 of
        // the theoretical one (the bound).
        let t = 4.0;
        let (x_ref, q_ref) = integrate(Integrator::Rk4, 1e-3, t);
        for (integrator, order) in [(Integrator::Euler, 1.0), (Integrator::Rk4, 4.0)] {
            let error = |h: f64| {
                let (x, q) = integrate(integrator, h, t);
                (x - x_ref).norm() + q.angle_to(&q_ref)
            };
            let (e1, e2) = (error(0.1), error(0.05));
            let measured = (e1 / e2).log2();
            assert!(
                (measured - order).abs() < 0.3,
                "{integrator}: order {measured:.2} (errors {e1:.2e}, {e2:.2e})"
            );
        }
    }

    #[test]
    fn orientation_stays_a_unit_quaternion() {
        let (_, q) = integrate(Integrator::Rk4, 0.3, 60.0);
        assert!((q.into_inner().norm() - 1.0).abs() < 1e-12);
        assert!("rk5".parse::<Integrator>().is_err());
        assert_eq!("euler".parse::<Integrator>().unwrap(), Integrator::Euler);
    }
}
