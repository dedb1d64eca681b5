//! Restarted GMRES with right preconditioning for a general (nonsymmetric) operator
//! `A x = b` given only by its products (Saad & Schultz 1986; Saad, *Iterative Methods for
//! Sparse Linear Systems*, 2nd ed., alg. 6.9 for GMRES(m) and section 9.3.2 for right
//! preconditioning).
//!
//! Each cycle builds an orthonormal Krylov basis `V` of `A P^-1` from the current residual
//! (Arnoldi, modified Gram-Schmidt), reduces the Hessenberg matrix by Givens rotations so
//! that the least-squares residual `|beta e_1 - H y|` is known at every step, and updates
//! `x += Z y` with the preconditioned vectors `z_k = P^-1 v_k` kept (flexible GMRES, Saad
//! 1993, SIAM J. Sci. Comput. 14:461; Saad's book alg. 9.6): one application of `P^-1`
//! fewer per cycle than forming `P^-1 (V y)`, and exact for a preconditioner that is not
//! exactly linear (one applied in single precision). With right preconditioning that
//! residual is the residual of the unpreconditioned system, so the tolerance means
//! `|b - A x| / |b|`. The rotated estimate `|g_(k+1)|` is that residual's norm to rounding:
//! every `A z_k` is computed and orthogonalised explicitly, so `A Z = V H` holds to
//! rounding (for a preconditioner that is not exactly linear too) and
//! `b - A x = V (beta e_1 - H y)`, of norm `|g_(k+1)|` for orthonormal `V`. The solve stops
//! on it, without one more product, from a tolerance of [`ESTIMATE_TRUSTED_FROM`]; below
//! that, near double precision's floor, where the two can part (the residual gap of finite
//! precision, Greenbaum, Rozloznik & Strakos 1997, BIT 37:706), and at every restart the
//! true residual is recomputed (one product) and the solve only stops on it.

use super::solve::{SolveError, SolveInfo};

/// Smallest tolerance at which a cycle's rotated residual estimate ends the solve without
/// the true residual recomputed: three decades above double precision's `2.2e-16` times
/// the 10-50 steps of a cycle (about 1e-14). Measured (2026-12-25, every solve of
/// `bench_periodic_steps --child 2000` at 1e-8 and of `bench_reused_factorisation` at
/// 1e-10): the estimate and the recomputed residual equal in all four printed digits.
pub const ESTIMATE_TRUSTED_FROM: f64 = 1e-11;

/// Limits of a GMRES solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmresOptions {
    /// Relative residual `|b - A x| / |b|` to reach.
    pub tolerance: f64,
    /// Krylov vectors kept before a restart (the `m` of GMRES(m)).
    pub restart: usize,
    /// Largest number of Arnoldi steps (products with `A`) over all cycles.
    pub max_iterations: usize,
}

impl Default for GmresOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-6,
            restart: 50,
            max_iterations: 1000,
        }
    }
}

/// Solves `A x = b` with `apply(v, out)` computing `out = A v` and `precondition(v, out)`
/// computing `out = P^-1 v` (the identity for none); `x` holds the initial guess on entry
/// and the solution on return. A guess whose residual is larger than `|b|` (worse than
/// starting from zero, as a guess from another scene can be) is dropped for zero, at no
/// extra product. Non-convergence within `max_iterations` is
/// [`SolveError::NotConverged`] carrying the true residual reached.
pub fn gmres(
    mut apply: impl FnMut(&[f64], &mut [f64]),
    mut precondition: impl FnMut(&[f64], &mut [f64]),
    b: &[f64],
    x: &mut [f64],
    options: &GmresOptions,
) -> Result<SolveInfo, SolveError> {
    let n = b.len();
    if x.len() != n {
        return Err(SolveError::Length {
            expected: n,
            got: x.len(),
        });
    }
    let b_norm = norm(b);
    if b_norm == 0.0 {
        x.iter_mut().for_each(|v| *v = 0.0);
        return Ok(SolveInfo {
            iterations: 0,
            residual: 0.0,
        });
    }
    let restart = options.restart.max(1);
    let mut work = vec![0.0; n];
    let mut r = vec![0.0; n];
    let mut iterations = 0;
    loop {
        // True residual r = b - A x.
        apply(x, &mut work);
        for ((ri, bi), ai) in r.iter_mut().zip(b).zip(&work) {
            *ri = bi - ai;
        }
        let mut beta = norm(&r);
        if iterations == 0 && (beta > b_norm || beta.is_nan()) {
            x.iter_mut().for_each(|v| *v = 0.0);
            r.copy_from_slice(b);
            beta = b_norm;
        }
        let residual = beta / b_norm;
        if residual <= options.tolerance {
            return Ok(SolveInfo {
                iterations,
                residual,
            });
        }
        if iterations >= options.max_iterations || !residual.is_finite() {
            return Err(SolveError::NotConverged {
                iterations,
                residual,
                tolerance: options.tolerance,
            });
        }
        let cycle = Cycle {
            steps: restart.min(options.max_iterations - iterations),
            b_norm,
            tolerance: options.tolerance,
        };
        let (taken, estimate) = cycle.run(&mut apply, &mut precondition, &r, beta, x);
        iterations += taken;
        if estimate <= options.tolerance && options.tolerance >= ESTIMATE_TRUSTED_FROM {
            return Ok(SolveInfo {
                iterations,
                residual: estimate,
            });
        }
    }
}

/// One GMRES(m) cycle from a residual: its length and when it may stop early.
struct Cycle {
    /// Arnoldi steps at most (the restart length, or fewer left under the cap).
    steps: usize,
    /// `|b|`, which makes residuals relative.
    b_norm: f64,
    /// Relative residual to reach.
    tolerance: f64,
}

impl Cycle {
    /// Builds the Krylov basis of `A P^-1` from the residual `r` (`beta = |r|`), with the
    /// Hessenberg matrix reduced by Givens rotations as it grows, until `steps` steps, the
    /// rotated residual estimate reaching the tolerance or a breakdown; then adds the
    /// least-squares correction `Z y` to `x`. Returns the steps taken (products with `A`
    /// in the basis) and the last relative residual estimate `|g_(k+1)| / |b|`.
    fn run(
        &self,
        apply: &mut impl FnMut(&[f64], &mut [f64]),
        precondition: &mut impl FnMut(&[f64], &mut [f64]),
        r: &[f64],
        beta: f64,
        x: &mut [f64],
    ) -> (usize, f64) {
        let n = r.len();
        let mut basis: Vec<Vec<f64>> = Vec::with_capacity(self.steps + 1);
        basis.push(r.iter().map(|v| v / beta).collect());
        // Column k of the Hessenberg matrix, rotated: hessenberg[k][0..=k] (upper triangle).
        let mut hessenberg: Vec<Vec<f64>> = Vec::with_capacity(self.steps);
        let mut rotations: Vec<(f64, f64)> = Vec::with_capacity(self.steps);
        // Rotated right-hand side beta e_1.
        let mut g = vec![beta];
        // z_k = P^-1 v_k.
        let mut preconditioned: Vec<Vec<f64>> = Vec::with_capacity(self.steps);
        let mut taken = 0;
        let mut estimate = f64::INFINITY;
        for k in 0..self.steps {
            let mut z = vec![0.0; n];
            precondition(&basis[k], &mut z);
            let mut w = vec![0.0; n];
            apply(&z, &mut w);
            preconditioned.push(z);
            taken += 1;
            let (h, next_norm) = arnoldi_column(&mut w, &basis);
            hessenberg.push(rotate_column(h, &mut rotations, &mut g));
            estimate = g[k + 1].abs() / self.b_norm;
            if estimate <= self.tolerance || next_norm == 0.0 {
                break;
            }
            w.iter_mut().for_each(|v| *v /= next_norm);
            basis.push(w);
        }
        // x += Z y, H y = g.
        let y = back_substitute(&hessenberg, &g);
        for (z, yi) in preconditioned.iter().zip(&y) {
            for (xi, zi) in x.iter_mut().zip(z) {
                *xi += yi * zi;
            }
        }
        (taken, estimate)
    }
}

/// One Arnoldi step by modified Gram-Schmidt: removes from `w = A P^-1 v_k` its component
/// along each vector of the orthonormal `basis` in turn. Returns the Hessenberg column
/// `h_{i,k} = (w, v_i)` (`i = 0..=k`) followed by `h_{k+1,k} = |w|` after the removal,
/// and that norm.
fn arnoldi_column(w: &mut [f64], basis: &[Vec<f64>]) -> (Vec<f64>, f64) {
    let mut h = Vec::with_capacity(basis.len() + 1);
    for v in basis {
        let coefficient = dot(w, v);
        for (wi, vi) in w.iter_mut().zip(v) {
            *wi -= coefficient * vi;
        }
        h.push(coefficient);
    }
    let next_norm = norm(w);
    h.push(next_norm);
    (h, next_norm)
}

/// Reduces the new Hessenberg column `h` (length `k + 2`): applies the `k` earlier
/// `rotations`, then the new rotation that zeroes `h[k + 1]`, which it records and applies
/// to the rotated right-hand side `g` (growing it to `k + 2` entries). Returns the column's
/// upper-triangular part `h[0..=k]`.
fn rotate_column(mut h: Vec<f64>, rotations: &mut Vec<(f64, f64)>, g: &mut Vec<f64>) -> Vec<f64> {
    let k = rotations.len();
    for (i, &(c, s)) in rotations.iter().enumerate() {
        let (a, b) = (h[i], h[i + 1]);
        h[i] = c * a + s * b;
        h[i + 1] = -s * a + c * b;
    }
    let (c, s) = givens(h[k], h[k + 1]);
    h[k] = c * h[k] + s * h[k + 1];
    h.pop();
    rotations.push((c, s));
    g.push(-s * g[k]);
    g[k] *= c;
    h
}

/// Solves the upper-triangular `H y = g` by back substitution, `H` stored by columns as
/// [`rotate_column`] returns them (`g` may be one entry longer: the residual estimate).
fn back_substitute(hessenberg: &[Vec<f64>], g: &[f64]) -> Vec<f64> {
    let m = hessenberg.len();
    let mut y = vec![0.0; m];
    for i in (0..m).rev() {
        let tail: f64 = (i + 1..m).map(|j| hessenberg[j][i] * y[j]).sum();
        y[i] = (g[i] - tail) / hessenberg[i][i];
    }
    y
}

/// The rotation `(c, s)` with `c a + s b = sqrt(a^2 + b^2)` and `-s a + c b = 0`.
fn givens(a: f64, b: f64) -> (f64, f64) {
    if b == 0.0 {
        (1.0, 0.0)
    } else {
        let r = a.hypot(b);
        (a / r, b / r)
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(p, q)| p * q).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fixed nonsymmetric, non-normal 5x5 matrix (diagonally dominant, so invertible).
    const A: [[f64; 5]; 5] = [
        [4.0, 1.0, 0.0, -2.0, 0.5],
        [-1.0, 3.0, 2.0, 0.0, 0.0],
        [0.0, -3.0, 5.0, 1.0, 0.0],
        [2.0, 0.0, 0.0, 4.0, -1.0],
        [0.0, 1.5, 0.0, -1.0, 3.0],
    ];

    fn apply_a(v: &[f64], out: &mut [f64]) {
        for (o, row) in out.iter_mut().zip(&A) {
            *o = row.iter().zip(v).map(|(a, x)| a * x).sum();
        }
    }

    fn identity(v: &[f64], out: &mut [f64]) {
        out.copy_from_slice(v);
    }

    #[test]
    fn solves_a_small_nonsymmetric_system_exactly_in_n_steps() {
        let solution = [1.0, -2.0, 0.5, 3.0, -1.0];
        let mut b = [0.0; 5];
        apply_a(&solution, &mut b);
        let mut x = [0.0; 5];
        let options = GmresOptions {
            tolerance: 1e-12,
            restart: 5,
            max_iterations: 5,
        };
        let info = gmres(apply_a, identity, &b, &mut x, &options).unwrap();
        // In exact arithmetic GMRES terminates within n = 5 steps; rounding leaves
        // O(cond * eps) ~ 1e-15.
        assert!(info.iterations <= 5);
        assert!(info.residual <= 1e-12, "{info:?}");
        for (xi, si) in x.iter().zip(solution) {
            assert!((xi - si).abs() < 1e-11, "{x:?}");
        }
    }

    /// A solution and its right-hand side `b = A x`.
    fn solved_problem() -> ([f64; 5], [f64; 5]) {
        let solution = [0.3, 0.7, -1.1, 2.0, 0.2];
        let mut b = [0.0; 5];
        apply_a(&solution, &mut b);
        (solution, b)
    }

    /// The Jacobi (diagonal) preconditioner of `A`.
    fn jacobi(v: &[f64], out: &mut [f64]) {
        for (k, (o, vk)) in out.iter_mut().zip(v).enumerate() {
            *o = vk / A[k][k];
        }
    }

    #[test]
    fn a_guess_worse_than_zero_is_dropped_for_zero_at_no_cost() {
        // A guess whose residual exceeds |b| (here 100 times the solution, residual about
        // 99 |b|) gives the solve from zero bit for bit: the same iterations, the same
        // products (one for the starting residual, then one per step), the same x.
        let (solution, b) = solved_problem();
        let options = GmresOptions {
            tolerance: 1e-10,
            restart: 5,
            max_iterations: 50,
        };
        let solve_from = |guess: [f64; 5]| {
            let products = std::cell::Cell::new(0);
            let counted = |v: &[f64], out: &mut [f64]| {
                products.set(products.get() + 1);
                apply_a(v, out);
            };
            let mut x = guess;
            let info = gmres(counted, jacobi, &b, &mut x, &options).unwrap();
            (x, info.iterations, products.get())
        };
        let from_zero = solve_from([0.0; 5]);
        let from_far = solve_from(solution.map(|v| 100.0 * v));
        assert_eq!(from_far, from_zero);
        // A guess better than zero is kept: the exact solution needs no step.
        assert_eq!(solve_from(solution).1, 0);
    }

    #[test]
    fn restarts_and_right_preconditioning_reach_the_same_solution() {
        let (solution, b) = solved_problem();
        let options = GmresOptions {
            tolerance: 1e-10,
            restart: 2,
            max_iterations: 200,
        };
        let mut x = [0.0; 5];
        let info = gmres(apply_a, jacobi, &b, &mut x, &options).unwrap();
        assert!(info.residual <= 1e-10);
        // The reported residual is the true one to rounding: recompute it.
        let mut ax = [0.0; 5];
        apply_a(&x, &mut ax);
        let r: f64 = ax.iter().zip(&b).map(|(p, q)| (p - q).powi(2)).sum();
        assert!((r.sqrt() / norm(&b) - info.residual).abs() < 1e-14);
        for (xi, si) in x.iter().zip(solution) {
            assert!((xi - si).abs() < 1e-9, "{x:?}");
        }
    }

    #[test]
    fn the_estimate_ends_a_solve_without_another_product_from_its_trusted_tolerance() {
        // A nonsymmetric tridiagonal system of 60 unknowns, solved in one cycle (restart
        // 60) from zero in fewer steps than unknowns: one product for the starting
        // residual, one per step, and one more to recompute the residual only below
        // ESTIMATE_TRUSTED_FROM. The true residual meets the tolerance either way; the
        // estimate reported in place of it is that residual to within 1e-3 of itself.
        const N: usize = 60;
        let tridiagonal = |v: &[f64], out: &mut [f64]| {
            for k in 0..N {
                let below = if k > 0 { v[k - 1] } else { 0.0 };
                let above = if k + 1 < N { v[k + 1] } else { 0.0 };
                out[k] = 3.0 * v[k] - below - 0.5 * above;
            }
        };
        let b: Vec<f64> = (0..N).map(|k| (k as f64 * 0.37).sin()).collect();
        for (tolerance, extra) in [(1e-9, 0), (1e-14, 1)] {
            let estimated = extra == 0;
            let products = std::cell::Cell::new(0);
            let counted = |v: &[f64], out: &mut [f64]| {
                products.set(products.get() + 1);
                tridiagonal(v, out)
            };
            let options = GmresOptions {
                tolerance,
                restart: N,
                max_iterations: N,
            };
            let mut x = vec![0.0; N];
            let info = gmres(counted, identity, &b, &mut x, &options).unwrap();
            assert!(info.iterations < N, "{info:?}");
            assert_eq!(products.get(), 1 + info.iterations + extra, "{info:?}");
            let mut ax = vec![0.0; N];
            tridiagonal(&x, &mut ax);
            let r: f64 = ax.iter().zip(&b).map(|(p, q)| (p - q).powi(2)).sum();
            let true_residual = r.sqrt() / norm(&b);
            assert!(true_residual <= tolerance, "{true_residual:e} {info:?}");
            assert!(
                !estimated || (true_residual - info.residual).abs() <= 1e-3 * true_residual,
                "{true_residual:e} {info:?}"
            );
        }
    }

    #[test]
    fn a_preconditioner_rounded_to_single_precision_costs_no_accuracy() {
        // The Jacobi preconditioner applied in single precision is not linear (rounding);
        // flexible GMRES keeps the vectors it returned, so the solution still reaches 1e-13
        // in one cycle (no restart) and within one iteration of the exact Jacobi's count.
        let (solution, b) = solved_problem();
        let rounded = |v: &[f64], out: &mut [f64]| {
            jacobi(v, out);
            out.iter_mut().for_each(|o| *o = f64::from(*o as f32));
        };
        let options = GmresOptions {
            tolerance: 1e-13,
            restart: 5,
            max_iterations: 5,
        };
        let mut exact = [0.0; 5];
        let reference = gmres(apply_a, jacobi, &b, &mut exact, &options).unwrap();
        let mut x = [0.0; 5];
        let info = gmres(apply_a, rounded, &b, &mut x, &options).unwrap();
        assert!(info.residual <= 1e-13, "{info:?}");
        assert!(
            info.iterations <= reference.iterations + 1,
            "{info:?} {reference:?}"
        );
        for (xi, si) in x.iter().zip(solution) {
            assert!((xi - si).abs() < 1e-12, "{x:?}");
        }
    }

    #[test]
    fn an_iteration_cap_is_an_error_carrying_the_residual() {
        let b = [1.0, 2.0, 3.0, 4.0, 5.0];
        let mut x = [0.0; 5];
        let options = GmresOptions {
            tolerance: 1e-12,
            restart: 5,
            max_iterations: 2,
        };
        match gmres(apply_a, identity, &b, &mut x, &options) {
            Err(SolveError::NotConverged {
                iterations,
                residual,
                ..
            }) => {
                assert_eq!(iterations, 2);
                // Two steps reduce the residual but cannot solve a 5-dimensional system
                // with a generic right-hand side.
                assert!(residual > 1e-12 && residual < 1.0, "{residual}");
            }
            other => panic!("expected NotConverged, got {other:?}"),
        }
    }
}
