//! Near field: the pairwise lubrication correction `R2B - R2B_inf` of Stokesian Dynamics
//! (thesis eq. 4.6; Durlofsky, Brady & Bossis 1987).
//!
//! `R2B` is the exact two-sphere resistance ([`crate::lubrication::pair_resistance`]);
//! `R2B_inf` is what the inverted far-field mobility already holds for that pair alone, the
//! inverse of the two-sphere grand mobility. Their difference decays quickly with distance,
//! so it is added only for pairs closer than a cutoff (see [`NearFieldOptions`]).

use crate::dense::spd_inverse;
use crate::lubrication::pair_resistance;
use crate::mobility::{pair_mobility_ft, pair_mobility_fts, self_mobility_fts, Truncation};
use nalgebra::{DMatrix, SMatrix, Vector3};
use rayon::prelude::*;

/// Default lubrication cutoff (centre distance, units of `a`) of the F/T/S truncation.
/// The largest entry of `R2B - R2B_inf` decays as `6.6 s^-6` (2.7e-5 at `s = 8`); on the
/// 64-sphere example aggregate the drag differs from the uncut value by 5.5e-4 relative
/// (see `docs/physics.md`).
pub const FTS_CUTOFF: f64 = 8.0;

/// Default lubrication cutoff of the F/T truncation. Its far field misses the stresslets,
/// so `R2B - R2B_inf` decays only as `3.8 s^-4` (1.8e-4 at `s = 12`).
pub const FT_CUTOFF: f64 = 12.0;

/// Where the near-field correction is applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearFieldOptions {
    /// Pairs with centre distance `r < cutoff` (units of `a`) get `R2B - R2B_inf`;
    /// `None`: [`FTS_CUTOFF`] or [`FT_CUTOFF`] by truncation.
    pub cutoff: Option<f64>,
    /// Smallest surface gap (units of `a`) at which `R2B` of two spheres of one rigid body
    /// is evaluated; touching spheres of a body are evaluated at this gap. The rigid
    /// projection of `R2B` is regular at contact, so results converge as it goes to zero.
    pub intra_body_min_gap: f64,
}

impl Default for NearFieldOptions {
    fn default() -> Self {
        Self {
            cutoff: None,
            intra_body_min_gap: 1e-6,
        }
    }
}

impl NearFieldOptions {
    /// The cutoff in force for `truncation`.
    pub fn cutoff_for(&self, truncation: Truncation) -> f64 {
        self.cutoff.unwrap_or(match truncation {
            Truncation::Fts => FTS_CUTOFF,
            Truncation::Ft => FT_CUTOFF,
        })
    }
}

/// The correction for one pair `(i, j)`: a `2 dof x 2 dof` matrix over
/// `[sphere i, sphere j]` in the generalised ordering of [`crate::tensor`].
#[derive(Debug, Clone)]
pub struct PairCorrection {
    /// First sphere.
    pub i: usize,
    /// Second sphere.
    pub j: usize,
    /// `R2B - R2B_inf` for the pair.
    pub block: DMatrix<f64>,
}

/// What the far field already holds for a pair alone, which the near field replaces by the
/// exact two-sphere resistance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PairFarField {
    /// `R2B_inf`, the inverted two-sphere grand mobility of the `rpy`/`sd` models.
    Grand(Truncation),
    /// `Z_L`, the two-sphere F/T friction of the multipole rung at order `L`
    /// ([`crate::multipole::two_sphere_friction`]).
    Multipole(usize),
}

impl From<Truncation> for PairFarField {
    fn from(truncation: Truncation) -> Self {
        PairFarField::Grand(truncation)
    }
}

/// `R2B(d_eval) - far(d)` for spheres at `x1` and `x2 = x1 + d`, where `d_eval` is `d`
/// stretched to surface gap `min_gap` if the spheres are closer (`min_gap = 0`: no stretch)
/// and `far` the pair's far-field resistance (`R2B_inf` for SD, `Z_L` for the multipole
/// rung, whose correction is F/T, 12 x 12).
pub fn pair_correction(
    d: &Vector3<f64>,
    min_gap: f64,
    far: impl Into<PairFarField>,
) -> DMatrix<f64> {
    let r = d.norm();
    let d_eval = if r - 2.0 < min_gap {
        d * ((2.0 + min_gap) / r)
    } else {
        *d
    };
    let exact = pair_resistance(&d_eval);
    let truncation = match far.into() {
        PairFarField::Grand(truncation) => truncation,
        PairFarField::Multipole(order) => {
            let multipole = crate::multipole::two_sphere_friction(order, d);
            let slot = |a: usize| 11 * (a / 6) + a % 6;
            return DMatrix::from_fn(12, 12, |a, b| exact[(slot(a), slot(b))] - multipole[(a, b)]);
        }
    };
    let dof = truncation.dof();
    // Generalised indices of the kept unknowns inside the 22x22 F/T/S pair matrix.
    let keep: Vec<usize> = (0..2)
        .flat_map(|s| (0..dof).map(move |k| 11 * s + k))
        .collect();
    let far_inverse = match truncation {
        Truncation::Fts => DMatrix::from_column_slice(
            22,
            22,
            two_sphere_far_resistance::<11, 22>(&pair_mobility_fts(&-d)).as_slice(),
        ),
        Truncation::Ft => DMatrix::from_column_slice(
            12,
            12,
            two_sphere_far_resistance::<6, 12>(&pair_mobility_ft(&-d)).as_slice(),
        ),
    };
    DMatrix::from_fn(2 * dof, 2 * dof, |a, b| {
        exact[(keep[a], keep[b])] - far_inverse[(a, b)]
    })
}

/// `R2B_inf`, the inverse of the two-sphere grand mobility `[[M_self, M_12], [M_21, M_self]]`
/// (`D` unknowns per sphere, `D2 = 2 D`), where `M_12 = M(x_1 - x_2)` and `M_21 = M_12^T`.
fn two_sphere_far_resistance<const D: usize, const D2: usize>(
    m12: &SMatrix<f64, D, D>,
) -> SMatrix<f64, D2, D2> {
    debug_assert_eq!(D2, 2 * D);
    let self_block = self_mobility_fts();
    let far = SMatrix::<f64, D2, D2>::from_fn(|a, b| match (a < D, b < D) {
        (true, false) => m12[(a, b - D)],
        (false, true) => m12[(b, a - D)],
        (true, true) => self_block[(a, b)],
        (false, false) => self_block[(a - D, b - D)],
    });
    spd_inverse(&far).expect("the two-sphere grand mobility is positive definite for r >= 2")
}

/// Corrections for the given pairs (in parallel), with intra-body pairs
/// (`same_body(i, j)`) floored at the option's minimum gap.
pub fn near_field_corrections(
    positions: &[Vector3<f64>],
    pairs: &[(usize, usize)],
    same_body: impl Fn(usize, usize) -> bool + Sync,
    options: &NearFieldOptions,
    far: impl Into<PairFarField>,
) -> Vec<PairCorrection> {
    let pairs: Vec<_> = pairs
        .iter()
        .map(|&(i, j)| (i, j, positions[j] - positions[i], same_body(i, j)))
        .collect();
    near_field_corrections_at(&pairs, options, far)
}

/// As `near_field_corrections` for pairs `(i, j, d, same_body)` given with their
/// displacement `d = x_j - x_i` (in a periodic cell: to any image of `j`, and `i = j` for
/// a sphere and one of its images) and whether the two spheres belong to one rigid body
/// (not to a body and its image).
pub fn near_field_corrections_at(
    pairs: &[(usize, usize, Vector3<f64>, bool)],
    options: &NearFieldOptions,
    far: impl Into<PairFarField>,
) -> Vec<PairCorrection> {
    let far = far.into();
    pairs
        .par_iter()
        .map(|&(i, j, d, same_body)| {
            let min_gap = if same_body {
                options.intra_body_min_gap
            } else {
                0.0
            };
            PairCorrection {
                i,
                j,
                block: pair_correction(&d, min_gap, far),
            }
        })
        .collect()
}
