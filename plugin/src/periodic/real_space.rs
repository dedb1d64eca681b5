//! The real-space part of the periodic mobility as a sparse block operator: for every
//! sphere the blocks of the neighbours within `r_c`, found by a cell list (`O(N)` for
//! bounded density), plus its own block (isolated sphere, its images, minus the wave
//! part's self-interaction). A pair's block is stored once, for `i < j`, and read
//! transposed by the row of `j`; rows are independent, so the product runs in parallel
//! over spheres. Where `r_c <= L/2` along every axis only one image of a pair is that
//! close, and its block is kept as a direction and five coefficients
//! ([`RealPairFt`]: a quarter of the `6 x 6` block's bytes, which the product, bound by
//! memory traffic, reads once per iteration); in smaller cells the images' blocks are
//! summed into a `6 x 6` block.

use nalgebra::Vector3;
use rayon::prelude::*;

use super::cell::PeriodicCell;
use super::kernels::{add_real_ft, wave_self_ft, RealPairFt};
use crate::mobility::{self_mobility_ft, BlockFt};
use crate::tensor::FT_DOF;
use crate::workers::scatter_in_order;

/// Neighbour blocks, one per pair: the grand mobility is symmetric, `M_ji = M_ij^T`.
pub struct RealSpace {
    /// `M_ij` of every neighbour pair `i < j`.
    pairs: PairBlocks,
    /// `rows[i]` = `(j, pair)` over neighbours `j != i`: `M_ij` is block `pair` for
    /// `j > i` and its transpose for `j < i`.
    rows: Vec<Vec<(usize, usize)>>,
    /// Own block of every sphere (the same for all).
    own: BlockFt,
}

/// The stored blocks of the neighbour pairs.
enum PairBlocks {
    /// One image per pair (`r_c <= L/2` along every axis).
    OneImage(Vec<RealPairFt>),
    /// Every image closer than `r_c` summed.
    Summed(Vec<BlockFt>),
}

/// A stored pair block: `acc += M_ij x`, or `M_ij^T x` when `transposed`.
trait PairBlock: Sync {
    fn add_product(&self, x: &[f64], transposed: bool, acc: &mut [f64; FT_DOF]);
}

impl PairBlock for RealPairFt {
    fn add_product(&self, x: &[f64], transposed: bool, acc: &mut [f64; FT_DOF]) {
        RealPairFt::add_product(self, x, transposed, acc);
    }
}

impl PairBlock for BlockFt {
    fn add_product(&self, x: &[f64], transposed: bool, acc: &mut [f64; FT_DOF]) {
        match transposed {
            false => add_block(self, x, acc),
            true => add_block_transposed(self, x, acc),
        }
    }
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
        let pairs: Vec<(usize, usize)> = later_neighbours(cell, positions, r_c)
            .iter()
            .enumerate()
            .flat_map(|(i, list)| list.iter().map(move |&j| (i, j)))
            .collect();
        let image = |&(i, j): &(usize, usize)| cell.minimum_image(&(positions[i] - positions[j]));
        let blocks = if 2.0 * r_c <= cell.min_side() {
            PairBlocks::OneImage(
                pairs
                    .par_iter()
                    .map(|p| RealPairFt::new(&image(p), xi))
                    .collect(),
            )
        } else {
            let lattice = cell.lattice_vectors(r_c + 0.5 * cell.sides().norm());
            PairBlocks::Summed(
                pairs
                    .par_iter()
                    .map(|p| pair_block(&image(p), &lattice, xi, r_c))
                    .collect(),
            )
        };
        let mut rows = vec![Vec::new(); positions.len()];
        scatter_in_order(
            &mut rows,
            &pairs,
            |&(i, j)| [i, j],
            |row, pair, &(i, j), slot| row.push(([j, i][slot], pair)),
        );
        Self {
            pairs: blocks,
            rows,
            own,
        }
    }

    /// Number of stored neighbour blocks (one per pair).
    pub fn blocks(&self) -> usize {
        match &self.pairs {
            PairBlocks::OneImage(pairs) => pairs.len(),
            PairBlocks::Summed(blocks) => blocks.len(),
        }
    }

    /// `out += M_real f` for grand vectors of 6 entries per sphere.
    pub fn apply_add(&self, f: &[f64], out: &mut [f64]) {
        match &self.pairs {
            PairBlocks::OneImage(pairs) => self.apply_add_with(pairs, f, out),
            PairBlocks::Summed(blocks) => self.apply_add_with(blocks, f, out),
        }
    }

    fn apply_add_with(&self, blocks: &[impl PairBlock], f: &[f64], out: &mut [f64]) {
        out.par_chunks_mut(FT_DOF)
            .zip(self.rows.par_iter())
            .enumerate()
            .for_each(|(i, (y, row))| {
                let mut acc = [0.0; FT_DOF];
                add_block(&self.own, &f[i * FT_DOF..(i + 1) * FT_DOF], &mut acc);
                for &(j, pair) in row {
                    let x = &f[j * FT_DOF..(j + 1) * FT_DOF];
                    blocks[pair].add_product(x, j < i, &mut acc);
                }
                for (o, a) in y.iter_mut().zip(acc) {
                    *o += a;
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
}
