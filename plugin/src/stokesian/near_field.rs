//! Near field: the pairwise lubrication correction `R2B - R2B_inf` of Stokesian Dynamics
//! (thesis eq. 4.6; Durlofsky, Brady & Bossis 1987).
//!
//! `R2B` is the exact two-sphere resistance ([`crate::lubrication::pair_resistance`]);
//! `R2B_inf` is what the inverted far-field mobility already holds for that pair alone, the
//! inverse of the two-sphere grand mobility. Their difference decays quickly with distance,
//! so it is added only for pairs closer than a cutoff (see [`NearFieldOptions`]). For equal
//! spheres it is 22 scalar functions of the centre distance times tensors of the pair
//! direction; by default the functions come from the tables of [`CorrectionTable`] and
//! only the tensors are formed per pair ([`PairEvaluation`]).

use super::correction_table::{two_sphere_far_resistance, CorrectionTable};
use crate::lubrication::{
    pair_ft_matrix_from_scalars, pair_matrix_from_scalars, pair_resistance, ResistanceScalars,
};
use crate::mobility::{pair_mobility_ft, pair_mobility_fts, Truncation};
use crate::tensor::FT_DOF;
use nalgebra::{DMatrix, SMatrix, Vector3};
use rayon::prelude::*;
use std::sync::OnceLock;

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
    /// How each pair's correction is evaluated (default: from the tables).
    pub evaluation: PairEvaluation,
}

impl Default for NearFieldOptions {
    fn default() -> Self {
        Self {
            cutoff: None,
            intra_body_min_gap: 1e-6,
            evaluation: PairEvaluation::Tabulated,
        }
    }
}

/// How a pair correction `R2B - R2B_inf` of the `rpy`/`sd` models is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PairEvaluation {
    /// From the scalar tables of [`CorrectionTable`] (the direct route where they do not
    /// reach): the same numbers to 1e-12, a few table look-ups per pair.
    Tabulated,
    /// Directly: the remainder series of `R2B` and the inverse of the 22x22 two-sphere
    /// mobility for every pair (the reference the tables are tested against).
    Direct,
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

/// The correction for one pair `(i, j)`, over `[sphere i, sphere j]` in the generalised
/// ordering of [`crate::tensor`]: its F/T part always at hand (what rigid projections and
/// F/T models read), the whole `2 dof x 2 dof` matrix on demand ([`Self::matrix`]).
#[derive(Debug, Clone)]
pub struct PairCorrection {
    /// First sphere.
    pub i: usize,
    /// Second sphere.
    pub j: usize,
    /// The F/T part of `R2B - R2B_inf`: rows `[F_i, T_i, F_j, T_j]`, columns
    /// `[U_i, Omega_i, U_j, Omega_j]`.
    pub ft: SMatrix<f64, 12, 12>,
    source: WholeCorrection,
    /// The whole matrix, assembled on its first use.
    whole: OnceLock<DMatrix<f64>>,
}

/// Where the whole matrix of a [`PairCorrection`] comes from.
#[derive(Debug, Clone)]
enum WholeCorrection {
    /// F/T only: the whole matrix is `ft`.
    FtOnly,
    /// F/T/S from the tables: the unit pair direction and the 22 scalars.
    Tensor(Vector3<f64>, ResistanceScalars),
    /// Evaluated directly (F/T/S, 22 x 22).
    Direct(DMatrix<f64>),
}

impl PairCorrection {
    /// The correction of the pair at `d = x_j - x_i`, the exact part evaluated at surface
    /// gap `min_gap` or more (spheres closer than that are evaluated as if stretched apart
    /// along `d` to it; see [`NearFieldOptions::intra_body_min_gap`]).
    pub fn new(
        (i, j): (usize, usize),
        d: &Vector3<f64>,
        min_gap: f64,
        far: PairFarField,
        evaluation: PairEvaluation,
    ) -> Self {
        let r = d.norm();
        let s_eval = if r - 2.0 < min_gap { 2.0 + min_gap } else { r };
        let tabulated = match far {
            PairFarField::Grand(truncation) if evaluation == PairEvaluation::Tabulated => {
                CorrectionTable::global()
                    .correction(truncation, s_eval, r)
                    .map(|scalars| (truncation, scalars))
            }
            _ => None,
        };
        let unit = d / r;
        let (ft, whole) = match tabulated {
            Some((truncation, scalars)) => (
                pair_ft_matrix_from_scalars(&unit, &scalars),
                match truncation {
                    Truncation::Ft => WholeCorrection::FtOnly,
                    Truncation::Fts => WholeCorrection::Tensor(unit, scalars),
                },
            ),
            None => {
                let d_eval = d * (s_eval / r);
                let whole = match far {
                    PairFarField::Grand(truncation) => {
                        pair_correction_direct(d, &d_eval, truncation)
                    }
                    PairFarField::Multipole(order) => multipole_pair_correction(d, &d_eval, order),
                };
                let dof = whole.nrows() / 2;
                let slot = |a: usize| dof * (a / 6) + a % 6;
                let ft = SMatrix::from_fn(|a, b| whole[(slot(a), slot(b))]);
                if dof == FT_DOF {
                    (ft, WholeCorrection::FtOnly)
                } else {
                    (ft, WholeCorrection::Direct(whole))
                }
            }
        };
        Self {
            i,
            j,
            ft,
            source: whole,
            whole: OnceLock::new(),
        }
    }

    /// The whole `2 dof x 2 dof` correction (22 x 22 with stresslets, else 12 x 12),
    /// assembled once.
    pub fn matrix(&self) -> &DMatrix<f64> {
        self.whole.get_or_init(|| match &self.source {
            WholeCorrection::FtOnly => DMatrix::from_column_slice(12, 12, self.ft.as_slice()),
            WholeCorrection::Tensor(unit, scalars) => DMatrix::from_column_slice(
                22,
                22,
                pair_matrix_from_scalars(unit, scalars).as_slice(),
            ),
            WholeCorrection::Direct(whole) => whole.clone(),
        })
    }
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
/// and `far` the pair's far-field resistance (`R2B_inf` for SD, from the tables; `Z_L` for
/// the multipole rung, whose correction is F/T, 12 x 12).
pub fn pair_correction(
    d: &Vector3<f64>,
    min_gap: f64,
    far: impl Into<PairFarField>,
) -> DMatrix<f64> {
    PairCorrection::new((0, 1), d, min_gap, far.into(), PairEvaluation::Tabulated)
        .matrix()
        .clone()
}

/// `R2B(d_eval) - Z_L(d)` of the multipole rung of order `L` (F/T, 12 x 12).
fn multipole_pair_correction(
    d: &Vector3<f64>,
    d_eval: &Vector3<f64>,
    order: usize,
) -> DMatrix<f64> {
    let exact = pair_resistance(d_eval);
    let multipole = crate::multipole::two_sphere_friction(order, d);
    let slot = |a: usize| 11 * (a / 6) + a % 6;
    DMatrix::from_fn(12, 12, |a, b| exact[(slot(a), slot(b))] - multipole[(a, b)])
}

/// `R2B(d_eval) - R2B_inf(d)` evaluated directly: the exact two-sphere resistance from its
/// series and the inverse of the two-sphere grand mobility (what
/// [`CorrectionTable`] tabulates; used where the tables do not reach).
pub fn pair_correction_direct(
    d: &Vector3<f64>,
    d_eval: &Vector3<f64>,
    truncation: Truncation,
) -> DMatrix<f64> {
    let exact = pair_resistance(d_eval);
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

/// A pair `(i, j, d, same_body)` given with its displacement `d = x_j - x_i` (in a periodic
/// cell: to any image of `j`, and `i = j` for a sphere and one of its images) and whether
/// the two spheres belong to one rigid body (not to a body and its image).
pub type LubricatedPair = (usize, usize, Vector3<f64>, bool);

/// As `near_field_corrections` for [`LubricatedPair`]s.
pub fn near_field_corrections_at(
    pairs: &[LubricatedPair],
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
            PairCorrection::new((i, j), &d, min_gap, far, options.evaluation)
        })
        .collect()
}
