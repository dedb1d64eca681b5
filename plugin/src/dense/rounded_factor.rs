//! The Cholesky factor `L~` of a symmetric positive definite matrix rounded to single
//! precision, `A~ = L~ L~^T`, computed in single precision (faer): twice the SIMD lanes of
//! the double-precision factorisation, and its triangular solves read half the bytes of the
//! double-precision factor's (at the orders where a factor is reused, hundreds to
//! thousands, they are memory-bound: at order 792 on the 2-core machine both solves take
//! 74-84 us against 120-138 us, `bench_resistance --child solves-single 72` and
//! `solves-double`). Vectors are rounded to single precision on the way in and widened on
//! the way out, so a solve is `A~^-1 v` to single-precision accuracy, about
//! `1e-7 cond(A)` relative: a preconditioner's error, which a flexible Krylov method
//! ([`crate::periodic::gmres`]) tolerates, or the correction of an iterative refinement
//! ([`super::RefinedCholesky`]), and never the answer itself.

use super::{cholesky_lower_in_place, parallelism};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, MatMut};

/// `L~` in single precision.
pub struct RoundedFactor {
    lower: Mat<f32>,
}

impl RoundedFactor {
    /// Rounds the lower triangle of `lower` to single precision and factors it; `None`
    /// when the rounded matrix has a non-positive pivot.
    pub fn factor(lower: &Mat<f64>) -> Option<Self> {
        let n = lower.nrows();
        let mut rounded = Mat::<f32>::zeros(n, n);
        for j in 0..n {
            let source = &lower.col_as_slice(j)[j..];
            for (t, &a) in rounded.col_as_slice_mut(j)[j..].iter_mut().zip(source) {
                *t = a as f32;
            }
        }
        cholesky_lower_in_place(rounded.as_mut()).ok()?;
        Some(Self { lower: rounded })
    }

    /// Bytes held for a factor of order `n`.
    pub fn bytes_for(n: usize) -> usize {
        n * n * std::mem::size_of::<f32>()
    }

    /// Overwrites `v` with `L~^-1 v`.
    pub fn solve_lower_in_place(&self, v: &mut [f64]) {
        let n = v.len();
        self.in_single(MatMut::from_column_major_slice_mut(v, n, 1), false, true);
    }

    /// Overwrites `v` with `L~^-T v`.
    pub fn solve_lower_transpose_in_place(&self, v: &mut [f64]) {
        let n = v.len();
        self.in_single(MatMut::from_column_major_slice_mut(v, n, 1), true, false);
    }

    /// Overwrites the columns `m` with `L~^-1 m`.
    pub fn solve_lower_columns_in_place(&self, m: MatMut<'_, f64>) {
        self.in_single(m, false, true);
    }

    /// Overwrites the columns `m` with `A~^-1 m = L~^-T L~^-1 m`.
    pub fn solve_columns_in_place(&self, m: MatMut<'_, f64>) {
        self.in_single(m, true, true);
    }

    /// Rounds `m`, applies `L~^-1` (with `lower`) and then `L~^-T` (with `transpose`),
    /// and widens the result back into `m`.
    fn in_single(&self, mut m: MatMut<'_, f64>, transpose: bool, lower: bool) {
        let n = self.lower.nrows();
        assert_eq!(m.nrows(), n, "rounded factor: wrong length");
        let mut single = Mat::<f32>::from_fn(n, m.ncols(), |i, c| m[(i, c)] as f32);
        let par = parallelism(n);
        if lower {
            solve_lower_triangular_in_place(self.lower.as_ref(), single.as_mut(), par);
        }
        if transpose {
            solve_upper_triangular_in_place(self.lower.transpose(), single.as_mut(), par);
        }
        for c in 0..m.ncols() {
            for (i, s) in single.col_as_slice(c).iter().enumerate() {
                m[(i, c)] = f64::from(*s);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dense::DenseCholesky;

    #[test]
    fn rounded_solves_are_the_double_ones_to_single_precision() {
        // A well-conditioned SPD matrix of order 600 (parallel from 512): both solves
        // agree with the double-precision factor's to 1e-5 of the largest entry (single
        // precision's 6e-8 times the growth of a triangular solve), and differ from it
        // (the rounding is real).
        let n = 600;
        let a = Mat::<f64>::from_fn(n, n, |i, j| match i == j {
            true => 4.0 + (i % 7) as f64 * 0.1,
            false => 0.5 / (1.0 + i.abs_diff(j) as f64).powi(2),
        });
        let rounded = RoundedFactor::factor(&a).expect("positive definite");
        let cholesky = DenseCholesky::factor(a).expect("positive definite");
        let v: Vec<f64> = (0..n)
            .map(|i| ((i * 13 % 17) as f64 - 8.0) * 0.37)
            .collect();
        for transpose in [false, true] {
            let mut exact = Mat::<f64>::from_fn(n, 1, |i, _| v[i]);
            let mut single = v.clone();
            match transpose {
                false => {
                    cholesky.solve_lower_in_place(exact.as_mut());
                    rounded.solve_lower_in_place(&mut single);
                }
                true => {
                    cholesky.solve_lower_transpose_in_place(exact.as_mut());
                    rounded.solve_lower_transpose_in_place(&mut single);
                }
            }
            let scale = exact
                .col_as_slice(0)
                .iter()
                .fold(0.0f64, |m, x| m.max(x.abs()));
            let error = exact
                .col_as_slice(0)
                .iter()
                .zip(&single)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(
                error < 1e-5 * scale,
                "transpose {transpose}: {error:e} of {scale}"
            );
            assert!(error > 0.0, "transpose {transpose}: no rounding");
        }
    }
}
