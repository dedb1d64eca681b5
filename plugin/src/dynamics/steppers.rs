//! One time step of several rigid bodies: positions by classical formulas, orientations on
//! the rotation group (exponential updates, so quaternions stay unit to rounding).
//!
//! `eval(poses)` gives every body's [`Twist`]; `k1` is its value at the start, already
//! known to the caller (the previous step's end).

use super::integrators::Integrator;
use super::lie::{dexp_inv, exp, log, Pose, Twist};
use super::report::DynamicsError;
use nalgebra::Vector3;
use std::collections::VecDeque;

/// What a step produced.
#[derive(Debug, Clone)]
pub(crate) struct Step {
    /// Poses at the end.
    pub poses: Vec<Pose>,
    /// Twists at the end when the method evaluated them anyway (first same as last).
    pub end: Option<Vec<Twist>>,
    /// Local error estimate of embedded methods: largest sphere displacement error,
    /// units of `a`.
    pub error: Option<f64>,
}

/// Velocity evaluation of a set of poses.
pub(crate) type Eval<'a> = dyn FnMut(&[Pose]) -> Result<Vec<Twist>, DynamicsError> + 'a;

/// A weighted stage: coefficient, stage twists, their Lie-algebra increments.
type Term<'a> = (f64, &'a [Twist], &'a [Vector3<f64>]);

/// Poses `x + h sum_j a_j V_j`, `exp(sum_j h a_j K_j) Q` for stage twists `k` with Lie
/// algebra increments `K_j` (`omega[j]`).
fn combine(p0: &[Pose], h: f64, terms: &[Term]) -> Vec<Pose> {
    p0.iter()
        .enumerate()
        .map(|(b, p)| {
            let (mut dx, mut dw) = (Vector3::zeros(), Vector3::zeros());
            for &(a, k, omega) in terms {
                dx += k[b].v * (a * h);
                dw += omega[b] * (a * h);
            }
            Pose {
                x: p.x + dx,
                q: exp(dw) * p.q,
            }
        })
        .collect()
}

/// Lie-algebra increments `dexp^-1_{Omega_b}(W_b)` of stage twists at stage rotations
/// `omega` (relative to the step's start).
fn increments(k: &[Twist], omega: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    k.iter()
        .zip(omega)
        .map(|(t, o)| dexp_inv(o, &t.w))
        .collect()
}

/// Rotation vectors of `poses` relative to `p0`: `log(Q Q0^-1)`.
fn rotations(p0: &[Pose], poses: &[Pose]) -> Vec<Vector3<f64>> {
    p0.iter()
        .zip(poses)
        .map(|(a, b)| log(&(b.q * a.q.inverse())))
        .collect()
}

/// Explicit Lie-Euler: `x + h V`, `exp(h W) Q`.
pub(crate) fn euler(p0: &[Pose], k1: &[Twist], h: f64) -> Step {
    let w: Vec<_> = k1.iter().map(|t| t.w).collect();
    Step {
        poses: combine(p0, h, &[(1.0, k1, &w)]),
        end: None,
        error: None,
    }
}

/// CF4, the commutator-free Lie group method of order 4 (Celledoni, Marthinsen & Owren
/// 2003, Future Gener. Comput. Syst. 19:341): classical RK4 stages
/// with exponentials of stage angular velocities; classical RK4 on positions.
pub(crate) fn cf4(
    p0: &[Pose],
    k1: &[Twist],
    h: f64,
    eval: &mut Eval,
) -> Result<Step, DynamicsError> {
    let stage = |base: &[Pose], k: &[(f64, &[Twist])]| -> Vec<Pose> {
        base.iter()
            .zip(p0)
            .enumerate()
            .map(|(b, (base, start))| {
                let mut dx = Vector3::zeros();
                let mut dw = Vector3::zeros();
                for &(a, t) in k {
                    dx += t[b].v * (a * h);
                    dw += t[b].w * (a * h);
                }
                Pose {
                    x: start.x + dx,
                    q: exp(dw) * base.q,
                }
            })
            .collect()
    };
    let p2 = stage(p0, &[(0.5, k1)]);
    let k2 = eval(&p2)?;
    let p3 = stage(p0, &[(0.5, &k2)]);
    let k3 = eval(&p3)?;
    // Stage 4: exp(h (W3 - W1/2)) applied to Q2 = exp(h W1 / 2) Q0; position x0 + h V3.
    let p4: Vec<Pose> = p2
        .iter()
        .zip(p0)
        .enumerate()
        .map(|(b, (q2, start))| Pose {
            x: start.x + k3[b].v * h,
            q: exp((k3[b].w - k1[b].w * 0.5) * h) * q2.q,
        })
        .collect();
    let k4 = eval(&p4)?;
    let poses = p0
        .iter()
        .enumerate()
        .map(|(b, p)| {
            let (w1, w2, w3, w4) = (k1[b].w, k2[b].w, k3[b].w, k4[b].w);
            let first = exp((w1 * 3.0 + w2 * 2.0 + w3 * 2.0 - w4) * (h / 12.0)) * p.q;
            Pose {
                x: p.x + (k1[b].v + k2[b].v * 2.0 + k3[b].v * 2.0 + k4[b].v) * (h / 6.0),
                q: exp((-w1 + w2 * 2.0 + w3 * 2.0 + w4 * 3.0) * (h / 12.0)) * first,
            }
        })
        .collect();
    Ok(Step {
        poses,
        end: None,
        error: None,
    })
}

/// Bogacki-Shampine 3(2) (Bogacki & Shampine 1989, Appl. Math. Lett. 2:321, eq. 2) as a
/// Runge-Kutta-Munthe-Kaas method (Munthe-Kaas 1999, Appl. Numer. Math. 29:115): stages
/// in the Lie algebra at the start orientation with increments `dexp^-1_Omega(W)`. The
/// error estimate is the difference of the third- and second-order solutions, per body
/// `|dx| + r_b |dOmega|` with `r_b` the body's bounding radius (`radii`).
pub(crate) fn bs32(
    p0: &[Pose],
    k1: &[Twist],
    h: f64,
    radii: &[f64],
    eval: &mut Eval,
) -> Result<Step, DynamicsError> {
    let zero = vec![Vector3::zeros(); p0.len()];
    let o1 = increments(k1, &zero);
    let p2 = combine(p0, h, &[(0.5, k1, &o1)]);
    let k2 = eval(&p2)?;
    let o2 = increments(&k2, &rotations(p0, &p2));
    let p3 = combine(p0, h, &[(0.75, &k2, &o2)]);
    let k3 = eval(&p3)?;
    let o3 = increments(&k3, &rotations(p0, &p3));
    let third = [
        (2.0 / 9.0, k1, o1.as_slice()),
        (1.0 / 3.0, &k2, &o2),
        (4.0 / 9.0, &k3, &o3),
    ];
    let poses = combine(p0, h, &third);
    let k4 = eval(&poses)?;
    let o4 = increments(&k4, &rotations(p0, &poses));
    let second = [
        (7.0 / 24.0, k1, o1.as_slice()),
        (0.25, &k2, &o2),
        (1.0 / 3.0, &k3, &o3),
        (0.125, &k4, &o4),
    ];
    let error = (0..p0.len())
        .map(|b| {
            let (mut dx, mut dw) = (Vector3::zeros(), Vector3::zeros());
            for (&(a3, k, o), &(a2, _, _)) in third.iter().zip(&second[..3]) {
                dx += k[b].v * ((a3 - a2) * h);
                dw += o[b] * ((a3 - a2) * h);
            }
            dx -= k4[b].v * (0.125 * h);
            dw -= o4[b] * (0.125 * h);
            dx.norm() + radii[b] * dw.norm()
        })
        .fold(0.0, f64::max);
    Ok(Step {
        poses,
        end: Some(k4),
        error: Some(error),
    })
}

/// Adams-Bashforth coefficients `beta_j` of `f_{n-j}` (thesis A.2.2 for order 4).
fn adams_coefficients(integrator: Integrator) -> &'static [f64] {
    match integrator {
        Integrator::Ab2 => &[1.5, -0.5],
        _ => &[55.0 / 24.0, -59.0 / 24.0, 37.0 / 24.0, -9.0 / 24.0],
    }
}

/// Past poses and twists, newest first, for the Adams-Bashforth methods.
pub(crate) type Past = VecDeque<(Vec<Pose>, Vec<Twist>)>;

/// Number of past states an Adams-Bashforth method needs (its steps).
pub(crate) fn adams_steps(integrator: Integrator) -> usize {
    adams_coefficients(integrator).len()
}

/// Lie-group Adams-Bashforth step from `past[0]` (Faltinsen, Marthinsen & Munthe-Kaas
/// 2001, Appl. Numer. Math. 39:349): in the algebra at `Q_n`, past orientations are
/// `Omega_j = log(Q_{n-j} Q_n^-1)`, their increments `dexp^-1_{Omega_j}(W_{n-j})`, and
/// `Omega_{n+1} = h sum_j beta_j dexp^-1_{Omega_j}(W_{n-j})`; positions by the classical
/// formula. `past` must hold [`adams_steps`] entries at spacing `h`.
pub(crate) fn adams(integrator: Integrator, past: &Past, h: f64) -> Step {
    let beta = adams_coefficients(integrator);
    let (p0, _) = &past[0];
    let poses = p0
        .iter()
        .enumerate()
        .map(|(b, p)| {
            let (mut dx, mut dw) = (Vector3::zeros(), Vector3::zeros());
            for (&coefficient, (poses, twists)) in beta.iter().zip(past) {
                let omega = log(&(poses[b].q * p.q.inverse()));
                dx += twists[b].v * (coefficient * h);
                dw += dexp_inv(&omega, &twists[b].w) * (coefficient * h);
            }
            Pose {
                x: p.x + dx,
                q: exp(dw) * p.q,
            }
        })
        .collect();
    Step {
        poses,
        end: None,
        error: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    /// A smooth pose-dependent field: the body axis `b = Q e_x` turns towards `-y` like a
    /// settling dumbbell, `W = k b x (-y) + Q (0, 0, 0.3)`, and the body translates with
    /// `V = Q (1, 2, 3) + 0.1 x`.
    fn field(p: &[Pose]) -> Result<Vec<Twist>, DynamicsError> {
        Ok(p.iter()
            .map(|p| Twist {
                v: p.q * Vector3::new(1.0, 2.0, 3.0) + p.x * 0.1,
                w: (p.q * Vector3::x()).cross(&-Vector3::y()) * 0.8
                    + p.q * Vector3::new(0.0, 0.0, 0.3),
            })
            .collect())
    }

    fn integrate(integrator: Integrator, h: f64, t: f64) -> Pose {
        let mut p = vec![Pose {
            x: Vector3::zeros(),
            q: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.2),
        }];
        let mut past = Past::new();
        let mut eval = field;
        for _ in 0..(t / h).round() as usize {
            let k1 = field(&p).unwrap();
            past.push_front((p.clone(), k1.clone()));
            let step = match integrator {
                Integrator::Euler => euler(&p, &k1, h),
                Integrator::Bs32 => bs32(&p, &k1, h, &[1.0], &mut eval).unwrap(),
                Integrator::Ab2 | Integrator::Ab4 if past.len() >= adams_steps(integrator) => {
                    adams(integrator, &past, h)
                }
                _ => cf4(&p, &k1, h, &mut eval).unwrap(),
            };
            p = step.poses;
        }
        p[0]
    }

    #[test]
    fn measured_orders_match_the_theory() {
        // Errors against a fine RK4 solution at steps 0.1 and 0.05 to t = 4; measured order
        // within 0.3 of the theoretical one (the bound).
        let t = 4.0;
        let reference = integrate(Integrator::Rk4, 1e-3, t);
        for integrator in Integrator::ALL {
            let error = |h: f64| {
                let p = integrate(integrator, h, t);
                (p.x - reference.x).norm() + p.q.angle_to(&reference.q)
            };
            let (e1, e2) = (error(0.1), error(0.05));
            let measured = (e1 / e2).log2();
            let order = integrator.order() as f64;
            assert!(
                (measured - order).abs() < 0.3,
                "{integrator}: order {measured:.2} (errors {e1:.2e}, {e2:.2e})"
            );
        }
    }

    #[test]
    fn orientations_stay_unit_quaternions() {
        for integrator in Integrator::ALL {
            let p = integrate(integrator, 0.3, 60.0);
            assert!(
                (p.q.into_inner().norm() - 1.0).abs() < 1e-12,
                "{integrator}"
            );
        }
    }

    #[test]
    fn the_embedded_error_estimate_is_third_order() {
        // Local error of the second-order companion: O(h^3), so halving h divides the
        // estimate by 8 (within 0.3 in the exponent).
        let p = [Pose {
            x: Vector3::zeros(),
            q: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.2),
        }];
        let k1 = field(&p).unwrap();
        let mut eval = field;
        let mut e = |h: f64| bs32(&p, &k1, h, &[1.0], &mut eval).unwrap().error.unwrap();
        let measured = (e(0.1) / e(0.05)).log2();
        assert!((measured - 3.0).abs() < 0.3, "{measured}");
    }
}
