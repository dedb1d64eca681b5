//! Assembly of the dense grand mobility `M_inf` from the pair and self blocks
//! (Durlofsky, Brady & Bossis 1987 section 2; thesis eq. 3.28).
//!
//! `M` is `(N dof) x (N dof)`, sphere-major. Diagonal blocks are the isolated-sphere
//! mobilities; the off-diagonal block at block-row `i`, block-column `j` is
//! `M_ij = pair(x_i - x_j)` and the mirror block is its transpose, so each pair is evaluated
//! once and the result is symmetric to the last bit.

use faer::Mat;
use nalgebra::{SMatrix, Vector3};
use rayon::prelude::*;

use super::pair_tensors::{self_mobility_fts, write_pair_fts, BlockFts};
use super::Truncation;

/// Dense free-space grand mobility of spheres at `positions` (radius 1, non-overlapping for
/// positive definiteness; only coincident centres are invalid), in the given truncation.
///
/// Returns the symmetric `(N dof)^2` matrix with `V = M F`, conventions in [`super`].
pub fn grand_mobility(positions: &[Vector3<f64>], truncation: Truncation) -> Mat<f64> {
    let n = positions.len() * truncation.dof();
    let mut m = Mat::zeros(n, n);
    assemble_into(positions, truncation, &mut m);
    m
}

/// The lower triangle (diagonal blocks included) of the grand mobility; the strict upper
/// triangle is zero. All a lower Cholesky factorisation reads, at half the cost.
pub fn grand_mobility_lower(positions: &[Vector3<f64>], truncation: Truncation) -> Mat<f64> {
    let n = positions.len() * truncation.dof();
    let mut m = Mat::zeros(n, n);
    assemble_lower_into(positions, truncation, &mut m);
    m
}

/// Writes the grand mobility into `out`, which must already be `(N dof) x (N dof)`; every
/// entry is overwritten (lets callers reuse the allocation between time steps).
pub fn assemble_into(positions: &[Vector3<f64>], truncation: Truncation, out: &mut Mat<f64>) {
    assemble_lower_into(positions, truncation, out);
    let n = out.nrows();
    for c in 1..n {
        for r in 0..c {
            out[(r, c)] = out[(c, r)];
        }
    }
}

/// Writes the lower triangle (diagonal blocks included) of the grand mobility into `out`,
/// which must already be `(N dof) x (N dof)`; the strict upper triangle is left as it was.
pub fn assemble_lower_into(positions: &[Vector3<f64>], truncation: Truncation, out: &mut Mat<f64>) {
    let dof = truncation.dof();
    let n = positions.len() * dof;
    assert_eq!(out.nrows(), n, "grand mobility: wrong row count");
    assert_eq!(out.ncols(), n, "grand mobility: wrong column count");
    match truncation {
        Truncation::Fts => fill_lower_blocks::<11>(positions, out),
        Truncation::Ft => fill_lower_blocks::<6>(positions, out),
    }
}

/// Block-column-parallel fill of the lower triangle for `D` unknowns per sphere (`D = 6` or
/// `11`): block column `j` holds the self block and `M_ij = pair(x_i - x_j)` for `i > j`,
/// each pair block written straight into the `D` columns as it is evaluated. The F/T block
/// is the top-left `D x D` corner of the F/T/S block.
fn fill_lower_blocks<const D: usize>(positions: &[Vector3<f64>], out: &mut Mat<f64>) {
    let self_block: SMatrix<f64, D, D> = self_mobility_fts().fixed_view::<D, D>(0, 0).into_owned();
    out.as_mut()
        .par_col_chunks_mut(D)
        .enumerate()
        .for_each(|(j, mut block_column)| {
            let mut columns: Vec<&mut [f64]> = block_column
                .as_mut()
                .col_iter_mut()
                .map(|col| {
                    col.try_as_col_major_mut()
                        .expect("faer matrices are column-major")
                        .as_slice_mut()
                })
                .collect();
            let mut full = BlockFts::zeros();
            for (c, col) in columns.iter_mut().enumerate() {
                col[j * D..(j + 1) * D].copy_from_slice(self_block.column(c).as_slice());
            }
            for (i, x) in positions.iter().enumerate().skip(j + 1) {
                write_pair_fts(&(x - positions[j]), &mut full);
                for (c, col) in columns.iter_mut().enumerate() {
                    let block: &mut [f64; D] = (&mut col[i * D..(i + 1) * D])
                        .try_into()
                        .expect("a block of D rows");
                    for (r, v) in block.iter_mut().enumerate() {
                        *v = full[(r, c)];
                    }
                }
            }
        });
}

#[cfg(test)]
mod tests;
