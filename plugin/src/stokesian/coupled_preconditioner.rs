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
//! - `M_tilde`, block-diagonal by body: each body's own far field, the free-space F/T
//!   grand mobility among its spheres (pair blocks from their arms, so a body is whole
//!   whatever the cell) with the periodic self block of one sphere on its diagonal (the
//!   isolated-sphere `diag(1, 3/4)` lowered by the `O(a/L)` hindrance of its own images,
//!   Hasimoto 1959; `1 - 2.837/L` in a cube), factored once. What it leaves out is the
//!   coupling between bodies and the periodic correction of a body's own pairs, both weak
//!   in a dilute cell, so GMRES is left with the bodies' mutual interactions only (as the
//!   block-diagonal preconditioner of the rigid multiblob method, Usabiaga et al. 2016).
//!   Bodies of one sphere, and bodies of more than [`BODY_BLOCK_MAX_SPHERES`] (whose dense
//!   block would cost more than it saves), keep the self block alone per sphere;
//! - `R_tilde`, the body-diagonal blocks of `S^T (M_tilde^-1 + Delta) S`: per body the dense
//!   `6 x 6` `S_b^T M_tilde_b^-1 S_b` plus the lubrication blocks between that body's
//!   own spheres, inverted once.
//!
//! For single-sphere bodies without lubrication `P^-1 = [[0, I], [-I, M_tilde]]` and
//! `A P^-1 = [[I, M - M_tilde], [0, I]]`, whose minimal polynomial is `(z - 1)^2`: GMRES
//! ends in two iterations whatever the spectrum of `M`; for one body alone in a large cell
//! `M_tilde` is nearly all of `M`, and GMRES ends in about as few.

use super::coupled::CoupledProblem;
use crate::mobility::pair_mobility_ft;
use crate::rigid::RigidMap;
use crate::tensor::FT_DOF;
use nalgebra::{Cholesky, DMatrix, DVector, Dyn, Matrix6, Vector6};
use rayon::prelude::*;

/// Bodies of more spheres than this keep the per-sphere self block in `M_tilde` (module
/// doc): a dense block has `(6 n)^2` entries and its factorisation `O(n^3)` flops, against
/// the GMRES iterations it saves.
pub(crate) const BODY_BLOCK_MAX_SPHERES: usize = 128;

/// One body's part of `M_tilde`.
enum BodyFar {
    /// Each sphere by the periodic self block.
    Spheres(Vec<usize>),
    /// The body's own far field (module doc), factored; its spheres in order.
    Dense {
        spheres: Vec<usize>,
        cholesky: Cholesky<f64, Dyn>,
    },
}

/// The approximate inverse `P^-1` of the coupled system.
pub(crate) struct BlockTriangular {
    /// `M_self^-1` of one sphere.
    self_resistance: Matrix6<f64>,
    /// `M_tilde` body by body.
    far: Vec<BodyFar>,
    /// `S_b^T M_tilde_b^-1 S_b` of every body.
    far_body: Vec<Matrix6<f64>>,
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
    /// Builds, factors and inverts the per-body blocks of `problem` with `self_mobility`
    /// the periodic self block of one sphere (diagonal in an orthorhombic cell by its
    /// reflection symmetries; rounding off the diagonal is dropped). A body whose block of
    /// `R_tilde` is singular is [`SingularBody`].
    pub fn new(
        problem: &CoupledProblem,
        self_mobility: &Matrix6<f64>,
    ) -> Result<Self, SingularBody> {
        let self_mobility = Matrix6::from_diagonal(&self_mobility.diagonal());
        let self_resistance = Matrix6::from_diagonal(&self_mobility.diagonal().map(|m| 1.0 / m));
        let rigid = &problem.rigid;
        let mut members = vec![Vec::new(); rigid.ncols() / 6];
        for (sphere, &body) in rigid.body_of().iter().enumerate() {
            members[body].push(sphere);
        }
        let far: Vec<BodyFar> = members
            .into_par_iter()
            .map(|spheres| BodyFar::new(rigid, spheres, &self_mobility))
            .collect();
        let far_body: Vec<Matrix6<f64>> = far
            .par_iter()
            .map(|f| f.projected(rigid, &self_resistance))
            .collect();
        let lubrication = problem.near_field.body_resistances(rigid);
        let blocks = far_body
            .iter()
            .zip(lubrication)
            .map(|(f, l)| f + l)
            .collect();
        Ok(Self {
            self_resistance,
            far,
            far_body,
            body_inverses: inverted(blocks)?,
        })
    }

    /// `S_b^T M_tilde_b^-1 S_b` of every body: the body friction of `M_tilde`.
    pub fn far_body_resistances(&self) -> &[Matrix6<f64>] {
        &self.far_body
    }

    /// `M_tilde^-1 v` (6 per sphere).
    pub fn resist(&self, v: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; v.len()];
        self.resist_into(v, &mut out);
        out
    }

    fn resist_into(&self, v: &[f64], out: &mut [f64]) {
        let solved: Vec<Vec<f64>> = self
            .far
            .par_iter()
            .map(|f| f.resist(v, &self.self_resistance))
            .collect();
        for (f, values) in self.far.iter().zip(&solved) {
            for (&sphere, value) in f.spheres().iter().zip(values.chunks_exact(FT_DOF)) {
                out[FT_DOF * sphere..FT_DOF * (sphere + 1)].copy_from_slice(value);
            }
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
        let lubrication = problem.near_field.apply(z2);
        let mut far = vec![0.0; spheres];
        self.resist_into(&u, &mut far);
        for ((z, a), b) in z1.iter_mut().zip(&far).zip(&lubrication) {
            *z += a + b;
        }
    }
}

impl BodyFar {
    /// A body's part of `M_tilde` (module doc) from its spheres' arms; the self blocks
    /// alone where its own far field is not positive definite (spheres of one body that
    /// overlap), since a preconditioner must not refuse a problem the solve can answer.
    fn new(rigid: &RigidMap, spheres: Vec<usize>, self_mobility: &Matrix6<f64>) -> Self {
        let n = spheres.len();
        if n == 1 || n > BODY_BLOCK_MAX_SPHERES {
            return Self::Spheres(spheres);
        }
        let arms = rigid.arms();
        let mut m = DMatrix::zeros(FT_DOF * n, FT_DOF * n);
        for (a, &i) in spheres.iter().enumerate() {
            m.fixed_view_mut::<6, 6>(FT_DOF * a, FT_DOF * a)
                .copy_from(self_mobility);
            for (b, &j) in spheres.iter().enumerate().take(a) {
                let block = pair_mobility_ft(&(arms[i] - arms[j]));
                m.fixed_view_mut::<6, 6>(FT_DOF * a, FT_DOF * b)
                    .copy_from(&block);
                m.fixed_view_mut::<6, 6>(FT_DOF * b, FT_DOF * a)
                    .copy_from(&block.transpose());
            }
        }
        match m.cholesky() {
            Some(cholesky) => Self::Dense { spheres, cholesky },
            None => Self::Spheres(spheres),
        }
    }

    fn spheres(&self) -> &[usize] {
        match self {
            Self::Spheres(spheres) | Self::Dense { spheres, .. } => spheres,
        }
    }

    /// `M_tilde_b^-1 v` on the body's spheres, in their order.
    fn resist(&self, v: &[f64], self_resistance: &Matrix6<f64>) -> Vec<f64> {
        let gathered = DVector::from_iterator(
            FT_DOF * self.spheres().len(),
            self.spheres()
                .iter()
                .flat_map(|&s| v[FT_DOF * s..FT_DOF * (s + 1)].iter().copied()),
        );
        match self {
            Self::Spheres(_) => gathered
                .as_slice()
                .chunks_exact(FT_DOF)
                .flat_map(|c| (self_resistance * Vector6::from_column_slice(c)).data.0[0])
                .collect(),
            Self::Dense { cholesky, .. } => cholesky.solve(&gathered).data.into(),
        }
    }

    /// `S_b^T M_tilde_b^-1 S_b`.
    fn projected(&self, rigid: &RigidMap, self_resistance: &Matrix6<f64>) -> Matrix6<f64> {
        match self {
            Self::Spheres(spheres) => spheres
                .iter()
                .map(|&s| {
                    let p = rigid.sphere_block(s);
                    p.transpose() * self_resistance * p
                })
                .sum(),
            Self::Dense { spheres, cholesky } => {
                let mut s_b = DMatrix::zeros(FT_DOF * spheres.len(), 6);
                for (a, &i) in spheres.iter().enumerate() {
                    s_b.fixed_view_mut::<6, 6>(FT_DOF * a, 0)
                        .copy_from(&rigid.sphere_block(i));
                }
                let x = cholesky.solve(&s_b);
                let product = s_b.transpose() * x;
                Matrix6::from_fn(|r, c| 0.5 * (product[(r, c)] + product[(c, r)]))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn map(positions: &[Vector3<f64>]) -> RigidMap {
        let n = positions.len() as f64;
        let centre = positions.iter().sum::<Vector3<f64>>() / n;
        RigidMap::new(positions, &vec![0; positions.len()], &[centre], FT_DOF)
    }

    fn self_block() -> Matrix6<f64> {
        Matrix6::from_diagonal(&Vector6::new(0.9, 0.9, 0.9, 0.7, 0.7, 0.7))
    }

    #[test]
    fn a_bodys_block_inverts_its_own_far_field() {
        // A bent triplet of touching spheres: `resist` is `M_b^-1` of the body's own far
        // field (pair blocks from the arms, the given self block on the diagonal), and the
        // projected block is `S_b^T M_b^-1 S_b`, symmetric.
        let positions = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(2.0, 2.0, 0.3),
        ];
        let rigid = map(&positions);
        let far = BodyFar::new(&rigid, vec![0, 1, 2], &self_block());
        assert!(matches!(far, BodyFar::Dense { .. }));
        let mut m = DMatrix::zeros(18, 18);
        for a in 0..3 {
            for b in 0..3 {
                let block = if a == b {
                    self_block()
                } else {
                    pair_mobility_ft(&(positions[a] - positions[b]))
                };
                m.fixed_view_mut::<6, 6>(6 * a, 6 * b).copy_from(&block);
            }
        }
        let v: Vec<f64> = (0..18).map(|k| ((k * 5 % 7) as f64 - 3.0) * 0.25).collect();
        let solved = DVector::from_vec(far.resist(&v, &self_block().map(|x| 1.0 / x)));
        let back = &m * solved;
        let error = back
            .iter()
            .zip(&v)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(error < 1e-12, "{error:e}");
        let mut s = DMatrix::zeros(18, 6);
        for a in 0..3 {
            s.fixed_view_mut::<6, 6>(6 * a, 0)
                .copy_from(&rigid.sphere_block(a));
        }
        let expected = s.transpose() * m.cholesky().unwrap().solve(&s);
        let projected = far.projected(&rigid, &Matrix6::identity());
        let error = (DMatrix::from_column_slice(6, 6, projected.as_slice()) - expected).amax();
        assert!(error < 1e-12, "{error:e}");
    }

    #[test]
    fn an_indefinite_body_block_falls_back_to_the_self_blocks() {
        // Two spheres 0.2 a apart (deeply overlapping, which a validated configuration
        // never holds) make the far-field formula's block indefinite (its `3/(4 r)`
        // coupling exceeds the self mobility): the preconditioner keeps each sphere's self
        // block instead of refusing the solve.
        let positions = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(0.2, 0.0, 0.0)];
        let rigid = map(&positions);
        let far = BodyFar::new(&rigid, vec![0, 1], &self_block());
        assert!(matches!(far, BodyFar::Spheres(_)));
    }
}
