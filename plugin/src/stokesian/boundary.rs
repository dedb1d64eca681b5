//! The fluid's boundary for Stokesian Dynamics: unbounded, or a periodic cell (DESIGN
//! section 3, rung 4), and what a periodic scene needs before the SD operator is built:
//! bodies made whole across the boundary, overlaps by minimum image, the periodic far field
//! (dense Ewald sum, [`crate::periodic`], in the model's truncation: F/T or F/T/S) and
//! lubrication pairs by minimum image.
//!
//! # Cell size (thesis 8.1)
//!
//! A body in a periodic cell is one of an infinite array of replicas hindering each other:
//! its drag rises by about `2.84 F / L` over free space (Hasimoto 1959). The thesis found the
//! settling *behaviour* (orientation, path) independent of the cell once the side exceeds
//! `3 l_max` (`l_max` the body's overall length), and spheres interacting across the
//! boundary below that; absolute drags needed `10-20 l_max`. So: a side below `3 l_max` of
//! a multi-sphere body is a warning (the numbers are those of the periodic array, correct
//! as such); a body as long as the cell is an error (it would touch its own images and its
//! unwrapping is ambiguous), and so is any overlap through the boundary.

use super::near_field::{LubricatedPair, NearFieldOptions};
use super::system::SdError;
use crate::characterize::longest_distance;
use crate::geometry::{Configuration, INTRA_BODY_OVERLAP_TOLERANCE};
use crate::mobility::Truncation;
use crate::periodic::{
    choose_parameters_for, later_neighbours, EwaldInfo, EwaldSum, PeriodicCell, PeriodicError,
};
use faer::Mat;
use nalgebra::Vector3;

/// Default largest error of a periodic mobility entry (units of the isolated-sphere
/// mobility) when none is asked for.
pub const DEFAULT_EWALD_TOLERANCE: f64 = 1e-8;

/// The fluid's boundary.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Boundary {
    /// Unbounded fluid at rest at infinity.
    #[default]
    Free,
    /// A periodic cell; velocities relative to the cell-averaged suspension velocity.
    Periodic {
        /// The cell.
        cell: PeriodicCell,
        /// Largest error of a far-field mobility entry the Ewald sum may leave.
        tolerance: f64,
    },
}

/// A periodic scene made ready for the SD operator.
pub(crate) struct PeriodicScene {
    /// Positions with every body whole (rigid-body arms are taken from these).
    pub positions: Vec<Vector3<f64>>,
    /// Body centres of the whole bodies.
    pub centres: Vec<Vector3<f64>>,
    /// The dense periodic grand mobility.
    pub mobility: Mat<f64>,
    /// What the Ewald sum did.
    pub ewald: EwaldInfo,
    /// Lubrication pairs `(i, j, d, same_body)`: sphere `i` and the image of `j` at
    /// `x_i + d` (`i = j` for a sphere and its own image, one of each `{n, -n}`).
    pub pairs: Vec<LubricatedPair>,
    /// Warnings (cell small against a body).
    pub warnings: Vec<String>,
}

/// Unwraps, checks and sums a periodic scene. Lubrication pairs are every sphere and every
/// image of another sphere (or of itself) closer than the cut-off; `lubricate(same_body)`
/// says whether such a pair gets the correction (`same_body`: two spheres of one body,
/// not of a body and its image).
pub(crate) fn periodic_scene(
    config: &Configuration,
    cell: &PeriodicCell,
    tolerance: f64,
    truncation: Truncation,
    near_field: &NearFieldOptions,
    lubricate: impl Fn(bool) -> bool,
) -> Result<PeriodicScene, SdError> {
    let body_of = config.body_of();
    let PeriodicBodies {
        positions,
        centres,
        warnings,
    } = periodic_bodies(config, cell)?;
    let parameters = choose_parameters_for(cell, tolerance, None, truncation)?;
    let sum = EwaldSum::new(*cell, parameters);
    let mobility = match truncation {
        Truncation::Ft => sum.dense_ft(&positions),
        Truncation::Fts => sum.dense_fts(&positions)?,
    };
    let cutoff = near_field.cutoff_for(truncation);
    let pairs = lubrication_pairs(cell, &positions, body_of, cutoff, lubricate);
    Ok(PeriodicScene {
        positions,
        centres,
        mobility,
        ewald: sum.info(),
        pairs,
        warnings,
    })
}

/// The bodies of a periodic scene made whole and checked.
pub(crate) struct PeriodicBodies {
    /// Positions with every body whole (rigid-body arms are taken from these).
    pub positions: Vec<Vector3<f64>>,
    /// Body centres of the whole bodies.
    pub centres: Vec<Vector3<f64>>,
    /// Warnings (cell small against a body).
    pub warnings: Vec<String>,
}

/// Makes every body whole by minimum image, refuses bodies as long as the cell and
/// overlaps through the boundary, and warns about cells below `3 l_max` (thesis 8.1).
pub(crate) fn periodic_bodies(
    config: &Configuration,
    cell: &PeriodicCell,
) -> Result<PeriodicBodies, PeriodicError> {
    let body_of = config.body_of();
    let positions = cell.unwrap_bodies(config.positions(), body_of);
    let mut members: Vec<Vec<Vector3<f64>>> = vec![Vec::new(); config.n_bodies()];
    for (p, &b) in positions.iter().zip(body_of) {
        members[b].push(*p);
    }
    let mut warnings = Vec::new();
    let mut centres = Vec::with_capacity(members.len());
    for (body, members) in members.iter().enumerate() {
        centres.push(members.iter().sum::<Vector3<f64>>() / members.len() as f64);
        for axis in 0..3 {
            let (lo, hi) = members.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
                (lo.min(p[axis]), hi.max(p[axis]))
            });
            let extent = hi - lo + 2.0;
            if extent >= cell.sides()[axis] {
                return Err(PeriodicError::BodyLargerThanCell {
                    body,
                    extent,
                    side: cell.sides()[axis],
                });
            }
        }
        if members.len() > 1 {
            let l_max = longest_distance(members).length + 2.0;
            if cell.min_side() < 3.0 * l_max {
                warnings.push(format!(
                    "cell side {:.3} a is below 3 l_max = {:.3} a of body {body}: its periodic images hinder it (thesis 8.1); use a cell of 10-20 l_max for drags close to free space",
                    cell.min_side(),
                    3.0 * l_max
                ));
            }
        }
    }
    cell.check_overlaps(&positions, body_of, INTRA_BODY_OVERLAP_TOLERANCE)?;
    Ok(PeriodicBodies {
        positions,
        centres,
        warnings,
    })
}

/// Lubrication pairs `(i, j, d, same_body)` of whole-body `positions`: every sphere and
/// every image of another sphere (or of itself) closer than `cutoff`, where
/// `lubricate(same_body)` says whether such a pair gets the correction. When every side is
/// at least `3 cutoff` only minimum images can be that close and a periodic cell list
/// finds them in `O(N)`; otherwise every pair and lattice image is scanned.
pub(crate) fn lubrication_pairs(
    cell: &PeriodicCell,
    positions: &[Vector3<f64>],
    body_of: &[usize],
    cutoff: f64,
    lubricate: impl Fn(bool) -> bool,
) -> Vec<LubricatedPair> {
    let mut pairs = Vec::new();
    if !(lubricate(true) || lubricate(false)) {
        return pairs;
    }
    // One body's own pair is the unwrapped one; any other is an image.
    let own = |i: usize, j: usize, d: &Vector3<f64>| {
        body_of[i] == body_of[j] && i != j && (d - (positions[j] - positions[i])).norm() < 1e-9
    };
    if cell.min_side() >= 3.0 * cutoff {
        for (i, list) in later_neighbours(cell, positions, cutoff).iter().enumerate() {
            for &j in list {
                let d = cell.minimum_image(&(positions[j] - positions[i]));
                let own = own(i, j, &d);
                if lubricate(own) {
                    pairs.push((i, j, d, own));
                }
            }
        }
        return pairs;
    }
    let lattice = cell.lattice_vectors(cutoff + cell.sides().norm());
    for i in 0..positions.len() {
        for j in i..positions.len() {
            // The image of j nearest to i, then all others within the cut-off.
            let base = positions[i] + cell.minimum_image(&(positions[j] - positions[i]));
            for n in &lattice {
                let d = base + n - positions[i];
                if i == j && !first_of_pair(n) {
                    continue;
                }
                let own = own(i, j, &d);
                if d.norm() < cutoff && lubricate(own) {
                    pairs.push((i, j, d, own));
                }
            }
        }
    }
    pairs
}

/// Whether the lattice vector `n != 0` is the representative of `{n, -n}` (first non-zero
/// component positive); `false` for `n = 0`.
fn first_of_pair(n: &Vector3<f64>) -> bool {
    n.iter().find(|c| **c != 0.0).is_some_and(|c| *c > 0.0)
}
