//! The far field of the multipole rung: the Galerkin matrix of all spheres (lower
//! triangle), factored once ([`crate::dense::DenseCholesky`], as the other rungs' far field), and the
//! sphere-level F/T friction it implies, `Z = C^T M^-1 C`, applied without forming it:
//! `C` maps a sphere's `(U, Omega)` to the projections `<psi, U + Omega x n>` and, by the
//! same numbers, a density to its force and torque ([`super::basis::rigid_coupling`]).

use super::basis::{rigid_coupling, size};
use super::propagator::{self_block, PairBlocks};
use crate::dense::DenseCholesky;
use crate::tensor::FT_DOF;
use faer::{Mat, MatMut, MatRef};
use nalgebra::Vector3;
use rayon::prelude::*;

/// The factored multipole Galerkin matrix of one configuration.
pub struct MultipoleFarField {
    order: usize,
    spheres: usize,
    factor: DenseCholesky,
}

/// Bytes of the dense Galerkin matrix of `spheres` spheres at `order`.
pub fn galerkin_bytes(spheres: usize, order: usize) -> usize {
    (spheres * size(order)).pow(2) * std::mem::size_of::<f64>()
}

impl MultipoleFarField {
    /// Assembles and factors the Galerkin matrix. Fails with the first non-positive pivot
    /// (the exact single-layer operator is positive definite; a failure means overlapping
    /// spheres or round-off).
    pub fn new(positions: &[Vector3<f64>], order: usize) -> Result<Self, usize> {
        let k = size(order);
        let n = positions.len();
        let mut lower = Mat::<f64>::zeros(n * k, n * k);
        let own = self_block(order);
        for s in 0..n {
            for a in 0..k {
                for b in 0..=a {
                    lower[(s * k + a, s * k + b)] = own[a * k + b];
                }
            }
        }
        // Rows of spheres in chunks: blocks computed in parallel, then written.
        let chunk = 8.max(rayon::current_num_threads());
        for start in (1..n).step_by(chunk) {
            let rows: Vec<(usize, Vec<f64>)> = (start..(start + chunk).min(n))
                .into_par_iter()
                .map_init(
                    || PairBlocks::new(order),
                    |blocks, i| {
                        let mut row = vec![0.0; i * k * k];
                        for j in 0..i {
                            let d = positions[j] - positions[i];
                            blocks.block(&d, &mut row[j * k * k..(j + 1) * k * k]);
                        }
                        (i, row)
                    },
                )
                .collect();
            for (i, row) in rows {
                for j in 0..i {
                    let block = &row[j * k * k..(j + 1) * k * k];
                    // Column by column: faer's storage is column-major.
                    for b in 0..k {
                        let column = &mut lower.col_as_slice_mut(j * k + b)[i * k..(i + 1) * k];
                        for (a, entry) in column.iter_mut().enumerate() {
                            *entry = block[a * k + b];
                        }
                    }
                }
            }
        }
        Ok(Self {
            order,
            spheres: n,
            factor: DenseCholesky::factor(lower)?,
        })
    }

    /// The multipole order `L`.
    pub fn order(&self) -> usize {
        self.order
    }

    /// `C rhs`: each column's sphere motions projected on the basis (`k N` rows).
    fn lifted(&self, rhs: MatRef<'_, f64>) -> Mat<f64> {
        let k = size(self.order);
        let coupling = rigid_coupling();
        let mut big = Mat::<f64>::zeros(self.spheres * k, rhs.ncols());
        for c in 0..rhs.ncols() {
            for s in 0..self.spheres {
                for &(basis, slot, value) in &coupling {
                    big[(s * k + basis, c)] += value * rhs[(s * FT_DOF + slot, c)];
                }
            }
        }
        big
    }

    /// `Y = L^-1 C rhs` (`M = L L^T` the Galerkin matrix), so that `rhs^T Z rhs = Y^T Y`
    /// with one triangular solve ([`DenseCholesky::solve_lower_in_place`]).
    pub fn half_solve(&self, rhs: MatRef<'_, f64>) -> Mat<f64> {
        let mut big = self.lifted(rhs);
        self.factor.solve_lower_in_place(big.as_mut());
        big
    }

    /// Overwrites `rhs` (columns of sphere-level `[U, Omega]`, `6 N` rows) with
    /// `Z rhs = C^T M^-1 C rhs`: the forces and torques the spheres exert on the fluid.
    pub fn solve_in_place(&self, mut rhs: MatMut<'_, f64>) {
        let k = size(self.order);
        let coupling = rigid_coupling();
        let mut big = self.lifted(rhs.as_ref());
        self.factor.solve_in_place(big.as_mut());
        for c in 0..rhs.ncols() {
            for s in 0..self.spheres {
                for slot in 0..FT_DOF {
                    rhs[(s * FT_DOF + slot, c)] = 0.0;
                }
                for &(basis, slot, value) in &coupling {
                    rhs[(s * FT_DOF + slot, c)] += value * big[(s * k + basis, c)];
                }
            }
        }
    }
}
