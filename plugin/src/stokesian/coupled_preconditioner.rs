//! A right preconditioner for the coupled system of [`super::coupled`],
//! `A = [[M, -(I + M Delta) S], [S^T, 0]]` (`S = Sigma`).
//!
//! `P^-1` is the exact inverse of `A` with `M` replaced by a local `M_tilde` and the
//! Schur complement `S^T (M_tilde^-1 + Delta) S` by a local `R_tilde`: block elimination
//! of `A z = r` gives `z_2 = R^-1 (r_2 - S^T M^-1 r_1)` and
//! `z_1 = M^-1 r_1 + (M^-1 + Delta) S z_2` (with `R = S^T (M^-1 + Delta) S`, SD's body
//! resistance), so with both approximations exact `A P^-1 = I`, and with `M_tilde = M`
//! alone the first block row of `A P^-1` is already exact (Saad section 9.3.2 for right
//! preconditioning; Murphy, Golub & Wathen 2000 for Schur-complement preconditioners of
//! saddle-point systems). The approximations are:
//!
//! - `M_tilde`, the periodic self block of one sphere: the isolated-sphere
//!   `diag(1, 3/4)` lowered by the `O(a/L)` hindrance of its own images (Hasimoto 1959;
//!   `1 - 2.837/L` in a cube);
//! - `R_tilde`, the body-diagonal blocks of `S^T (M_tilde^-1 + Delta) S`: per body the dense
//!   `6 x 6` `sum_i P_i^T M_tilde^-1 P_i` plus the lubrication blocks between that body's
//!   own spheres (`P_i` the sphere's block of `Sigma`), inverted once.
//!
//! For single-sphere bodies without lubrication `P^-1 = [[0, I], [-I, M_tilde]]` and
//! `A P^-1 = [[I, M - M_tilde], [0, I]]`, whose minimal polynomial is `(z - 1)^2`: GMRES
//! ends in two iterations whatever the spectrum of `M`.

use super::coupled::CoupledProblem;
use crate::tensor::FT_DOF;
use nalgebra::{Matrix6, Vector6};

/// The approximate inverse `P^-1` of the coupled system.
pub(crate) struct BlockTriangular {
    /// `M_self^-1`.
    self_resistance: Matrix6<f64>,
    /// `R_tilde_b^-1` of every body.
    body_inverses: Vec<Matrix6<f64>>,
}

/// Why the preconditioner could not be built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SingularBody(pub usize);

/// The inverse of every body's `6 x 6` block, or the first body whose block is singular.
pub(crate) fn inverted(blocks: Vec<Matrix6<f64>>) -> Result<Vec<Matrix6<f64>>, SingularBody> {
    blocks
        .into_iter()
        .enumerate()
        .map(|(body, block)| block.try_inverse().ok_or(SingularBody(body)))
        .collect()
}

impl BlockTriangular {
    /// Builds and inverts the per-body blocks of `problem` with `self_mobility` the
    /// periodic self block (diagonal in an orthorhombic cell by its reflection symmetries,
    /// so inverted entry-wise; rounding off the diagonal is dropped).
    pub fn new(
        problem: &CoupledProblem,
        self_mobility: &Matrix6<f64>,
    ) -> Result<Self, SingularBody> {
        let self_resistance = Matrix6::from_diagonal(&self_mobility.diagonal().map(|m| 1.0 / m));
        let rigid = &problem.rigid;
        let body_of = rigid.body_of();
        let mut blocks = vec![Matrix6::zeros(); rigid.ncols() / 6];
        for (sphere, &body) in body_of.iter().enumerate() {
            let p = rigid.sphere_block(sphere);
            blocks[body] += p.transpose() * self_resistance * p;
        }
        for pair in problem.near_field.pairs() {
            let spheres = [pair.i, pair.j];
            for (sa, &a) in spheres.iter().enumerate() {
                for (sb, &b) in spheres.iter().enumerate() {
                    if body_of[a] != body_of[b] {
                        continue;
                    }
                    let block = pair.ft.fixed_view::<6, 6>(FT_DOF * sa, FT_DOF * sb);
                    blocks[body_of[a]] += rigid.project_pair_block(a, b, &block);
                }
            }
        }
        Ok(Self {
            self_resistance,
            body_inverses: inverted(blocks)?,
        })
    }

    /// `M_tilde^-1` of one sphere.
    pub fn self_resistance(&self) -> &Matrix6<f64> {
        &self.self_resistance
    }

    /// `M_tilde^-1 v` (6 per sphere).
    pub fn resist(&self, v: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; v.len()];
        self.resist_into(v, &mut out);
        out
    }

    fn resist_into(&self, v: &[f64], out: &mut [f64]) {
        for (o, v) in out.chunks_exact_mut(FT_DOF).zip(v.chunks_exact(FT_DOF)) {
            o.copy_from_slice((self.self_resistance * Vector6::from_column_slice(v)).as_slice());
        }
    }

    /// `out = P^-1 r` for `r = [r_1 (6 per sphere), r_2 (6 per body)]`.
    pub fn apply(&self, problem: &CoupledProblem, r: &[f64], out: &mut [f64]) {
        let spheres = problem.rigid.nrows();
        let (r1, r2) = r.split_at(spheres);
        let (z1, z2) = out.split_at_mut(spheres);
        // z_1 <- M_tilde^-1 r_1 (kept), then z_2 = R_tilde^-1 (r_2 - S^T M_tilde^-1 r_1).
        self.resist_into(r1, z1);
        let projected = problem.rigid.apply_transpose(z1);
        for (((z, r), p), inverse) in z2
            .chunks_exact_mut(6)
            .zip(r2.chunks_exact(6))
            .zip(projected.chunks_exact(6))
            .zip(&self.body_inverses)
        {
            let rhs = Vector6::from_column_slice(r) - Vector6::from_column_slice(p);
            z.copy_from_slice((inverse * rhs).as_slice());
        }
        // z_1 += (M_tilde^-1 + Delta) S z_2.
        let u = problem.rigid.apply(z2);
        let lubrication = problem.near_field.apply(&u);
        let mut far = vec![0.0; spheres];
        self.resist_into(&u, &mut far);
        for ((z, a), b) in z1.iter_mut().zip(&far).zip(&lubrication) {
            *z += a + b;
        }
    }
}
