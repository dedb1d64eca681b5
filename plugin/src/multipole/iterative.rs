//! The multipole Galerkin system `M x = b` by preconditioned conjugate gradients, for
//! systems whose Cholesky factorisation (`(K N)^3 / 3` flops) costs more than the
//! iterations' products with the assembled matrix (`2 (K N)^2` flops per column and
//! iteration, one pass over its lower triangle for all columns: memory-bound).
//!
//! Preconditioner (two levels, block diagonal, symmetric positive definite): the degree-1
//! unknowns of all spheres (9 per sphere, force and torque among them: the long-range part
//! of the coupling) solved exactly, their Galerkin submatrix (order `9 N`) factored once;
//! every higher degree by the inverse of the one-sphere self block, the same for every
//! sphere (the self block couples no two degrees, [`super::propagator::self_block`]). On
//! 64 touching spheres it takes 26 (`mp-l3`) and 23 (`mp-l2`) iterations to residual 1e-6,
//! against 56 and 53 with the one-sphere blocks alone (docs/performance.md).
//!
//! Friction `B^T M^-1 B` by the variational estimate (e.g. Saad, *Iterative Methods for
//! Sparse Linear Systems*, 2nd ed., section 6.11 on error and residual in CG): with
//! `X ~ M^-1 B`, residual `R = B - M X` and error `E = M^-1 R`,
//! `B^T M^-1 B = B^T X + X^T R + E^T M E`, so `B^T X + X^T R` is off by `E^T M E`: the
//! square of the residual in the `M^-1` norm. A residual of 1e-7 gives the friction to
//! about 1e-11 relative.

use super::basis::size;
use super::propagator::self_block;
use crate::dense::{symmetric_lower_times_columns, DenseCholesky};
use faer::{Mat, MatRef};
use nalgebra::DMatrix;

/// Unknowns per sphere of the preconditioner's exact (coarse) level: its degrees
/// `1 ..= D` come first in a sphere's vector ([`super::basis::index`]), `3 D (D + 2)` of
/// them. `D = 1` below order 5, `D = 2` from it (`mp-l4`), where the larger factorisation
/// (`24 N` unknowns) costs less than the iterations it saves: 24 instead of 37 at N = 128,
/// 4.7-5.1 s against 5.6-6.0 s; at order 4 the two are even (20 against 33 iterations,
/// 2.7-3.1 s both; docs/performance.md).
fn coarse_per_sphere(order: usize) -> usize {
    size(if order >= 5 { 2 } else { 1 })
}

/// Iteration limit of the engine's solves: far above the 20-60 iterations measured on
/// touching clusters; reaching it means the system is not positive definite in practice.
pub const MAX_ITERATIONS: usize = 1000;

/// How a preconditioned conjugate-gradient solve failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IterationFailure {
    /// A search direction of zero or negative curvature `p^T M p`: the matrix is not
    /// positive definite.
    NotPositiveDefinite {
        /// Iteration of the breakdown, counted from 1.
        iteration: usize,
    },
    /// The iteration limit spent; worst relative residual left.
    NotConverged {
        /// Worst relative residual of the columns.
        residual: f64,
    },
}

/// The assembled Galerkin matrix with its preconditioner.
pub struct IterativeGalerkin {
    /// Lower triangle of `M` (sphere-major, `K` unknowns per sphere).
    lower: Mat<f64>,
    /// Unknowns per sphere.
    per_sphere: usize,
    /// Unknowns per sphere of the coarse level ([`coarse_per_sphere`]).
    coarse_per_sphere: usize,
    /// The factored coarse submatrix of all spheres.
    coarse: DenseCholesky,
    /// Inverse of the one-sphere self block, row-major `K x K`.
    own_inverse: Vec<f64>,
}

/// A solution `X` of `M X = B` and its residual `R = B - M X`.
pub struct IterativeSolution {
    /// The iterate.
    pub x: Mat<f64>,
    /// `B - M X`.
    pub residual: Mat<f64>,
    /// Iterations taken.
    pub iterations: usize,
}

impl IterativeGalerkin {
    /// Takes the assembled lower triangle ([`super::far_field::assemble_lower`]) and
    /// factors its degree-1 part; fails with that factor's first non-positive pivot.
    pub fn new(lower: Mat<f64>, order: usize) -> Result<Self, usize> {
        let k = size(order);
        let kc = coarse_per_sphere(order);
        let spheres = lower.nrows() / k;
        let mut coarse = Mat::<f64>::zeros(kc * spheres, kc * spheres);
        for t in 0..spheres {
            for b in 0..kc {
                let source = lower.col_as_slice(t * k + b);
                let target = coarse.col_as_slice_mut(t * kc + b);
                for s in t..spheres {
                    let first = if s == t { b } else { 0 };
                    target[s * kc + first..(s + 1) * kc]
                        .copy_from_slice(&source[s * k + first..s * k + kc]);
                }
            }
        }
        let own = DMatrix::from_row_slice(k, k, self_block(order));
        let own_inverse = own
            .cholesky()
            .expect("the one-sphere self block is positive definite")
            .inverse();
        Ok(Self {
            lower,
            per_sphere: k,
            coarse_per_sphere: kc,
            coarse: DenseCholesky::factor(coarse)?,
            own_inverse: own_inverse.transpose().as_slice().to_vec(),
        })
    }

    /// The assembled lower triangle.
    pub fn lower(&self) -> &Mat<f64> {
        &self.lower
    }

    /// `P r` for every column: one-sphere blocks, then the coarse rows overwritten by the
    /// coarse solve (the self block's coarse rows see only coarse entries).
    fn precondition(&self, r: &Mat<f64>) -> Mat<f64> {
        let (k, kc) = (self.per_sphere, self.coarse_per_sphere);
        let spheres = r.nrows() / k;
        let mut z = Mat::<f64>::zeros(r.nrows(), r.ncols());
        let mut low = Mat::<f64>::zeros(kc * spheres, r.ncols());
        for c in 0..r.ncols() {
            let (rc, zc) = (r.col_as_slice(c), z.col_as_slice_mut(c));
            for s in 0..spheres {
                let rs = &rc[s * k..(s + 1) * k];
                for (a, out) in zc[s * k..(s + 1) * k].iter_mut().enumerate() {
                    let row = &self.own_inverse[a * k..(a + 1) * k];
                    *out = row.iter().zip(rs).map(|(m, v)| m * v).sum();
                }
                low.col_as_slice_mut(c)[s * kc..(s + 1) * kc].copy_from_slice(&rs[..kc]);
            }
        }
        self.coarse.solve_in_place(low.as_mut());
        for c in 0..r.ncols() {
            for s in 0..spheres {
                z.col_as_slice_mut(c)[s * k..s * k + kc]
                    .copy_from_slice(&low.col_as_slice(c)[s * kc..(s + 1) * kc]);
            }
        }
        z
    }

    /// Solves `M X = B` column by column (the products blocked over the columns) to
    /// relative residual `tolerance` in every column, from `X = 0`, in at most
    /// `max_iterations`. A column stops changing once it has converged.
    pub fn solve(
        &self,
        b: MatRef<'_, f64>,
        tolerance: f64,
        max_iterations: usize,
    ) -> Result<IterativeSolution, IterationFailure> {
        let (n, columns) = (b.nrows(), b.ncols());
        let norms: Vec<f64> = (0..columns).map(|c| b.col(c).norm_l2()).collect();
        let mut x = Mat::<f64>::zeros(n, columns);
        let mut r = b.to_owned();
        let mut z = self.precondition(&r);
        let mut p = z.clone();
        let mut rz: Vec<f64> = (0..columns).map(|c| column_dot(&r, &z, c)).collect();
        let mut q = Mat::<f64>::zeros(n, columns);
        let mut iteration = 0;
        loop {
            let relative: Vec<f64> = (0..columns)
                .map(|c| match norms[c] {
                    0.0 => 0.0,
                    norm => r.col(c).norm_l2() / norm,
                })
                .collect();
            let active: Vec<bool> = relative.iter().map(|&e| e > tolerance).collect();
            if !active.contains(&true) {
                return Ok(IterativeSolution {
                    x,
                    residual: r,
                    iterations: iteration,
                });
            }
            if iteration == max_iterations {
                let residual = relative.iter().copied().fold(0.0, f64::max);
                return Err(IterationFailure::NotConverged { residual });
            }
            iteration += 1;
            symmetric_lower_times_columns(&self.lower, p.as_ref(), q.as_mut());
            for c in (0..columns).filter(|&c| active[c]) {
                let curvature = column_dot(&p, &q, c);
                if curvature.is_nan() || curvature <= 0.0 {
                    return Err(IterationFailure::NotPositiveDefinite { iteration });
                }
                let alpha = rz[c] / curvature;
                for ((xi, ri), (pi, qi)) in x
                    .col_as_slice_mut(c)
                    .iter_mut()
                    .zip(r.col_as_slice_mut(c))
                    .zip(p.col_as_slice(c).iter().zip(q.col_as_slice(c)))
                {
                    *xi += alpha * pi;
                    *ri -= alpha * qi;
                }
            }
            z = self.precondition(&r);
            for c in (0..columns).filter(|&c| active[c]) {
                let rz_new = column_dot(&r, &z, c);
                let beta = rz_new / rz[c];
                rz[c] = rz_new;
                for (pi, zi) in p.col_as_slice_mut(c).iter_mut().zip(z.col_as_slice(c)) {
                    *pi = zi + beta * *pi;
                }
            }
        }
    }
}

fn column_dot(a: &Mat<f64>, b: &Mat<f64>, c: usize) -> f64 {
    crate::dense::dot(a.col_as_slice(c), b.col_as_slice(c))
}
