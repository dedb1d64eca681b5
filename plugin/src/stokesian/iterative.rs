//! The matrix-free SD mobility problem of rigid bodies in a periodic cell (F/T): body
//! velocities under external forces and torques from the coupled system of
//! [`super::coupled`], solved by restarted GMRES ([`gmres`]) with the block-triangular
//! preconditioner of [`super::coupled_preconditioner`]. `M` is never formed: the far
//! field is the PME operator ([`PeriodicOperator`], `O(N log N)` per product), the near
//! field the sparse pair corrections found by cell list; memory and time per iteration grow
//! as `N` (times `log N` for the FFT).
//!
//! The answer is the dense engine's (`StokesianSystem::body_velocities` with
//! `Boundary::Periodic`) up to the two approximations it adds, both controlled: the PME
//! mobility's entry error (`ewald_tolerance`) and the GMRES residual (`solver.tolerance`).

use super::boundary::{lubrication_pairs, periodic_bodies};
use super::coarse_correction::{CoarseMobility, TwoLevel};
use super::coupled::{CoupledProblem, NearField};
use super::coupled_preconditioner::{BlockTriangular, SingularBody};
use super::model::Model;
use super::near_field::NearFieldOptions;
use super::system::{SphereLoads, MAX_DENSE_BYTES};
use crate::geometry::Configuration;
use crate::mobility::Truncation;
use crate::periodic::{
    choose_parameters, gmres, EwaldSum, GmresOptions, PeriodicCell, PeriodicError,
    PeriodicOperator, PmeInfo, PmeOptions, SolveError, SolveInfo,
};
use crate::rigid::RigidMap;
use crate::tensor::FT_DOF;
use nalgebra::{Matrix6, Vector3};

/// Periodic scenes of at least this many spheres with an F/T model are solved matrix-free,
/// smaller ones densely: by the service's Mobility requests and by time stepping
/// (`dynamics`). The iterative solve is already the cheaper from about 250 spheres
/// (docs/performance.md); below 1 000 the dense one is kept for its exactness (Cholesky, no
/// residual).
pub const ITERATIVE_FROM_SPHERES: usize = 1000;

/// Relative residual of the free-space block system that stands in for a direct solve
/// (`reused_factorisation`). The periodic matrix-free solve stops at
/// [`RESIDUAL_PER_EWALD_TOLERANCE`] times its Ewald tolerance instead (1e-8 at the default
/// 1e-8).
pub const GMRES_TOLERANCE: f64 = 1e-10;

/// Relative residual of the coupled system asked of GMRES wherever the engine chooses the
/// matrix-free solve itself ([`ITERATIVE_FROM_SPHERES`]), per unit of the Ewald entry
/// tolerance: the residual the far field's own error already leaves, so that the answer is
/// the dense one to the Ewald tolerance, and no tighter: a looser Ewald tolerance asks for
/// fewer iterations too. Measured on the settling DLCA-20 cells of `bench_periodic_steps
/// --accuracy` (1 000 and 2 000 spheres, Ewald 1e-4 to 1e-8, docs/performance.md): the body
/// velocities' error against Ewald 1e-10 is the same in two digits at this ratio as at 1e-2
/// (4.9e-7 at 1 000 spheres and 1e-8, 9.0e-7 at 2 000), in 30-45 % fewer iterations; at 10
/// it grows by up to 40 %, so one decade of margin is left.
pub const RESIDUAL_PER_EWALD_TOLERANCE: f64 = 1.0;

/// The smallest relative residual asked of GMRES (double precision's reach on these
/// systems), whatever the Ewald tolerance.
const SMALLEST_RESIDUAL: f64 = 1e-13;

/// Entry tolerance of the Ewald sum of the preconditioner's self block (a preconditioner
/// needs no more).
const SELF_BLOCK_TOLERANCE: f64 = 1e-4;

/// Which preconditioner GMRES uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Preconditioner {
    /// None (plain GMRES; for comparison).
    None,
    /// Block upper-triangular: each body's own far field for `M` (the periodic self block
    /// for a lone sphere), per-body dense `Sigma^T (M_self^-1 + Delta) Sigma` for the Schur
    /// complement.
    #[default]
    BlockTriangular,
    /// The block-triangular one followed by a coarse correction for the long-wave part of
    /// `M` (the Ewald wave part at a small splitting parameter, on a coarse grid; see
    /// `coarse_correction`).
    TwoLevel,
}

/// What the iterative solve needs besides the geometry and the cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterativeSdOptions {
    /// The model: `rpy-ft` or `sd-ft` (the PME operator is F/T).
    pub model: Model,
    /// Where lubrication is applied.
    pub near_field: NearFieldOptions,
    /// Largest error of a far-field mobility entry the PME operator may leave.
    pub ewald_tolerance: f64,
    /// GMRES limits (relative residual of the coupled system, restart, iteration cap).
    pub solver: GmresOptions,
    /// The preconditioner.
    pub preconditioner: Preconditioner,
}

impl Default for IterativeSdOptions {
    fn default() -> Self {
        Self {
            model: Model::SdFt,
            near_field: NearFieldOptions::default(),
            ewald_tolerance: 1e-6,
            solver: GmresOptions::default(),
            preconditioner: Preconditioner::default(),
        }
    }
}

impl IterativeSdOptions {
    /// The options with which the engine chooses the matrix-free solve itself (from
    /// [`ITERATIVE_FROM_SPHERES`]): GMRES to [`RESIDUAL_PER_EWALD_TOLERANCE`] times the
    /// Ewald tolerance, so that the answer is the dense one to the Ewald tolerance.
    pub fn in_place_of_dense(
        model: Model,
        near_field: NearFieldOptions,
        ewald_tolerance: f64,
    ) -> Self {
        Self {
            model,
            near_field,
            ewald_tolerance,
            solver: GmresOptions {
                tolerance: (RESIDUAL_PER_EWALD_TOLERANCE * ewald_tolerance).max(SMALLEST_RESIDUAL),
                ..GmresOptions::default()
            },
            ..Self::default()
        }
    }
}

/// Why the iterative solve failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IterativeSdError {
    /// The periodic scene or the PME operator was refused.
    #[error(transparent)]
    Periodic(#[from] PeriodicError),
    /// Only the F/T truncation has a matrix-free periodic mobility.
    #[error("the iterative periodic solve supports the F/T models (rpy-ft, sd-ft) only, not {0}")]
    NeedsFt(Model),
    /// The lubrication blocks could exceed [`MAX_DENSE_BYTES`] (checked before any is
    /// built): the folded `Delta Sigma` holds up to four `6 x 6` blocks per pair, as many
    /// bytes as the pair's own block; a smaller lubrication cut-off needs fewer.
    #[error("{pairs} lubricated pairs need {gib:.1} GiB of pair blocks (limit 8 GiB); use a smaller lubrication cut-off or fewer spheres")]
    TooManyPairs {
        /// Pairs within the cut-off (images included).
        pairs: usize,
        /// Memory their blocks would take, GiB.
        gib: f64,
    },
    /// A body's block of the preconditioner is singular.
    #[error("the preconditioner block of body {0} is singular")]
    SingularPreconditioner(usize),
    /// GMRES did not converge (the error carries the residual reached).
    #[error(transparent)]
    Solve(#[from] SolveError),
}

/// The SD mobility problem of one periodic configuration, ready to solve.
pub struct IterativeSd {
    problem: CoupledProblem,
    preconditioner: Built,
    solver: GmresOptions,
    warnings: Vec<String>,
}

impl IterativeSd {
    /// Unwraps and checks the bodies, builds the PME operator and the lubrication
    /// corrections (pairs by minimum image, images included, as the dense engine) and the
    /// preconditioner.
    pub fn new(
        config: &Configuration,
        cell: PeriodicCell,
        options: &IterativeSdOptions,
    ) -> Result<Self, IterativeSdError> {
        let model = options.model;
        let truncation = model.truncation();
        if truncation != Truncation::Ft {
            return Err(IterativeSdError::NeedsFt(model));
        }
        let bodies = periodic_bodies(config, &cell)?;
        let pme = PmeOptions {
            tolerance: options.ewald_tolerance,
            ..PmeOptions::default()
        };
        let mobility = PeriodicOperator::new(cell, &bodies.positions, &pme)?;
        let pairs = lubrication_pairs(
            &cell,
            &bodies.positions,
            config.body_of(),
            options.near_field.cutoff_for(truncation),
            |same| model.lubrication().applies(same),
        );
        let block_bytes = (2 * truncation.dof()).pow(2) * std::mem::size_of::<f64>();
        if pairs.len() * block_bytes > MAX_DENSE_BYTES {
            return Err(IterativeSdError::TooManyPairs {
                pairs: pairs.len(),
                gib: (pairs.len() * block_bytes) as f64 / f64::from(1u32 << 30),
            });
        }
        let rigid = RigidMap::new(
            &bodies.positions,
            config.body_of(),
            &bodies.centres,
            truncation.dof(),
        );
        let problem = CoupledProblem {
            mobility,
            near_field: NearField::new(&pairs, &options.near_field, &rigid),
            rigid,
        };
        let local = || {
            BlockTriangular::new(&problem, &periodic_self_mobility(&cell)?)
                .map_err(|SingularBody(body)| IterativeSdError::SingularPreconditioner(body))
        };
        let preconditioner = match options.preconditioner {
            Preconditioner::None => Built::None,
            Preconditioner::BlockTriangular => Built::Local(Box::new(local()?)),
            Preconditioner::TwoLevel => Built::TwoLevel(Box::new(
                TwoLevel::new(local()?, CoarseMobility::new(cell, &bodies.positions)?)
                    .map_err(|SingularBody(body)| IterativeSdError::SingularPreconditioner(body))?,
            )),
        };
        Ok(Self {
            problem,
            preconditioner,
            solver: options.solver,
            warnings: bodies.warnings,
        })
    }

    /// Parameters of the PME far field.
    pub fn pme_info(&self) -> PmeInfo {
        self.problem.mobility.info()
    }

    /// Number of lubricated pairs (images included).
    pub fn lubricated_pairs(&self) -> usize {
        self.problem.near_field.pair_count()
    }

    /// Warnings about the scene (a cell small against a body, thesis 8.1).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Body velocities `xi` (`[V, W]` per body, about the body centres) under external
    /// forces and torques `external` (`[F, T]` per body), with how GMRES went.
    pub fn body_velocities(
        &self,
        external: &[f64],
    ) -> Result<(Vec<f64>, SolveInfo), IterativeSdError> {
        self.solve(external).map(|s| (s.xi, s.info))
    }

    /// The mobility problem with its per-sphere answer: body velocities and the
    /// hydrodynamic loads on every sphere (the solved total sphere forces `f = R u`,
    /// negated) under external loads `external` (`[F, T]` per body).
    pub fn solve(&self, external: &[f64]) -> Result<IterativeSolution, IterativeSdError> {
        self.solve_from(external, None)
    }

    /// Unknowns of the coupled system (the length of [`IterativeSolution::unknowns`]).
    pub fn unknowns(&self) -> usize {
        self.problem.len()
    }

    /// [`Self::solve`] with GMRES started from `guess`, the [`IterativeSolution::unknowns`]
    /// of an earlier solve of the same bodies (ignored when its length differs). The stop
    /// test is the same, `|b - A x| <= tol |b|`, so the answer is as accurate as from zero;
    /// from the solution at a nearby configuration (the previous stage or step) it starts
    /// with a small residual and needs fewer iterations.
    pub fn solve_from(
        &self,
        external: &[f64],
        guess: Option<&[f64]>,
    ) -> Result<IterativeSolution, IterativeSdError> {
        let spheres = self.problem.rigid.nrows();
        let bodies = self.problem.rigid.ncols();
        if external.len() != bodies {
            return Err(SolveError::Length {
                expected: bodies,
                got: external.len(),
            }
            .into());
        }
        let mut b = vec![0.0; self.problem.len()];
        b[spheres..].copy_from_slice(external);
        let mut x = match guess {
            Some(g) if g.len() == b.len() && g.iter().all(|v| v.is_finite()) => g.to_vec(),
            _ => vec![0.0; b.len()],
        };
        let apply = |v: &[f64], out: &mut [f64]| self.problem.apply(v, out);
        let precondition =
            |v: &[f64], out: &mut [f64]| self.preconditioner.apply(&self.problem, v, out);
        let info = gmres(apply, precondition, &b, &mut x, &self.solver)?;
        let unknowns = x.clone();
        let xi = x.split_off(spheres);
        let hydrodynamic = |k: usize| -> Vec<Vector3<f64>> {
            x.chunks_exact(FT_DOF)
                .map(|f| -Vector3::from_column_slice(&f[k..k + 3]))
                .collect()
        };
        let loads = SphereLoads {
            force: hydrodynamic(0),
            torque: hydrodynamic(3),
            stresslet: Vec::new(),
        };
        Ok(IterativeSolution {
            xi,
            loads,
            info,
            unknowns,
        })
    }
}

/// The preconditioner as built.
enum Built {
    None,
    Local(Box<BlockTriangular>),
    TwoLevel(Box<TwoLevel>),
}

impl Built {
    /// `out = P^-1 v` (the identity for none).
    fn apply(&self, problem: &CoupledProblem, v: &[f64], out: &mut [f64]) {
        match self {
            Self::None => out.copy_from_slice(v),
            Self::Local(p) => p.apply(problem, v, out),
            Self::TwoLevel(p) => p.apply(problem, v, out),
        }
    }
}

/// The answer of [`IterativeSd::solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct IterativeSolution {
    /// `[V, W]` per body, about the body centres.
    pub xi: Vec<f64>,
    /// Hydrodynamic force and torque on every sphere (no stresslets: F/T).
    pub loads: SphereLoads,
    /// How GMRES went.
    pub info: SolveInfo,
    /// Every unknown of the coupled system (the sphere forces, then `xi`): the starting
    /// point for [`IterativeSd::solve_from`] at a nearby configuration.
    pub unknowns: Vec<f64>,
}

/// The `6 x 6` periodic self mobility of one sphere in `cell` (dense Ewald sum of one block).
fn periodic_self_mobility(cell: &PeriodicCell) -> Result<Matrix6<f64>, PeriodicError> {
    let parameters = choose_parameters(cell, SELF_BLOCK_TOLERANCE, None)?;
    let origin = Vector3::zeros();
    Ok(EwaldSum::new(*cell, parameters).block(&origin, &origin, true))
}
