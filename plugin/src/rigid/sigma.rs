//! The rigid-body map `Sigma` (thesis 4.3; Swan et al. 2011 for its use in SD).
//!
//! A sphere `i` of body `b`, at arm `r_i = x_i - c_b` from the body centre, moves with
//! `U_i = V_b + W_b x r_i = V_b - [r_i]x W_b`, `Omega_i = W_b`, and has no strain rate of its
//! own (`E_i = 0`, rigid). So `Sigma` is block sparse, with the per-sphere block
//! `[[I, -[r_i]x], [0, I]]` on the U/Omega rows and zero on the E rows. Its transpose gives
//! `F_b = sum_i F_i` and `T_b = sum_i (T_i + r_i x F_i)`.

use faer::Mat;
use nalgebra::{Matrix3, Vector3};

/// `Sigma` for one configuration and truncation (`dof` = 6 or 11 unknowns per sphere).
#[derive(Debug, Clone)]
pub struct RigidMap {
    dof: usize,
    n_bodies: usize,
    body_of: Vec<usize>,
    arms: Vec<Vector3<f64>>,
}

impl RigidMap {
    /// The map for spheres at `positions` belonging to `body_of[i]` of `centres.len()`
    /// bodies, with `dof` unknowns per sphere (the first six are U and Omega).
    pub fn new(
        positions: &[Vector3<f64>],
        body_of: &[usize],
        centres: &[Vector3<f64>],
        dof: usize,
    ) -> Self {
        debug_assert!(dof >= 6);
        let arms = positions
            .iter()
            .zip(body_of)
            .map(|(p, &b)| p - centres[b])
            .collect();
        Self {
            dof,
            n_bodies: centres.len(),
            body_of: body_of.to_vec(),
            arms,
        }
    }

    /// Rows of `Sigma`: `dof` times the number of spheres.
    pub fn nrows(&self) -> usize {
        self.dof * self.arms.len()
    }

    /// Columns of `Sigma`: six per body.
    pub fn ncols(&self) -> usize {
        6 * self.n_bodies
    }

    /// Body of each sphere.
    pub fn body_of(&self) -> &[usize] {
        &self.body_of
    }

    /// Arm `x_i - c_b` of each sphere from its body centre.
    pub fn arms(&self) -> &[Vector3<f64>] {
        &self.arms
    }

    /// Sphere velocities `Sigma * xi` for body velocities `xi` (`[V_b, W_b]` per body).
    pub fn apply(&self, xi: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.nrows()];
        for (i, (&b, r)) in self.body_of.iter().zip(&self.arms).enumerate() {
            let v = Vector3::from_column_slice(&xi[6 * b..6 * b + 3]);
            let w = Vector3::from_column_slice(&xi[6 * b + 3..6 * b + 6]);
            let u = v + w.cross(r);
            let row = &mut out[self.dof * i..];
            row[..3].copy_from_slice(u.as_slice());
            row[3..6].copy_from_slice(w.as_slice());
        }
        out
    }

    /// Body forces and torques `Sigma^T * f` for sphere forces `f` (`[F_i, T_i, ...]`).
    pub fn apply_transpose(&self, f: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.ncols()];
        for (i, (&b, r)) in self.body_of.iter().zip(&self.arms).enumerate() {
            let force = Vector3::from_column_slice(&f[self.dof * i..self.dof * i + 3]);
            let torque = Vector3::from_column_slice(&f[self.dof * i + 3..self.dof * i + 6]);
            let body_torque = torque + r.cross(&force);
            for k in 0..3 {
                out[6 * b + k] += force[k];
                out[6 * b + 3 + k] += body_torque[k];
            }
        }
        out
    }

    /// The 6x6 block of `Sigma` for sphere `i`: rows U_i, Omega_i; columns V_b, W_b.
    pub fn sphere_block(&self, i: usize) -> nalgebra::Matrix6<f64> {
        let mut block = nalgebra::Matrix6::identity();
        block
            .fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-cross_matrix(&self.arms[i])));
        block
    }

    /// `P_a^T B P_b` for the 6x6 block `B` coupling spheres `a` and `b` (rows of `a`,
    /// columns of `b`) and their [`Self::sphere_block`]s `P = [[I, -[r]x], [0, I]]`: with
    /// `B = [[A, B'], [C, D]]` and `X = B' - A [r_b]x`, it is
    /// `[[A, X], [[r_a]x A + C, [r_a]x X + D - C [r_b]x]]`, four 3x3 products with cross
    /// matrices instead of two 6x6 products.
    pub fn project_pair_block<S>(
        &self,
        a: usize,
        b: usize,
        block: &nalgebra::Matrix<f64, nalgebra::U6, nalgebra::U6, S>,
    ) -> nalgebra::Matrix6<f64>
    where
        S: nalgebra::storage::Storage<f64, nalgebra::U6, nalgebra::U6>,
    {
        let (ra, rb) = (cross_matrix(&self.arms[a]), cross_matrix(&self.arms[b]));
        let quarter = |row: usize, column: usize| -> Matrix3<f64> {
            block.fixed_view::<3, 3>(row, column).into_owned()
        };
        let (a_, b_, c_, d_) = (quarter(0, 0), quarter(0, 3), quarter(3, 0), quarter(3, 3));
        let x = b_ - a_ * rb;
        let mut projected = nalgebra::Matrix6::zeros();
        projected.fixed_view_mut::<3, 3>(0, 0).copy_from(&a_);
        projected.fixed_view_mut::<3, 3>(0, 3).copy_from(&x);
        projected
            .fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(ra * a_ + c_));
        projected
            .fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(ra * x + d_ - c_ * rb));
        projected
    }

    /// `Sigma` as a dense matrix (the right-hand side of the far-field solve).
    pub fn dense(&self) -> Mat<f64> {
        let mut m = Mat::zeros(self.nrows(), self.ncols());
        for i in 0..self.arms.len() {
            let block = self.sphere_block(i);
            let b = self.body_of[i];
            for r in 0..6 {
                for c in 0..6 {
                    m[(self.dof * i + r, 6 * b + c)] = block[(r, c)];
                }
            }
        }
        m
    }
}

/// `[r]x`, the matrix with `[r]x v = r x v`.
pub fn cross_matrix(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_projected_pair_block_is_the_product_with_the_sphere_blocks() {
        let rigid = map();
        let block = nalgebra::Matrix6::from_fn(|i, j| ((3 * i + 7 * j) % 11) as f64 - 4.5);
        for (a, b) in [(0, 1), (1, 0), (1, 1), (0, 2), (2, 1)] {
            let direct = rigid.sphere_block(a).transpose() * block * rigid.sphere_block(b);
            let projected = rigid.project_pair_block(a, b, &block);
            assert!(
                (projected - direct).abs().max() <= 1e-13 * direct.abs().max(),
                "{a} {b}"
            );
        }
    }

    fn map() -> RigidMap {
        let pos = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(9.0, 1.0, 0.0),
        ];
        let centres = [Vector3::new(1.0, 0.0, 0.0), Vector3::new(9.0, 1.0, 0.0)];
        RigidMap::new(&pos, &[0, 0, 1], &centres, 11)
    }

    #[test]
    fn rotation_moves_spheres_about_the_centre() {
        let m = map();
        let u = m.apply(&[0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        // W = z: sphere 0 at arm (-1,0,0) moves with z x (-1,0,0) = (0,-1,0).
        assert_eq!(&u[0..6], &[0.0, -1.0, 0.0, 0.0, 0.0, 1.0]);
        assert_eq!(&u[11..14], &[0.0, 1.0, 0.0]);
        assert!(
            u[6..11].iter().all(|&e| e == 0.0),
            "rigid spheres have no strain rate"
        );
    }

    #[test]
    fn transpose_is_the_adjoint_and_dense_agrees() {
        let m = map();
        let xi: Vec<f64> = (0..12).map(|k| (k as f64 * 0.7).sin()).collect();
        let f: Vec<f64> = (0..33).map(|k| (k as f64 * 1.3).cos()).collect();
        let lhs: f64 = m.apply(&xi).iter().zip(&f).map(|(a, b)| a * b).sum();
        let rhs: f64 = m
            .apply_transpose(&f)
            .iter()
            .zip(&xi)
            .map(|(a, b)| a * b)
            .sum();
        assert!((lhs - rhs).abs() < 1e-13, "<Sigma xi, f> = <xi, Sigma^T f>");
        let d = m.dense();
        let u = m.apply(&xi);
        for r in 0..m.nrows() {
            let row: f64 = (0..12).map(|c| d[(r, c)] * xi[c]).sum();
            assert!((row - u[r]).abs() < 1e-14);
        }
    }
}
