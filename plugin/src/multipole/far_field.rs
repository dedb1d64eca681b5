//! The far field of the multipole rung: the Galerkin matrix of all spheres (lower
//! triangle), factored once ([`crate::dense::DenseCholesky`], as the other rungs' far field)
//! or, for large systems, solved by preconditioned conjugate gradients
//! ([`crate::conjugate_gradients`]), and the
//! sphere-level F/T friction it implies, `Z = C^T M^-1 C`, applied without forming it:
//! `C` maps a sphere's `(U, Omega)` to the projections `<psi, U + Omega x n>` and, by the
//! same numbers, a density to its force and torque ([`super::basis::rigid_coupling`]).

use super::basis::{rigid_coupling, size};
use super::propagator::{self_block, PairBlocks};
use crate::conjugate_gradients::{IterationFailure, SpdRoute, SpdSolver};
use crate::tensor::FT_DOF;
use faer::{Mat, MatMut, MatRef};
use nalgebra::Vector3;
use rayon::prelude::*;

/// The multipole Galerkin matrix of one configuration, factored or kept for iterations.
pub struct MultipoleFarField {
    order: usize,
    spheres: usize,
    /// `M^-1` by the Cholesky factor below [`ITERATIVE_FROM`] unknowns, by preconditioned
    /// conjugate gradients from it.
    solver: SpdSolver,
}

/// From this many unknowns (`K N`) the Galerkin system is solved iteratively: measured on
/// touching clusters, the factorisation wins at 2 304 unknowns (`mp-l3`, N = 32: 0.13 s
/// against 0.16 s) and the iterations at 2 880 (`mp-l2`, N = 64: 0.20 s against 0.24 s),
/// by 2.9x at 9 216 (docs/performance.md).
pub const ITERATIVE_FROM: usize = 2560;

/// From this many unknowns (and below [`ITERATIVE_FROM`]) the Galerkin matrix is factored in
/// single precision and its solves refined ([`crate::dense::RefinedCholesky`]): measured on
/// touching clusters (docs/performance.md), 1.1-1.2x faster than the double-precision
/// factor at 1 440 unknowns (`mp-l2`, N = 32) and 2 304 (`mp-l3`, N = 32), as the grand
/// mobility's ([`crate::stokesian::GRAND_REFINED_FROM`]).
pub const REFINED_FROM: usize = 1000;

/// How a Galerkin matrix of `unknowns` unknowns at `order` is solved.
fn route(unknowns: usize, order: usize) -> SpdRoute {
    if unknowns >= ITERATIVE_FROM {
        SpdRoute::Iterative {
            per_sphere: size(order),
            coarse_per_sphere: coarse_per_sphere(order),
        }
    } else if unknowns >= REFINED_FROM {
        SpdRoute::Refined
    } else {
        SpdRoute::Factored
    }
}

/// Unknowns per sphere of the iterations' exact (coarse) level: its degrees `1 ..= D`
/// come first in a sphere's vector ([`super::basis::index`]), `3 D (D + 2)` of them
/// (degree 1 holds the force and torque: the long-range part of the coupling). On 64
/// touching spheres degree 1 takes 26 (`mp-l3`) and 23 (`mp-l2`) iterations to residual
/// 1e-6, against 56 and 53 with the one-sphere blocks alone. `D = 1` below order 5, `D = 2`
/// from it (`mp-l4`), where the larger factorisation (`24 N` unknowns) costs less than the
/// iterations it saves: 24 instead of 37 at N = 128, 4.7-5.1 s against 5.6-6.0 s; at order
/// 4 the two are even (20 against 33 iterations, 2.7-3.1 s both; docs/performance.md).
fn coarse_per_sphere(order: usize) -> usize {
    size(if order >= 5 { 2 } else { 1 })
}

/// Bytes of the dense Galerkin matrix of `spheres` spheres at `order`.
pub fn galerkin_bytes(spheres: usize, order: usize) -> usize {
    (spheres * size(order)).pow(2) * std::mem::size_of::<f64>()
}

impl MultipoleFarField {
    /// Assembles the Galerkin matrix and factors it (or, from [`ITERATIVE_FROM`] unknowns,
    /// the preconditioner's coarse part: degree 1, degrees 1-2 from order 5). Fails with the first non-positive pivot
    /// (the exact single-layer operator is positive definite; a failure means overlapping
    /// spheres or round-off).
    pub fn new(positions: &[Vector3<f64>], order: usize) -> Result<Self, usize> {
        let lower = assemble_lower(positions, order);
        let route = route(lower.nrows(), order);
        Ok(Self {
            order,
            spheres: positions.len(),
            solver: SpdSolver::new(lower, route)?,
        })
    }

    /// How the system is solved.
    pub fn route(&self) -> SpdRoute {
        self.solver.route()
    }

    /// `rhs^T Z rhs` (`Z = C^T M^-1 C`, `rhs` columns of sphere-level `[U, Omega]`):
    /// [`SpdSolver::friction`] of `C rhs`.
    pub fn friction(&self, rhs: MatRef<'_, f64>) -> Result<Mat<f64>, IterationFailure> {
        self.solver.friction(self.lifted(rhs).as_ref())
    }

    /// The multipole order `L`.
    pub fn order(&self) -> usize {
        self.order
    }

    /// `C rhs`: each column's sphere motions projected on the basis (`k N` rows).
    pub(super) fn lifted(&self, rhs: MatRef<'_, f64>) -> Mat<f64> {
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

    /// Overwrites `rhs` (columns of sphere-level `[U, Omega]`, `6 N` rows) with
    /// `Z rhs = C^T M^-1 C rhs`: the forces and torques the spheres exert on the fluid.
    pub fn solve_in_place(&self, mut rhs: MatMut<'_, f64>) {
        let k = size(self.order);
        let coupling = rigid_coupling();
        let mut big = self.lifted(rhs.as_ref());
        self.solver.solve_in_place(big.as_mut());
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

/// The Galerkin matrix of all spheres, sphere-major, its lower triangle filled. The `K`
/// columns of sphere `j` (its self block and the blocks `M[i][j]`, `i > j`) are disjoint
/// memory, so each sphere's columns are built by one task, straight into the matrix.
pub fn assemble_lower(positions: &[Vector3<f64>], order: usize) -> Mat<f64> {
    let k = size(order);
    let n = positions.len();
    let mut lower = Mat::<f64>::zeros(n * k, n * k);
    let own = self_block(order);
    lower
        .as_mut()
        .par_col_chunks_mut(k)
        .enumerate()
        .for_each_init(
            || (PairBlocks::new(order), vec![0.0; k * k]),
            |(blocks, block), (j, mut columns)| {
                for i in j..n {
                    if i == j {
                        block.copy_from_slice(own);
                    } else {
                        blocks.block(&(positions[j] - positions[i]), block);
                    }
                    for b in 0..k {
                        let column = columns
                            .as_mut()
                            .col_mut(b)
                            .try_as_col_major_mut()
                            .expect("faer columns are contiguous")
                            .as_slice_mut();
                        // Row-major block: entry (a, b) at a k + b; the self block's lower half.
                        let first = if i == j { b } else { 0 };
                        for a in first..k {
                            column[i * k + a] = block[a * k + b];
                        }
                    }
                }
            },
        );
    lower
}
