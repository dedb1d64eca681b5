//! A Cholesky factor `L` rounded to single precision, for preconditioners: its two
//! triangular solves read half the bytes of the double-precision factor, and at the orders
//! where a factor is reused (hundreds to thousands) they are memory-bound (at order 792 on
//! the 2-core machine both solves take 74-84 us against 120-138 us, `bench_resistance
//! --child solves-single 72` and `solves-double`). The vector is
//! rounded to single precision on the way in and widened on the way out, so the solve is
//! `L~^-1 v` of the rounded factor to single-precision accuracy, about `1e-7 cond(L)`
//! relative: a preconditioner's error, which a flexible Krylov method
//! ([`crate::periodic::gmres`]) tolerates, and never the answer itself.

use super::{parallelism, DenseCholesky};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, MatMut};

/// `L` of a [`DenseCholesky`] in single precision.
pub struct RoundedFactor {
    lower: Mat<f32>,
}

impl RoundedFactor {
    /// Rounds the factor of `cholesky`.
    pub fn new(cholesky: &DenseCholesky) -> Self {
        let lower = cholesky.lower();
        let n = lower.nrows();
        Self {
            lower: Mat::from_fn(n, n, |i, j| match i >= j {
                true => lower[(i, j)] as f32,
                false => 0.0,
            }),
        }
    }

    /// Bytes held for a factor of order `n`.
    pub fn bytes_for(n: usize) -> usize {
        n * n * std::mem::size_of::<f32>()
    }

    /// Overwrites `v` with `L~^-1 v`.
    pub fn solve_lower_in_place(&self, v: &mut [f64]) {
        self.in_single(v, |lower, rhs, par| {
            solve_lower_triangular_in_place(lower.as_ref(), rhs, par)
        });
    }

    /// Overwrites `v` with `L~^-T v`.
    pub fn solve_lower_transpose_in_place(&self, v: &mut [f64]) {
        self.in_single(v, |lower, rhs, par| {
            solve_upper_triangular_in_place(lower.transpose(), rhs, par)
        });
    }

    fn in_single(&self, v: &mut [f64], solve: impl FnOnce(&Mat<f32>, MatMut<'_, f32>, faer::Par)) {
        let n = self.lower.nrows();
        assert_eq!(v.len(), n, "rounded factor: wrong length");
        let mut single = Mat::<f32>::from_fn(n, 1, |i, _| v[i] as f32);
        solve(&self.lower, single.as_mut(), parallelism(n));
        for (out, s) in v.iter_mut().zip(single.col_as_slice(0)) {
            *out = f64::from(*s);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let cholesky = DenseCholesky::factor(a).expect("positive definite");
        let rounded = RoundedFactor::new(&cholesky);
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
