//! Dense symmetric positive definite systems `M x = b` with a few right-hand sides by
//! preconditioned conjugate gradients, for matrices whose Cholesky factorisation
//! (`n^3 / 3` flops) costs more than the iterations' products with the assembled matrix
//! (`2 n^2` flops per column and iteration, one pass over its lower triangle for every six
//! columns: memory-bound); and [`SpdSolver`], which applies `M^-1` by the factor or by the
//! iterations. Used by the multipole rung's Galerkin matrix and by the grand mobility of one
//! large body (docs/derivations/multipole.md, docs/performance.md).
//!
//! The unknowns come in blocks of `K` per sphere. Preconditioner (two levels, block
//! diagonal, symmetric positive definite): the first `K_c` unknowns of every sphere (the
//! force in the grand mobility, degree 1 with force and torque among it in the multipole
//! Galerkin matrix: the long-range part of the coupling) solved exactly,
//! their submatrix (order `K_c N`) factored once; each sphere's other unknowns by the
//! inverse of the one-sphere diagonal block, the same for every sphere (equal spheres).
//!
//! Friction `B^T M^-1 B` by the variational estimate (e.g. Saad, *Iterative Methods for
//! Sparse Linear Systems*, 2nd ed., section 6.11 on error and residual in CG): with
//! `X ~ M^-1 B`, residual `R = B - M X` and error `E = M^-1 R`,
//! `B^T M^-1 B = B^T X + X^T R + E^T M E`, so `B^T X + X^T R` is off by `E^T M E`: the
//! square of the residual in the `M^-1` norm. A residual of 1e-7 gives the friction to
//! about 1e-11 relative.

use crate::dense::{symmetric_lower_times_columns, DenseCholesky};
use faer::{Mat, MatMut, MatRef};
use nalgebra::DMatrix;
use std::sync::OnceLock;

/// Iteration limit of the engine's solves: far above the 20-60 iterations measured on
/// touching clusters; reaching it means the system is not positive definite in practice.
pub const MAX_ITERATIONS: usize = 1000;

/// Relative residual of an iterative friction: the variational estimate's error is its
/// square, about 1e-11.
const FRICTION_TOLERANCE: f64 = 1e-7;

/// Relative residual of an iterative solve, whose error is linear in it.
const SOLVE_TOLERANCE: f64 = 1e-10;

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

/// An assembled matrix with its two-level block preconditioner.
pub struct BlockPreconditionedCg {
    /// Lower triangle of `M` (sphere-major, `K` unknowns per sphere).
    lower: Mat<f64>,
    /// Unknowns per sphere, `K`.
    per_sphere: usize,
    /// Unknowns per sphere of the exact (coarse) level, `K_c`: the first of each block.
    coarse_per_sphere: usize,
    /// The factored coarse submatrix of all spheres.
    coarse: DenseCholesky,
    /// Inverse of the one-sphere diagonal block, row-major `K x K`.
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

impl BlockPreconditionedCg {
    /// Takes the assembled lower triangle (order a multiple of `per_sphere`; every sphere's
    /// diagonal block the same) and factors its coarse part and the one-sphere block; fails
    /// with the first non-positive pivot of the coarse factor, or 0 if the one-sphere block
    /// is not positive definite.
    pub fn new(
        lower: Mat<f64>,
        per_sphere: usize,
        coarse_per_sphere: usize,
    ) -> Result<Self, usize> {
        let (k, kc) = (per_sphere, coarse_per_sphere);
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
        let block =
            |s: usize| DMatrix::from_fn(k, k, |a, b| lower[(s * k + a.max(b), s * k + a.min(b))]);
        let own = block(0);
        debug_assert!(
            (1..spheres).all(|s| block(s) == own),
            "equal spheres have equal diagonal blocks"
        );
        let own_inverse = own.cholesky().ok_or(0usize)?.inverse();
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

    /// `P r` for every column: each sphere's diagonal block, then the coarse rows
    /// overwritten by the coarse solve.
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

/// A symmetric positive definite matrix ready to apply `M^-1`: factored, or kept for
/// conjugate gradients.
pub enum SpdSolver {
    /// The Cholesky factor `M = L L^T`.
    Factored(DenseCholesky),
    /// The assembled matrix and its preconditioner.
    Iterative {
        /// The iterations.
        iterations: BlockPreconditionedCg,
        /// The factor, made only if an iterative solve ever fails.
        fallback: OnceLock<Result<DenseCholesky, usize>>,
    },
}

impl SpdSolver {
    /// Factors `lower`, or with `iterate` prepares its iterations (blocks of `per_sphere`
    /// unknowns, the first `coarse_per_sphere` of each exact in the preconditioner). Fails
    /// with the first non-positive pivot.
    pub fn new(
        lower: Mat<f64>,
        iterate: bool,
        per_sphere: usize,
        coarse_per_sphere: usize,
    ) -> Result<Self, usize> {
        Ok(if iterate {
            SpdSolver::Iterative {
                iterations: BlockPreconditionedCg::new(lower, per_sphere, coarse_per_sphere)?,
                fallback: OnceLock::new(),
            }
        } else {
            SpdSolver::Factored(DenseCholesky::factor(lower)?)
        })
    }

    /// Whether `M^-1` is applied by iterations rather than a factor.
    pub fn is_iterative(&self) -> bool {
        matches!(self, SpdSolver::Iterative { .. })
    }

    /// `B^T M^-1 B`: with the factor as `Y^T Y`, `Y = L^-1 B`; iteratively by the
    /// variational estimate `B^T X + X^T R` (module docs), symmetrised.
    pub fn friction(&self, b: MatRef<'_, f64>) -> Result<Mat<f64>, IterationFailure> {
        Ok(match self {
            SpdSolver::Factored(factor) => {
                let mut half = b.to_owned();
                factor.solve_lower_in_place(half.as_mut());
                half.transpose() * &half
            }
            SpdSolver::Iterative { iterations, .. } => {
                let solution = iterations.solve(b, FRICTION_TOLERANCE, MAX_ITERATIONS)?;
                tracing::debug!(
                    iterations = solution.iterations,
                    unknowns = b.nrows(),
                    "friction by conjugate gradients"
                );
                let estimate =
                    b.transpose() * &solution.x + solution.x.transpose() * &solution.residual;
                Mat::from_fn(b.ncols(), b.ncols(), |i, j| {
                    0.5 * (estimate[(i, j)] + estimate[(j, i)])
                })
            }
        })
    }

    /// Overwrites `rhs` with `M^-1 rhs`: the factor's two triangular solves, or conjugate
    /// gradients to relative residual 1e-10; should the iterations ever fail, the kept
    /// matrix is factored once and used instead, and if that fails too `rhs` is left as it
    /// was with a warning (a friction computed on the same matrix converged, so neither is
    /// expected).
    pub fn solve_in_place(&self, mut rhs: MatMut<'_, f64>) {
        match self {
            SpdSolver::Factored(factor) => factor.solve_in_place(rhs),
            SpdSolver::Iterative {
                iterations,
                fallback,
            } => match iterations.solve(rhs.as_ref(), SOLVE_TOLERANCE, MAX_ITERATIONS) {
                Ok(solution) => rhs.copy_from(&solution.x),
                Err(failure) => {
                    let factor =
                        fallback.get_or_init(|| DenseCholesky::factor(iterations.lower().clone()));
                    match factor {
                        Ok(factor) => factor.solve_in_place(rhs),
                        Err(pivot) => tracing::warn!(
                            ?failure,
                            pivot,
                            "iterative solve: iterations and factorisation failed"
                        ),
                    }
                }
            },
        }
    }
}
