//! A symmetric positive definite `A x = b` solved to double precision with a Cholesky
//! factor computed in single precision, by iterative refinement (Higham, *Accuracy and
//! Stability of Numerical Algorithms*, 2nd ed., section 12.1; the scheme of LAPACK's
//! `dsposv`): `A~ = L~ L~^T` factors `A` rounded to single precision, then
//!
//! ```text
//! x_0 = 0,   r_k = b - A x_k (double),   x_(k+1) = x_k + L~^-T L~^-1 r_k (single),
//! ```
//!
//! each step shrinking the error by about `2^-24 cond(A)` (1e-5 on the grand mobilities of
//! touching clusters: three steps reach double precision). The factorisation's `n^3 / 3`
//! flops run at twice the double-precision rate (twice the SIMD lanes); a step costs two
//! single-precision triangular solves and one double-precision product per right-hand side,
//! `O(n^2)`, so the route pays from a few hundred unknowns per right-hand side
//! (docs/performance.md). A column is done when its residual is within the caller's
//! tolerance or at double precision's floor, `|r|_inf <= sqrt(n) eps |A|_inf |x|_inf`
//! (`dsposv`'s test); a step that does not halve the worst residual (relative to what it
//! must reach) means `2^-24 cond(A)` is not small, and the solve reports it so that the
//! caller factors in double precision instead.

use super::{symmetric_lower_times_columns, RoundedFactor};
use faer::{Mat, MatRef};

/// Refinement steps before a solve is given up; far above the three measured.
const MAX_STEPS: usize = 30;

/// `A` in double precision (lower triangle) with the Cholesky factor of its rounding.
pub struct RefinedCholesky {
    lower: Mat<f64>,
    rounded: RoundedFactor,
    /// `|A|_inf`, the largest absolute row sum.
    norm: f64,
}

/// A refined solution `X` of `A X = B`, its residual `R = B - A X` and the steps taken.
pub struct Refinement {
    /// The solution.
    pub x: Mat<f64>,
    /// `B - A X`, formed in double precision.
    pub residual: Mat<f64>,
    /// Refinement steps (one per pair of triangular solves).
    pub steps: usize,
}

/// Why a refined solve stopped short.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefinementStalled {
    /// Steps taken.
    pub steps: usize,
    /// Worst ratio of a column's residual to what it had to reach.
    pub excess: f64,
}

impl RefinedCholesky {
    /// Rounds `lower` (its lower triangle) to single precision and factors the rounding.
    /// Fails, handing `lower` back, when the rounded matrix has a non-positive pivot.
    pub fn factor(lower: Mat<f64>) -> Result<Self, Mat<f64>> {
        match RoundedFactor::factor(&lower) {
            Some(rounded) => Ok(Self {
                norm: infinity_norm(&lower),
                lower,
                rounded,
            }),
            None => Err(lower),
        }
    }

    /// The double-precision lower triangle of `A`.
    pub fn lower(&self) -> &Mat<f64> {
        &self.lower
    }

    /// Bytes held for a matrix of order `n`: the triangle in double precision and the
    /// factor in single.
    pub fn bytes_for(n: usize) -> usize {
        n * n * std::mem::size_of::<f64>() + RoundedFactor::bytes_for(n)
    }

    /// Solves `A X = B` until every column's residual is within `tolerance` of `|b|_inf`
    /// or at double precision's floor (module docs); `tolerance = 0` asks for the floor.
    pub fn solve(
        &self,
        b: MatRef<'_, f64>,
        tolerance: f64,
    ) -> Result<Refinement, RefinementStalled> {
        let (n, columns) = (b.nrows(), b.ncols());
        assert_eq!(n, self.lower.nrows(), "refined solve: wrong length");
        let floor = (n as f64).sqrt() * f64::EPSILON * self.norm;
        let targets: Vec<f64> = (0..columns)
            .map(|c| tolerance * inf_norm(b.col(c).iter()))
            .collect();
        let mut x = Mat::<f64>::zeros(n, columns);
        let mut residual = b.to_owned();
        let mut product = Mat::<f64>::zeros(n, columns);
        let mut correction = Mat::<f64>::zeros(n, columns);
        let mut excess = f64::INFINITY;
        for steps in 1..=MAX_STEPS {
            correction.copy_from(&residual);
            self.rounded.solve_columns_in_place(correction.as_mut());
            x += &correction;
            symmetric_lower_times_columns(&self.lower, x.as_ref(), product.as_mut());
            let previous = excess;
            excess = 0.0;
            for c in 0..columns {
                let (rc, bc, pc) = (
                    residual.col_as_slice_mut(c),
                    b.col(c),
                    product.col_as_slice(c),
                );
                for ((r, &bi), &pi) in rc.iter_mut().zip(bc.iter()).zip(pc) {
                    *r = bi - pi;
                }
                let reach = targets[c].max(floor * inf_norm(x.col_as_slice(c).iter()));
                let left = inf_norm(rc.iter());
                excess = excess.max(match left {
                    0.0 => 0.0,
                    _ => left / reach,
                });
            }
            if excess <= 1.0 {
                return Ok(Refinement { x, residual, steps });
            }
            if steps > 1 && excess > 0.5 * previous {
                return Err(RefinementStalled { steps, excess });
            }
        }
        Err(RefinementStalled {
            steps: MAX_STEPS,
            excess,
        })
    }
}

/// `|A|_inf` of a symmetric matrix from its lower triangle: column `j` below the diagonal
/// adds to rows `j+1..` and, summed, to row `j` (four partial sums, so that the loop
/// vectorises).
fn infinity_norm(lower: &Mat<f64>) -> f64 {
    let n = lower.nrows();
    let mut row_sums = vec![0.0f64; n];
    for j in 0..n {
        let column = &lower.col_as_slice(j)[j..];
        let mut partial = [0.0f64; 4];
        for (rows, values) in row_sums[j + 1..].chunks_mut(4).zip(column[1..].chunks(4)) {
            for (k, (row, a)) in rows.iter_mut().zip(values).enumerate() {
                *row += a.abs();
                partial[k] += a.abs();
            }
        }
        row_sums[j] += column[0].abs() + partial.iter().sum::<f64>();
    }
    row_sums.into_iter().fold(0.0, f64::max)
}

fn inf_norm<'a>(values: impl Iterator<Item = &'a f64>) -> f64 {
    values.fold(0.0, |m, v| m.max(v.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dense::DenseCholesky;

    /// A symmetric positive definite matrix of order `n` with condition number about
    /// `0.6 n / shift`: a Gaussian kernel (positive semi-definite, largest eigenvalue about
    /// `0.6 n`, the others decaying fast) plus `shift` on the diagonal.
    fn kernel_matrix(n: usize, shift: f64) -> Mat<f64> {
        Mat::from_fn(n, n, |i, j| {
            let d = i.abs_diff(j) as f64 / n as f64;
            (-8.0 * d * d).exp() + if i == j { shift } else { 0.0 }
        })
    }

    fn right_hand_sides(n: usize, columns: usize) -> Mat<f64> {
        Mat::from_fn(n, columns, |i, c| ((i * (c + 3) % 11) as f64 - 5.0) * 0.3)
    }

    /// On a moderately conditioned matrix (`cond` about 60 and 400; parallel solves from
    /// order 512) the refined solution is the double-precision factor's to 1e-12 relative
    /// (both backward stable, each within about `cond eps = 1e-13` of the exact one), in a
    /// few steps, and its reported residual is the true one.
    #[test]
    fn refined_solutions_are_the_double_precision_ones() {
        for n in [90, 600] {
            let a = kernel_matrix(n, 1.0);
            let b = right_hand_sides(n, 6);
            let refined = RefinedCholesky::factor(a.clone()).expect("positive definite");
            let solution = refined.solve(b.as_ref(), 0.0).expect("converges");
            assert!(solution.steps <= 4, "n {n}: {} steps", solution.steps);
            let mut exact = b.clone();
            DenseCholesky::factor(a.clone())
                .expect("positive definite")
                .solve_in_place(exact.as_mut());
            let error = (&solution.x - &exact).norm_max() / exact.norm_max();
            assert!(error < 1e-12, "n {n}: {error:e}");
            let residual = &b - &a * &solution.x;
            let mismatch = (&residual - &solution.residual).norm_max();
            assert!(mismatch < 1e-14 * b.norm_max(), "n {n}: {mismatch:e}");
        }
    }

    /// A loose tolerance stops earlier and is met; the floor is met with it at zero.
    #[test]
    fn the_tolerance_decides_the_steps() {
        let n = 200;
        let a = kernel_matrix(n, 0.05);
        let b = right_hand_sides(n, 2);
        let refined = RefinedCholesky::factor(a.clone()).expect("positive definite");
        let loose = refined.solve(b.as_ref(), 1e-4).expect("converges");
        let tight = refined.solve(b.as_ref(), 0.0).expect("converges");
        assert!(
            loose.steps < tight.steps,
            "{} vs {}",
            loose.steps,
            tight.steps
        );
        for c in 0..2 {
            let scale = b.col(c).norm_max();
            assert!(loose.residual.col(c).norm_max() <= 1e-4 * scale);
            assert!(tight.residual.col(c).norm_max() <= 1e-12 * scale);
        }
    }

    /// A matrix whose condition number exceeds single precision's reach (`2^-24 cond > 1`,
    /// here `cond ~ 4e7`) cannot be refined by a single-precision factor: the solve reports
    /// it instead of returning an unconverged answer (on the 2-core machine the rounded
    /// factorisation succeeds and the second step fails to halve the residual; a processor
    /// whose rounding makes the factorisation fail reports that instead).
    #[test]
    fn an_ill_conditioned_matrix_is_reported() {
        let n = 120;
        let a = kernel_matrix(n, 2e-6);
        let b = right_hand_sides(n, 1);
        match RefinedCholesky::factor(a) {
            Err(_) => {}
            Ok(refined) => {
                let stalled = refined
                    .solve(b.as_ref(), 0.0)
                    .err()
                    .expect("must not converge");
                assert!(stalled.excess > 1.0);
            }
        }
    }

    /// A matrix that is not positive definite fails the rounded factorisation and is
    /// handed back unchanged.
    #[test]
    fn an_indefinite_matrix_is_handed_back() {
        let mut a = kernel_matrix(40, 0.5);
        a[(7, 7)] = -1.0;
        let back = RefinedCholesky::factor(a.clone())
            .err()
            .expect("indefinite");
        assert_eq!(back, a);
    }
}
