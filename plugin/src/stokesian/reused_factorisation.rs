//! The free-space mobility problem of a configuration near one already factored. Time
//! stepping moves the spheres little from one evaluation to the next, so the far-field
//! factorisation of an earlier configuration, the *reference* (`M_o ~ L L^T`,
//! `Y = L^-1 Sigma_o`), preconditions the new configuration's system instead of being
//! repeated.
//!
//! With the far field's sphere forces `f` as unknowns beside the body velocities `xi`, the
//! mobility problem `R_body xi = F` of [`super::StokesianSystem`]
//! (`R_body = Sigma^T M^-1 Sigma + P`, `P = Sigma^T Delta Sigma`, thesis eq. 4.6 projected
//! on the bodies) is the block system
//!
//! ```text
//! [ M         -Sigma ] [ f  ]   [ 0 ]
//! [ Sigma^T    P     ] [ xi ] = [ F ]
//! ```
//!
//! (eliminating `f = M^-1 Sigma xi` gives back `R_body xi = F`). GMRES solves it with the
//! configuration's `M`, `Sigma` and `P`, right-preconditioned by the exact inverse of the
//! same system with the reference's `L L^T` and `Sigma_o` and the configuration's `P`
//! (lubrication changes fastest near contact, and its body block is cheap): for a residual
//! `(r_f, r_xi)`,
//!
//! ```text
//! z = L^-1 r_f,    S xi = r_xi - Y^T z  (S = Y^T Y + P),    f = L^-T (z + Y xi),
//! ```
//!
//! so an iteration is one product with the lower triangle of `M` and two triangular
//! solves, `O(N^2)`, where a factorisation is `O(N^3)`. The reference's factor is that of
//! `M_o` rounded to single precision, computed in single precision ([`RoundedFactor`]:
//! twice the SIMD lanes of a double-precision factorisation, and half the bytes for the
//! memory-bound solves); GMRES is the flexible one, so the rounding changes the iterations
//! at most, not the answer. The reference's own configuration is solved the same way (its
//! preconditioner differs from its system only by the rounding: 1-3 iterations). The solve
//! stops at the relative residual [`GMRES_TOLERANCE`] of the block system, so the body
//! velocities are the direct solve's to about that. When GMRES needs more than
//! [`MAX_ITERATIONS`] (the configuration has moved too far from the reference), the
//! configuration is factored afresh and becomes the reference; when it needed more than
//! [`REFRESH_AFTER`], the next configuration is; should GMRES fail even with the
//! configuration's own factor (or that factor or `S` not be positive definite in single
//! precision), the load is solved directly ([`StokesianSystem::body_velocities`]). A solve
//! of the same load as the last ones (the bodies' weights and torques) starts from their
//! block solutions extrapolated to the new configuration ([`SolutionHistory`]), which
//! leaves a residual second order in the move.

use super::iterative::GMRES_TOLERANCE;
use super::solution_history::SolutionHistory;
use super::system::{
    dense_peak_bytes, free_space_near_field, projected_near_field, SdError, SdOptions,
    MAX_DENSE_BYTES,
};
use super::{Boundary, StokesianSystem};
use crate::dense::{dot, symmetric_lower_times, RoundedFactor};
use crate::geometry::Configuration;
use crate::mobility::assemble_lower_into;
use crate::periodic::{gmres, GmresOptions};
use crate::rigid::RigidMap;
use faer::Mat;
use nalgebra::{Cholesky, DMatrix, DVector, Dyn, Vector3};

/// Scenes whose far field has at least this many unknowns `n` (spheres times 6 for F/T
/// models, 11 for F/T/S) are solved with a reused factorisation by time stepping
/// (`dynamics`). An iteration is three memory-bound passes over `n^2/2` entries (the
/// product in double precision, the two solves in single) against the factorisation's
/// `n^3/3` flops. Measured on the 2-core machine (docs/performance.md, one mobility problem
/// after a small move, `bench_reused_factorisation`): since the blocked one-vector product
/// and the single-precision solves of 2026-12-24 the reuse is 1.35-1.43x faster than
/// factoring at 275-473 unknowns of `sd-fts`, and breaks even for `rpy-ft` (no near field
/// to amortise) from 414 to 1 032 unknowns, where time stepping's starting guesses then
/// make it gain (700 before, when `sd-fts` broke even at 759).
pub const REUSE_FROM_UNKNOWNS: usize = 400;

/// GMRES iterations after which a configuration is factored afresh instead.
pub const MAX_ITERATIONS: usize = 24;

/// GMRES iterations beyond which the reference is refreshed at the next configuration.
pub const REFRESH_AFTER: usize = 8;

/// An earlier configuration's factored far field, kept to precondition the ones after it.
pub struct FactoredReference {
    options: SdOptions,
    body_of: Vec<usize>,
    /// `L`: `M_o` rounded to single precision and factored in single precision.
    rounded: RoundedFactor,
    /// `Y = L^-1 Sigma_o`.
    half: Mat<f64>,
    /// `Y^T Y`, the preconditioner's far-field body friction.
    far_body: DMatrix<f64>,
    /// True once a solve needed more than [`REFRESH_AFTER`] iterations.
    stale: bool,
    /// The last load solved for and its block solutions `[f; xi]` at the last
    /// configurations: the next solve of the same load starts from their extrapolation.
    solved: Option<SolvedLoad>,
    /// A matrix of the far field's size to assemble the next configuration's `M` into.
    spare: Option<Mat<f64>>,
}

impl FactoredReference {
    /// Factors the configuration of `parts` (its `M` rounded to single precision) into a
    /// reference and returns it with the configuration's own block system; `None` when
    /// the rounded `M` or the preconditioner's `S` is not positive definite.
    fn factor(options: &SdOptions, body_of: &[usize], parts: Parts) -> Option<(Self, Nearby)> {
        let rounded = RoundedFactor::factor(&parts.lower)?;
        let mut half = parts.rigid.dense();
        rounded.solve_lower_columns_in_place(half.as_mut());
        let nb = half.ncols();
        let far_body = DMatrix::from_fn(nb, nb, |i, j| {
            dot(half.col_as_slice(i), half.col_as_slice(j))
        });
        let reference = Self {
            options: *options,
            body_of: body_of.to_vec(),
            rounded,
            half,
            far_body,
            stale: false,
            solved: None,
            spare: None,
        };
        let nearby = Nearby::new(parts, &reference).ok()?;
        Some((reference, nearby))
    }

    /// Records the block solution `x` of `load` at sphere centres `centres`; another load
    /// than the last starts the history afresh.
    fn record(&mut self, load: &[f64], centres: &[Vector3<f64>], x: &[f64]) {
        match &mut self.solved {
            Some(solved) if same_load(&solved.load, load) => solved.history.push(centres, x),
            _ => {
                let mut history = SolutionHistory::new();
                history.push(centres, x);
                self.solved = Some(SolvedLoad {
                    load: load.to_vec(),
                    history,
                });
            }
        }
    }

    /// The starting guess of a solve of `load` at `centres` (the block system has `len`
    /// unknowns): the extrapolated earlier solutions of the same load.
    fn guess(&self, load: &[f64], centres: &[Vector3<f64>], len: usize) -> Option<Vec<f64>> {
        let solved = self.solved.as_ref().filter(|s| same_load(&s.load, load))?;
        solved.history.guess(centres, len, |p, q| p - q)
    }

    /// `z += Y xi`.
    fn add_half_times(&self, z: &mut [f64], xi: &[f64]) {
        for (k, &xk) in xi.iter().enumerate() {
            for (zi, yi) in z.iter_mut().zip(self.half.col_as_slice(k)) {
                *zi += yi * xk;
            }
        }
    }

    /// Whether this reference can precondition `config`: the same spheres in the same
    /// bodies, the same options, and not stale.
    fn serves(&self, config: &Configuration, options: &SdOptions) -> bool {
        !self.stale && self.options == *options && self.body_of == config.body_of()
    }
}

/// One load's block solutions along the sequence.
struct SolvedLoad {
    load: Vec<f64>,
    history: SolutionHistory,
}

/// One configuration's `M` (lower triangle), `Sigma` and `P`.
struct Parts {
    lower: Mat<f64>,
    rigid: RigidMap,
    near_body: DMatrix<f64>,
}

impl Parts {
    /// Assembles the parts of `config`, `M` into `spare` when it has the size.
    fn assemble(config: &Configuration, options: &SdOptions, spare: Option<Mat<f64>>) -> Self {
        let truncation = options.model.truncation();
        let n = config.len() * truncation.dof();
        let mut lower = spare
            .filter(|m| m.nrows() == n)
            .unwrap_or_else(|| Mat::zeros(n, n));
        assemble_lower_into(config.positions(), truncation, &mut lower);
        let rigid = RigidMap::new(
            config.positions(),
            config.body_of(),
            &config.body_centres(),
            truncation.dof(),
        );
        let near_body = projected_near_field(&rigid, &free_space_near_field(config, options));
        Self {
            lower,
            rigid,
            near_body,
        }
    }
}

/// One configuration's block system: its [`Parts`] and the preconditioner's Schur
/// complement `S = Y^T Y + P`.
struct Nearby {
    lower: Mat<f64>,
    rigid: RigidMap,
    near_body: DMatrix<f64>,
    schur: Cholesky<f64, Dyn>,
}

/// The body mobility of one configuration of a sequence of nearby ones, by GMRES
/// preconditioned with a reference's factorisation (module doc).
pub struct SequenceMobility {
    config: Configuration,
    reference: FactoredReference,
    /// `None` once the configuration is solved directly (module doc).
    nearby: Option<Nearby>,
    iterations: usize,
    factorisations: usize,
}

impl SequenceMobility {
    /// The mobility of `config` with `previous` as reference when it serves; factored
    /// afresh otherwise. `None` for a model or boundary that has no reusable
    /// factorisation (the multipole rung, a periodic cell), for a scene whose two matrices
    /// (the reference's factor and its own) would pass [`MAX_DENSE_BYTES`], and for one
    /// whose matrices are not positive definite in single precision (the direct solve
    /// then reports what is wrong).
    pub fn new(
        config: &Configuration,
        options: &SdOptions,
        previous: Option<FactoredReference>,
    ) -> Option<Self> {
        if options.boundary != Boundary::Free || options.model.multipole_order().is_some() {
            return None;
        }
        // The reference's factor (single precision) and the new configuration's matrix,
        // and at a refactorisation the old reference's, are held together.
        let peak = dense_peak_bytes(options.model, config.len(), config.n_bodies());
        let rounded = RoundedFactor::bytes_for(config.len() * options.model.truncation().dof());
        if 2 * peak + rounded > MAX_DENSE_BYTES {
            return None;
        }
        let mut spare = None;
        let mut assembled = None;
        if let Some(mut reference) = previous {
            spare = reference.spare.take();
            if reference.serves(config, options) {
                match Nearby::new(Parts::assemble(config, options, spare.take()), &reference) {
                    Ok(nearby) => {
                        return Some(Self {
                            config: config.clone(),
                            reference,
                            nearby: Some(nearby),
                            iterations: 0,
                            factorisations: 0,
                        })
                    }
                    Err(parts) => assembled = Some(*parts),
                }
            }
        }
        let parts = assembled.unwrap_or_else(|| Parts::assemble(config, options, spare));
        let (reference, nearby) = FactoredReference::factor(options, config.body_of(), parts)?;
        Some(Self {
            config: config.clone(),
            reference,
            nearby: Some(nearby),
            iterations: 0,
            factorisations: 1,
        })
    }

    /// Body velocities `xi` (`[V, W]` per body about its centre) under the loads `load`
    /// (`[F, T]` per body).
    pub fn solve(&mut self, load: &[f64]) -> Result<Vec<f64>, SdError> {
        let expected = self.reference.far_body.nrows();
        if load.len() != expected {
            return Err(SdError::Length {
                expected,
                got: load.len(),
            });
        }
        if let Some(xi) = self.iterate(load) {
            return Ok(xi);
        }
        if self.factorisations == 0 && self.refactor() {
            if let Some(xi) = self.iterate(load) {
                return Ok(xi);
            }
        }
        // Not even the configuration's own factor served: the direct solve (a factorisation
        // in double precision).
        self.nearby = None;
        self.reference.stale = true;
        self.factorisations += 1;
        StokesianSystem::new(&self.config, &self.reference.options)?.body_velocities(load)
    }

    /// GMRES on the block system; `None` when it did not converge (its iterations counted).
    fn iterate(&mut self, load: &[f64]) -> Option<Vec<f64>> {
        let positions = self.config.positions();
        let Some((x, iterations)) = self
            .nearby
            .as_ref()?
            .solve(&self.reference, load, positions)
        else {
            self.iterations += MAX_ITERATIONS;
            return None;
        };
        self.iterations += iterations;
        self.reference.stale |= iterations > REFRESH_AFTER;
        self.reference.record(load, positions, &x);
        Some(x[x.len() - load.len()..].to_vec())
    }

    /// Makes the configuration its own reference (keeping the solutions recorded); false
    /// when its factor or `S` is not positive definite in single precision.
    fn refactor(&mut self) -> bool {
        let Some(nearby) = self.nearby.take() else {
            return false;
        };
        let parts = Parts {
            lower: nearby.lower,
            rigid: nearby.rigid,
            near_body: nearby.near_body,
        };
        let options = self.reference.options;
        let Some((mut reference, nearby)) =
            FactoredReference::factor(&options, self.config.body_of(), parts)
        else {
            return false;
        };
        reference.solved = self.reference.solved.take();
        self.reference = reference;
        self.nearby = Some(nearby);
        self.factorisations += 1;
        true
    }

    /// GMRES iterations of this configuration's solves so far.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Far-field factorisations this configuration needed (0 when the reference served; a
    /// direct solve counts one).
    pub fn factorisations(&self) -> usize {
        self.factorisations
    }

    /// The reference, for the next configuration.
    pub fn into_reference(self) -> FactoredReference {
        let mut reference = self.reference;
        reference.spare = self.nearby.map(|nearby| nearby.lower);
        reference
    }
}

impl Nearby {
    /// The block system of `parts` with `reference`'s preconditioner; the parts back when
    /// the preconditioner's Schur complement is not positive definite.
    fn new(parts: Parts, reference: &FactoredReference) -> Result<Self, Box<Parts>> {
        let Some(schur) = (&reference.far_body + &parts.near_body).cholesky() else {
            return Err(Box::new(parts));
        };
        Ok(Self {
            lower: parts.lower,
            rigid: parts.rigid,
            near_body: parts.near_body,
            schur,
        })
    }

    /// The block solution `[f; xi]` at sphere centres `centres` and the iterations spent,
    /// started from the reference's earlier solutions of the same load (to [`same_load`])
    /// extrapolated; `None` when GMRES did not converge within [`MAX_ITERATIONS`].
    fn solve(
        &self,
        reference: &FactoredReference,
        load: &[f64],
        centres: &[Vector3<f64>],
    ) -> Option<(Vec<f64>, usize)> {
        let n_f = self.lower.nrows();
        let n_xi = load.len();
        let mut b = vec![0.0; n_f + n_xi];
        b[n_f..].copy_from_slice(load);
        let mut x = reference
            .guess(load, centres, b.len())
            .unwrap_or_else(|| vec![0.0; b.len()]);
        let apply = |v: &[f64], out: &mut [f64]| {
            let (f, xi) = v.split_at(n_f);
            let (out_f, out_xi) = out.split_at_mut(n_f);
            symmetric_lower_times(&self.lower, f, out_f);
            for (o, s) in out_f.iter_mut().zip(self.rigid.apply(xi)) {
                *o -= s;
            }
            let p_xi = &self.near_body * DVector::from_column_slice(xi);
            for ((o, s), p) in out_xi
                .iter_mut()
                .zip(self.rigid.apply_transpose(f))
                .zip(p_xi.iter())
            {
                *o = s + p;
            }
        };
        // The module doc's preconditioner with `L` in single precision (flexible GMRES
        // keeps every preconditioned vector, so the rounding costs iterations at most).
        let precondition = |r: &[f64], out: &mut [f64]| {
            let (r_f, r_xi) = r.split_at(n_f);
            let (z, out_xi) = out.split_at_mut(n_f);
            z.copy_from_slice(r_f);
            reference.rounded.solve_lower_in_place(z);
            let y = &reference.half;
            let rhs = DVector::from_fn(n_xi, |k, _| r_xi[k] - dot(y.col_as_slice(k), z));
            let xi = self.schur.solve(&rhs);
            reference.add_half_times(z, xi.as_slice());
            reference.rounded.solve_lower_transpose_in_place(z);
            out_xi.copy_from_slice(xi.as_slice());
        };
        let options = GmresOptions {
            tolerance: GMRES_TOLERANCE,
            restart: MAX_ITERATIONS,
            max_iterations: MAX_ITERATIONS,
        };
        let info = gmres(apply, precondition, &b, &mut x, &options).ok()?;
        Some((x, info.iterations))
    }
}

/// Whether two body loads are the same to 1e-9 of the largest component: the torques about
/// moving body centres carry rounding that differs from one configuration to the next.
fn same_load(a: &[f64], b: &[f64]) -> bool {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-9 * scale)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stokesian::Model;
    use nalgebra::UnitQuaternion;

    /// Three rigid bodies of four spheres each (a tetrahedron, a chain, a square), a
    /// sphere diameter and a half apart, turned by `angle` about a tilted axis each and
    /// shifted by `shift` (a stand-in for a few time steps' motion).
    fn bodies(angle: f64, shift: f64) -> Configuration {
        let h = 3f64.sqrt();
        let shapes: [[Vector3<f64>; 4]; 3] = [
            [
                Vector3::new(0.0, 0.0, 0.0),
                Vector3::new(2.0, 0.0, 0.0),
                Vector3::new(1.0, h, 0.0),
                Vector3::new(1.0, h / 3.0, (8.0f64 / 3.0).sqrt() * 1.0),
            ],
            [0.0, 2.0, 4.0, 6.0].map(|x| Vector3::new(x, 0.0, 0.0)),
            [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)].map(|(x, z)| Vector3::new(x, 0.0, z)),
        ];
        let origins = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(-1.0, 4.6 + shift, 0.3),
            Vector3::new(0.5 - shift, 8.0, -0.4),
        ];
        let mut positions = Vec::new();
        let mut labels = Vec::new();
        for (b, (shape, origin)) in shapes.iter().zip(origins).enumerate() {
            let axis = nalgebra::Unit::new_normalize(Vector3::new(1.0, 2.0, 0.5 + b as f64));
            let q = UnitQuaternion::from_axis_angle(&axis, angle * (b + 1) as f64);
            positions.extend(shape.iter().map(|p| origin + q * p));
            labels.extend([b as i64; 4]);
        }
        Configuration::new(positions, &labels).unwrap()
    }

    fn direct(config: &Configuration, options: &SdOptions, load: &[f64]) -> Vec<f64> {
        StokesianSystem::new(config, options)
            .unwrap()
            .body_velocities(load)
            .unwrap()
    }

    fn load() -> Vec<f64> {
        (0..18).map(|k| ((k * 7 % 11) as f64 - 5.0) * 0.1).collect()
    }

    fn relative_error(a: &[f64], b: &[f64]) -> f64 {
        let scale = b.iter().map(|v| v.abs()).fold(0.0, f64::max);
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
            / scale
    }

    #[test]
    fn a_nearby_configuration_gets_the_direct_answer_from_the_reference_factorisation() {
        // The answer is the direct solve's to the GMRES residual (1e-10 of the block
        // system; the bodies' resistance has a condition number of order 1e2 here): 1e-8,
        // at the reference's own configuration too, where its preconditioner differs from
        // the system only by the rounding of `M` to single precision (1-3 iterations).
        for model in [Model::SdFts, Model::SdFtsInter, Model::RpyFts, Model::SdFt] {
            let options = SdOptions {
                model,
                ..SdOptions::default()
            };
            let start = bodies(0.0, 0.0);
            let mut first = SequenceMobility::new(&start, &options, None).unwrap();
            assert_eq!(first.factorisations(), 1);
            let at_start = first.solve(&load()).unwrap();
            let error = relative_error(&at_start, &direct(&start, &options, &load()));
            assert!(error < 1e-8, "{model} at the reference: error {error:e}");
            assert!(
                (1..=3).contains(&first.iterations()),
                "{model} at the reference: {} iterations",
                first.iterations()
            );
            let moved = bodies(0.02, 0.05);
            let mut next =
                SequenceMobility::new(&moved, &options, Some(first.into_reference())).unwrap();
            let xi = next.solve(&load()).unwrap();
            let error = relative_error(&xi, &direct(&moved, &options, &load()));
            assert!(error < 1e-8, "{model}: error {error:e}");
            assert_eq!(next.factorisations(), 0, "{model}");
            assert!(
                (1..=REFRESH_AFTER).contains(&next.iterations()),
                "{model}: {} iterations",
                next.iterations()
            );
        }
    }

    #[test]
    fn a_repeated_load_starts_from_the_last_solution() {
        // The same load again at the same configuration starts at its converged answer, so
        // GMRES stops before its first iteration with the same velocities; at the next
        // configuration the guess from the reference's own solve saves iterations
        // against a cold start.
        let options = SdOptions::default();
        let start = bodies(0.0, 0.0);
        let moved = bodies(0.02, 0.05);
        let reference = |solved: bool| {
            let mut first = SequenceMobility::new(&start, &options, None).unwrap();
            if solved {
                first.solve(&load()).unwrap();
            }
            first.into_reference()
        };
        let mut cold = SequenceMobility::new(&moved, &options, Some(reference(false))).unwrap();
        let xi = cold.solve(&load()).unwrap();
        let cold_iterations = cold.iterations();
        let again = cold.solve(&load()).unwrap();
        assert_eq!(
            cold.iterations(),
            cold_iterations,
            "no iteration for a solved load"
        );
        assert!(relative_error(&again, &xi) < 1e-9);
        let mut warm = SequenceMobility::new(&moved, &options, Some(reference(true))).unwrap();
        let warm_xi = warm.solve(&load()).unwrap();
        assert!(relative_error(&warm_xi, &direct(&moved, &options, &load())) < 1e-8);
        assert!(
            warm.iterations() < cold_iterations,
            "{} iterations from the guess, {cold_iterations} cold",
            warm.iterations()
        );
    }

    #[test]
    fn along_a_smooth_path_the_extrapolated_start_saves_iterations() {
        // Six configurations a small step apart on a smooth path (turns of 0.004 rad and
        // shifts of 0.01 a), each solved with the first one's factorisation: every answer is
        // the direct solve's (1e-8, as above), and starting from the earlier solutions
        // extrapolated takes fewer GMRES iterations in all than starting from the last
        // solution alone (the start's residual is second order in the step, not first).
        let options = SdOptions::default();
        let path = |k: usize| bodies(0.004 * k as f64, 0.01 * k as f64);
        let iterations = |extrapolate: bool| {
            let mut sequence = SequenceMobility::new(&path(0), &options, None).unwrap();
            sequence.solve(&load()).unwrap();
            let mut total = 0;
            for k in 1..6 {
                let mut reference = sequence.into_reference();
                if !extrapolate {
                    if let Some(solved) = &mut reference.solved {
                        solved.history.keep_latest_only();
                    }
                }
                sequence = SequenceMobility::new(&path(k), &options, Some(reference)).unwrap();
                let xi = sequence.solve(&load()).unwrap();
                let error = relative_error(&xi, &direct(&path(k), &options, &load()));
                assert!(error < 1e-8, "step {k}: error {error:e}");
                assert_eq!(sequence.factorisations(), 0, "step {k}");
                total += sequence.iterations();
            }
            total
        };
        let (extrapolated, last_only) = (iterations(true), iterations(false));
        assert!(
            extrapolated < last_only,
            "{extrapolated} iterations extrapolated, {last_only} from the last solution"
        );
    }

    #[test]
    fn a_configuration_far_from_the_reference_is_factored_afresh_with_the_same_answer() {
        // Turned by 0.3 to 0.9 rad and shifted by half a radius, the old factorisation is no
        // longer a good preconditioner: either GMRES converges slowly (the reference is
        // then marked stale) or it gives up and the configuration is factored. Both give
        // the direct answer.
        let options = SdOptions {
            model: Model::SdFts,
            ..SdOptions::default()
        };
        let first = SequenceMobility::new(&bodies(0.0, 0.0), &options, None).unwrap();
        let far = bodies(0.3, 0.5);
        let mut next = SequenceMobility::new(&far, &options, Some(first.into_reference())).unwrap();
        let xi = next.solve(&load()).unwrap();
        assert!(relative_error(&xi, &direct(&far, &options, &load())) < 1e-8);
        let refactored = next.factorisations() == 1;
        let stale = next.reference.stale;
        assert!(
            refactored || stale,
            "{} iterations, neither refactored nor stale",
            next.iterations()
        );
        assert_eq!(stale, !refactored && next.iterations() > REFRESH_AFTER);
        // The same configuration again: a stale reference is factored afresh, a refactored
        // one (this configuration's own) serves without a factorisation.
        let after = SequenceMobility::new(&far, &options, Some(next.into_reference())).unwrap();
        assert_eq!(after.factorisations(), usize::from(stale));
    }

    #[test]
    fn without_a_serving_factor_the_direct_solve_answers_and_marks_the_reference_stale() {
        // The last resort of `solve` (GMRES failed even with the configuration's own
        // factor, which no scene of the tests makes happen): reached here by removing the
        // iterations' operator, as `solve` itself does once it falls back. Each solve is
        // then the direct one (the same answer to rounding, one factorisation each, no
        // iterations), and the reference is stale, so the next configuration is factored
        // afresh instead of being preconditioned by it.
        let options = SdOptions {
            model: Model::SdFts,
            ..SdOptions::default()
        };
        let start = bodies(0.0, 0.0);
        let mut mobility = SequenceMobility::new(&start, &options, None).unwrap();
        mobility.nearby = None;
        let want = direct(&start, &options, &load());
        for k in 1..=2 {
            let xi = mobility.solve(&load()).unwrap();
            assert!(relative_error(&xi, &want) < 1e-12, "solve {k}");
            assert_eq!(mobility.factorisations(), 1 + k, "solve {k}");
            assert_eq!(mobility.iterations(), 0, "solve {k}");
            assert!(mobility.reference.stale, "solve {k}");
        }
        let moved = bodies(0.02, 0.05);
        let next =
            SequenceMobility::new(&moved, &options, Some(mobility.into_reference())).unwrap();
        assert_eq!(next.factorisations(), 1);
        assert!(!next.reference.stale);
    }

    #[test]
    fn other_bodies_or_options_are_not_served_by_the_reference() {
        let options = SdOptions {
            model: Model::SdFts,
            ..SdOptions::default()
        };
        let start = bodies(0.0, 0.0);
        let reference = || {
            SequenceMobility::new(&start, &options, None)
                .unwrap()
                .into_reference()
        };
        // Two of the bodies merged into one.
        let positions = start.positions().to_vec();
        let labels: Vec<i64> = (0..12).map(|i| if i < 8 { 0 } else { 1 }).collect();
        let merged = Configuration::new(positions, &labels).unwrap();
        let m = SequenceMobility::new(&merged, &options, Some(reference())).unwrap();
        assert_eq!(m.factorisations(), 1);
        let other_model = SdOptions {
            model: Model::RpyFts,
            ..options
        };
        let m = SequenceMobility::new(&start, &other_model, Some(reference())).unwrap();
        assert_eq!(m.factorisations(), 1);
        // A scene whose two matrices would pass the dense memory limit (one alone would
        // not): 2 200 spheres of sd-fts, 4.7 GB a matrix against 8 GiB. Refused before any
        // allocation, so the direct solve takes it.
        let lattice: Vec<Vector3<f64>> = (0..2200)
            .map(|k| Vector3::new((k % 13) as f64, ((k / 13) % 13) as f64, (k / 169) as f64) * 2.5)
            .collect();
        let large = Configuration::new(lattice, &[0; 2200]).unwrap();
        assert!(dense_peak_bytes(options.model, 2200, 1) <= MAX_DENSE_BYTES);
        assert!(SequenceMobility::new(&large, &options, None).is_none());
        // The multipole rung has no reusable factorisation.
        let multipole = SdOptions {
            model: Model::MpL2,
            ..options
        };
        assert!(SequenceMobility::new(&start, &multipole, None).is_none());
    }
}
