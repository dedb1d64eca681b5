//! The coupled far-field + near-field mobility problem of rigid bodies in a periodic cell,
//! posed without `M^-1` so that it can be applied matrix-free.
//!
//! SD's body resistance is `Sigma^T (M^-1 + Delta) Sigma` (thesis eq. 4.6 projected on
//! the rigid bodies, eq. 4.8 with the external forces), with `M` the periodic far-field
//! mobility, `Delta = sum_pairs (R2B - R2B_inf)` the lubrication corrections and `Sigma`
//! the rigid map. Calling the far-field sphere forces `lambda = M^-1 Sigma xi` an unknown
//! gives the equivalent square system in `(lambda, xi)` (6 per sphere, 6 per body)
//!
//! ```text
//! [ M      -Sigma             ] [lambda]   [ 0     ]
//! [ Sigma^T  Sigma^T Delta Sigma ] [  xi  ] = [ F_ext ]
//! ```
//!
//! whose first row says `lambda = M^-1 Sigma xi` and whose second is then
//! `Sigma^T (M^-1 + Delta) Sigma xi = F_ext`. A product costs one product with `M`
//! ([`PeriodicOperator::apply`], PME), one with the sparse `Delta` and two with `Sigma`.
//! The matrix is nonsymmetric (the symmetric-indefinite form has `-M`), hence GMRES.

use super::near_field::PairCorrection;
use crate::periodic::PeriodicOperator;
use crate::rigid::RigidMap;
use crate::tensor::FT_DOF;
use rayon::prelude::*;

/// The sparse near-field corrections `Delta` with, for every sphere, the pairs it belongs
/// to, so that `Delta u` runs in parallel over spheres.
pub(crate) struct NearField {
    pairs: Vec<PairCorrection>,
    /// `(pair, slot)` for every sphere: slot 0 is the pair's `i`, 1 its `j`.
    memberships: Vec<Vec<(usize, usize)>>,
}

impl NearField {
    /// The corrections of `n_spheres` spheres (F/T blocks, `12 x 12`).
    pub fn new(pairs: Vec<PairCorrection>, n_spheres: usize) -> Self {
        let mut memberships = vec![Vec::new(); n_spheres];
        for (index, pair) in pairs.iter().enumerate() {
            memberships[pair.i].push((index, 0));
            memberships[pair.j].push((index, 1));
        }
        Self { pairs, memberships }
    }

    /// The pair corrections.
    pub fn pairs(&self) -> &[PairCorrection] {
        &self.pairs
    }

    /// `Delta u` for sphere velocities `u` (6 per sphere). A sphere paired with its own
    /// image gets both rows of the pair (both slots move with it).
    pub fn apply(&self, u: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; u.len()];
        out.par_chunks_mut(FT_DOF)
            .zip(self.memberships.par_iter())
            .for_each(|(row, memberships)| {
                for &(index, slot) in memberships {
                    let pair = &self.pairs[index];
                    for (column_slot, sphere) in [pair.i, pair.j].into_iter().enumerate() {
                        let v = &u[FT_DOF * sphere..FT_DOF * sphere + FT_DOF];
                        for (p, out) in row.iter_mut().enumerate() {
                            for (q, vq) in v.iter().enumerate() {
                                *out +=
                                    pair.block[(FT_DOF * slot + p, FT_DOF * column_slot + q)] * vq;
                            }
                        }
                    }
                }
            });
        out
    }
}

/// The operator of the coupled system on `x = [lambda, xi]`.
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

    /// `out = A x`: `[M lambda - Sigma xi, Sigma^T (lambda + Delta Sigma xi)]`.
    pub fn apply(&self, x: &[f64], out: &mut [f64]) {
        let spheres = self.rigid.nrows();
        let (lambda, xi) = x.split_at(spheres);
        let (velocity_rows, force_rows) = out.split_at_mut(spheres);
        self.mobility.apply(lambda, velocity_rows);
        let u = self.rigid.apply(xi);
        for (row, uk) in velocity_rows.iter_mut().zip(&u) {
            *row -= uk;
        }
        let mut force = self.near_field.apply(&u);
        for (f, l) in force.iter_mut().zip(lambda) {
            *f += l;
        }
        force_rows.copy_from_slice(&self.rigid.apply_transpose(&force));
    }
}
