//! A block upper-triangular right preconditioner for the coupled system of
//! [`super::coupled`].
//!
//! The system `A = [[M, -S], [S^T, D]]` (`S = Sigma`, `D = Sigma^T Delta Sigma`) factors as
//! `A = [[I, 0], [S^T M^-1, I]] [[M, -S], [0, D + S^T M^-1 S]]` (block LU), so with the
//! upper factor `P` as right preconditioner `A P^-1` is unit lower triangular and GMRES ends
//! in two steps (Murphy, Golub & Wathen 2000 for the idea; Saad section 9.3.2). Neither
//! factor is available without `M^-1`, so both are approximated locally:
//!
//! - `M ~ M_self`, the isolated-sphere block `diag(1, 3/4)` (the periodic self block
//!   differs from it by the `O(a/L)` image terms, Hasimoto 1959);
//! - the Schur complement, SD's body resistance `Sigma^T (M^-1 + Delta) Sigma`, by its
//!   body-diagonal blocks with `M^-1 ~ M_self^-1`: per body the dense `6 x 6`
//!   `sum_i P_i^T M_self^-1 P_i` plus the lubrication blocks of that body's own spheres
//!   (`P_i` the sphere's block of `Sigma`).
//!
//! Applying `P^-1` to `(r_1, r_2)`: `z_2 = R_tilde^-1 r_2`, then
//! `z_1 = M_self^-1 (r_1 + Sigma z_2)`.

use super::coupled::CoupledProblem;
use crate::mobility::self_mobility_ft;
use crate::tensor::FT_DOF;
use nalgebra::{Matrix6, Vector6};

/// The inverse block upper-triangular approximation `P^-1` of the coupled system.
pub(crate) struct BlockTriangular {
    /// `M_self^-1`.
    self_resistance: Matrix6<f64>,
    /// `R_tilde_b^-1` of every body.
    body_inverses: Vec<Matrix6<f64>>,
}

/// Why the preconditioner could not be built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SingularBody(pub usize);

impl BlockTriangular {
    /// Builds and inverts the per-body blocks of `problem`.
    pub fn new(problem: &CoupledProblem) -> Result<Self, SingularBody> {
        // The isolated-sphere mobility is diagonal: its inverse is entry-wise.
        let self_resistance =
            Matrix6::from_diagonal(&self_mobility_ft().diagonal().map(|m| 1.0 / m));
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
                    let block = pair.block.fixed_view::<6, 6>(FT_DOF * sa, FT_DOF * sb);
                    blocks[body_of[a]] +=
                        rigid.sphere_block(a).transpose() * block * rigid.sphere_block(b);
                }
            }
        }
        let body_inverses = blocks
            .into_iter()
            .enumerate()
            .map(|(body, block)| block.try_inverse().ok_or(SingularBody(body)))
            .collect::<Result<_, _>>()?;
        Ok(Self {
            self_resistance,
            body_inverses,
        })
    }

    /// `out = P^-1 r` for `r = [r_1 (6 per sphere), r_2 (6 per body)]`.
    pub fn apply(&self, problem: &CoupledProblem, r: &[f64], out: &mut [f64]) {
        let spheres = problem.rigid.nrows();
        let (r1, r2) = r.split_at(spheres);
        let (z1, z2) = out.split_at_mut(spheres);
        for ((z, r), inverse) in z2
            .chunks_exact_mut(6)
            .zip(r2.chunks_exact(6))
            .zip(&self.body_inverses)
        {
            z.copy_from_slice((inverse * Vector6::from_column_slice(r)).as_slice());
        }
        let u = problem.rigid.apply(z2);
        for ((z, r), u) in z1
            .chunks_exact_mut(FT_DOF)
            .zip(r1.chunks_exact(FT_DOF))
            .zip(u.chunks_exact(FT_DOF))
        {
            let sum = Vector6::from_column_slice(r) + Vector6::from_column_slice(u);
            z.copy_from_slice((self.self_resistance * sum).as_slice());
        }
    }
}
