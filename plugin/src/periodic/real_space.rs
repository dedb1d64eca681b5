//! The real-space part of the periodic mobility as a sparse block operator: for every
//! sphere the blocks of the neighbours within `r_c`, found by a cell list (`O(N)` for
//! bounded density), plus its own block (isolated sphere, its images, minus the wave
//! part's self-interaction). The grand mobility is symmetric, `M_ji = M_ij^T`, so each
//! pair's block is stored once, in the row of its first sphere `i < j`, and read both ways.
//! Where `r_c <= L/2` along every axis only one image of a pair is that close, and its
//! block is kept as a direction and five coefficients ([`RealPairFt`]: a quarter of the
//! `6 x 6` block's bytes) in groups of [`LANES`] pairs of a row ([`PairRows`]), so that the
//! product reads them in order and computes a group in SIMD registers; each range of rows
//! adds its pairs both ways to its own copy of the result, and the copies are summed in a
//! fixed order. In smaller cells the images' blocks are summed into a
//! `6 x 6` block, read transposed by the row of `j`.

use nalgebra::Vector3;
use rayon::prelude::*;
use std::sync::{Mutex, PoisonError};

use super::cell::PeriodicCell;
use super::kernels::{add_real_ft, wave_self_ft, RealPairFt};
use crate::mobility::{self_mobility_ft, BlockFt};
use crate::tensor::FT_DOF;
use crate::workers::scatter_in_order;

/// Neighbour blocks, one per pair, and every sphere's own block.
pub struct RealSpace {
    pairs: PairBlocks,
    /// Own block of every sphere (the same for all).
    own: BlockFt,
}

/// The stored blocks of the neighbour pairs.
enum PairBlocks {
    /// One image per pair (`r_c <= L/2` along every axis).
    OneImage(PairRows),
    /// Every image closer than `r_c` summed.
    Summed {
        /// `M_ij` of every neighbour pair `i < j`.
        blocks: Vec<BlockFt>,
        /// `rows[i]` = `(j, pair)` over neighbours `j != i`: `M_ij` is block `pair` for
        /// `j > i` and its transpose for `j < i`.
        rows: Vec<Vec<(usize, usize)>>,
    },
}

/// Pairs a row's product computes at once (four `f64` lanes of an AVX2 register).
const LANES: usize = 4;

/// Rows of spheres one parallel task of a product's loop over rows takes.
const ROWS_PER_TASK: usize = 64;

/// Ranges of rows of the [`PairRows`] product, each with its own copy of the result: a
/// fixed number, so that the sums (and their bits) do not depend on the threads.
const PRODUCT_RANGES: usize = 8;

/// The one-image blocks `M_ij` of every pair `i < j`, row `i` in groups
/// `starts[i]..starts[i + 1]` of [`LANES`] later neighbours `j`, the last group of a row
/// padded with zero blocks.
struct PairRows {
    starts: Vec<usize>,
    groups: Vec<Group>,
    pairs: usize,
    /// The ranges' copies of finished products, taken by the next (a solve's products
    /// allocate them once).
    spare: Mutex<Vec<Vec<f64>>>,
}

/// [`LANES`] pairs of a row: the later neighbours and [`RealPairFt::coefficients`] lane by
/// lane.
struct Group {
    neighbours: [usize; LANES],
    coefficients: [[f64; LANES]; 8],
}

impl PairRows {
    /// The blocks of the pairs `(i, j)`, `j` in `later[i]`, for splitting `xi`: one
    /// parallel pass writes every group once (the row `i` of group `g` by bisection).
    fn new(cell: &PeriodicCell, positions: &[Vector3<f64>], later: &[Vec<usize>], xi: f64) -> Self {
        let mut starts = Vec::with_capacity(later.len() + 1);
        starts.push(0);
        for row in later {
            starts.push(starts[starts.len() - 1] + row.len().div_ceil(LANES));
        }
        let groups = (0..starts[later.len()])
            .into_par_iter()
            .map(|g| {
                let i = starts.partition_point(|&start| start <= g) - 1;
                let first = (g - starts[i]) * LANES;
                let mut group = Group {
                    neighbours: [i; LANES],
                    coefficients: [[0.0; LANES]; 8],
                };
                let entries = &later[i][first..(first + LANES).min(later[i].len())];
                for (l, &j) in entries.iter().enumerate() {
                    group.neighbours[l] = j;
                    let d = cell.minimum_image(&(positions[i] - positions[j]));
                    let values = RealPairFt::new(&d, xi).coefficients();
                    for (lanes, value) in group.coefficients.iter_mut().zip(values) {
                        lanes[l] = value;
                    }
                }
                group
            })
            .collect();
        Self {
            starts,
            groups,
            pairs: later.iter().map(Vec::len).sum(),
            spare: Mutex::new(Vec::new()),
        }
    }

    /// `out += sum_j M_ij x_j` over every pair both ways: row `i`'s groups add
    /// `M_ij x_j` to `out_i` and `M_ji x_i` (the direction reversed) to `out_j`, [`LANES`]
    /// pairs at a time, where with `(f, t)` the source's force and torque
    /// `U = uf_i f + uf_ee e (e.f) + rot e x t`, `Omega = rot e x f + ot_i t + ot_ee e (e.t)`.
    fn add_product(&self, x: &[f64], out: &mut [f64]) {
        let rows = self.starts.len() - 1;
        let per_range = rows.div_ceil(PRODUCT_RANGES).max(1);
        let copies: Vec<Vec<f64>> = (0..PRODUCT_RANGES)
            .into_par_iter()
            .map(|range| {
                let spare = self
                    .spare
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .pop();
                let mut copy = spare.unwrap_or_default();
                copy.clear();
                copy.resize(x.len(), 0.0);
                let (first, last) = (
                    (range * per_range).min(rows),
                    ((range + 1) * per_range).min(rows),
                );
                // Compiled for the widest SIMD instructions the processor has (pulp's
                // run-time dispatch): a group's lanes become one register.
                pulp::Arch::new().dispatch(|| {
                    for i in first..last {
                        self.add_row(i, x, &mut copy);
                    }
                });
                copy
            })
            .collect();
        out.par_chunks_mut(FT_DOF * ROWS_PER_TASK)
            .enumerate()
            .for_each(|(task, y)| {
                let at = task * FT_DOF * ROWS_PER_TASK;
                for copy in &copies {
                    for (o, c) in y.iter_mut().zip(&copy[at..]) {
                        *o += c;
                    }
                }
            });
        let mut spare = self.spare.lock().unwrap_or_else(PoisonError::into_inner);
        spare.extend(copies);
        spare.truncate(PRODUCT_RANGES);
    }

    /// Row `i`'s pairs into `out` (see [`PairRows::add_product`]).
    #[inline(always)]
    fn add_row(&self, i: usize, x: &[f64], out: &mut [f64]) {
        let own: [f64; FT_DOF] = std::array::from_fn(|k| x[i * FT_DOF + k]);
        let mut lanes = [[0.0; LANES]; FT_DOF];
        for group in &self.groups[self.starts[i]..self.starts[i + 1]] {
            let loads: [[f64; LANES]; FT_DOF] = std::array::from_fn(|k| {
                std::array::from_fn(|l| x[group.neighbours[l] * FT_DOF + k])
            });
            let mut reverse = [[0.0; LANES]; FT_DOF];
            for l in 0..LANES {
                let c: [f64; 8] = std::array::from_fn(|k| group.coefficients[k][l]);
                let forward = directed_product(c, std::array::from_fn(|k| loads[k][l]));
                let [ex, ey, ez, ..] = c;
                let backward = directed_product([-ex, -ey, -ez, c[3], c[4], c[5], c[6], c[7]], own);
                for k in 0..FT_DOF {
                    lanes[k][l] += forward[k];
                    reverse[k][l] = backward[k];
                }
            }
            for (l, &j) in group.neighbours.iter().enumerate() {
                for (k, r) in reverse.iter().enumerate() {
                    out[j * FT_DOF + k] += r[l];
                }
            }
        }
        for (k, lane) in lanes.iter().enumerate() {
            out[i * FT_DOF + k] += lane.iter().sum::<f64>();
        }
    }
}

/// `M x` of one entry with [`RealPairFt::coefficients`] `c` and `x = [f, t]`.
#[inline(always)]
fn directed_product(c: [f64; 8], x: [f64; FT_DOF]) -> [f64; FT_DOF] {
    let [ex, ey, ez, uf_i, uf_ee, rot, ot_i, ot_ee] = c;
    let [fx, fy, fz, tx, ty, tz] = x;
    let e_f = ex * fx + ey * fy + ez * fz;
    let e_t = ex * tx + ey * ty + ez * tz;
    [
        uf_i * fx + uf_ee * e_f * ex + rot * (ey * tz - ez * ty),
        uf_i * fy + uf_ee * e_f * ey + rot * (ez * tx - ex * tz),
        uf_i * fz + uf_ee * e_f * ez + rot * (ex * ty - ey * tx),
        rot * (ey * fz - ez * fy) + ot_i * tx + ot_ee * e_t * ex,
        rot * (ez * fx - ex * fz) + ot_i * ty + ot_ee * e_t * ey,
        rot * (ex * fy - ey * fx) + ot_i * tz + ot_ee * e_t * ez,
    ]
}

impl RealSpace {
    /// Blocks for spheres at `positions` with splitting `xi` and cut-off `r_c`.
    pub fn new(cell: &PeriodicCell, positions: &[Vector3<f64>], xi: f64, r_c: f64) -> Self {
        let mut own = self_mobility_ft();
        let (uf, ot) = wave_self_ft(xi);
        for k in 0..3 {
            own[(k, k)] -= uf;
            own[(3 + k, 3 + k)] -= ot;
        }
        for n in cell.lattice_vectors(r_c).iter().skip(1) {
            add_real_ft(n, xi, &mut own);
        }
        let later = later_neighbours(cell, positions, r_c);
        if 2.0 * r_c <= cell.min_side() {
            return Self {
                pairs: PairBlocks::OneImage(PairRows::new(cell, positions, &later, xi)),
                own,
            };
        }
        let pairs: Vec<(usize, usize)> = later
            .iter()
            .enumerate()
            .flat_map(|(i, list)| list.iter().map(move |&j| (i, j)))
            .collect();
        let mut rows = vec![Vec::new(); positions.len()];
        scatter_in_order(
            &mut rows,
            &pairs,
            |&(i, j)| [i, j],
            |row, pair, &(i, j), slot| row.push(([j, i][slot], pair)),
        );
        let lattice = cell.lattice_vectors(r_c + 0.5 * cell.sides().norm());
        let blocks = pairs
            .par_iter()
            .map(|&(i, j)| {
                let r = cell.minimum_image(&(positions[i] - positions[j]));
                pair_block(&r, &lattice, xi, r_c)
            })
            .collect();
        Self {
            pairs: PairBlocks::Summed { blocks, rows },
            own,
        }
    }

    /// Number of neighbour pairs stored (each once, whatever the layout).
    pub fn blocks(&self) -> usize {
        match &self.pairs {
            PairBlocks::OneImage(rows) => rows.pairs,
            PairBlocks::Summed { blocks, .. } => blocks.len(),
        }
    }

    /// `out += M_real f` for grand vectors of 6 entries per sphere.
    pub fn apply_add(&self, f: &[f64], out: &mut [f64]) {
        if let PairBlocks::OneImage(rows) = &self.pairs {
            rows.add_product(f, out);
        }
        out.par_chunks_mut(FT_DOF * ROWS_PER_TASK)
            .enumerate()
            .for_each(|(task, y)| {
                for (k, y) in y.chunks_exact_mut(FT_DOF).enumerate() {
                    let i = task * ROWS_PER_TASK + k;
                    let mut acc = [0.0; FT_DOF];
                    add_block(&self.own, &f[i * FT_DOF..(i + 1) * FT_DOF], &mut acc);
                    if let PairBlocks::Summed { blocks, rows } = &self.pairs {
                        for &(j, pair) in &rows[i] {
                            let x = &f[j * FT_DOF..(j + 1) * FT_DOF];
                            match j < i {
                                false => add_block(&blocks[pair], x, &mut acc),
                                true => add_block_transposed(&blocks[pair], x, &mut acc),
                            }
                        }
                    }
                    for (o, a) in y.iter_mut().zip(acc) {
                        *o += a;
                    }
                }
            });
    }
}

/// `M_ij` for the minimum image `r = x_i - x_j`: the images `r + n` of `lattice` closer
/// than `r_c`.
fn pair_block(r: &Vector3<f64>, lattice: &[Vector3<f64>], xi: f64, r_c: f64) -> BlockFt {
    let mut block = BlockFt::zeros();
    for n in lattice {
        let d = r + n;
        if d.norm_squared() < r_c * r_c {
            add_real_ft(&d, xi, &mut block);
        }
    }
    block
}

fn add_block(block: &BlockFt, x: &[f64], acc: &mut [f64; FT_DOF]) {
    for q in 0..FT_DOF {
        let xq = x[q];
        for p in 0..FT_DOF {
            acc[p] += block[(p, q)] * xq;
        }
    }
}

/// `acc += B^T x`: column `p` of `B` (contiguous) against `x`.
fn add_block_transposed(block: &BlockFt, x: &[f64], acc: &mut [f64; FT_DOF]) {
    for (p, a) in acc.iter_mut().enumerate() {
        *a += block
            .column(p)
            .iter()
            .zip(x)
            .map(|(b, x)| b * x)
            .sum::<f64>();
    }
}

/// For every sphere `i` the later spheres `j > i` with some image closer than `r_c` (each
/// pair once): a periodic cell list when at least three cells of side `>= r_c` fit along
/// every axis (then `r_c <= L/3` and only the minimum image can be that close), otherwise
/// every pair. The cells per axis are at most `max(3, ceil(N^(1/3)))`, so the list has
/// `O(N)` bins whatever the cell side (larger cells only add candidates, never lose a
/// neighbour).
pub(crate) fn later_neighbours(
    cell: &PeriodicCell,
    positions: &[Vector3<f64>],
    r_c: f64,
) -> Vec<Vec<usize>> {
    let sides = cell.sides();
    let n = positions.len();
    let most = ((n as f64).cbrt().ceil() as usize).max(3);
    let counts: [usize; 3] = std::array::from_fn(|k| ((sides[k] / r_c).floor() as usize).min(most));
    if counts.iter().any(|&c| c < 3) {
        // Small cell: every pair, any image within r_c (the lattice is summed per block).
        let lattice = cell.lattice_vectors(r_c + 0.5 * sides.norm());
        return (0..n)
            .map(|i| {
                (i + 1..n)
                    .filter(|&j| {
                        let r = cell.minimum_image(&(positions[i] - positions[j]));
                        lattice.iter().any(|m| (r + m).norm() < r_c)
                    })
                    .collect()
            })
            .collect();
    }
    let key = |p: &Vector3<f64>| -> [usize; 3] {
        let w = cell.wrap(p);
        std::array::from_fn(|k| ((w[k] / sides[k] * counts[k] as f64) as usize).min(counts[k] - 1))
    };
    let index = |c: [usize; 3]| (c[0] * counts[1] + c[1]) * counts[2] + c[2];
    let mut bins: Vec<Vec<usize>> = vec![Vec::new(); counts.iter().product()];
    for (i, p) in positions.iter().enumerate() {
        bins[index(key(p))].push(i);
    }
    let rc2 = r_c * r_c;
    positions
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let c = key(p);
            let mut list = Vec::new();
            for dx in [counts[0] - 1, 0, 1] {
                for dy in [counts[1] - 1, 0, 1] {
                    for dz in [counts[2] - 1, 0, 1] {
                        let other = [
                            (c[0] + dx) % counts[0],
                            (c[1] + dy) % counts[1],
                            (c[2] + dz) % counts[2],
                        ];
                        for &j in &bins[index(other)] {
                            if j > i && cell.minimum_image(&(positions[j] - p)).norm_squared() < rc2
                            {
                                list.push(j);
                            }
                        }
                    }
                }
            }
            list
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::periodic::random_suspension;
    use crate::random::Rng;

    #[test]
    fn each_pair_stored_once_gives_the_product_of_both_blocks() {
        // Against every row's blocks made afresh from the minimum image of `x_i - x_j`
        // (their values are checked against the dense Ewald sum in `pme_tests`): `M_ji =
        // M_ij^T` must hold for the transposed read to be right (the `U <- T` blocks are
        // odd in `r`, so a plain copy would be wrong). The cell of side 12 keeps one image
        // per pair (`2 r_c <= L`, the direction-and-coefficients form), the one of side 10
        // sums the images of a pair (`6 x 6` blocks).
        let (xi, r_c) = (0.5, 5.5);
        for (side, one_image) in [(12.0, true), (10.0, false)] {
            let cell = PeriodicCell::cubic(side).unwrap();
            let x = random_suspension(30, &cell, 0.5, 4).unwrap();
            let real = RealSpace::new(&cell, &x, xi, r_c);
            assert_eq!(matches!(real.pairs, PairBlocks::OneImage(_)), one_image);
            let mut rng = Rng::new(3);
            let f: Vec<f64> = (0..6 * x.len())
                .map(|_| 2.0 * rng.uniform() - 1.0)
                .collect();
            let mut stored = vec![0.0; f.len()];
            real.apply_add(&f, &mut stored);
            let lattice = cell.lattice_vectors(r_c + 0.5 * cell.sides().norm());
            let lists = later_neighbours(&cell, &x, r_c);
            assert_eq!(real.blocks(), lists.iter().map(Vec::len).sum::<usize>());
            for i in 0..x.len() {
                let mut acc = [0.0; FT_DOF];
                add_block(&real.own, &f[6 * i..6 * i + 6], &mut acc);
                let earlier = (0..i).filter(|&j| lists[j].contains(&i));
                for j in earlier.chain(lists[i].iter().copied()) {
                    let r = cell.minimum_image(&(x[i] - x[j]));
                    add_block(
                        &pair_block(&r, &lattice, xi, r_c),
                        &f[6 * j..6 * j + 6],
                        &mut acc,
                    );
                }
                for (k, a) in acc.iter().enumerate() {
                    let got = stored[6 * i + k];
                    assert!(
                        (got - a).abs() < 1e-14 * a.abs().max(1.0),
                        "side {side}, {i} {k}: {got} {a}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_product_has_the_same_bits_on_any_number_of_threads() {
        // The pair rows add their transposed blocks to a fixed number of copies of the
        // result, summed in order (PRODUCT_RANGES), so one, two or three threads give the
        // same bits; 300 spheres fill every range.
        let cell = PeriodicCell::cubic(24.0).unwrap();
        let x = random_suspension(300, &cell, 0.5, 8).unwrap();
        let real = RealSpace::new(&cell, &x, 0.6, 5.0);
        assert!(matches!(real.pairs, PairBlocks::OneImage(_)));
        let mut rng = Rng::new(5);
        let f: Vec<f64> = (0..6 * x.len())
            .map(|_| 2.0 * rng.uniform() - 1.0)
            .collect();
        let product = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut out = vec![0.0; f.len()];
            pool.install(|| real.apply_add(&f, &mut out));
            out
        };
        let one = product(1);
        assert!(one.iter().any(|&v| v != 0.0));
        for threads in [2, 3] {
            assert!(product(threads) == one, "{threads} threads");
        }
    }
}
