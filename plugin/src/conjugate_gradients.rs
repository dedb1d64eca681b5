//! Dense symmetric positive definite systems `M x = b` with a few right-hand sides by
//! preconditioned conjugate gradients, for matrices whose Cholesky factorisation
//! (`n^3 / 3` flops) costs more than the iterations' products with the assembled matrix
//! (`2 n^2` flops per column and iteration, one pass over its lower triangle for every six
//! columns: memory-bound); and [`SpdSolver`], which applies `M^-1` by the factor, by a
//! single-precision factor with refinement ([`crate::dense::RefinedCholesky`]) or by the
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
//!
//! The products run on the triangle rounded to single precision ([`RoundedLower`]: half the
//! bytes of a pass, the products being memory-bound), inside iterative refinement (e.g.
//! Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., chapter 12): when
//! the iterations on the rounded matrix `M~` (`|M~ - M| <= 2^-24 |M|` entrywise) reach the
//! tolerance, the true residual `B - M X` is formed with the double-precision triangle and,
//! if it is not yet within the tolerance, the iterations restart from it. Each restart
//! shrinks the error by about `2^-24 cond(M)`; should one fail to halve the true residual,
//! or the rounded matrix break down, the whole solve is repeated in double precision, so
//! the answer (and any failure reported) is always that of `M` itself. `X` and `R` are
//! those of `M`: the variational estimate's error stays `E^T M E`. A processor without
//! AVX2 and FMA has no rounded copy and iterates in double precision from the start.

use crate::dense::{symmetric_lower_times_columns, DenseCholesky, RefinedCholesky, RoundedLower};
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

/// How a preconditioned conjugate-gradient solve (or a refinement) failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IterationFailure {
    /// A search direction of zero or negative curvature `p^T M p`, or a refinement that
    /// stalled and a double-precision factorisation that failed: the matrix is not
    /// positive definite.
    NotPositiveDefinite {
        /// Iteration (refinement step) of the breakdown, counted from 1.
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
    /// The same rounded to single precision, for the iterations' products (where the
    /// processor has the instructions for it; otherwise they use `lower`).
    rounded: Option<RoundedLower>,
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
    /// diagonal block the same, and without coupling between its coarse and other
    /// unknowns, as one sphere's self-mobility and self-Galerkin blocks are: otherwise the
    /// preconditioner is not symmetric and the iterations can stall; both checked in debug
    /// builds) and factors its coarse part and the one-sphere block; fails with the first non-positive pivot of the
    /// coarse factor, or 0 if the one-sphere block is not positive definite.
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
        debug_assert!(
            (0..kc).all(|a| (kc..k).all(|b| own[(a, b)].abs() <= 1e-12 * own.amax())),
            "a sphere's own block couples its coarse and other unknowns"
        );
        let own_inverse = own.cholesky().ok_or(0usize)?.inverse();
        let coarse = DenseCholesky::factor(coarse)?;
        Ok(Self {
            rounded: RoundedLower::new(&lower),
            lower,
            per_sphere: k,
            coarse_per_sphere: kc,
            coarse,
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
    /// `max_iterations`: on the rounded matrix with refinement, or if that fails (or the
    /// processor has no rounded copy) in double precision (module docs). A column stops changing once it has converged.
    pub fn solve(
        &self,
        b: MatRef<'_, f64>,
        tolerance: f64,
        max_iterations: usize,
    ) -> Result<IterativeSolution, IterationFailure> {
        let exact = || {
            self.iterate(b.to_owned(), b, tolerance, max_iterations, &|p, q| {
                symmetric_lower_times_columns(&self.lower, p, q)
            })
        };
        let Some(rounded) = &self.rounded else {
            return exact();
        };
        self.refined(rounded, b, tolerance, max_iterations)
            .or_else(|failure| {
                tracing::debug!(
                    ?failure,
                    unknowns = b.nrows(),
                    "single-precision iterations failed; solving in double precision"
                );
                exact()
            })
    }

    /// Iterations on the rounded matrix, restarted from the true residual until it is
    /// within `tolerance`; fails if a restart does not halve it.
    fn refined(
        &self,
        rounded: &RoundedLower,
        b: MatRef<'_, f64>,
        tolerance: f64,
        max_iterations: usize,
    ) -> Result<IterativeSolution, IterationFailure> {
        let norms = column_norms(b);
        let mut x = Mat::<f64>::zeros(b.nrows(), b.ncols());
        let mut residual = b.to_owned();
        let mut iterations = 0;
        let mut worst_before = f64::INFINITY;
        loop {
            let correction = self.iterate(
                residual,
                b,
                tolerance,
                max_iterations - iterations,
                &|p, q| rounded.times_columns(p, q),
            )?;
            iterations += correction.iterations;
            x += &correction.x;
            let mut product = Mat::<f64>::zeros(b.nrows(), b.ncols());
            symmetric_lower_times_columns(&self.lower, x.as_ref(), product.as_mut());
            residual = b - &product;
            let worst = worst_relative(&residual, &norms);
            if worst <= tolerance {
                return Ok(IterativeSolution {
                    x,
                    residual,
                    iterations,
                });
            }
            if worst > 0.5 * worst_before {
                return Err(IterationFailure::NotConverged { residual: worst });
            }
            worst_before = worst;
        }
    }

    /// Conjugate gradients for `M D = R_0` with `product` for `M`, from `D = 0`, until
    /// every column's residual is within `tolerance` of the same column of `b`.
    fn iterate(
        &self,
        start: Mat<f64>,
        b: MatRef<'_, f64>,
        tolerance: f64,
        max_iterations: usize,
        product: &dyn Fn(MatRef<'_, f64>, MatMut<'_, f64>),
    ) -> Result<IterativeSolution, IterationFailure> {
        let (n, columns) = (b.nrows(), b.ncols());
        let norms = column_norms(b);
        let mut x = Mat::<f64>::zeros(n, columns);
        let mut r = start;
        let mut z = self.precondition(&r);
        let mut p = z.clone();
        let mut rz: Vec<f64> = (0..columns).map(|c| column_dot(&r, &z, c)).collect();
        let mut q = Mat::<f64>::zeros(n, columns);
        let mut iteration = 0;
        loop {
            let relative = relative_residuals(&r, &norms);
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
            product(p.as_ref(), q.as_mut());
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

fn column_norms(b: MatRef<'_, f64>) -> Vec<f64> {
    (0..b.ncols()).map(|c| b.col(c).norm_l2()).collect()
}

/// Each column's residual norm relative to `norms` (0 for a zero right-hand side).
fn relative_residuals(r: &Mat<f64>, norms: &[f64]) -> Vec<f64> {
    norms
        .iter()
        .enumerate()
        .map(|(c, &norm)| match norm {
            0.0 => 0.0,
            norm => r.col(c).norm_l2() / norm,
        })
        .collect()
}

fn worst_relative(r: &Mat<f64>, norms: &[f64]) -> f64 {
    relative_residuals(r, norms).into_iter().fold(0.0, f64::max)
}

/// How [`SpdSolver`] applies `M^-1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpdRoute {
    /// The Cholesky factor in double precision.
    Factored,
    /// The Cholesky factor in single precision, with iterative refinement
    /// ([`RefinedCholesky`]): the factorisation at twice the rate, for few right-hand sides.
    Refined,
    /// Conjugate gradients on the assembled matrix ([`BlockPreconditionedCg`]).
    Iterative {
        /// Unknowns per sphere.
        per_sphere: usize,
        /// Of them, the preconditioner's exact level.
        coarse_per_sphere: usize,
    },
}

/// A symmetric positive definite matrix ready to apply `M^-1` by one of the [`SpdRoute`]s.
/// The refined and iterative routes keep the double-precision matrix and fall back on its
/// factor should they ever fail, so every answer is a double-precision one.
pub enum SpdSolver {
    /// The Cholesky factor `M = L L^T`.
    Factored(DenseCholesky),
    /// The single-precision factor inside iterative refinement.
    Refined {
        /// The matrix and its rounded factor.
        refined: Box<RefinedCholesky>,
        /// The double-precision factor, made only if a refinement ever stalls.
        fallback: OnceLock<Result<DenseCholesky, usize>>,
    },
    /// The assembled matrix and its preconditioner.
    Iterative {
        /// The iterations.
        iterations: Box<BlockPreconditionedCg>,
        /// The factor, made only if an iterative solve ever fails.
        fallback: OnceLock<Result<DenseCholesky, usize>>,
    },
}

impl SpdSolver {
    /// Prepares `lower` for `route` (the refined route factors in double precision at once
    /// when the rounded matrix is not positive definite). Fails with the first
    /// non-positive pivot.
    pub fn new(lower: Mat<f64>, route: SpdRoute) -> Result<Self, usize> {
        Ok(match route {
            SpdRoute::Factored => SpdSolver::Factored(DenseCholesky::factor(lower)?),
            SpdRoute::Refined => match RefinedCholesky::factor(lower) {
                Ok(refined) => SpdSolver::Refined {
                    refined: Box::new(refined),
                    fallback: OnceLock::new(),
                },
                Err(lower) => SpdSolver::Factored(DenseCholesky::factor(lower)?),
            },
            SpdRoute::Iterative {
                per_sphere,
                coarse_per_sphere,
            } => SpdSolver::Iterative {
                iterations: Box::new(BlockPreconditionedCg::new(
                    lower,
                    per_sphere,
                    coarse_per_sphere,
                )?),
                fallback: OnceLock::new(),
            },
        })
    }

    /// The route `M^-1` is applied by (a refined solver whose rounded factorisation failed
    /// is [`SpdRoute::Factored`]).
    pub fn route(&self) -> SpdRoute {
        match self {
            SpdSolver::Factored(_) => SpdRoute::Factored,
            SpdSolver::Refined { .. } => SpdRoute::Refined,
            SpdSolver::Iterative { iterations, .. } => SpdRoute::Iterative {
                per_sphere: iterations.per_sphere,
                coarse_per_sphere: iterations.coarse_per_sphere,
            },
        }
    }

    /// `B^T M^-1 B`: with the factor as `Y^T Y`, `Y = L^-1 B`; refined or iteratively by the
    /// variational estimate `B^T X + X^T R` (module docs), symmetrised.
    pub fn friction(&self, b: MatRef<'_, f64>) -> Result<Mat<f64>, IterationFailure> {
        let solution = match self {
            SpdSolver::Factored(factor) => return Ok(factored_friction(factor, b)),
            SpdSolver::Refined { refined, fallback } => {
                match refined.solve(b, FRICTION_TOLERANCE) {
                    Ok(solution) => IterativeSolution {
                        x: solution.x,
                        residual: solution.residual,
                        iterations: solution.steps,
                    },
                    Err(stalled) => {
                        tracing::debug!(?stalled, "refined friction stalled: factoring");
                        let factor =
                            fallback.get_or_init(|| DenseCholesky::factor(refined.lower().clone()));
                        return match factor {
                            Ok(factor) => Ok(factored_friction(factor, b)),
                            Err(_) => Err(IterationFailure::NotPositiveDefinite {
                                iteration: stalled.steps,
                            }),
                        };
                    }
                }
            }
            SpdSolver::Iterative { iterations, .. } => {
                iterations.solve(b, FRICTION_TOLERANCE, MAX_ITERATIONS)?
            }
        };
        tracing::debug!(
            iterations = solution.iterations,
            unknowns = b.nrows(),
            route = ?self.route(),
            "friction by the variational estimate"
        );
        let estimate = b.transpose() * &solution.x + solution.x.transpose() * &solution.residual;
        Ok(Mat::from_fn(b.ncols(), b.ncols(), |i, j| {
            0.5 * (estimate[(i, j)] + estimate[(j, i)])
        }))
    }

    /// Overwrites `rhs` with `M^-1 rhs`: the factor's two triangular solves, refinement to
    /// double precision's floor, or conjugate gradients to relative residual 1e-10; should
    /// a refinement or the iterations ever fail, the kept matrix is factored once and used
    /// instead, and if that fails too `rhs` is left as it was with a warning (a friction
    /// computed on the same matrix converged, so neither is expected).
    pub fn solve_in_place(&self, mut rhs: MatMut<'_, f64>) {
        let (fallback, lower) = match self {
            SpdSolver::Factored(factor) => return factor.solve_in_place(rhs),
            SpdSolver::Refined { refined, fallback } => match refined.solve(rhs.as_ref(), 0.0) {
                Ok(solution) => return rhs.copy_from(&solution.x),
                Err(stalled) => {
                    tracing::debug!(?stalled, "refined solve stalled: factoring");
                    (fallback, refined.lower())
                }
            },
            SpdSolver::Iterative {
                iterations,
                fallback,
            } => match iterations.solve(rhs.as_ref(), SOLVE_TOLERANCE, MAX_ITERATIONS) {
                Ok(solution) => return rhs.copy_from(&solution.x),
                Err(failure) => {
                    tracing::debug!(?failure, "iterative solve failed: factoring");
                    (fallback, iterations.lower())
                }
            },
        };
        match fallback.get_or_init(|| DenseCholesky::factor(lower.clone())) {
            Ok(factor) => factor.solve_in_place(rhs),
            Err(pivot) => tracing::warn!(
                pivot,
                "solve: refinement or iterations and factorisation failed"
            ),
        }
    }
}

/// `B^T M^-1 B = Y^T Y`, `Y = L^-1 B`: symmetric positive semi-definite by construction.
fn factored_friction(factor: &DenseCholesky, b: MatRef<'_, f64>) -> Mat<f64> {
    let mut half = b.to_owned();
    factor.solve_lower_in_place(half.as_mut());
    half.transpose() * &half
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Rng;

    /// A symmetric positive definite matrix of `spheres` blocks of three unknowns, every
    /// diagonal block the same and without coupling between the first (coarse) unknown and
    /// the others (as in the engine's matrices, so that the preconditioner is symmetric),
    /// coupled by random off-diagonal blocks (diagonally dominant).
    fn coupled_blocks(spheres: usize, rng: &mut Rng) -> Mat<f64> {
        let n = 3 * spheres;
        let own = [[2.0, 0.0, 0.0], [0.0, 1.5, 0.2], [0.0, 0.2, 1.8]];
        let mut m = Mat::<f64>::zeros(n, n);
        for s in 0..spheres {
            for a in 0..3 {
                for b in 0..3 {
                    m[(3 * s + a, 3 * s + b)] = own[a][b];
                }
            }
        }
        for i in 0..n {
            for j in 0..i {
                if i / 3 != j / 3 {
                    let v = 0.1 * (rng.uniform() - 0.5) / spheres as f64;
                    m[(i, j)] = v;
                    m[(j, i)] = v;
                }
            }
        }
        m
    }

    /// A matrix beyond single precision's reach (a Gaussian kernel plus 2e-6 on the
    /// diagonal, condition number about 4e7: the rounded factorisation succeeds on this
    /// machine, the refinement stalls) gets, by the refined route, exactly the answers of the
    /// double-precision factor it falls back on.
    #[test]
    fn a_stalled_refinement_gives_the_double_precision_answers() {
        let n = 120;
        let a = Mat::<f64>::from_fn(n, n, |i, j| {
            let d = i.abs_diff(j) as f64 / n as f64;
            (-8.0 * d * d).exp() + if i == j { 2e-6 } else { 0.0 }
        });
        let b = Mat::<f64>::from_fn(n, 2, |i, c| ((i * (c + 3) % 11) as f64 - 5.0) * 0.3);
        let factored = SpdSolver::new(a.clone(), SpdRoute::Factored).expect("positive definite");
        let refined = SpdSolver::new(a, SpdRoute::Refined).expect("positive definite");
        let (exact, answer) = (
            factored.friction(b.as_ref()).expect("factored"),
            refined.friction(b.as_ref()).expect("falls back"),
        );
        assert_eq!(exact, answer);
        let (mut exact, mut answer) = (b.clone(), b);
        factored.solve_in_place(exact.as_mut());
        refined.solve_in_place(answer.as_mut());
        assert_eq!(exact, answer);
    }

    /// The iterations on the rounded triangle return an iterate whose residual against
    /// the double-precision matrix is the one they report and within the tolerance: the
    /// refinement, not the rounded matrix, decides when to stop.
    #[test]
    fn refined_iterations_meet_the_tolerance_of_the_double_precision_matrix() {
        let mut rng = Rng::new(5);
        let m = coupled_blocks(200, &mut rng);
        let n = m.nrows();
        let b = Mat::from_fn(n, 7, |_, _| rng.uniform() - 0.5);
        let cg = BlockPreconditionedCg::new(m.clone(), 3, 1).expect("positive definite");
        let Some(rounded) = &cg.rounded else {
            return; // No AVX2: no rounded copy (dense::rounded_lower's tests).
        };
        let solution = cg
            .refined(rounded, b.as_ref(), 1e-12, MAX_ITERATIONS)
            .expect("converges");
        let residual = &b - &m * &solution.x;
        for c in 0..b.ncols() {
            let norm = b.col(c).norm_l2();
            assert!(residual.col(c).norm_l2() <= 1e-12 * norm, "column {c}");
            let reported = (residual.col(c) - solution.residual.col(c)).norm_l2();
            assert!(
                reported <= 1e-15 * norm,
                "column {c}: reported residual {reported}"
            );
        }
    }

    /// Two unknowns coupled by `1 - 2^-30`, which rounds to 1 in single precision: the
    /// rounded matrix is singular along `(1, -1)`, its iterations break down, and the solve
    /// repeats them in double precision and still answers to the tolerance.
    #[test]
    fn a_matrix_that_rounding_makes_singular_is_solved_in_double_precision() {
        let coupling = 1.0 - 2f64.powi(-30);
        let m = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else { coupling });
        let cg = BlockPreconditionedCg::new(m.clone(), 1, 1).expect("positive definite");
        let b = Mat::from_fn(2, 1, |i, _| if i == 0 { 1.0 } else { -1.0 });
        if let Some(rounded) = &cg.rounded {
            assert!(matches!(
                cg.refined(rounded, b.as_ref(), 1e-10, MAX_ITERATIONS),
                Err(IterationFailure::NotPositiveDefinite { iteration: 1 })
            ));
        }
        let solution = cg
            .solve(b.as_ref(), 1e-10, MAX_ITERATIONS)
            .expect("converges");
        let residual = &b - &m * &solution.x;
        assert!(residual.norm_l2() <= 1e-10 * b.norm_l2());
        let exact = 1.0 / (1.0 - coupling);
        assert!((solution.x[(0, 0)] - exact).abs() <= 1e-6 * exact);
    }
}
