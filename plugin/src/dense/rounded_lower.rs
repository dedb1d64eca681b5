//! The lower triangle of a symmetric matrix rounded to single precision, for the products
//! of conjugate gradients: a pass over it reads half the bytes of the double-precision
//! triangle, and the products are memory-bound (docs/performance.md). Entries are widened
//! to double precision as they are read and every sum is formed in double precision, so
//! the product is exactly `A~ x` (to double-precision rounding) for the symmetric matrix
//! `A~` of the rounded entries, `|A~ - A| <= 2^-24 |A|` entrywise. The copy exists only on
//! processors with AVX2 and FMA ([`RoundedLower::new`] is `None` elsewhere): without them
//! its product would be no faster than the double-precision one, which callers use instead.
//!
//! Layout: chunks of four rows, in row blocks of 32 chunks (128 rows), each
//! block holding the segments of every column that reaches it, column after column. A
//! product sweeps the storage once, in order, and a row block's `x` and `y` stay in the
//! level-1 cache while every column passes over them (column after column over the whole
//! height would stream `x` and `y`, 36 times the matrix's bytes for six right-hand sides,
//! through the level-2 cache). Column `j`'s segment in a block starts at the block's first
//! chunk or at chunk `floor(j / 4)`, whichever is later; entries above the diagonal and
//! below the last row are zero and the diagonal entry is halved, so that one uniform loop
//! per segment gives both halves of the symmetric product: `y_i += a_ij x_j` over its rows
//! and `y_j += sum_i a_ij x_i` over the same rows count the diagonal once, half in each.

use super::product_threads;
use faer::{Mat, MatMut, MatRef};
use rayon::prelude::*;
use std::ops::Range;

/// Rows per chunk: one four-lane single-precision load, widened to one four-lane
/// double-precision vector.
const CHUNK: usize = 4;

/// Chunks per row block: the block's `x` and `y` for six right-hand sides take 12 kB of
/// the 32 kB level-1 data cache.
const BLOCK_CHUNKS: usize = 32;

/// Right-hand sides per pass over the triangle: with as many broadcasts and dot-product
/// accumulators, one matrix vector and one `y` vector they take 14 of the 16 AVX2
/// registers.
const RHS_BLOCK: usize = 6;

/// Rows `4k .. 4k + 4` of `R` right-hand sides (or products).
type Rows<const R: usize> = [[f64; CHUNK]; R];

/// Proof that the processor has the instructions of the product: AVX2 with FMA.
#[cfg(target_arch = "x86_64")]
type Instructions = pulp::x86::V3;
/// No other target has the product (uninhabited).
#[cfg(not(target_arch = "x86_64"))]
type Instructions = std::convert::Infallible;

/// The product's instructions, if this processor has them.
fn instructions() -> Option<Instructions> {
    #[cfg(target_arch = "x86_64")]
    return pulp::x86::V3::try_new();
    #[cfg(not(target_arch = "x86_64"))]
    return None;
}

/// A symmetric matrix's lower triangle in single precision (module docs).
pub struct RoundedLower {
    simd: Instructions,
    order: usize,
    /// Where each row block starts in `chunks`, and the end of the last.
    block_starts: Vec<usize>,
    chunks: Vec<[f32; CHUNK]>,
}

/// The chunks `first..end` of column `j`'s segment in row block `block` of a matrix of
/// `row_chunks` chunks of rows.
fn segment(block: usize, j: usize, row_chunks: usize) -> Range<usize> {
    let top = BLOCK_CHUNKS * block;
    (j / CHUNK).max(top)..(top + BLOCK_CHUNKS).min(row_chunks)
}

/// The columns that reach row block `block` of a matrix of order `n`.
fn block_columns(block: usize, n: usize) -> Range<usize> {
    0..(CHUNK * BLOCK_CHUNKS * (block + 1)).min(n)
}

/// Where each row block of a matrix of order `n` starts in the storage, and its end.
fn block_starts(n: usize) -> Vec<usize> {
    let row_chunks = n.div_ceil(CHUNK);
    let mut starts = vec![0];
    for block in 0..row_chunks.div_ceil(BLOCK_CHUNKS) {
        let chunks: usize = block_columns(block, n)
            .map(|j| segment(block, j, row_chunks).len())
            .sum();
        starts.push(starts[block] + chunks);
    }
    starts
}

impl RoundedLower {
    /// Rounds the lower triangle (diagonal included) of `lower`; its upper triangle is not
    /// read. `None` on a processor without AVX2 and FMA.
    pub fn new(lower: &Mat<f64>) -> Option<Self> {
        let simd = instructions()?;
        let n = lower.nrows();
        assert_eq!(n, lower.ncols(), "rounded triangle: square matrix");
        let row_chunks = n.div_ceil(CHUNK);
        let block_starts = block_starts(n);
        let mut chunks = vec![[0.0f32; CHUNK]; block_starts[block_starts.len() - 1]];
        let mut blocks = Vec::with_capacity(block_starts.len() - 1);
        let mut rest = chunks.as_mut_slice();
        for bounds in block_starts.windows(2) {
            let (block, tail) = rest.split_at_mut(bounds[1] - bounds[0]);
            blocks.push(block);
            rest = tail;
        }
        blocks
            .into_par_iter()
            .enumerate()
            .for_each(|(block, stored)| {
                let mut at = 0;
                for j in block_columns(block, n) {
                    let rows = segment(block, j, row_chunks);
                    let segment = &mut stored[at..at + rows.len()];
                    at += rows.len();
                    let source = &lower.col_as_slice(j)[CHUNK * rows.start..];
                    for (chunk, values) in segment.iter_mut().zip(source.chunks(CHUNK)) {
                        for (entry, &value) in chunk.iter_mut().zip(values) {
                            *entry = value as f32;
                        }
                    }
                    if rows.start == j / CHUNK {
                        // Column j's own chunk: nothing above the diagonal, half the diagonal.
                        let own = &mut segment[0];
                        own[..j % CHUNK].fill(0.0);
                        own[j % CHUNK] = (0.5 * lower[(j, j)]) as f32;
                    }
                }
            });
        Some(Self {
            simd,
            order: n,
            block_starts,
            chunks,
        })
    }

    /// Bytes held: four per stored entry.
    pub fn bytes(&self) -> usize {
        std::mem::size_of_val(self.chunks.as_slice())
    }

    /// Bytes of the rounded triangle of a matrix of order `n`, before building it (0 where
    /// [`RoundedLower::new`] builds none).
    pub fn bytes_for(n: usize) -> usize {
        match instructions() {
            Some(_) => {
                block_starts(n)[n.div_ceil(CHUNK).div_ceil(BLOCK_CHUNKS)]
                    * std::mem::size_of::<[f32; CHUNK]>()
            }
            None => 0,
        }
    }

    /// `Y = A~ X`: one pass over the triangle for every six columns of `X`. From order 512
    /// the row blocks are split into one range per thread with equal shares of the
    /// triangle, each summing into its own `Y`.
    pub fn times_columns(&self, x: MatRef<'_, f64>, mut y: MatMut<'_, f64>) {
        let n = self.order;
        assert!(
            x.nrows() == n && y.nrows() == n && x.ncols() == y.ncols(),
            "rounded symmetric product: wrong shape"
        );
        let threads = product_threads(n);
        let blocks = self.block_starts.len() - 1;
        let total = self.chunks.len() as f64;
        let mut ranges: Vec<Range<usize>> = Vec::with_capacity(threads);
        let mut first = 0;
        for t in 1..=threads {
            let share = total * t as f64 / threads as f64;
            let mut end = first;
            while end < blocks && (self.block_starts[end + 1] as f64) <= share + 0.5 {
                end += 1;
            }
            if t == threads {
                end = blocks;
            }
            ranges.push(first..end);
            first = end;
        }
        let mut first = 0;
        while first < x.ncols() {
            let width = (x.ncols() - first).min(RHS_BLOCK);
            let (xs, ys) = (
                x.subcols(first, width),
                y.as_mut().subcols_mut(first, width),
            );
            match width {
                1 => self.block::<1>(xs, ys, &ranges),
                2 => self.block::<2>(xs, ys, &ranges),
                3 => self.block::<3>(xs, ys, &ranges),
                4 => self.block::<4>(xs, ys, &ranges),
                5 => self.block::<5>(xs, ys, &ranges),
                _ => self.block::<RHS_BLOCK>(xs, ys, &ranges),
            }
            first += width;
        }
    }

    /// `Y = A~ X` for `R` columns: `X` interleaved by chunks of rows, one partial `Y` per
    /// range of row blocks, summed.
    fn block<const R: usize>(
        &self,
        x: MatRef<'_, f64>,
        mut y: MatMut<'_, f64>,
        ranges: &[Range<usize>],
    ) {
        let n = self.order;
        let interleaved: Vec<Rows<R>> = (0..n.div_ceil(CHUNK))
            .map(|k| {
                std::array::from_fn(|c| {
                    std::array::from_fn(|lane| {
                        let i = CHUNK * k + lane;
                        if i < n {
                            x[(i, c)]
                        } else {
                            0.0
                        }
                    })
                })
            })
            .collect();
        let partial: Vec<Vec<Rows<R>>> = ranges
            .par_iter()
            .map(|blocks| {
                let mut out = vec![[[0.0; CHUNK]; R]; interleaved.len()];
                self.add_blocks(blocks.clone(), &interleaved, &mut out);
                out
            })
            .collect();
        for c in 0..R {
            for (i, out) in y.as_mut().col_mut(c).iter_mut().enumerate() {
                *out = partial.iter().map(|p| p[i / CHUNK][c][i % CHUNK]).sum();
            }
        }
    }

    /// Adds the products of row blocks `blocks` with `x` to `y` (both interleaved), segment
    /// after segment in storage order.
    fn add_blocks<const R: usize>(&self, blocks: Range<usize>, x: &[Rows<R>], y: &mut [Rows<R>]) {
        #[cfg(not(target_arch = "x86_64"))]
        match self.simd {}
        #[cfg(target_arch = "x86_64")]
        self.simd.vectorize(
            #[inline(always)]
            || {
                let row_chunks = self.order.div_ceil(CHUNK);
                for block in blocks {
                    let mut at = self.block_starts[block];
                    for j in block_columns(block, self.order) {
                        let rows = segment(block, j, row_chunks);
                        let stored = &self.chunks[at..at + rows.len()];
                        at += rows.len();
                        segment_times(self.simd, stored, j, rows, x, y);
                    }
                }
            },
        );
    }
}

/// One stored segment of column `j` (rows `rows`, in chunks) times `R` right-hand sides on
/// AVX2 vectors (module docs): twelve multiply-adds per chunk of four rows for six
/// right-hand sides.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn segment_times<const R: usize>(
    simd: pulp::x86::V3,
    stored: &[[f32; CHUNK]],
    j: usize,
    rows: Range<usize>,
    x: &[Rows<R>],
    y: &mut [Rows<R>],
) {
    use pulp::{cast, f64x4};
    let (own, lane) = (j / CHUNK, j % CHUNK);
    let broadcast: [f64x4; R] = std::array::from_fn(|c| simd.splat_f64x4(x[own][c][lane]));
    let mut dots = [simd.splat_f64x4(0.0); R];
    for ((a, xs), ys) in stored.iter().zip(&x[rows.clone()]).zip(&mut y[rows]) {
        let a = simd.convert_f32x4_to_f64x4(cast(*a));
        for c in 0..R {
            ys[c] = cast(simd.mul_add_f64x4(a, broadcast[c], cast(ys[c])));
            dots[c] = simd.mul_add_f64x4(a, cast(xs[c]), dots[c]);
        }
    }
    for c in 0..R {
        let dot: [f64; CHUNK] = cast(dots[c]);
        y[own][c][lane] += (dot[0] + dot[1]) + (dot[2] + dot[3]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Rng;

    /// A symmetric matrix with entries of every size and sign (and exactly representable
    /// in single precision where `exact`).
    fn symmetric(n: usize, rng: &mut Rng, exact: bool) -> Mat<f64> {
        let mut a = Mat::<f64>::zeros(n, n);
        for j in 0..n {
            for i in j..n {
                let v = rng.uniform() - 0.5;
                let v = if exact {
                    (v * 1024.0).round()
                } else {
                    v * 10f64.powi((i % 7) as i32 - 3)
                };
                a[(i, j)] = v;
                a[(j, i)] = v;
            }
        }
        a
    }

    /// Exactly representable entries and right-hand sides of small integers: the rounded
    /// product must equal the full product exactly, for every order around the chunk,
    /// block and thread boundaries and every block width (a lost chunk, lane, column or
    /// block of right-hand sides shows).
    #[test]
    fn product_of_representable_entries_is_exact() {
        let mut rng = Rng::new(7);
        for n in [1, 2, 3, 4, 5, 7, 8, 9, 13, 17, 127, 128, 129, 600] {
            let a = symmetric(n, &mut rng, true);
            let Some(rounded) = RoundedLower::new(&a) else {
                return; // No AVX2: no copy (`the_copy_exists_where_its_instructions_do`).
            };
            for columns in [1, 2, 3, 4, 5, 6, 7, 13] {
                let x = Mat::from_fn(n, columns, |i, c| ((i * 7 + c * 3) % 11) as f64 - 5.0);
                let mut y = Mat::<f64>::zeros(n, columns);
                rounded.times_columns(x.as_ref(), y.as_mut());
                let full = &a * &x;
                assert_eq!(y, full, "order {n}, {columns} columns");
            }
        }
    }

    /// General entries: the product is that of the rounded matrix, within single-precision
    /// rounding of the entries (2^-24 relative to the sum of |a_ij x_j|).
    #[test]
    fn product_is_within_single_precision_of_the_full_product() {
        let mut rng = Rng::new(11);
        let n = 530;
        let a = symmetric(n, &mut rng, false);
        let Some(rounded) = RoundedLower::new(&a) else {
            return; // No AVX2: no copy (`the_copy_exists_where_its_instructions_do`).
        };
        let x = Mat::from_fn(n, 6, |_, _| rng.uniform() - 0.5);
        let mut y = Mat::<f64>::zeros(n, 6);
        rounded.times_columns(x.as_ref(), y.as_mut());
        let full = &a * &x;
        let magnitude =
            Mat::from_fn(n, n, |i, j| a[(i, j)].abs()) * Mat::from_fn(n, 6, |i, c| x[(i, c)].abs());
        for c in 0..6 {
            for i in 0..n {
                let bound = 2f64.powi(-24) * magnitude[(i, c)] * 1.01;
                assert!(
                    (y[(i, c)] - full[(i, c)]).abs() <= bound,
                    "row {i} column {c}: {} against {}",
                    y[(i, c)],
                    full[(i, c)]
                );
            }
        }
        assert_eq!(rounded.bytes(), RoundedLower::bytes_for(n));
    }

    /// The copy exists exactly where its instructions do, and the memory guard's count
    /// follows it (none where there is no copy).
    #[test]
    fn the_copy_exists_where_its_instructions_do() {
        let a = symmetric(9, &mut Rng::new(3), false);
        let rounded = RoundedLower::new(&a);
        assert_eq!(rounded.is_some(), instructions().is_some());
        let bytes = rounded.as_ref().map_or(0, RoundedLower::bytes);
        assert_eq!(bytes, RoundedLower::bytes_for(9));
    }
}
