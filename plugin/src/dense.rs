//! Dense kernels: the in-place Cholesky factorisation of the large far-field matrices
//! (faer), and small kernels for the per-pair work of the near field, where a general
//! library's set-up cost exceeds the arithmetic (a 22x22 inverse is about 5 000 flops),
//! and the SIMD products of the reused factorisation's iterations (symmetric matrix times
//! vector from the lower triangle, dot product); [`rounded_lower`]: the lower triangle in
//! single precision for the products of conjugate gradients; [`rounded_factor`]: a Cholesky
//! factor in single precision for the solves of a preconditioner; [`refined_cholesky`]: a
//! factor computed in single precision, refined to double-precision solutions.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch, LltError};
use faer::linalg::cholesky::llt::solve::solve_in_place_with_conj;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{get_global_parallelism, Conj, Mat, MatMut, MatRef, Par};
use nalgebra::SMatrix;
use rayon::prelude::*;

pub mod refined_cholesky;
pub mod rounded_factor;
pub mod rounded_lower;

pub use refined_cholesky::RefinedCholesky;
pub use rounded_factor::RoundedFactor;
pub use rounded_lower::RoundedLower;

/// The Cholesky factor `L` of a symmetric positive definite matrix, `A = L L^T`, computed
/// in place (faer, parallel); `A^-1` is applied by two triangular solves and never formed.
pub struct DenseCholesky {
    lower: Mat<f64>,
}

impl DenseCholesky {
    /// Factors `lower` (only its lower triangle is read). Fails with the index of the first
    /// non-positive pivot.
    pub fn factor(mut lower: Mat<f64>) -> Result<Self, usize> {
        cholesky_lower_in_place(lower.as_mut())?;
        Ok(Self { lower })
    }

    /// The factor `L` (lower triangle; the strict upper one holds what the input had).
    pub fn lower(&self) -> &Mat<f64> {
        &self.lower
    }

    /// Overwrites `rhs` (columns) with `L^-1 rhs`, half of `A^-1 = L^-T L^-1`: for any
    /// `B`, `B^T A^-1 B = (L^-1 B)^T (L^-1 B)`, one triangular solve instead of two and
    /// symmetric positive semi-definite by construction.
    pub fn solve_lower_in_place(&self, rhs: MatMut<'_, f64>) {
        solve_lower_triangular_in_place(self.lower.as_ref(), rhs, parallelism(self.lower.nrows()));
    }

    /// Overwrites `rhs` (columns) with `L^-T rhs`, the other half of `A^-1`.
    pub fn solve_lower_transpose_in_place(&self, rhs: MatMut<'_, f64>) {
        solve_upper_triangular_in_place(
            self.lower.transpose(),
            rhs,
            parallelism(self.lower.nrows()),
        );
    }

    /// Overwrites `rhs` (columns) with `A^-1 rhs`.
    pub fn solve_in_place(&self, rhs: MatMut<'_, f64>) {
        let mut buffer = MemBuffer::new(faer::dyn_stack::StackReq::EMPTY);
        solve_in_place_with_conj(
            self.lower.as_ref(),
            Conj::No,
            rhs,
            parallelism(self.lower.nrows()),
            MemStack::new(&mut buffer),
        );
    }
}

/// Overwrites the lower triangle of `lower` with its Cholesky factor (faer, in place, both
/// threads from [`PARALLEL_FACTOR_FROM`]); fails with the index of the first non-positive
/// pivot. In either precision.
fn cholesky_lower_in_place<T: faer::traits::ComplexField>(
    lower: MatMut<'_, T>,
) -> Result<(), usize> {
    let n = lower.nrows();
    let par = parallelism_from(n, PARALLEL_FACTOR_FROM);
    let mut buffer = MemBuffer::new(cholesky_in_place_scratch::<T>(n, par, Default::default()));
    cholesky_in_place(
        lower,
        Default::default(),
        par,
        MemStack::new(&mut buffer),
        Default::default(),
    )
    .map(|_| ())
    .map_err(|LltError::NonPositivePivot { index }| index)
}

/// Below this order the solves and the products run on one thread: the threads'
/// synchronisation costs more than they save (measured on the main job's near groups,
/// docs/performance.md).
const PARALLEL_FROM: usize = 512;

/// Below this order the factorisation runs on one thread. Computed on a pool thread
/// ([`crate::workers`]), the parallel one is faster from here (order 286 to 440: 5-13 %,
/// docs/performance.md, "Where the work runs").
const PARALLEL_FACTOR_FROM: usize = 256;

fn parallelism(n: usize) -> Par {
    parallelism_from(n, PARALLEL_FROM)
}

/// Every thread from order `from`, else one.
fn parallelism_from(n: usize, from: usize) -> Par {
    if n < from {
        Par::Seq
    } else {
        get_global_parallelism()
    }
}

/// Threads of a product with a matrix of order `n`: one below [`PARALLEL_FROM`], else all.
fn product_threads(n: usize) -> usize {
    match n < PARALLEL_FROM {
        true => 1,
        false => rayon::current_num_threads().max(1),
    }
}

/// `y = A x` for a symmetric `A` of which only the lower triangle (diagonal included) is
/// read ([`symmetric_lower_times_columns`] with one column).
pub fn symmetric_lower_times(lower: &Mat<f64>, x: &[f64], y: &mut [f64]) {
    let n = lower.nrows();
    assert!(
        x.len() == n && y.len() == n,
        "symmetric product: wrong length"
    );
    symmetric_lower_times_columns(
        lower,
        MatRef::from_column_major_slice(x, n, 1),
        MatMut::from_column_major_slice_mut(y, n, 1),
    );
}

/// `Y = A X` for a symmetric `A` of which only the lower triangle (diagonal included) is
/// read: column `j` contributes `A[j.., j] X[j, c]` to `Y[j.., c]` and
/// `A[j+1.., j] . X[j+1.., c]` to `Y[j, c]`, one pass over the triangle for all columns of
/// `X`: column pairs times six right-hand sides in registers (`column_pair`), the columns
/// of `X` left over one at a time by blocks of four matrix columns (`column_block`; 2.3x
/// faster than column by column at order 792, `bench_resistance --child vector-product`). From order 512
/// the matrix columns are split into one range per thread with equal shares of the
/// triangle, each summing into its own `Y`.
pub fn symmetric_lower_times_columns(lower: &Mat<f64>, x: MatRef<'_, f64>, mut y: MatMut<'_, f64>) {
    let n = lower.nrows();
    assert!(
        x.nrows() == n && y.nrows() == n && x.ncols() == y.ncols(),
        "symmetric product: wrong shape"
    );
    let threads = product_threads(n);
    let x = x.to_owned();
    let columns = x.ncols();
    let partial: Vec<Vec<f64>> = if threads == 1 {
        let mut part = vec![0.0; n * columns];
        add_lower_columns(lower, &x, 0..n, &mut part);
        vec![part]
    } else {
        // Column `j` holds `n - j` entries: the first `j` columns hold `n^2 - (n - j)^2` of
        // them (times a half), so the k-th of `t` equal shares starts at
        // `n (1 - sqrt(1 - k/t))`.
        let start =
            |k: usize| (n as f64 * (1.0 - (1.0 - k as f64 / threads as f64).sqrt())) as usize;
        (0..threads)
            .into_par_iter()
            .map(|k| {
                let mut part = vec![0.0; n * columns];
                add_lower_columns(lower, &x, start(k)..start(k + 1).min(n), &mut part);
                part
            })
            .collect()
    };
    for c in 0..columns {
        for (i, out) in y.as_mut().col_mut(c).iter_mut().enumerate() {
            *out = partial.iter().map(|p| p[c * n + i]).sum();
        }
    }
}

/// Adds the products of the lower-triangle columns `columns` of a symmetric matrix with `x`
/// to `y` (column-major, `x`'s shape; see [`symmetric_lower_times_columns`]), compiled for
/// the widest SIMD instructions the processor has (pulp's run-time dispatch, as faer's own
/// kernels).
fn add_lower_columns(
    lower: &Mat<f64>,
    x: &Mat<f64>,
    columns: std::ops::Range<usize>,
    y: &mut [f64],
) {
    pulp::Arch::new().dispatch(LowerColumns {
        lower,
        x,
        columns,
        y,
    });
}

/// The arguments of [`add_lower_columns`], run under the dispatched instruction set.
struct LowerColumns<'a> {
    lower: &'a Mat<f64>,
    x: &'a Mat<f64>,
    columns: std::ops::Range<usize>,
    y: &'a mut [f64],
}

/// Right-hand sides carried through one pass over a pair of matrix columns
/// ([`column_pair`]): with the `2 x 6` dot-product accumulators, two matrix vectors, one `x`
/// and one `y` vector they fill the sixteen AVX2 registers.
const RHS_BLOCK: usize = 6;

impl pulp::WithSimd for LowerColumns<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let Self {
            lower,
            x,
            columns,
            y,
        } = self;
        let n = lower.nrows();
        let mut ys: Vec<&mut [f64]> = y.chunks_exact_mut(n).collect();
        let mut first = 0;
        while first + RHS_BLOCK <= x.ncols() {
            let xs: [&[f64]; RHS_BLOCK] = std::array::from_fn(|c| x.col_as_slice(first + c));
            let block: &mut [&mut [f64]; RHS_BLOCK] = (&mut ys[first..first + RHS_BLOCK])
                .try_into()
                .expect("RHS_BLOCK columns");
            let mut j = columns.start;
            while j + 2 <= columns.end {
                column_pair(simd, lower, j, &xs, block);
                j += 2;
            }
            if j < columns.end {
                for (x, y) in xs.iter().zip(block.iter_mut()) {
                    single_column(simd, lower, j, x, y);
                }
            }
            first += RHS_BLOCK;
        }
        for (c, y) in ys.iter_mut().enumerate().skip(first) {
            let x = x.col_as_slice(c);
            let mut j = columns.start;
            while j + COLUMN_BLOCK <= columns.end {
                column_block(simd, lower, j, x, y);
                j += COLUMN_BLOCK;
            }
            for j in j..columns.end {
                single_column(simd, lower, j, x, y);
            }
        }
    }
}

/// Matrix columns carried through one pass over their rows for a single right-hand side
/// ([`column_block`]): with their four multipliers, four dot-product accumulators, the
/// four matrix vectors, one `x` and one `y` vector they fit the sixteen AVX2 registers.
const COLUMN_BLOCK: usize = 4;

/// Columns `j .. j + 4` of the lower triangle times one right-hand side in one pass over
/// their rows: each `x` and `y` vector is loaded once for eight multiply-adds (the
/// one-column pass loads both for two).
#[inline(always)]
fn column_block<S: pulp::Simd>(simd: S, lower: &Mat<f64>, j: usize, x: &[f64], y: &mut [f64]) {
    let columns: [&[f64]; COLUMN_BLOCK] = std::array::from_fn(|c| lower.col_as_slice(j + c));
    // The 4 x 4 diagonal block (lower triangle and its mirror), then rows j + 4 ...
    for r in 0..COLUMN_BLOCK {
        for c in 0..=r {
            let a = columns[c][j + r];
            y[j + r] += a * x[j + c];
            if r != c {
                y[j + c] += a * x[j + r];
            }
        }
    }
    let start = j + COLUMN_BLOCK;
    let rows: [&[f64]; COLUMN_BLOCK] = columns.map(|column| &column[start..]);
    let heads = rows.map(|r| S::as_simd_f64s(r));
    let head = rows[0].len() - heads[0].1.len();
    let (x_head, _) = S::as_simd_f64s(&x[start..start + head]);
    let (y_head, _) = S::as_mut_simd_f64s(&mut y[start..start + head]);
    let b: [S::f64s; COLUMN_BLOCK] = std::array::from_fn(|c| simd.splat_f64s(x[j + c]));
    let mut acc = [simd.splat_f64s(0.0); COLUMN_BLOCK];
    for (k, (xv, yv)) in x_head.iter().zip(y_head.iter_mut()).enumerate() {
        let v: [S::f64s; COLUMN_BLOCK] = std::array::from_fn(|c| heads[c].0[k]);
        let mut sum = *yv;
        for c in 0..COLUMN_BLOCK {
            sum = simd.mul_add_e_f64s(v[c], b[c], sum);
            acc[c] = simd.mul_add_e_f64s(v[c], *xv, acc[c]);
        }
        *yv = sum;
    }
    let mut dots = acc.map(|a| simd.reduce_sum_f64s(a));
    for t in 0..heads[0].1.len() {
        let i = start + head + t;
        for c in 0..COLUMN_BLOCK {
            let a = heads[c].1[t];
            y[i] += a * x[j + c];
            dots[c] += a * x[i];
        }
    }
    for (c, dot) in dots.iter().enumerate() {
        y[j + c] += dot;
    }
}

/// Column `j` of the lower triangle times one right-hand side: `y[j..] += A[j.., j] x_j`,
/// `y_j += A[j+1.., j] . x[j+1..]`.
#[inline(always)]
fn single_column<S: pulp::Simd>(simd: S, lower: &Mat<f64>, j: usize, x: &[f64], y: &mut [f64]) {
    let column = &lower.col_as_slice(j)[j..];
    let (yj, y_below) = y[j..].split_first_mut().expect("j < n");
    *yj += column[0] * x[j] + dot_and_axpy(simd, &column[1..], &x[j + 1..], x[j], y_below);
}

/// Columns `j` and `j + 1` of the lower triangle times [`RHS_BLOCK`] right-hand sides in
/// one pass over their rows: each matrix vector is loaded once for twelve multiply-adds.
#[inline(always)]
fn column_pair<S: pulp::Simd>(
    simd: S,
    lower: &Mat<f64>,
    j: usize,
    xs: &[&[f64]; RHS_BLOCK],
    ys: &mut [&mut [f64]; RHS_BLOCK],
) {
    let first = lower.col_as_slice(j);
    let second = lower.col_as_slice(j + 1);
    // The 2 x 2 diagonal block, then rows j + 2 .. of both columns.
    let (d0, off, d1) = (first[j], first[j + 1], second[j + 1]);
    for (x, y) in xs.iter().zip(ys.iter_mut()) {
        y[j] += d0 * x[j] + off * x[j + 1];
        y[j + 1] += off * x[j] + d1 * x[j + 1];
    }
    let start = j + 2;
    let (a0, a1) = (&first[start..], &second[start..]);
    let (a0_head, a0_tail) = S::as_simd_f64s(a0);
    let (a1_head, a1_tail) = S::as_simd_f64s(a1);
    let head = a0.len() - a0_tail.len();
    let b0: [S::f64s; RHS_BLOCK] = std::array::from_fn(|c| simd.splat_f64s(xs[c][j]));
    let b1: [S::f64s; RHS_BLOCK] = std::array::from_fn(|c| simd.splat_f64s(xs[c][j + 1]));
    let x_heads: [&[S::f64s]; RHS_BLOCK] =
        std::array::from_fn(|c| S::as_simd_f64s(&xs[c][start..start + head]).0);
    let y_heads = ys
        .each_mut()
        .map(|y| S::as_mut_simd_f64s(&mut y[start..start + head]).0);
    let mut acc0 = [simd.splat_f64s(0.0); RHS_BLOCK];
    let mut acc1 = [simd.splat_f64s(0.0); RHS_BLOCK];
    for (k, (&v0, &v1)) in a0_head.iter().zip(a1_head).enumerate() {
        for c in 0..RHS_BLOCK {
            let xv = x_heads[c][k];
            let yv = &mut y_heads[c][k];
            *yv = simd.mul_add_e_f64s(v0, b0[c], simd.mul_add_e_f64s(v1, b1[c], *yv));
            acc0[c] = simd.mul_add_e_f64s(v0, xv, acc0[c]);
            acc1[c] = simd.mul_add_e_f64s(v1, xv, acc1[c]);
        }
    }
    for c in 0..RHS_BLOCK {
        let (x, y) = (xs[c], &mut *ys[c]);
        let (x0, x1) = (x[j], x[j + 1]);
        let mut dot0 = simd.reduce_sum_f64s(acc0[c]);
        let mut dot1 = simd.reduce_sum_f64s(acc1[c]);
        for (t, (&m0, &m1)) in a0_tail.iter().zip(a1_tail).enumerate() {
            let i = start + head + t;
            y[i] += m0 * x0 + m1 * x1;
            dot0 += m0 * x[i];
            dot1 += m1 * x[i];
        }
        y[j] += dot0;
        y[j + 1] += dot1;
    }
}

/// `y += s a` and returns `a . x`, in one pass over `a`: SIMD vectors of the dispatched
/// width, the dot product in two interleaved partial sums (a single sum is a chain of
/// dependent additions).
#[inline(always)]
fn dot_and_axpy<S: pulp::Simd>(simd: S, a: &[f64], x: &[f64], s: f64, y: &mut [f64]) -> f64 {
    assert!(
        x.len() == a.len() && y.len() == a.len(),
        "dot_and_axpy: wrong length"
    );
    let (a_head, a_tail) = S::as_simd_f64s(a);
    let (x_head, x_tail) = S::as_simd_f64s(x);
    let (y_head, y_tail) = S::as_mut_simd_f64s(y);
    let scale = simd.splat_f64s(s);
    let mut sums = [simd.splat_f64s(0.0); 2];
    for (k, ((a, x), y)) in a_head.iter().zip(x_head).zip(y_head.iter_mut()).enumerate() {
        sums[k % 2] = simd.mul_add_e_f64s(*a, *x, sums[k % 2]);
        *y = simd.mul_add_e_f64s(*a, scale, *y);
    }
    let mut dot = simd.reduce_sum_f64s(simd.add_f64s(sums[0], sums[1]));
    for ((a, x), y) in a_tail.iter().zip(x_tail).zip(y_tail) {
        dot += a * x;
        *y += a * s;
    }
    dot
}

/// `a . b` (equal lengths) on SIMD vectors of the dispatched width, in two interleaved
/// partial sums.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "dot: wrong length");
    pulp::Arch::new().dispatch(Dot(a, b))
}

/// The arguments of [`dot`], run under the dispatched instruction set.
struct Dot<'a>(&'a [f64], &'a [f64]);

impl pulp::WithSimd for Dot<'_> {
    type Output = f64;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) -> f64 {
        let (a_head, a_tail) = S::as_simd_f64s(self.0);
        let (b_head, b_tail) = S::as_simd_f64s(self.1);
        let mut sums = [simd.splat_f64s(0.0); 2];
        for (k, (a, b)) in a_head.iter().zip(b_head).enumerate() {
            sums[k % 2] = simd.mul_add_e_f64s(*a, *b, sums[k % 2]);
        }
        let tail: f64 = a_tail.iter().zip(b_tail).map(|(a, b)| a * b).sum();
        simd.reduce_sum_f64s(simd.add_f64s(sums[0], sums[1])) + tail
    }
}

/// Inverse of a small symmetric positive definite matrix by Cholesky: `A = L L^T`,
/// `A^-1 = L^-T L^-1` (Golub & Van Loan, *Matrix Computations*, alg. 4.2.1). Reads the
/// lower triangle of `a`; returns `None` if a pivot is not positive (`a` not SPD).
pub fn spd_inverse<const N: usize>(a: &SMatrix<f64, N, N>) -> Option<SMatrix<f64, N, N>> {
    // Row-major lower factor: l[i][k] for k <= i.
    let mut l = [[0.0f64; N]; N];
    for j in 0..N {
        let pivot = a[(j, j)] - l[j][..j].iter().map(|v| v * v).sum::<f64>();
        if pivot.is_nan() || pivot <= 0.0 {
            return None;
        }
        let diag = pivot.sqrt();
        l[j][j] = diag;
        for i in j + 1..N {
            let dot: f64 = l[i][..j].iter().zip(&l[j][..j]).map(|(x, y)| x * y).sum();
            l[i][j] = (a[(i, j)] - dot) / diag;
        }
    }
    // Column-major inverse of L: w[j][i] = (L^-1)_{ij}, lower (i >= j).
    let mut w = [[0.0f64; N]; N];
    for j in 0..N {
        w[j][j] = 1.0 / l[j][j];
        for i in j + 1..N {
            let dot: f64 = (j..i).map(|k| l[i][k] * w[j][k]).sum();
            w[j][i] = -dot / l[i][i];
        }
    }
    // (A^-1)_{ij} = sum_{k >= max(i, j)} (L^-1)_{ki} (L^-1)_{kj}.
    let mut inverse = SMatrix::<f64, N, N>::zeros();
    for i in 0..N {
        for j in 0..=i {
            let v: f64 = (i..N).map(|k| w[i][k] * w[j][k]).sum();
            inverse[(i, j)] = v;
            inverse[(j, i)] = v;
        }
    }
    Some(inverse)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_of_an_spd_matrix() {
        let b = SMatrix::<f64, 7, 7>::from_fn(|i, j| ((i * 7 + j) as f64 * 0.37).sin());
        let a = b * b.transpose() + SMatrix::<f64, 7, 7>::identity() * 0.1;
        let inv = spd_inverse(&a).unwrap();
        let residual = (a * inv - SMatrix::<f64, 7, 7>::identity()).norm();
        assert!(residual < 1e-12, "||A A^-1 - I|| = {residual}");
    }

    #[test]
    fn symmetric_product_from_the_lower_triangle_is_the_full_product() {
        // One thread below PARALLEL_FROM, the column ranges of every thread above; the
        // strict upper triangle (7) is never read. Sums of n terms of size 1: 1e-12.
        for n in [9, PARALLEL_FROM + 89] {
            let full = Mat::<f64>::from_fn(n, n, |i, j| ((i.min(j) * 5 + i.max(j)) as f64).cos());
            let lower = Mat::<f64>::from_fn(n, n, |i, j| if i >= j { full[(i, j)] } else { 7.0 });
            let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).sin()).collect();
            let mut y = vec![1.0; n];
            symmetric_lower_times(&lower, &x, &mut y);
            for (i, yi) in y.iter().enumerate() {
                let exact: f64 = (0..n).map(|j| full[(i, j)] * x[j]).sum();
                assert!(
                    (yi - exact).abs() < 1e-12,
                    "n = {n}, row {i}: {yi} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn symmetric_product_of_many_columns_is_the_full_product() {
        // Column pairs times blocks of six right-hand sides, the odd last column and the
        // remainder columns (blocks of four matrix columns, then single ones): orders of
        // every residue modulo 4 (12 ends a block of four on the last row), 1, 6, 7 and 13
        // columns, one thread and several (with two threads, 605 starts the second range
        // at the odd column 177).
        // The strict upper triangle (7) is never read; `y` starts non-zero and is
        // overwritten. Sums of n terms of size 1: 1e-12.
        for n in [9, 10, 11, 12, PARALLEL_FROM + 89, PARALLEL_FROM + 93] {
            let full = Mat::<f64>::from_fn(n, n, |i, j| ((i.min(j) * 5 + i.max(j)) as f64).cos());
            let lower = Mat::<f64>::from_fn(n, n, |i, j| if i >= j { full[(i, j)] } else { 7.0 });
            for columns in [1, 6, 7, 13] {
                let x = Mat::<f64>::from_fn(n, columns, |i, c| ((i * 3 + c) as f64 * 0.3).sin());
                let mut y = Mat::<f64>::from_fn(n, columns, |_, _| 1.0);
                symmetric_lower_times_columns(&lower, x.as_ref(), y.as_mut());
                let exact = &full * &x;
                for c in 0..columns {
                    for i in 0..n {
                        let error = (y[(i, c)] - exact[(i, c)]).abs();
                        assert!(
                            error < 1e-12,
                            "n = {n}, {columns} columns, ({i}, {c}): {error:.1e}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn dot_product_of_every_length_is_the_exact_sum() {
        // Small integers: every partial sum is exact, so any lost or doubled element of
        // the SIMD head or the tail shows as a wrong integer.
        for n in 0..40 {
            let a: Vec<f64> = (0..n).map(|i| (i % 7) as f64 - 3.0).collect();
            let b: Vec<f64> = (0..n).map(|i| (i * 5 % 11) as f64).collect();
            let exact: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            assert_eq!(dot(&a, &b), exact, "n = {n}");
        }
    }

    #[test]
    fn indefinite_matrix_is_refused() {
        let mut a = SMatrix::<f64, 3, 3>::identity();
        a[(2, 2)] = -1.0;
        assert!(spd_inverse(&a).is_none());
    }
}
