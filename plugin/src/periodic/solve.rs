//! Conjugate gradients for `M x = b` with the periodic mobility, which is symmetric
//! positive definite (Hestenes & Stiefel 1952; Saad, *Iterative Methods for Sparse Linear
//! Systems*, alg. 6.18). Needs only products with `M`.

use super::operator::PeriodicOperator;

/// How a solve went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveInfo {
    /// Iterations (products with `M`) used.
    pub iterations: usize,
    /// Final relative residual `|b - M x| / |b|` (recursively updated).
    pub residual: f64,
}

/// Why a solve failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// The residual did not fall below the tolerance within the iteration limit.
    #[error("the iterative solve did not converge: relative residual {residual:e} after {iterations} iterations (tolerance {tolerance:e})")]
    NotConverged {
        /// Iterations done.
        iterations: usize,
        /// Relative residual reached.
        residual: f64,
        /// Tolerance asked for.
        tolerance: f64,
    },
    /// A search direction had non-positive curvature: the operator is not positive
    /// definite (e.g. overlapping spheres).
    #[error(
        "the mobility is not positive definite (curvature {curvature:e} at iteration {iteration})"
    )]
    NotPositiveDefinite {
        /// Iteration.
        iteration: usize,
        /// `p . M p`.
        curvature: f64,
    },
    /// The right-hand side has the wrong length.
    #[error("expected {expected} values, got {got}")]
    Length {
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
}

/// Solves `M x = b` to relative residual `tolerance` within `max_iterations`; `x` holds the
/// initial guess on entry and the solution on return.
pub fn conjugate_gradients(
    m: &PeriodicOperator,
    b: &[f64],
    x: &mut [f64],
    tolerance: f64,
    max_iterations: usize,
) -> Result<SolveInfo, SolveError> {
    let n = m.len();
    for got in [b.len(), x.len()] {
        if got != n {
            return Err(SolveError::Length { expected: n, got });
        }
    }
    let dot = |a: &[f64], c: &[f64]| a.iter().zip(c).map(|(p, q)| p * q).sum::<f64>();
    let b_norm = dot(b, b).sqrt();
    if b_norm == 0.0 {
        x.iter_mut().for_each(|v| *v = 0.0);
        return Ok(SolveInfo {
            iterations: 0,
            residual: 0.0,
        });
    }
    let mut q = vec![0.0; n];
    m.apply(x, &mut q);
    let mut r: Vec<f64> = b.iter().zip(&q).map(|(bi, qi)| bi - qi).collect();
    let mut p = r.clone();
    let mut rr = dot(&r, &r);
    for iteration in 0..max_iterations {
        let residual = rr.sqrt() / b_norm;
        if residual <= tolerance {
            return Ok(SolveInfo {
                iterations: iteration,
                residual,
            });
        }
        m.apply(&p, &mut q);
        let curvature = dot(&p, &q);
        if curvature.is_nan() || curvature <= 0.0 {
            return Err(SolveError::NotPositiveDefinite {
                iteration,
                curvature,
            });
        }
        let alpha = rr / curvature;
        for k in 0..n {
            x[k] += alpha * p[k];
            r[k] -= alpha * q[k];
        }
        let rr_new = dot(&r, &r);
        let beta = rr_new / rr;
        rr = rr_new;
        for k in 0..n {
            p[k] = r[k] + beta * p[k];
        }
    }
    let residual = rr.sqrt() / b_norm;
    if residual <= tolerance {
        return Ok(SolveInfo {
            iterations: max_iterations,
            residual,
        });
    }
    Err(SolveError::NotConverged {
        iterations: max_iterations,
        residual,
        tolerance,
    })
}
