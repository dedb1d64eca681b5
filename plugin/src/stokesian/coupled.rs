//! The coupled far-field + near-field mobility problem of rigid bodies in a periodic cell,
//! posed without `M^-1` so that it can be applied matrix-free.
//!
//! SD's body resistance is `Sigma^T (M^-1 + Delta) Sigma` (thesis eq. 4.6 projected on
//! the rigid bodies; eq. 4.8 with the external forces), with `M` the periodic far-field
//! mobility, `Delta = sum_pairs (R2B - R2B_inf)` the lubrication corrections and `Sigma`
//! the rigid map. With the total sphere forces `f` (6 per sphere) and the body velocities
//! `xi` (6 per body) as unknowns, and `u = Sigma xi`,
//!
//! ```text
//! [ M        -(I + M Delta) Sigma ] [ f  ]   [ 0     ]
//! [ Sigma^T   0                   ] [ xi ] = [ F_ext ]
//! ```
//!
//! The first row, `M (f - Delta u) = u`, says that the far field carries the part of the
//! force lubrication does not (`f - Delta u = M^-1 u`), so `f = (M^-1 + Delta) Sigma xi`;
//! the second, `Sigma^T f = F_ext`, is then `Sigma^T (M^-1 + Delta) Sigma xi = F_ext`.
//! This is the `(I + M Delta) u = M f` form of ASD (Sierou & Brady 2001) with the rigid
//! constraint as a saddle point (as in the rigid multiblob method, Usabiaga et al. 2016).
//! A product costs one product with `M` ([`PeriodicOperator::apply`], PME) on
//! `f - Delta u`, one with the sparse `Delta Sigma` ([`NearField::apply`]) and two with
//! `Sigma` (`u` and `Sigma^T f`).
//!
//! Why not `[[M, -Sigma], [Sigma^T, Sigma^T Delta Sigma]]` in the far-field forces
//! `lambda = M^-1 Sigma xi`, which is the same problem: that system has to invert `M`
//! even for bodies without lubrication, and `M`'s condition number grows with the cell
//! (its long-wave modes, CG needs 35 to 99 iterations from 250 to 10 000 spheres, see
//! `docs/performance.md`). Here a lone sphere's answer `xi = M F` needs only products
//! with `M`, and the preconditioner of [`super::coupled_preconditioner`] finds it in two
//! iterations whatever `M`'s spectrum.

use super::near_field::{near_field_corrections_at, LubricatedPair, NearFieldOptions};
use crate::mobility::Truncation;
use crate::periodic::PeriodicOperator;
use crate::rigid::RigidMap;
use crate::tensor::FT_DOF;
use crate::workers::scatter_in_order;
use nalgebra::{Matrix6, Vector6};
use rayon::prelude::*;

/// Pairs whose `12 x 12` blocks exist at once while [`NearField`] is built (18 MB).
const PAIRS_PER_BATCH: usize = 1 << 14;

/// The sparse near-field corrections `Delta`, which only ever act on rigid motions, held
/// as `Delta Sigma`: for every sphere `s` and every body `b` it has a lubricated partner
/// in, the `6 x 6` block `K_sb = sum over its pairs (s, t), t in b, of Delta_st Sigma_t`
/// ([`RigidMap::sphere_block`]), so that `Delta Sigma xi` costs one block per such
/// (sphere, body) instead of four per pair: a sphere of a 20-sphere aggregate has about 19
/// partners in 12 `a` but one or two bodies.
pub(crate) struct NearField {
    /// Pairs lubricated (images included).
    pair_count: usize,
    /// `(body, K_sb)` for every sphere `s`.
    rigid_blocks: Vec<Vec<(usize, Matrix6<f64>)>>,
}

impl NearField {
    /// The corrections (F/T blocks, `12 x 12`) of the lubricated `pairs` (`(i, j, d,
    /// same body)`, [`super::boundary::lubrication_pairs`]) of the spheres of `rigid`,
    /// folded into the blocks `K_sb`. The pairs' blocks are made [`PAIRS_PER_BATCH`] at a
    /// time and not kept: all at once they would be the peak memory of a large cell.
    pub fn new(pairs: &[LubricatedPair], options: &NearFieldOptions, rigid: &RigidMap) -> Self {
        Self::in_batches(pairs, options, rigid, PAIRS_PER_BATCH)
    }

    /// [`Self::new`] with `batch` pairs at a time.
    fn in_batches(
        pairs: &[LubricatedPair],
        options: &NearFieldOptions,
        rigid: &RigidMap,
        batch: usize,
    ) -> Self {
        let body_of = rigid.body_of();
        let mut rigid_blocks: Vec<Vec<(usize, Matrix6<f64>)>> = vec![Vec::new(); body_of.len()];
        for batch in pairs.chunks(batch) {
            // Per pair, in the order they are added: rows of `i` then of `j` (a sphere
            // paired with its own image gets all four, both slots move with it), each
            // against the columns of `i` then of `j`.
            let folded: Vec<[(usize, usize, Matrix6<f64>); 4]> =
                near_field_corrections_at(batch, options, Truncation::Ft)
                    .par_iter()
                    .map(|pair| {
                        let spheres = [pair.i, pair.j];
                        std::array::from_fn(|entry| {
                            let (slot, column_slot) = (entry / 2, entry % 2);
                            let t = spheres[column_slot];
                            let block = pair
                                .ft
                                .fixed_view::<6, 6>(FT_DOF * slot, FT_DOF * column_slot)
                                * rigid.sphere_block(t);
                            (spheres[slot], body_of[t], block)
                        })
                    })
                    .collect();
            scatter_in_order(
                &mut rigid_blocks,
                &folded,
                |entries| entries.map(|(s, _, _)| s),
                |blocks, _, entries, slot| {
                    let (_, body, block) = entries[slot];
                    match blocks.iter_mut().find(|(b, _)| *b == body) {
                        Some((_, sum)) => *sum += block,
                        None => blocks.push((body, block)),
                    }
                },
            );
        }
        Self {
            pair_count: pairs.len(),
            rigid_blocks,
        }
    }

    /// Pairs lubricated (images included).
    pub fn pair_count(&self) -> usize {
        self.pair_count
    }

    /// `Sigma_b^T Delta_bb Sigma_b` of every body `b`, the lubrication between its own
    /// spheres in its friction: `sum over s in b of Sigma_s^T K_sb`.
    pub fn body_resistances(&self, rigid: &RigidMap) -> Vec<Matrix6<f64>> {
        let mut resistances = vec![Matrix6::zeros(); rigid.ncols() / 6];
        for (s, blocks) in self.rigid_blocks.iter().enumerate() {
            let body = rigid.body_of()[s];
            if let Some((_, block)) = blocks.iter().find(|(b, _)| *b == body) {
                resistances[body] += rigid.sphere_block(s).transpose() * block;
            }
        }
        resistances
    }

    /// `Delta Sigma xi` for body velocities `xi` (6 per body; 6 per sphere out).
    pub fn apply(&self, xi: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; FT_DOF * self.rigid_blocks.len()];
        out.par_chunks_mut(FT_DOF)
            .zip(self.rigid_blocks.par_iter())
            .for_each(|(row, blocks)| {
                let mut sum = Vector6::zeros();
                for (body, block) in blocks {
                    sum += block * Vector6::from_column_slice(&xi[6 * body..6 * body + 6]);
                }
                row.copy_from_slice(sum.as_slice());
            });
        out
    }
}

/// The operator of the coupled system on `x = [f, xi]`.
pub(crate) struct CoupledProblem {
    pub mobility: PeriodicOperator,
    pub rigid: RigidMap,
    pub near_field: NearField,
}

impl CoupledProblem {
    /// Unknowns: 6 per sphere and 6 per body.
    pub fn len(&self) -> usize {
        self.rigid.nrows() + self.rigid.ncols()
    }

    /// `out = A x`: `[M (f - Delta u) - u, Sigma^T f]` with `u = Sigma xi`.
    pub fn apply(&self, x: &[f64], out: &mut [f64]) {
        let spheres = self.rigid.nrows();
        let (f, xi) = x.split_at(spheres);
        let (velocity_rows, force_rows) = out.split_at_mut(spheres);
        let u = self.rigid.apply(xi);
        let mut far = self.near_field.apply(xi);
        for (g, fk) in far.iter_mut().zip(f) {
            *g = fk - *g;
        }
        self.mobility.apply(&far, velocity_rows);
        for (row, uk) in velocity_rows.iter_mut().zip(&u) {
            *row -= uk;
        }
        force_rows.copy_from_slice(&self.rigid.apply_transpose(f));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::periodic::PeriodicCell;
    use crate::stokesian::boundary::lubrication_pairs;
    use crate::stokesian::near_field::PairCorrection;
    use nalgebra::{SVector, Vector3};

    /// A touching doublet, a sphere near it and a lone sphere in a cell of side 4.5: the
    /// 5 `a` cut-off pairs each sphere with its own images too (the doublet along `x`
    /// with its own image at gap 0.4).
    fn scene() -> (Vec<LubricatedPair>, Vec<PairCorrection>, RigidMap) {
        let cell = PeriodicCell::cubic(4.5).unwrap();
        let positions = [
            Vector3::new(1.0, 1.0, 1.0),
            Vector3::new(3.1, 1.0, 1.0),
            Vector3::new(1.3, 3.3, 1.2),
            Vector3::new(2.6, 2.2, 3.4),
        ];
        let body_of = [0, 0, 1, 2];
        let centres = [
            Vector3::new(2.05, 1.0, 1.0),
            positions[2],
            positions[3] + Vector3::new(0.1, -0.2, 0.3),
        ];
        let pairs = lubrication_pairs(&cell, &positions, &body_of, 5.0, |_| true);
        let corrections =
            near_field_corrections_at(&pairs, &NearFieldOptions::default(), Truncation::Ft);
        let rigid = RigidMap::new(&positions, &body_of, &centres, FT_DOF);
        (pairs, corrections, rigid)
    }

    #[test]
    fn delta_sigma_by_sphere_and_body_is_the_pairwise_product() {
        let (geometry, pairs, rigid) = scene();
        let body_of = rigid.body_of().to_vec();
        assert!(
            pairs.iter().any(|p| p.i == p.j),
            "a sphere with its own image"
        );
        assert!(pairs.iter().any(|p| body_of[p.i] != body_of[p.j]), "bodies");
        let xi: Vec<f64> = (0..18).map(|k| ((k * 7 % 11) as f64 - 5.0) / 3.0).collect();
        let u = rigid.apply(&xi);
        let mut pairwise = vec![0.0; u.len()];
        for pair in &pairs {
            let both = SVector::<f64, 12>::from_fn(|r, _| match r < FT_DOF {
                true => u[FT_DOF * pair.i + r],
                false => u[FT_DOF * pair.j + r - FT_DOF],
            });
            let f = pair.ft * both;
            for r in 0..FT_DOF {
                pairwise[FT_DOF * pair.i + r] += f[r];
                pairwise[FT_DOF * pair.j + r] += f[FT_DOF + r];
            }
        }
        let count = pairs.len();
        let near = NearField::new(&geometry, &NearFieldOptions::default(), &rigid);
        assert_eq!(near.pair_count(), count);
        let blocks = near.apply(&xi);
        // Batches change nothing: each sphere's blocks are summed in the pairs' order.
        let batched = NearField::in_batches(&geometry, &NearFieldOptions::default(), &rigid, 2);
        assert_eq!(batched.apply(&xi), blocks);
        let scale = pairwise.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(scale > 0.1, "{scale}");
        for (a, b) in blocks.iter().zip(&pairwise) {
            // Reassociated sums of a few dozen terms: rounding only.
            assert!((a - b).abs() < 1e-13 * scale, "{a} {b}");
        }
    }

    #[test]
    fn body_resistances_are_the_projected_pairs_within_each_body() {
        let (geometry, pairs, rigid) = scene();
        let body_of = rigid.body_of().to_vec();
        let mut projected = vec![Matrix6::zeros(); 3];
        for pair in &pairs {
            for (sa, a) in [pair.i, pair.j].into_iter().enumerate() {
                for (sb, b) in [pair.i, pair.j].into_iter().enumerate() {
                    if body_of[a] == body_of[b] {
                        let block = pair.ft.fixed_view::<6, 6>(FT_DOF * sa, FT_DOF * sb);
                        projected[body_of[a]] += rigid.project_pair_block(a, b, &block);
                    }
                }
            }
        }
        let near = NearField::new(&geometry, &NearFieldOptions::default(), &rigid);
        for (body, (a, b)) in near
            .body_resistances(&rigid)
            .iter()
            .zip(&projected)
            .enumerate()
        {
            let scale = b.abs().max();
            assert!(scale > 0.0, "body {body} is lubricated (its own images)");
            assert!((a - b).abs().max() < 1e-13 * scale, "body {body}: {a} {b}");
            assert!((a - a.transpose()).abs().max() < 1e-12 * scale, "symmetric");
        }
    }
}
