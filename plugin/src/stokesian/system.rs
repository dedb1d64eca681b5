//! The Stokesian Dynamics resistance of a configuration of rigid bodies,
//! `R = M_inf^-1 + sum_pairs (R2B - R2B_inf)` (thesis eq. 4.6), and the two problems posed
//! on it: resistance (body velocities -> forces) and mobility (forces -> body velocities).
//!
//! `M_inf^-1` is never formed: `M_inf` is factored once (Cholesky, `M = L L^T`) and applied
//! by triangular solves. Rigid bodies impose the constraint exactly through
//! `R_body = Sigma^T R Sigma` ([`crate::rigid::RigidMap`]); because `R` is a sum, the far
//! field contributes `Sigma^T M^-1 Sigma = Y^T Y`, `Y = L^-1 Sigma` (one triangular solve
//! of six columns per body) and each lubricated pair
//! its projected block.

use super::boundary::{periodic_scene, Boundary};
use super::far_field::FarField;
use super::model::{Lubrication, Model};
use super::near_field::{
    near_field_corrections, near_field_corrections_at, NearFieldOptions, PairCorrection,
    PairFarField,
};
use crate::conjugate_gradients::{SpdRoute, SpdSolver};
use crate::dense::{RefinedCholesky, RoundedLower};
use crate::geometry::{Configuration, GeometryError};
use crate::mobility::grand_mobility_lower;
use crate::multipole::{
    galerkin_bytes, MultipoleFarField, ITERATIVE_FROM as MULTIPOLE_ITERATIVE_FROM,
    REFINED_FROM as MULTIPOLE_REFINED_FROM,
};
use crate::periodic::{EwaldInfo, PeriodicError};
use crate::rigid::RigidMap;
use crate::tensor::FT_DOF;
use faer::Mat;
use nalgebra::{DMatrix, DVector, Matrix6, Vector3};
use rayon::prelude::*;

/// What a Stokesian Dynamics evaluation needs besides the geometry.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SdOptions {
    /// The model.
    pub model: Model,
    /// Where lubrication is applied.
    pub near_field: NearFieldOptions,
    /// The fluid's boundary (default: unbounded).
    pub boundary: Boundary,
}

/// Why a Stokesian Dynamics evaluation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SdError {
    /// The configuration is invalid.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// The far-field grand mobility lost positive definiteness (Cholesky pivot `index`):
    /// the truncated multipole expansion is not valid for this configuration.
    #[error("the far-field mobility is not positive definite (pivot {index}); the configuration is outside the model's validity")]
    FarFieldNotPositiveDefinite {
        /// Failed pivot.
        index: usize,
    },
    /// The iterative solve of a large far-field system (multipole Galerkin or grand
    /// mobility) failed.
    #[error("the far field's conjugate gradients failed ({failure:?}); the configuration is outside the model's validity")]
    FarFieldIterations {
        /// How the iterations failed.
        failure: crate::conjugate_gradients::IterationFailure,
    },
    /// The body resistance is not positive definite (e.g. ill-conditioned by near contact).
    #[error(
        "the body resistance matrix is not positive definite; bodies are too close for the model"
    )]
    BodyResistanceNotPositiveDefinite,
    /// An ambient strain rate was given to a model without stresslets.
    #[error("an ambient strain rate needs a model with stresslets (F/T/S)")]
    StrainNeedsStresslets,
    /// The dense solve would exceed [`MAX_DENSE_BYTES`].
    #[error("{spheres} spheres need {gib:.1} GiB for the dense solve in this truncation (limit {limit_gib:.0} GiB); use fewer spheres or an F/T model")]
    TooLarge {
        /// Number of spheres.
        spheres: usize,
        /// Size the matrix would have, GiB.
        gib: f64,
        /// The limit, GiB.
        limit_gib: f64,
    },
    /// The periodic scene was refused (cell too small, overlap through the boundary,
    /// unreachable Ewald tolerance).
    #[error(transparent)]
    Periodic(#[from] PeriodicError),
    /// The multipole rung is built for an unbounded fluid only.
    #[error("model {0} is free-space only; a periodic cell needs an rpy-* or sd-* model")]
    MultipoleNeedsFreeSpace(Model),
    /// An input vector has the wrong length.
    #[error("expected {expected} values, got {got}")]
    Length {
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
}

/// Largest dense solve the engine allocates ([`dense_peak_bytes`], 8 GiB): one body of
/// about 2 900 spheres in the F/T/S truncation or 5 400 in F/T; as many free spheres
/// (one body each, where `Sigma` is as large as the matrix) about 1 900 and 2 700. Larger
/// scenes are refused before any allocation.
pub const MAX_DENSE_BYTES: usize = 8 << 30;

/// Hydrodynamic loads on every sphere (on the sphere, by the fluid), in engine units.
#[derive(Debug, Clone, PartialEq)]
pub struct SphereLoads {
    /// Force on each sphere, in `6 pi eta a U`.
    pub force: Vec<Vector3<f64>>,
    /// Torque on each sphere, in `6 pi eta a^2 U`.
    pub torque: Vec<Vector3<f64>>,
    /// Stresslet of each sphere as basis-5 components ([`crate::tensor`]); empty for F/T
    /// models.
    pub stresslet: Vec<[f64; 5]>,
}

/// The far field: the inverted grand mobility of the `rpy`/`sd` models (factored, or by
/// conjugate gradients for large bodies), or the multipole Galerkin friction of the `mp`
/// models (F/T at the sphere level).
enum FarFieldOperator {
    Grand(FarField),
    /// From [`GRAND_REFINED_FROM`] unknowns per body: refined (single-precision factor),
    /// from [`GRAND_ITERATIVE_FROM`] by conjugate gradients.
    GrandSolver {
        solver: Box<SpdSolver>,
        /// `Sigma^T M^-1 Sigma`, computed with the far field (iteratively it can fail, and
        /// failing is reported by [`StokesianSystem::new`]).
        body_friction: Mat<f64>,
    },
    Multipole {
        far: Box<MultipoleFarField>,
        /// `Sigma^T Z Sigma`, computed with the far field (iteratively it can fail, and
        /// failing is reported by [`StokesianSystem::new`]).
        body_friction: Mat<f64>,
    },
}

impl FarFieldOperator {
    fn solve_in_place(&self, rhs: faer::MatMut<'_, f64>) {
        match self {
            FarFieldOperator::Grand(far) => far.solve_in_place(rhs),
            FarFieldOperator::GrandSolver { solver, .. } => solver.solve_in_place(rhs),
            FarFieldOperator::Multipole { far, .. } => far.solve_in_place(rhs),
        }
    }

    /// The far field's body friction `Sigma^T Z_far Sigma` (`Z_far` its sphere-level
    /// resistance: `M^-1`, or the multipole `C^T M^-1 C`, computed with the far field) for
    /// the rigid map: for the factored grand mobility `Y^T Y` with `Y = L^-1 Sigma` (one
    /// triangular solve).
    fn body_friction(&self, rigid: &RigidMap) -> DMatrix<f64> {
        let friction = match self {
            FarFieldOperator::Grand(far) => {
                let mut y = rigid.dense();
                far.half_solve_in_place(y.as_mut());
                y.transpose() * &y
            }
            FarFieldOperator::GrandSolver { body_friction, .. }
            | FarFieldOperator::Multipole { body_friction, .. } => body_friction.clone(),
        };
        DMatrix::from_fn(friction.nrows(), friction.ncols(), |i, j| friction[(i, j)])
    }
}

/// From this many far-field unknowns per body (`dof N / B`) the grand mobility of a
/// free-space `rpy`/`sd` system is not factored but solved by conjugate gradients
/// ([`crate::conjugate_gradients`]; the force of every sphere exact in the preconditioner):
/// a factorisation costs `n^3 / 3` flops, an iteration one pass over the matrix per six
/// columns (per body), and the iterations stay at 24-26 from 64 to 512 spheres. Measured on
/// one tree body (docs/performance.md): even at 2 112 unknowns (`sd-fts`, N = 192) and
/// 3 072 (`rpy-ft`, N = 512), ahead by 1.1-1.3x at 2 816 (`sd-fts`, N = 256), 1.4x at 4 224
/// and 1.6x at 5 632, against the double-precision factor. Against the refined
/// single-precision factor ([`GRAND_REFINED_FROM`]) the iterations are even at 2 816 and
/// ahead by 1.2x at 4 224 and 1.45x at 5 632, so the threshold stays.
pub const GRAND_ITERATIVE_FROM: usize = 2800;

/// From this many far-field unknowns per body (and below [`GRAND_ITERATIVE_FROM`]) the
/// grand mobility of a free-space `rpy`/`sd` system is factored in single precision and its
/// solves refined to double precision ([`crate::dense::RefinedCholesky`]): the
/// factorisation's `n^3 / 3` flops at twice the rate, against two single-precision
/// triangular solves and a product per right-hand side and refinement step (three steps
/// for a solve, two for a friction) where the double-precision factor needs one
/// half-solve. Six right-hand sides per body. Measured on one tree body
/// (docs/performance.md, the friction alone): even at 704 and 880 unknowns (`sd-fts`, N = 64
/// and 80), ahead by 1.1x at 1 001, 1.25x at 1 408 and 1.3x at 1 760.
pub const GRAND_REFINED_FROM: usize = 1000;

/// Unknowns per sphere of the grand mobility's exact preconditioner level: the force.
pub const GRAND_COARSE_PER_SPHERE: usize = 3;

/// How the free-space grand mobility of `unknowns` unknowns (`dof` per sphere) in
/// `bodies` bodies is solved ([`GRAND_REFINED_FROM`], [`GRAND_ITERATIVE_FROM`]).
fn grand_route(unknowns: usize, bodies: usize, dof: usize) -> SpdRoute {
    let per_body = unknowns / bodies.max(1);
    if per_body >= GRAND_ITERATIVE_FROM {
        SpdRoute::Iterative {
            per_sphere: dof,
            coarse_per_sphere: GRAND_COARSE_PER_SPHERE,
        }
    } else if per_body >= GRAND_REFINED_FROM {
        SpdRoute::Refined
    } else {
        SpdRoute::Factored
    }
}

/// Peak bytes of the dense solve of `spheres` spheres in `bodies` bodies: the far-field
/// matrix, factored in place (for the multipole rung its Galerkin matrix; refined, also its
/// factor in single precision; when solved
/// iteratively also its triangle rounded to single precision, the factored coarse part and
/// the conjugate gradients' eight vectors per column), the rigid map `Sigma` and its solved copy (`dof N x 6 B` each) and the
/// `6 B x 6 B` body resistance.
pub fn dense_peak_bytes(model: Model, spheres: usize, bodies: usize) -> usize {
    let double = std::mem::size_of::<f64>();
    let (unknowns, matrix, vectors) = match model.multipole_order() {
        Some(order) => {
            let unknowns = spheres * crate::multipole::unknowns_per_sphere(order);
            let rounded = if unknowns >= MULTIPOLE_ITERATIVE_FROM {
                RoundedLower::bytes_for(unknowns)
            } else if unknowns >= MULTIPOLE_REFINED_FROM {
                RefinedCholesky::bytes_for(unknowns) - unknowns.pow(2) * double
            } else {
                0
            };
            (
                unknowns,
                galerkin_bytes(spheres, order) + (9 * spheres).pow(2) * double + rounded,
                8,
            )
        }
        None => {
            let unknowns = spheres * model.truncation().dof();
            match grand_route(unknowns, bodies, model.truncation().dof()) {
                SpdRoute::Iterative { .. } => (
                    unknowns,
                    (unknowns.pow(2) + (GRAND_COARSE_PER_SPHERE * spheres).pow(2)) * double
                        + RoundedLower::bytes_for(unknowns),
                    8,
                ),
                SpdRoute::Refined => (unknowns, RefinedCholesky::bytes_for(unknowns), 5),
                SpdRoute::Factored => (unknowns, unknowns.pow(2) * double, 2),
            }
        }
    };
    let body_dof = 6 * bodies;
    matrix + (vectors * unknowns * body_dof + body_dof * body_dof) * double
}

/// The assembled SD operator of one configuration.
pub struct StokesianSystem {
    model: Model,
    dof: usize,
    rigid: RigidMap,
    far_field: FarFieldOperator,
    near_field: Vec<PairCorrection>,
    ewald: Option<EwaldInfo>,
    warnings: Vec<String>,
}

/// What [`StokesianSystem::new`] assembles for one boundary and model family.
struct Parts {
    rigid: RigidMap,
    far_field: FarFieldOperator,
    near_field: Vec<PairCorrection>,
    ewald: Option<EwaldInfo>,
    warnings: Vec<String>,
}

fn not_positive_definite(index: usize) -> SdError {
    SdError::FarFieldNotPositiveDefinite { index }
}

/// The pair corrections of an `rpy`/`sd` model in free space: every pair within the
/// truncation's lubrication cut-off that the model's lubrication applies to.
pub(crate) fn free_space_near_field(
    config: &Configuration,
    options: &SdOptions,
) -> Vec<PairCorrection> {
    let model = options.model;
    let truncation = model.truncation();
    let body_of = config.body_of();
    let same_body = |i: usize, j: usize| body_of[i] == body_of[j];
    let mut pairs = match model.lubrication() {
        Lubrication::None => Vec::new(),
        _ => config.pairs_within(options.near_field.cutoff_for(truncation)),
    };
    pairs.retain(|&(i, j)| model.lubrication().applies(same_body(i, j)));
    near_field_corrections(
        config.positions(),
        &pairs,
        same_body,
        &options.near_field,
        truncation,
    )
}

/// `Sigma^T Delta Sigma`, the pair corrections projected on their bodies (`6B x 6B`): each
/// pair's F/T block in parallel over pairs (four `6 x 6` blocks each), then summed.
pub(crate) fn projected_near_field(rigid: &RigidMap, pairs: &[PairCorrection]) -> DMatrix<f64> {
    let body_of = rigid.body_of();
    let projected: Vec<[(usize, usize, Matrix6<f64>); 4]> = pairs
        .par_iter()
        .map(|pair| {
            let spheres = [pair.i, pair.j];
            std::array::from_fn(|k| {
                let (sa, sb) = (k / 2, k % 2);
                let block = pair.ft.fixed_view::<6, 6>(FT_DOF * sa, FT_DOF * sb);
                let (a, b) = (spheres[sa], spheres[sb]);
                (
                    body_of[a],
                    body_of[b],
                    rigid.project_pair_block(a, b, &block),
                )
            })
        })
        .collect();
    let nb = rigid.ncols();
    let mut r = DMatrix::zeros(nb, nb);
    for (ba, bb, block) in projected.iter().flatten() {
        let mut target = r.fixed_view_mut::<6, 6>(6 * ba, 6 * bb);
        target += block;
    }
    r
}

impl Parts {
    /// The multipole rung of order `order` in free space: Galerkin far field, pair
    /// corrections `R2B - Z_L` within the rung's cutoff.
    fn multipole(
        config: &Configuration,
        options: &SdOptions,
        order: usize,
    ) -> Result<Self, SdError> {
        let positions = config.positions();
        let body_of = config.body_of();
        let dof = options.model.truncation().dof();
        let cutoff = options
            .near_field
            .cutoff
            .unwrap_or(crate::multipole::lubrication_cutoff(order));
        let rigid = RigidMap::new(positions, body_of, &config.body_centres(), dof);
        let far = MultipoleFarField::new(positions, order).map_err(not_positive_definite)?;
        let body_friction = far
            .friction(rigid.dense().as_ref())
            .map_err(|failure| SdError::FarFieldIterations { failure })?;
        Ok(Self {
            rigid,
            far_field: FarFieldOperator::Multipole {
                far: Box::new(far),
                body_friction,
            },
            near_field: near_field_corrections(
                positions,
                &config.pairs_within(cutoff),
                |i, j| body_of[i] == body_of[j],
                &options.near_field,
                PairFarField::Multipole(order),
            ),
            ewald: None,
            warnings: Vec::new(),
        })
    }

    /// The `rpy`/`sd` models in free space: the grand mobility (factored, or from
    /// [`GRAND_ITERATIVE_FROM`] unknowns per body and with `iterate` solved by conjugate
    /// gradients) and the pair corrections the model's lubrication applies to.
    fn free_space(
        config: &Configuration,
        options: &SdOptions,
        iterate: bool,
    ) -> Result<Self, SdError> {
        let truncation = options.model.truncation();
        let positions = config.positions();
        let rigid = RigidMap::new(
            positions,
            config.body_of(),
            &config.body_centres(),
            truncation.dof(),
        );
        let route = match iterate {
            true => grand_route(
                positions.len() * truncation.dof(),
                config.n_bodies(),
                truncation.dof(),
            ),
            false => SpdRoute::Factored,
        };
        let far_field = if route != SpdRoute::Factored {
            let solver = SpdSolver::new(grand_mobility_lower(positions, truncation), route)
                .map_err(not_positive_definite)?;
            let body_friction = solver
                .friction(rigid.dense().as_ref())
                .map_err(|failure| SdError::FarFieldIterations { failure })?;
            FarFieldOperator::GrandSolver {
                solver: Box::new(solver),
                body_friction,
            }
        } else {
            FarFieldOperator::Grand(
                FarField::new(positions, truncation).map_err(not_positive_definite)?,
            )
        };
        Ok(Self {
            rigid,
            far_field,
            near_field: free_space_near_field(config, options),
            ewald: None,
            warnings: Vec::new(),
        })
    }

    /// The `rpy`/`sd` models in a periodic cell: the dense Ewald-summed grand mobility and
    /// the pair corrections to every image within the cutoff.
    fn periodic(
        config: &Configuration,
        options: &SdOptions,
        cell: &crate::periodic::PeriodicCell,
        tolerance: f64,
    ) -> Result<Self, SdError> {
        let model = options.model;
        let truncation = model.truncation();
        let scene = periodic_scene(
            config,
            cell,
            tolerance,
            truncation,
            &options.near_field,
            |same: bool| model.lubrication().applies(same),
        )?;
        Ok(Self {
            rigid: RigidMap::new(
                &scene.positions,
                config.body_of(),
                &scene.centres,
                truncation.dof(),
            ),
            far_field: FarFieldOperator::Grand(
                FarField::factor(scene.mobility).map_err(not_positive_definite)?,
            ),
            near_field: near_field_corrections_at(&scene.pairs, &options.near_field, truncation),
            ewald: Some(scene.ewald),
            warnings: scene.warnings,
        })
    }
}

impl StokesianSystem {
    /// Factors the far field (or prepares its iterations) and computes the near-field pair
    /// corrections.
    pub fn new(config: &Configuration, options: &SdOptions) -> Result<Self, SdError> {
        Self::build(config, options, true)
    }

    /// [`Self::new`] with the grand mobility always factored in double precision, the
    /// reference of the tests of the other routes.
    #[cfg(test)]
    pub(crate) fn factored(config: &Configuration, options: &SdOptions) -> Result<Self, SdError> {
        Self::build(config, options, false)
    }

    fn build(config: &Configuration, options: &SdOptions, iterate: bool) -> Result<Self, SdError> {
        let model = options.model;
        let spheres = config.len();
        let bytes = dense_peak_bytes(model, spheres, config.n_bodies());
        if bytes > MAX_DENSE_BYTES {
            return Err(SdError::TooLarge {
                spheres,
                gib: bytes as f64 / f64::from(1u32 << 30),
                limit_gib: MAX_DENSE_BYTES as f64 / f64::from(1u32 << 30),
            });
        }
        let parts = match (&options.boundary, model.multipole_order()) {
            (Boundary::Free, Some(order)) => Parts::multipole(config, options, order)?,
            (Boundary::Periodic { .. }, Some(_)) => {
                return Err(SdError::MultipoleNeedsFreeSpace(model));
            }
            (Boundary::Free, None) => Parts::free_space(config, options, iterate)?,
            (Boundary::Periodic { cell, tolerance }, None) => {
                Parts::periodic(config, options, cell, *tolerance)?
            }
        };
        Ok(Self {
            model,
            dof: model.truncation().dof(),
            rigid: parts.rigid,
            far_field: parts.far_field,
            near_field: parts.near_field,
            ewald: parts.ewald,
            warnings: parts.warnings,
        })
    }

    /// Parameters and estimated error of the periodic far field's Ewald sum (`None` in
    /// free space).
    pub fn ewald_info(&self) -> Option<EwaldInfo> {
        self.ewald
    }

    /// Warnings about the scene (a periodic cell small against a body, thesis 8.1); empty
    /// when there is nothing to say.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The model this system was built for.
    pub fn model(&self) -> Model {
        self.model
    }

    /// Number of lubricated pairs.
    pub fn lubricated_pairs(&self) -> usize {
        self.near_field.len()
    }

    /// `R v` for a grand velocity `v` (sphere-major `[U, Omega, -E_inf]`): the generalised
    /// force `(-F, -T, -S)`, minus the hydrodynamic loads.
    pub fn grand_resistance_times(&self, v: &[f64]) -> Vec<f64> {
        let out = self.grand_resistance_times_columns(Mat::from_fn(v.len(), 1, |r, _| v[r]));
        (0..v.len()).map(|r| out[(r, 0)]).collect()
    }

    /// [`Self::grand_resistance_times`] for every column of `v` at once (the far field's
    /// triangular solves blocked over the columns).
    pub fn grand_resistance_times_columns(&self, v: Mat<f64>) -> Mat<f64> {
        let mut out = v.clone();
        self.far_field.solve_in_place(out.as_mut());
        let dof = self.dof;
        let mut local = DMatrix::zeros(2 * dof, v.ncols());
        let mut corrected = DMatrix::zeros(2 * dof, v.ncols());
        for pair in &self.near_field {
            let block = pair.matrix();
            let rows = |slot: usize| dof * [pair.i, pair.j][slot];
            for c in 0..v.ncols() {
                for slot in 0..2 {
                    for k in 0..dof {
                        local[(dof * slot + k, c)] = v[(rows(slot) + k, c)];
                    }
                }
            }
            block.mul_to(&local, &mut corrected);
            for c in 0..v.ncols() {
                for slot in 0..2 {
                    for k in 0..dof {
                        out[(rows(slot) + k, c)] += corrected[(dof * slot + k, c)];
                    }
                }
            }
        }
        out
    }

    /// The rigid-body resistance `Sigma^T R Sigma` (6B x 6B, per body `[V, W]` about the
    /// body centre): `F_hydro = -R_body xi`. Symmetric positive definite. The far field's
    /// body friction `Sigma^T Z_far Sigma` plus `Sigma^T Delta Sigma`, symmetrised.
    pub fn body_resistance(&self) -> DMatrix<f64> {
        let r = self.far_field.body_friction(&self.rigid)
            + projected_near_field(&self.rigid, &self.near_field);
        // Symmetrise the rounding of the pair blocks' projections.
        let rt = r.transpose();
        (r + rt) * 0.5
    }

    /// Resistance problem: hydrodynamic loads on every sphere for body velocities `xi`
    /// (`[V, W]` per body) in an ambient pure straining flow `ambient_strain` (`E_inf` as
    /// basis-5 components; zeros for a quiescent fluid). Rigid spheres have no strain rate,
    /// so each sphere's generalised velocity is `(U_i, Omega_i, -E_inf)`.
    pub fn sphere_loads(
        &self,
        xi: &[f64],
        ambient_strain: &[f64; 5],
    ) -> Result<SphereLoads, SdError> {
        self.check_len(xi.len(), self.rigid.ncols())?;
        let dof = self.dof;
        if dof == FT_DOF && ambient_strain.iter().any(|&e| e != 0.0) {
            return Err(SdError::StrainNeedsStresslets);
        }
        let mut velocity = self.rigid.apply(xi);
        for sphere in velocity.chunks_exact_mut(dof) {
            for (slot, e) in sphere[FT_DOF..].iter_mut().zip(ambient_strain) {
                *slot = -e;
            }
        }
        let generalised = self.grand_resistance_times(&velocity);
        let n = generalised.len() / dof;
        let at = |i: usize, k: usize| -> Vector3<f64> {
            -Vector3::from_column_slice(&generalised[dof * i + k..dof * i + k + 3])
        };
        Ok(SphereLoads {
            force: (0..n).map(|i| at(i, 0)).collect(),
            torque: (0..n).map(|i| at(i, 3)).collect(),
            stresslet: if dof > FT_DOF {
                (0..n)
                    .map(|i| std::array::from_fn(|k| -generalised[dof * i + FT_DOF + k]))
                    .collect()
            } else {
                Vec::new()
            },
        })
    }

    /// Mobility problem: body velocities `xi` (`[V, W]` per body) under external forces and
    /// torques `external` (`[F, T]` per body, torques about the body centres), from
    /// `R_body xi = external`.
    pub fn body_velocities(&self, external: &[f64]) -> Result<Vec<f64>, SdError> {
        self.check_len(external.len(), self.rigid.ncols())?;
        let cholesky = self
            .body_resistance()
            .cholesky()
            .ok_or(SdError::BodyResistanceNotPositiveDefinite)?;
        Ok(cholesky
            .solve(&DVector::from_column_slice(external))
            .as_slice()
            .to_vec())
    }

    fn check_len(&self, got: usize, expected: usize) -> Result<(), SdError> {
        if got == expected {
            Ok(())
        } else {
            Err(SdError::Length { expected, got })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The body resistance and the sphere loads of one large body by the refined
    /// single-precision factor and by conjugate gradients against the factored grand
    /// mobility of the same system. Tolerances: by conjugate gradients the friction's
    /// variational estimate is off by the square of its 1e-7 residual (1e-9 of the largest
    /// diagonal is 100x that), and the sphere loads come from a solve to residual 1e-10, so
    /// 1e-7 of the largest load allows a condition number of 1 000; refined, the friction's
    /// residual is 1e-7 or less and the loads' solve reaches double precision's floor, so
    /// both are the factor's to round-off amplified by the condition number (1e-12 and
    /// 1e-11 allow `cond` 1e3-1e4; measured 6e-16 and 7e-15).
    #[test]
    fn refined_and_iterative_routes_give_the_factored_body_resistance_and_loads() {
        for (model, spheres, refined) in [
            (Model::SdFts, 128, true),
            (Model::SdFts, 256, false),
            (Model::RpyFt, 467, false),
        ] {
            let unknowns = spheres * model.truncation().dof();
            let route = grand_route(unknowns, 1, model.truncation().dof());
            assert_eq!(
                route == SpdRoute::Refined,
                refined,
                "{model:?}: {unknowns} unknowns"
            );
            let (resistance_tolerance, load_tolerance) = match refined {
                true => (1e-12, 1e-11),
                false => (1e-9, 1e-7),
            };
            let positions = crate::geometry::random_cluster(spheres, 11, 0.0, 0.0);
            let config = Configuration::single_body(positions).expect("valid body");
            let options = SdOptions {
                model,
                ..SdOptions::default()
            };
            let solved = StokesianSystem::new(&config, &options).expect("converges");
            match &solved.far_field {
                FarFieldOperator::GrandSolver { solver, .. } => assert_eq!(solver.route(), route),
                _ => panic!("{model:?}: not solved by {route:?}"),
            }
            let factored = StokesianSystem::factored(&config, &options).expect("factors");
            assert!(matches!(factored.far_field, FarFieldOperator::Grand(_)));
            let (r_s, r_f) = (solved.body_resistance(), factored.body_resistance());
            let scale = (0..6).map(|i| r_f[(i, i)]).fold(0.0, f64::max);
            let error = (&r_s - &r_f).abs().max() / scale;
            assert!(
                error < resistance_tolerance,
                "{model:?} resistance: {error:.1e}"
            );
            let xi = [0.3, -0.2, 1.0, 0.05, 0.1, -0.07];
            let strain = [0.0; 5];
            let loads_s = solved.sphere_loads(&xi, &strain).expect("loads");
            let loads_f = factored.sphere_loads(&xi, &strain).expect("loads");
            let largest = loads_f.force.iter().map(|f| f.norm()).fold(0.0, f64::max);
            for (name, a, b) in [
                ("force", &loads_s.force, &loads_f.force),
                ("torque", &loads_s.torque, &loads_f.torque),
            ] {
                let worst = a
                    .iter()
                    .zip(b)
                    .map(|(x, y)| (x - y).norm())
                    .fold(0.0, f64::max);
                assert!(
                    worst < load_tolerance * largest,
                    "{model:?} {name}: {worst:.1e}"
                );
            }
        }
    }

    #[test]
    fn the_grand_mobility_routes_change_at_their_thresholds_per_body() {
        // Each body adds six right-hand sides, one more pass over the matrix per iteration
        // or refinement step.
        let route = |unknowns, bodies| grand_route(unknowns, bodies, 11);
        let iterative = SpdRoute::Iterative {
            per_sphere: 11,
            coarse_per_sphere: GRAND_COARSE_PER_SPHERE,
        };
        for bodies in [1, 2] {
            assert_eq!(
                route(bodies * GRAND_REFINED_FROM - 1, bodies),
                SpdRoute::Factored
            );
            assert_eq!(
                route(bodies * GRAND_REFINED_FROM, bodies),
                SpdRoute::Refined
            );
            assert_eq!(
                route(bodies * GRAND_ITERATIVE_FROM - 1, bodies),
                SpdRoute::Refined
            );
            assert_eq!(route(bodies * GRAND_ITERATIVE_FROM, bodies), iterative);
        }
    }
}
