//! The dense periodic F/T grand mobility by Ewald summation: each block is the real-space
//! sum over images within `r_c` plus the wave-space sum over `0 < |k| < k_c`
//! ([`super::kernels`]), the self blocks lose the wave part's self-interaction.
//!
//! The wave sum of a pair uses `cos k.(x_i - x_j) = c_i c_j + s_i s_j` and
//! `sin k.(x_i - x_j) = s_i c_j - c_i s_j` with the phases `(c, s)` of every sphere
//! computed once, so a pair costs a few flops per wave vector; wave vectors are taken in
//! half space (`k` and `-k` contribute equally).

use faer::Mat;
use nalgebra::{Matrix3, SMatrix, Vector3};
use rayon::prelude::*;

use super::cell::PeriodicCell;
use super::kernels::{add_real_ft, cross_left, wave_self_ft, wave_weights};
use super::parameters::EwaldParameters;
use crate::mobility::{self_mobility_ft, BlockFt};

/// What an Ewald sum did: its parameters, estimated error and size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EwaldInfo {
    /// The parameters (with the estimated error).
    pub parameters: EwaldParameters,
    /// Lattice vectors scanned for real-space images.
    pub lattice_vectors: usize,
    /// Wave vectors summed (half space).
    pub wave_vectors: usize,
}

/// One precomputed wave vector: `k`, the weights of [`wave_weights`] and `k^ k^`.
#[derive(Debug, Clone, Copy)]
struct WaveTerm {
    k: Vector3<f64>,
    weights: [f64; 3],
    projector: Matrix3<f64>,
}

/// The Ewald sum of the periodic F/T mobility in one cell with fixed parameters.
#[derive(Debug, Clone)]
pub struct EwaldSum {
    pub(super) cell: PeriodicCell,
    pub(super) parameters: EwaldParameters,
    pub(super) lattice: Vec<Vector3<f64>>,
    waves: Vec<WaveTerm>,
}

impl EwaldSum {
    /// Precomputes lattice and wave vectors for `cell` and `parameters`
    /// (from [`super::choose_parameters`]).
    pub fn new(cell: PeriodicCell, parameters: EwaldParameters) -> Self {
        let half_diagonal = 0.5 * cell.sides().norm();
        let lattice = cell.lattice_vectors(parameters.real_cutoff + half_diagonal);
        let volume = cell.volume();
        let waves = cell
            .half_reciprocal_vectors(parameters.wave_cutoff)
            .into_iter()
            .map(|k| {
                let k2 = k.norm_squared();
                WaveTerm {
                    k,
                    // Factor 2: the half space stands for k and -k.
                    weights: wave_weights(k2, parameters.xi, volume).map(|w| 2.0 * w),
                    projector: k * k.transpose() / k2,
                }
            })
            .collect();
        Self {
            cell,
            parameters,
            lattice,
            waves,
        }
    }

    /// The cell.
    pub fn cell(&self) -> &PeriodicCell {
        &self.cell
    }

    /// Parameters, error estimate and sizes.
    pub fn info(&self) -> EwaldInfo {
        EwaldInfo {
            parameters: self.parameters,
            lattice_vectors: self.lattice.len(),
            wave_vectors: self.waves.len(),
        }
    }

    /// The wave vectors summed (half space).
    pub(super) fn wave_vectors(&self) -> impl Iterator<Item = &Vector3<f64>> {
        self.waves.iter().map(|w| &w.k)
    }

    /// Real-space part of the block for the minimum-image displacement `r` (`self_block`:
    /// the sphere with its own images, the `n = 0` term left out).
    fn real_block(&self, r: &Vector3<f64>, self_block: bool, out: &mut BlockFt) {
        let rc2 = self.parameters.real_cutoff.powi(2);
        for (index, n) in self.lattice.iter().enumerate() {
            if self_block && index == 0 {
                continue;
            }
            let d = r + n;
            if d.norm_squared() < rc2 {
                add_real_ft(&d, self.parameters.xi, out);
            }
        }
    }

    /// Wave-space part of block `(i, j)` from the phases `(cos, sin)` of both spheres.
    fn wave_block(&self, phase_i: &[(f64, f64)], phase_j: &[(f64, f64)], out: &mut BlockFt) {
        let mut uf = Matrix3::zeros();
        let mut ot = Matrix3::zeros();
        let (mut uf_iso, mut ot_iso) = (0.0, 0.0);
        let mut uo = Vector3::zeros();
        for ((wave, &(ci, si)), &(cj, sj)) in self.waves.iter().zip(phase_i).zip(phase_j) {
            let cos = ci * cj + si * sj;
            let sin = si * cj - ci * sj;
            let [w_uf, w_uo, w_ot] = wave.weights;
            uf_iso += w_uf * cos;
            ot_iso += w_ot * cos;
            uf -= wave.projector * (w_uf * cos);
            ot -= wave.projector * (w_ot * cos);
            uo -= wave.k * (w_uo * sin);
        }
        let cross = cross_left(&uo);
        for p in 0..3 {
            for q in 0..3 {
                let id = if p == q { 1.0 } else { 0.0 };
                out[(p, q)] += uf[(p, q)] + uf_iso * id;
                out[(3 + p, 3 + q)] += ot[(p, q)] + ot_iso * id;
                out[(p, 3 + q)] += cross[(p, q)];
                out[(3 + p, q)] += cross[(p, q)];
            }
        }
    }

    /// Phases `(cos k.x, sin k.x)` of every wave vector for one position.
    fn phases(&self, x: &Vector3<f64>) -> Vec<(f64, f64)> {
        self.waves
            .iter()
            .map(|w| {
                let (s, c) = w.k.dot(x).sin_cos();
                (c, s)
            })
            .collect()
    }

    /// Block `M_ij` (velocity of `i` from the force on `j`) of the periodic mobility.
    pub fn block(&self, xi: &Vector3<f64>, xj: &Vector3<f64>, same_sphere: bool) -> BlockFt {
        let mut out = if same_sphere {
            self_block_base(self.parameters.xi)
        } else {
            BlockFt::zeros()
        };
        let r = self.cell.minimum_image(&(xi - xj));
        self.real_block(&r, same_sphere, &mut out);
        self.wave_block(&self.phases(xi), &self.phases(xj), &mut out);
        out
    }

    /// The dense `6N x 6N` periodic F/T grand mobility of spheres at `positions` (any
    /// images; the caller has checked overlaps with [`PeriodicCell::check_overlaps`]).
    /// Symmetric to the last bit (the lower triangle is mirrored).
    pub fn dense_ft(&self, positions: &[Vector3<f64>]) -> Mat<f64> {
        let n = positions.len();
        let phases: Vec<Vec<(f64, f64)>> = positions.iter().map(|x| self.phases(x)).collect();
        let base = self_block_base(self.parameters.xi);
        symmetric_from_lower(n, |i, j| {
            let mut block = if i == j { base } else { BlockFt::zeros() };
            let r = self.cell.minimum_image(&(positions[i] - positions[j]));
            self.real_block(&r, i == j, &mut block);
            self.wave_block(&phases[i], &phases[j], &mut block);
            block
        })
    }
}

/// The symmetric dense matrix of `n x n` blocks of size `D` from its lower triangle:
/// `block(i, j)` for `i >= j`, computed in parallel by column and mirrored, so the result
/// is symmetric to the last bit.
pub(super) fn symmetric_from_lower<const D: usize>(
    n: usize,
    block: impl Fn(usize, usize) -> SMatrix<f64, D, D> + Sync,
) -> Mat<f64> {
    let columns: Vec<Vec<SMatrix<f64, D, D>>> = (0..n)
        .into_par_iter()
        .map(|j| (j..n).map(|i| block(i, j)).collect())
        .collect();
    let mut m = Mat::zeros(n * D, n * D);
    for (j, column) in columns.iter().enumerate() {
        for (offset, block) in column.iter().enumerate() {
            let i = j + offset;
            for p in 0..D {
                for q in 0..D {
                    m[(i * D + p, j * D + q)] = block[(p, q)];
                    m[(j * D + q, i * D + p)] = block[(p, q)];
                }
            }
        }
    }
    m
}

/// The isolated-sphere block minus the wave part's self-interaction.
fn self_block_base(xi: f64) -> BlockFt {
    let (uf, ot) = wave_self_ft(xi);
    let mut base = self_mobility_ft();
    for k in 0..3 {
        base[(k, k)] -= uf;
        base[(3 + k, 3 + k)] -= ot;
    }
    base
}
