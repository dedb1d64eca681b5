//! Rotation of real spherical harmonics: for a proper rotation `Q`,
//! `Y_lm(Q^T n) = sum_m' D^l[m'][m] Y_lm'(n)`, so `D^l[m'][m] = int Y_lm'(Q u) Y_lm(u) du`,
//! evaluated exactly by a product rule of degree `2l` (the integrand is a polynomial of
//! degree `2l` on the sphere). The vector harmonics of [`super::basis`] rotate with the same
//! matrices: `Q psi_lm(Q^T n) = sum_m' D^l[m'][m] psi_lm'(n)` for each kind.

use super::basis::real_harmonics;
use crate::quadrature::gauss_legendre;
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

/// A product rule on the unit sphere, Gauss-Legendre in `z` times the trapezoid rule in
/// the azimuth, exact for polynomials of degree `degree`.
pub struct SphereRule {
    /// Nodes (unit vectors).
    pub points: Vec<[f64; 3]>,
    /// Weights (summing to `4 pi`).
    pub weights: Vec<f64>,
}

impl SphereRule {
    /// The rule exact to `degree`: `degree/2 + 1` Gauss nodes, `degree + 1` azimuths.
    pub fn new(degree: usize) -> Self {
        let (z, wz) = gauss_legendre(degree / 2 + 1);
        let n_phi = degree + 1;
        let mut points = Vec::with_capacity(z.len() * n_phi);
        let mut weights = Vec::with_capacity(z.len() * n_phi);
        for (&zk, &wk) in z.iter().zip(&wz) {
            let s = (1.0 - zk * zk).sqrt();
            for j in 0..n_phi {
                let phi = 2.0 * PI * j as f64 / n_phi as f64;
                points.push([s * phi.cos(), s * phi.sin(), zk]);
                weights.push(wk * 2.0 * PI / n_phi as f64);
            }
        }
        Self { points, weights }
    }
}

/// The matrices `D^l`, `l = 1 ..= order`, of one rotation, stored row-major one after the
/// other.
pub struct HarmonicRotation {
    order: usize,
    entries: Vec<f64>,
}

impl HarmonicRotation {
    /// `D^l` of the rotation `q`, from the rule's nodes `u` and `Y(u)` given in `table`.
    pub fn new(q: &Matrix3<f64>, table: &HarmonicTable) -> Self {
        let order = table.order;
        let count = (order + 1) * (order + 1);
        let mut entries = vec![0.0; block_offset(order + 1)];
        let mut rotated = vec![0.0; count];
        for (k, u) in table.rule.points.iter().enumerate() {
            let v = q * Vector3::from(*u);
            real_harmonics(order, [v.x, v.y, v.z], &mut rotated);
            let w = table.rule.weights[k];
            let at_u = &table.values[k * count..(k + 1) * count];
            for l in 1..=order {
                let width = 2 * l + 1;
                let base = l * l;
                let block = &mut entries[block_offset(l)..block_offset(l) + width * width];
                for (row, chunk) in block.chunks_exact_mut(width).enumerate() {
                    let left = w * rotated[base + row];
                    for (col, entry) in chunk.iter_mut().enumerate() {
                        *entry += left * at_u[base + col];
                    }
                }
            }
        }
        Self { order, entries }
    }

    /// `D^l` as a row-major `(2l + 1)^2` slice, rows `m'`, columns `m` (both from `-l`).
    pub fn block(&self, l: usize) -> &[f64] {
        debug_assert!((1..=self.order).contains(&l));
        let width = 2 * l + 1;
        &self.entries[block_offset(l)..block_offset(l) + width * width]
    }
}

/// Start of `D^l` in the flat storage: `sum_{k<l} (2k + 1)^2` over `k >= 1`.
fn block_offset(l: usize) -> usize {
    (1..l).map(|k| (2 * k + 1) * (2 * k + 1)).sum()
}

/// A rule exact to degree `2 order` and the harmonics at its nodes, made once per order.
pub struct HarmonicTable {
    order: usize,
    rule: SphereRule,
    values: Vec<f64>,
}

impl HarmonicTable {
    /// The table for degrees up to `order`.
    pub fn new(order: usize) -> Self {
        let rule = SphereRule::new(2 * order);
        let count = (order + 1) * (order + 1);
        let mut values = vec![0.0; rule.points.len() * count];
        for (k, u) in rule.points.iter().enumerate() {
            real_harmonics(order, *u, &mut values[k * count..(k + 1) * count]);
        }
        Self {
            order,
            rule,
            values,
        }
    }
}

/// A proper rotation taking `z` to the unit vector `d`.
pub fn rotation_to(d: &Vector3<f64>) -> Matrix3<f64> {
    let helper = if d.x.abs() < 0.6 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = helper.cross(d).normalize();
    let e2 = d.cross(&e1);
    Matrix3::from_columns(&[e1, e2, *d])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::multipole::basis::harmonic_index;
    use nalgebra::Rotation3;

    fn rotation(axis: [f64; 3], angle: f64) -> Matrix3<f64> {
        *Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::from(axis)), angle)
            .matrix()
    }

    #[test]
    fn rotated_harmonics_are_the_rotation_matrix_times_the_harmonics() {
        // Y_lm(Q^T n) = sum_m' D[m'][m] Y_lm'(n) at a point not on the rule.
        let order = 5;
        let table = HarmonicTable::new(order);
        let q = rotation([0.3, -0.5, 0.8], 1.1);
        let d = HarmonicRotation::new(&q, &table);
        let n = Vector3::new(0.2, 0.7, -0.3).normalize();
        let count = (order + 1) * (order + 1);
        let (mut at_n, mut at_rotated) = (vec![0.0; count], vec![0.0; count]);
        real_harmonics(order, [n.x, n.y, n.z], &mut at_n);
        let back = q.transpose() * n;
        real_harmonics(order, [back.x, back.y, back.z], &mut at_rotated);
        for l in 1..=order {
            let width = 2 * l + 1;
            let block = d.block(l);
            for m in 0..width {
                let sum: f64 = (0..width)
                    .map(|mp| block[mp * width + m] * at_n[harmonic_index(l, mp as i32 - l as i32)])
                    .sum();
                let expected = at_rotated[harmonic_index(l, m as i32 - l as i32)];
                assert!((sum - expected).abs() < 1e-13, "l {l} m {m}");
            }
        }
    }

    #[test]
    fn rotation_matrices_are_orthogonal_and_compose() {
        let table = HarmonicTable::new(4);
        let (q1, q2) = (
            rotation([1.0, 2.0, 0.5], 0.7),
            rotation([-0.4, 0.1, 1.0], 2.3),
        );
        let (d1, d2) = (
            HarmonicRotation::new(&q1, &table),
            HarmonicRotation::new(&q2, &table),
        );
        let d12 = HarmonicRotation::new(&(q1 * q2), &table);
        for l in 1..=4 {
            let w = 2 * l + 1;
            let a = nalgebra::DMatrix::from_row_slice(w, w, d1.block(l));
            let b = nalgebra::DMatrix::from_row_slice(w, w, d2.block(l));
            let ab = nalgebra::DMatrix::from_row_slice(w, w, d12.block(l));
            let identity = nalgebra::DMatrix::<f64>::identity(w, w);
            assert!((&a * a.transpose() - identity).abs().max() < 1e-13);
            assert!((&a * &b - ab).abs().max() < 1e-13);
        }
    }

    #[test]
    fn rotation_to_maps_z_to_the_direction() {
        for d in [
            Vector3::x(),
            -Vector3::z(),
            Vector3::new(0.3, -0.4, 0.5).normalize(),
        ] {
            let q = rotation_to(&d);
            assert!((q * Vector3::z() - d).norm() < 1e-15);
            assert!((q.determinant() - 1.0).abs() < 1e-14);
            assert!((q * q.transpose() - Matrix3::identity()).abs().max() < 1e-15);
        }
    }
}
