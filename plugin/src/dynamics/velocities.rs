//! Body velocities of a scene in a given set of poses: the mobility problem
//! `R_body xi = [F, T]` of the full Stokesian Dynamics system (thesis eq. 4.6 with the
//! rigid projection of [`crate::stokesian::StokesianSystem`]) at every evaluation, or rung 1
//! ([`BodyFrameMobility`], exact and `O(1)`) when the scene holds one body.
//!
//! The hydrodynamics works about each body's centroid `c`; for the caller's reference
//! point `x`, with `r = x - c`, the torque about the centroid is `T_c = T_x + r x F` and the
//! reference point moves with `V_x = V_c + W x r` (rigid-body kinematics).
//!
//! Bodies that touched without sticking are kept from approaching further by normal
//! contact forces at their closest spheres, the least forces that do so (a linear
//! complementarity problem on the mobility; see `constraint_correction`).

use super::body_frame::BodyFrameMobility;
use super::body_ladder::{ladder_twists, LadderCache};
use super::lie::{Pose, Twist};
use super::options::BodyCoupling;
use super::report::DynamicsError;
use super::scene::{Body, Scene};
use crate::geometry::Configuration;
use crate::mobility::Truncation;
use crate::periodic::PeriodicCell;
use crate::stokesian::{
    Boundary, FactoredReference, IterativeSd, IterativeSdError, IterativeSdOptions,
    IterativeSolution, SdError, SdOptions, SequenceMobility, SolutionHistory, StokesianSystem,
    ITERATIVE_FROM_SPHERES, REUSE_FROM_UNKNOWNS,
};
use nalgebra::{DMatrix, DVector, Vector3};

/// The rung-1 mobility of a one-body scene, with what it was computed for.
#[derive(Debug, Clone)]
pub(crate) struct Rung1Cache {
    sd: SdOptions,
    offsets: Vec<Vector3<f64>>,
    /// Centroid of the offsets (body frame).
    centroid: Vector3<f64>,
    pub(crate) mobility: BodyFrameMobility,
}

impl Rung1Cache {
    fn new(body: &Body, sd: &SdOptions) -> Result<Self, DynamicsError> {
        let config = Configuration::single_body(body.offsets.clone())?;
        let centroid = config.body_centres()[0];
        Ok(Self {
            sd: *sd,
            offsets: body.offsets.clone(),
            centroid,
            mobility: BodyFrameMobility::new(&config, sd)?,
        })
    }

    fn is_for(&self, body: &Body, sd: &SdOptions) -> bool {
        self.sd == *sd && self.offsets == body.offsets
    }
}

/// Refreshes the scene's caches: rung 1 for a one-body scene in free space, the body-level
/// ladder's per-body responses for several bodies in free space with
/// [`BodyCoupling::Ladder`] (each kept while its body's geometry and the model are
/// unchanged); dropped otherwise. In a periodic cell every scene, one body or several, is
/// stepped with the whole scene's periodic SD solve at every evaluation (rung 1 is exact
/// only in free space: the lattice breaks rotation invariance; the body-level ladder is
/// free-space only in this version, so [`BodyCoupling::Ladder`] falls back to it there).
/// Contacts, merging and wrapping in a cell: `dynamics/cell.rs`.
pub(crate) fn prepare(
    scene: &mut Scene,
    sd: &SdOptions,
    coupling: BodyCoupling,
) -> Result<(), DynamicsError> {
    let periodic = sd.boundary != Boundary::Free;
    if periodic && !scene.held.is_empty() {
        return Err(DynamicsError::Options(
            "bodies held at rest are free-space only: in a periodic cell the force that holds them would drive a mean flow".into(),
        ));
    }
    scene.ladder = match coupling {
        BodyCoupling::Ladder { near_gap }
            if !periodic && scene.bodies.len() > 1 && scene.held.is_empty() =>
        {
            Some(LadderCache::refreshed(
                scene.ladder.take(),
                scene,
                sd,
                near_gap,
            )?)
        }
        _ => None,
    };
    match scene.bodies.as_slice() {
        [body] if !periodic && scene.held.is_empty() => {
            if !scene.rung1.as_ref().is_some_and(|c| c.is_for(body, sd)) {
                scene.rung1 = Some(Rung1Cache::new(body, sd)?);
            }
        }
        _ => scene.rung1 = None,
    }
    Ok(())
}

/// The poses of a scene's bodies.
pub(crate) fn poses(scene: &Scene) -> Vec<Pose> {
    scene
        .bodies
        .iter()
        .map(|b| Pose {
            x: b.centre,
            q: b.orientation,
        })
        .collect()
}

/// What one run of evaluations carries from one solve to the next (RK stages and steps
/// move the spheres little): for the matrix-free periodic solve the last solutions of the
/// coupled system, whose extrapolation to the next configuration starts its solve
/// ([`SolutionHistory`]; GMRES stops on the same residual test); for the dense free-space
/// solve the last far-field factorisation, the next configuration's preconditioner
/// ([`SequenceMobility`]); and the work spent.
#[derive(Default)]
pub(crate) struct WarmStart {
    memory: SolveMemory,
    reference: Option<FactoredReference>,
    /// GMRES iterations of every iterative solve so far.
    pub(crate) iterations: usize,
    /// Dense far-field factorisations so far.
    pub(crate) factorisations: usize,
}

impl WarmStart {
    /// A warm start that goes on from `memory`'s solutions (leaving it empty until
    /// [`Self::keep_in`]).
    pub(crate) fn continuing(memory: &mut SolveMemory) -> Self {
        Self {
            memory: std::mem::take(memory),
            ..Self::default()
        }
    }

    /// Leaves the latest solutions in `memory` for the next call.
    pub(crate) fn keep_in(&mut self, memory: &mut SolveMemory) {
        *memory = std::mem::take(&mut self.memory);
    }
}

/// The matrix-free solves' latest solutions (the coupled system's unknowns at the last few
/// configurations solved, `stokesian/solution_history.rs`), carried from one call to the
/// next of the same scene: [`super::advance_observed_with`] and [`body_velocities_with`]
/// start their periodic matrix-free solves ([`ITERATIVE_FROM_SPHERES`] spheres or more, F/T
/// model) from them extrapolated to the new configuration, and leave theirs. The stop test
/// is the same whatever the start (`|b - A x| <= tol |b|`), so a velocity evaluation differs
/// from a fresh memory's only within the GMRES tolerance (an advance's located contacts,
/// and merges drawn from their times, can follow that difference), and a start worse than
/// zero is dropped (GMRES). Dense solves neither read nor write it: every free-space answer
/// is the same bits with any memory.
#[derive(Default)]
pub struct SolveMemory {
    solved: SolutionHistory,
    iterations: usize,
}

impl SolveMemory {
    /// Whether no solution is held (nothing was solved matrix-free).
    pub fn is_empty(&self) -> bool {
        self.solved.is_empty()
    }

    /// GMRES iterations of every solve made through this memory so far.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// `sd`'s solution under `external` (`[F, T]` per body), started from the held
    /// solutions extrapolated to the sphere centres `centres` (moves by minimum image in
    /// `cell`: a body wrapped into the cell has not moved), then held.
    pub(crate) fn solve(
        &mut self,
        sd: &IterativeSd,
        centres: &[Vector3<f64>],
        cell: &PeriodicCell,
        external: &[f64],
    ) -> Result<IterativeSolution, IterativeSdError> {
        let moved = |p: &Vector3<f64>, q: &Vector3<f64>| cell.minimum_image(&(p - q));
        let guess = self.solved.guess(centres, sd.unknowns(), moved);
        let solution = sd.solve_from(external, guess.as_deref())?;
        self.iterations += solution.info.iterations;
        self.solved.push(centres, &solution.unknowns);
        Ok(solution)
    }
}

/// Velocities of the scene's bodies if they stood at `poses` (the scene's geometry and
/// loads, other poses). Call [`prepare`] first: it chose rung 1, the body-level ladder or
/// the full dense solve. Bounced pairs within `contact_distance` are kept from approaching
/// by normal contact forces (in the full solve: a scene with bounced pairs is not
/// laddered). A matrix-free solve starts from `warm` and leaves its solution there. Every
/// returned twist is finite.
pub(crate) fn twists_at(
    scene: &Scene,
    poses: &[Pose],
    sd: &SdOptions,
    contact_distance: f64,
    warm: &mut WarmStart,
) -> Result<Vec<Twist>, DynamicsError> {
    let f = scene.force_per_sphere;
    let twists = match (&scene.rung1, scene.bodies.as_slice()) {
        _ if !scene.held.is_empty() => full_twists(scene, poses, sd, contact_distance, warm)?,
        (Some(cache), [body]) => {
            let pose = poses[0];
            let force = f * body.offsets.len() as f64;
            let r = -(pose.q * cache.centroid);
            let torque_c = body.torque + r.cross(&force);
            let (v, w) = cache.mobility.velocities(&pose.q, &force, &torque_c);
            vec![Twist {
                v: v + w.cross(&r),
                w,
            }]
        }
        _ => match &scene.ladder {
            Some(cache) if scene.non_sticking.is_empty() => {
                ladder_twists(scene, cache, poses, sd, warm)?
            }
            _ => full_twists_from(
                scene,
                poses,
                sd,
                contact_distance,
                ITERATIVE_FROM_SPHERES,
                warm,
            )?,
        },
    };
    match twists.iter().all(Twist::is_finite) {
        true => Ok(twists),
        false => Err(DynamicsError::NotFinite { t: scene.time }),
    }
}

/// Body velocities by the whole scene's mobility problem `R_body xi = [F, T]`, with the
/// normal contact forces of bounced pairs (see [`constraint_correction`]), reusing what
/// `warm` carries (a fresh one: the direct solve).
pub(super) fn full_twists(
    scene: &Scene,
    poses: &[Pose],
    sd: &SdOptions,
    contact_distance: f64,
    warm: &mut WarmStart,
) -> Result<Vec<Twist>, DynamicsError> {
    full_twists_from(
        scene,
        poses,
        sd,
        contact_distance,
        ITERATIVE_FROM_SPHERES,
        warm,
    )
}

/// [`full_twists`], solved matrix-free in a periodic cell from `iterative_from` spheres
/// (starting from `warm`).
fn full_twists_from(
    scene: &Scene,
    poses: &[Pose],
    sd: &SdOptions,
    contact_distance: f64,
    iterative_from: usize,
    warm: &mut WarmStart,
) -> Result<Vec<Twist>, DynamicsError> {
    let mut positions = Vec::with_capacity(scene.n_spheres());
    let mut labels = Vec::with_capacity(scene.n_spheres());
    for (b, (body, pose)) in scene.bodies.iter().zip(poses).enumerate() {
        positions.extend(body.offsets.iter().map(|d| pose.x + pose.q * d));
        labels.extend(std::iter::repeat_n(b as i64, body.offsets.len()));
    }
    let config = Configuration::new(positions, &labels)?;
    let centroids = config.body_centres();
    let mut external = Vec::with_capacity(6 * scene.bodies.len());
    for ((body, pose), c) in scene.bodies.iter().zip(poses).zip(&centroids) {
        let force = scene.force_per_sphere * body.offsets.len() as f64;
        let torque_c = body.torque + (pose.x - c).cross(&force);
        external.extend(force.iter().chain(torque_c.iter()));
    }
    let free: Vec<bool> = scene
        .bodies
        .iter()
        .map(|b| !scene.held.contains(&b.label))
        .collect();
    let mut mobility = SceneMobility::new(&config, sd, iterative_from, &free, warm)?;
    let mut xi = mobility.solve_warm(&DVector::from_vec(external), &config, warm)?;
    let rows = contact_rows(scene, &config, &centroids, contact_distance, sd);
    if !rows.is_empty() {
        xi += constraint_correction(&mut mobility, &xi, &rows)?;
    }
    mobility.hand_back(warm);
    Ok(xi
        .as_slice()
        .chunks_exact(6)
        .zip(poses)
        .zip(&centroids)
        .map(|((xi, pose), c)| {
            let v = Vector3::new(xi[0], xi[1], xi[2]);
            let w = Vector3::new(xi[3], xi[4], xi[5]);
            Twist {
                v: v + w.cross(&(pose.x - c)),
                w,
            }
        })
        .collect())
}

/// The whole scene's body mobility `R_body^-1`, applied to loads `[F, T]` per body.
enum SceneMobility {
    /// The Cholesky factor of the free bodies' block `R_ff` of the dense body resistance,
    /// and their unknowns (indices into the `6 B` of `[V, W]` per body). A held body's
    /// twist is zero, so `R_ff xi_f = [F, T]_f` (its own load is whatever holds it) and
    /// `xi` is zero on it.
    Held {
        cholesky: nalgebra::Cholesky<f64, nalgebra::Dyn>,
        free: Vec<usize>,
        dof: usize,
    },
    /// Every body free, from [`REUSE_FROM_UNKNOWNS`] far-field unknowns in free space with an
    /// `rpy`/`sd` model: the dense solve preconditioned by the far-field factorisation of
    /// an earlier nearby configuration, or factored afresh when none serves.
    Reused(Box<SequenceMobility>),
    /// Every body free otherwise (a small scene, the multipole rung, a small periodic
    /// scene): the Cholesky factor of the dense body resistance.
    Dense(nalgebra::Cholesky<f64, nalgebra::Dyn>),
    /// A periodic scene of [`ITERATIVE_FROM_SPHERES`] spheres or more with an F/T model:
    /// the matrix-free solve (PME far field, sparse lubrication, GMRES to
    /// [`crate::stokesian::RESIDUAL_PER_EWALD_TOLERANCE`] times the Ewald tolerance), which needs memory and time per product linear in `N` (times
    /// `log N`) where the dense solve needs `N^2` and `N^3`.
    Iterative(Box<IterativeSd>, PeriodicCell),
}

impl SceneMobility {
    /// The mobility of `config`, matrix-free in a periodic cell (F/T models) from
    /// `iterative_from` spheres; `free[b]` is false for a body held at rest (free space
    /// only, [`prepare`]). A dense solve takes `warm`'s factorisation as its reference
    /// where it serves ([`Self::hand_back`] returns it).
    fn new(
        config: &Configuration,
        sd: &SdOptions,
        iterative_from: usize,
        free: &[bool],
        warm: &mut WarmStart,
    ) -> Result<Self, DynamicsError> {
        if let (Boundary::Periodic { cell, tolerance }, Truncation::Ft, true) = (
            sd.boundary,
            sd.model.truncation(),
            config.len() >= iterative_from,
        ) {
            let options = IterativeSdOptions::in_place_of_dense(sd.model, sd.near_field, tolerance);
            let solve = IterativeSd::new(config, cell, &options)?;
            return Ok(Self::Iterative(Box::new(solve), cell));
        }
        let all_free = free.iter().all(|&f| f);
        let unknowns = config.len() * sd.model.truncation().dof();
        if all_free && unknowns >= REUSE_FROM_UNKNOWNS {
            if let Some(sequence) = SequenceMobility::new(config, sd, warm.reference.take()) {
                return Ok(Self::Reused(Box::new(sequence)));
            }
        }
        warm.factorisations += 1;
        let resistance = StokesianSystem::new(config, sd)?.body_resistance();
        let not_spd = || SdError::BodyResistanceNotPositiveDefinite;
        if all_free {
            let cholesky = resistance.cholesky().ok_or_else(not_spd)?;
            return Ok(Self::Dense(cholesky));
        }
        let dof = resistance.nrows();
        let free: Vec<usize> = (0..dof).filter(|k| free[k / 6]).collect();
        let block = resistance.select_rows(&free).select_columns(&free);
        Ok(Self::Held {
            cholesky: block.cholesky().ok_or_else(not_spd)?,
            free,
            dof,
        })
    }

    /// `R_body^-1 load` at `config`, a matrix-free solve started from `warm`'s earlier
    /// solutions extrapolated to it (`warm` then records its solution and counts its
    /// iterations).
    fn solve_warm(
        &mut self,
        load: &DVector<f64>,
        config: &Configuration,
        warm: &mut WarmStart,
    ) -> Result<DVector<f64>, DynamicsError> {
        match self {
            Self::Iterative(solve, cell) => {
                let memory = &mut warm.memory;
                let solution = memory.solve(solve, config.positions(), cell, load.as_slice())?;
                warm.iterations += solution.info.iterations;
                Ok(DVector::from_vec(solution.xi))
            }
            _ => self.solve(load),
        }
    }

    /// `R_body^-1 load`.
    fn solve(&mut self, load: &DVector<f64>) -> Result<DVector<f64>, DynamicsError> {
        match self {
            Self::Held {
                cholesky,
                free,
                dof,
            } => {
                let xi = cholesky.solve(&load.select_rows(free.iter()));
                let mut out = DVector::zeros(*dof);
                for (&k, v) in free.iter().zip(xi.iter()) {
                    out[k] = *v;
                }
                Ok(out)
            }
            Self::Reused(sequence) => Ok(DVector::from_vec(sequence.solve(load.as_slice())?)),
            Self::Dense(cholesky) => Ok(cholesky.solve(load)),
            Self::Iterative(solve, _) => {
                let (xi, _) = solve.body_velocities(load.as_slice())?;
                Ok(DVector::from_vec(xi))
            }
        }
    }

    /// Returns a reusable factorisation to `warm` for the next configuration, with the work
    /// it cost.
    fn hand_back(self, warm: &mut WarmStart) {
        if let Self::Reused(sequence) = self {
            warm.iterations += sequence.iterations();
            warm.factorisations += sequence.factorisations();
            warm.reference = Some(sequence.into_reference());
        }
    }
}

/// For every pair of spheres of a bounced body pair (see [`super::advance`]) closer than
/// twice the contact distance (the zone in which the pair stays bounced), the row `J` with `J xi` = the normal separation rate
/// `n . (u_j - u_i)` (`u = V + W x (p - c)`, `n` from sphere `i` to sphere `j`; in a periodic
/// cell from sphere `i` to the nearest image of sphere `j`, whose rigid velocity is that of
/// `j`: a lattice translation changes no arm `p - c`).
fn contact_rows(
    scene: &Scene,
    config: &Configuration,
    centroids: &[Vector3<f64>],
    contact_distance: f64,
    sd: &SdOptions,
) -> Vec<DVector<f64>> {
    let body_of = config.body_of();
    let p = config.positions();
    let index = |label: i64| scene.bodies.iter().position(|b| b.label == label);
    let bounced: Vec<(usize, usize)> = scene
        .non_sticking
        .iter()
        .filter_map(|&(la, lb)| Some((index(la)?, index(lb)?)))
        .collect();
    let mut rows = Vec::new();
    if bounced.is_empty() {
        return rows;
    }
    let reach = 2.0 + 2.0 * contact_distance;
    let pairs: Vec<(usize, usize, Vector3<f64>)> = match super::cell::cell_of(sd) {
        None => config
            .pairs_within(reach)
            .into_iter()
            .map(|(i, j)| (i, j, p[j] - p[i]))
            .collect(),
        // Bounced pairs are few: every sphere pair of each, by minimum image (a body is
        // shorter than half the cell, so the nearest image is the only one that close).
        Some(cell) => (0..p.len())
            .flat_map(|i| (i + 1..p.len()).map(move |j| (i, j)))
            .filter(|&(i, j)| body_of[i] != body_of[j])
            .map(|(i, j)| (i, j, cell.minimum_image(&(p[j] - p[i]))))
            .filter(|(_, _, d)| d.norm() < reach)
            .collect(),
    };
    for (i, j, d) in pairs {
        let (a, b) = (body_of[i], body_of[j]);
        if !bounced.contains(&(a, b)) && !bounced.contains(&(b, a)) {
            continue;
        }
        let n = d.normalize();
        let mut row = DVector::zeros(6 * scene.bodies.len());
        let ri = (p[i] - centroids[a]).cross(&n);
        let rj = (p[j] - centroids[b]).cross(&n);
        for k in 0..3 {
            row[6 * a + k] = -n[k];
            row[6 * a + 3 + k] = -ri[k];
            row[6 * b + k] = n[k];
            row[6 * b + 3 + k] = rj[k];
        }
        rows.push(row);
    }
    rows
}

/// The velocity change from normal contact forces `lambda >= 0` (pushing the spheres
/// apart) that make no constrained pair approach: the linear complementarity problem
/// `s = J xi0 + A lambda >= 0`, `lambda >= 0`, `s . lambda = 0` with the Delassus matrix
/// `A = J M J^T` (`M = R_body^-1`), solved by projected Gauss-Seidel (Jean & Moreau's
/// non-smooth contact dynamics, here without inertia), 100 sweeps: exact for one contact,
/// converged for the few contacts of bounced pairs.
fn constraint_correction(
    mobility: &mut SceneMobility,
    xi0: &DVector<f64>,
    rows: &[DVector<f64>],
) -> Result<DVector<f64>, DynamicsError> {
    let k = rows.len();
    let mj = rows
        .iter()
        .map(|r| mobility.solve(r))
        .collect::<Result<Vec<_>, _>>()?;
    let a = DMatrix::from_fn(k, k, |i, j| rows[i].dot(&mj[j]));
    let s0: Vec<f64> = rows.iter().map(|r| r.dot(xi0)).collect();
    let mut lambda = vec![0.0; k];
    for _ in 0..100 {
        for i in 0..k {
            let rest: f64 = (0..k)
                .filter(|&j| j != i)
                .map(|j| a[(i, j)] * lambda[j])
                .sum();
            lambda[i] = (-(s0[i] + rest) / a[(i, i)]).max(0.0);
        }
    }
    Ok(mj
        .iter()
        .zip(&lambda)
        .fold(DVector::zeros(xi0.len()), |acc, (m, l)| acc + m * *l))
}

/// Velocities of every body of `scene` in its current poses under its external loads,
/// with model `sd` and body coupling `coupling`: rung 1 for one body (cached in the scene),
/// otherwise the body-level ladder or the full mobility problem. The reference point of each
/// body moves with `v`. In a periodic cell several bodies are first checked as
/// [`super::advance()`] checks them (no body as long as half the cell, no overlap through the
/// boundary).
pub fn body_velocities(
    scene: &mut Scene,
    sd: &SdOptions,
    coupling: BodyCoupling,
) -> Result<Vec<Twist>, DynamicsError> {
    body_velocities_with(scene, sd, coupling, &mut SolveMemory::default())
}

/// [`body_velocities`] whose matrix-free solve starts from `memory` and leaves its solution
/// there ([`SolveMemory`]): after an [`super::advance_observed_with`] of the same memory,
/// the velocities of the state reached cost about one product (its last solve was at that
/// state) instead of a solve from zero.
pub fn body_velocities_with(
    scene: &mut Scene,
    sd: &SdOptions,
    coupling: BodyCoupling,
    memory: &mut SolveMemory,
) -> Result<Vec<Twist>, DynamicsError> {
    scene.validate()?;
    if let Some(cell) = super::cell::cell_of(sd) {
        super::cell::check_scene(scene, &cell)?;
    }
    prepare(scene, sd, coupling)?;
    let mut warm = WarmStart::continuing(memory);
    let twists = twists_at(
        scene,
        &poses(scene),
        sd,
        super::options::DEFAULT_CONTACT_DISTANCE,
        &mut warm,
    );
    warm.keep_in(memory);
    twists
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    fn periodic(side: f64) -> SdOptions {
        SdOptions {
            model: crate::stokesian::Model::RpyFt,
            boundary: Boundary::Periodic {
                cell: crate::periodic::PeriodicCell::cubic(side).unwrap(),
                tolerance: 1e-9,
            },
            ..SdOptions::default()
        }
    }

    #[test]
    fn one_sphere_in_a_periodic_cell_moves_at_hasimotos_speed() {
        // Hasimoto (1959), exact for rpy-ft: U/U0 = 1 - 2.83729748/L + (4 pi/3)/L^3; the
        // Ewald tolerance 1e-9 and the constant's 9 digits allow 1e-7.
        for side in [5.0, 12.0] {
            let mut scene = Scene::from_configuration(
                &Configuration::single_body(vec![Vector3::new(0.3, 4.9, -1.0)]).unwrap(),
            )
            .unwrap();
            scene.force_per_sphere = Vector3::new(0.0, -1.0, 0.0);
            let twist =
                body_velocities(&mut scene, &periodic(side), BodyCoupling::Dense).unwrap()[0];
            let hasimoto = crate::periodic::hasimoto_speed(side);
            assert!(
                (-twist.v.y - hasimoto).abs() < 1e-7,
                "L = {side}: {twist:?}"
            );
        }
    }

    #[test]
    fn rung_one_and_the_full_problem_agree_for_an_off_centre_reference_point() {
        // A bent trimer with reference point away from its centroid, a torque and an
        // oblique force: rung 1 against the full mobility problem (the same SD operator,
        // evaluated in another frame), relative 1e-9 (see body_frame.rs for the bound).
        let q = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.9);
        let body = Body {
            label: 3,
            centre: Vector3::new(1.0, 2.0, 0.5),
            orientation: q,
            offsets: vec![
                Vector3::new(0.3, 0.0, 0.0),
                Vector3::new(2.3, 0.0, 0.0),
                Vector3::new(2.3, 2.05, 0.0),
            ],
            sphere_ids: vec![0, 1, 2],
            torque: Vector3::new(0.1, -0.3, 0.2),
        };
        let mut scene = Scene::new(vec![body]).unwrap();
        scene.force_per_sphere = Vector3::new(0.2, -1.0, 0.1);
        let sd = SdOptions::default();
        let fast = body_velocities(&mut scene, &sd, BodyCoupling::Dense).unwrap()[0];
        let full =
            full_twists(&scene, &poses(&scene), &sd, 0.0, &mut WarmStart::default()).unwrap()[0];
        let scale = fast.v.norm();
        assert!((fast.v - full.v).norm() < 1e-9 * scale);
        assert!((fast.w - full.w).norm() < 1e-9 * scale);
    }

    #[test]
    fn the_matrix_free_periodic_solve_steps_the_dense_solve() {
        // Three bodies (a dimer, a bent trimer and a sphere) in a 10 a cell, sd-ft, the
        // dimer and the trimer 0.004 a apart and bounced (their contact row active with a
        // contact distance of 0.01 a): the matrix-free route (PME far field, GMRES to 1e-9)
        // against the dense one (Ewald sum, Cholesky). Both far fields leave entry errors up
        // to the Ewald tolerance 1e-9 of the self mobility; the lubricated pair at gap
        // 0.004 a amplifies them through the resistance's conditioning: measured 1.6e-9 of
        // the largest speed (the same with GMRES to 1e-11), tolerance 1e-6. The contact
        // force changes the velocities by 2.3e-3 of it, so a route that dropped it would
        // fail.
        let body = |label: i64, centre: Vector3<f64>, offsets: Vec<Vector3<f64>>| Body {
            label,
            centre,
            // Turned about y only: the trimer stays above y = 1, the dimer below y = -1.
            orientation: UnitQuaternion::from_euler_angles(0.0, 0.7 * label as f64, 0.0),
            sphere_ids: (0..offsets.len())
                .map(|i| 10 * label as usize + i)
                .collect(),
            offsets,
            torque: Vector3::new(0.05, 0.0, -0.1),
        };
        let trimer = vec![
            Vector3::zeros(),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(2.0, 2.0, 0.0),
        ];
        let dimer = vec![Vector3::zeros(), Vector3::new(0.0, -2.0, 0.0)];
        // The dimer's first sphere 2.004 a below the trimer's first.
        let mut scene = Scene::new(vec![
            body(0, Vector3::new(1.0, 1.0, 1.0), dimer),
            body(1, Vector3::new(1.0, 3.004, 1.0), trimer),
            body(2, Vector3::new(6.0, 3.0, 7.0), vec![Vector3::zeros()]),
        ])
        .unwrap();
        scene.force_per_sphere = Vector3::new(0.1, -1.0, 0.0);
        scene.non_sticking.push((0, 1));
        let mut sd = periodic(10.0);
        sd.model = crate::stokesian::Model::SdFt;
        let at = poses(&scene);
        let cold = || WarmStart::default();
        let dense = full_twists_from(&scene, &at, &sd, 0.01, usize::MAX, &mut cold()).unwrap();
        let free = full_twists_from(&scene, &at, &sd, 0.01, 0, &mut cold()).unwrap();
        let scale = dense.iter().map(|t| t.v.norm()).fold(0.0, f64::max);
        for (d, f) in dense.iter().zip(&free) {
            assert!((d.v - f.v).norm() < 1e-6 * scale, "{d:?} {f:?}");
            assert!((d.w - f.w).norm() < 1e-6 * scale, "{d:?} {f:?}");
        }
        let config = Configuration::new(
            scene
                .bodies
                .iter()
                .flat_map(|b| b.world_positions())
                .collect(),
            &[0, 0, 1, 1, 1, 2],
        )
        .unwrap();
        assert!(matches!(
            SceneMobility::new(&config, &sd, 0, &[true; 3], &mut cold()).unwrap(),
            SceneMobility::Iterative(..)
        ));
    }

    #[test]
    fn a_call_continued_from_the_last_ones_memory_starts_where_it_ended() {
        // A host advancing a cell one step per call: 1 000 single spheres
        // (ITERATIVE_FROM_SPHERES, so every evaluation is the matrix-free solve) at volume
        // fraction 0.02, rpy-ft at Ewald 1e-6 (GMRES to 1e-6), settling under one force.
        // The second call with the first one's memory takes fewer GMRES iterations than with
        // a fresh memory and reaches the same state, and the velocities of that state from
        // the memory (its last solve was there: at most one iteration) are a fresh solve's,
        // within what the tolerance leaves (1e-6 of the residual, times the conditioning of
        // a dilute suspension, below 10).
        let n = ITERATIVE_FROM_SPHERES;
        let side = (n as f64 * 4.0 * std::f64::consts::PI / 3.0 / 0.02).cbrt();
        let cell = crate::periodic::PeriodicCell::cubic(side).unwrap();
        let centres = crate::periodic::random_suspension(n, &cell, 0.5, 3).unwrap();
        let labels: Vec<i64> = (0..n as i64).collect();
        let mut scene =
            Scene::from_configuration(&Configuration::new(centres, &labels).unwrap()).unwrap();
        scene.force_per_sphere = Vector3::new(0.0, -1.0, 0.0);
        let mut sd = periodic(side);
        sd.boundary = Boundary::Periodic {
            cell,
            tolerance: 1e-6,
        };
        let options = crate::dynamics::AdvanceOptions {
            dt: 0.5,
            sd,
            ..Default::default()
        };
        let step = |scene: &mut Scene, memory: &mut SolveMemory| {
            crate::dynamics::advance_observed_with(scene, 0.5, &options, memory, |_, _| {
                std::ops::ControlFlow::Continue(())
            })
            .unwrap()
        };
        let mut memory = SolveMemory::default();
        step(&mut scene, &mut memory);
        assert!(!memory.is_empty());
        let (mut warm_scene, mut cold_scene) = (scene.clone(), scene);
        let warm = step(&mut warm_scene, &mut memory);
        let cold = step(&mut cold_scene, &mut SolveMemory::default());
        assert!(
            warm.linear_iterations < cold.linear_iterations,
            "{} warm against {} from zero",
            warm.linear_iterations,
            cold.linear_iterations
        );
        let bound = 1e-5;
        let moved = |s: &Scene| s.bodies.iter().map(|b| b.centre).collect::<Vec<_>>();
        for (w, c) in moved(&warm_scene).iter().zip(moved(&cold_scene)) {
            assert!((w - c).norm() < bound * options.dt, "{w} {c}");
        }
        let coupling = BodyCoupling::Dense;
        let before = memory.iterations();
        let remembered = body_velocities_with(&mut warm_scene, &sd, coupling, &mut memory);
        let mut fresh_memory = SolveMemory::default();
        let fresh = body_velocities_with(&mut warm_scene, &sd, coupling, &mut fresh_memory);
        let fresh = fresh.unwrap();
        let (carried, from_zero) = (memory.iterations() - before, fresh_memory.iterations());
        assert!(
            carried <= 1 && from_zero > 1,
            "{carried} against {from_zero}"
        );
        let plain = body_velocities(&mut warm_scene, &sd, coupling).unwrap();
        assert_eq!(
            plain, fresh,
            "body_velocities is body_velocities_with a fresh memory"
        );
        for (r, f) in remembered.unwrap().iter().zip(&fresh) {
            assert!(
                (r.v - f.v).norm() < bound && (r.w - f.w).norm() < bound,
                "{r:?} {f:?}"
            );
        }
    }

    #[test]
    fn time_stepping_a_large_scene_reuses_the_factorisation_with_the_direct_answer() {
        // Four DLCA-46 aggregates a radius apart (one near group, so every evaluation is
        // the whole scene's dense solve), 184 spheres of sd-fts (2 024 unknowns): past
        // REUSE_FROM_UNKNOWNS, the run preconditions each evaluation with an earlier
        // factorisation. Its velocities are the direct solve's to the GMRES tolerance
        // (1e-10 of the block system; 1e-8 of the fastest body allows for the conditioning
        // of R_body), with fewer factorisations than evaluations.
        const SIZE: usize = 46;
        let shapes: Vec<Vec<Vector3<f64>>> = (0..4)
            .map(|k| crate::generate::dlca(SIZE, 11 + k, &Default::default()).unwrap())
            .collect();
        let radius = |shape: &[Vector3<f64>]| crate::characterize::collision_radius(shape);
        let spacing = 2.0 * shapes.iter().map(|s| radius(s)).fold(0.0, f64::max) + 1.0;
        let mut positions = Vec::new();
        let mut labels = Vec::new();
        for (k, shape) in shapes.iter().enumerate() {
            let c = shape.iter().sum::<Vector3<f64>>() / shape.len() as f64;
            let at = Vector3::new((k % 2) as f64, (k / 2) as f64, 0.0) * spacing;
            positions.extend(shape.iter().map(|p| p - c + at));
            labels.extend([k as i64; SIZE]);
        }
        let options = crate::dynamics::AdvanceOptions {
            dt: 0.25,
            ..Default::default()
        };
        let unknowns = positions.len() * options.sd.model.truncation().dof();
        assert!(unknowns >= REUSE_FROM_UNKNOWNS);
        let mut scene =
            Scene::from_configuration(&Configuration::new(positions, &labels).unwrap()).unwrap();
        let sd = options.sd;
        let mut worst: f64 = 0.0;
        let report =
            crate::dynamics::advance_observed(&mut scene, 1.0, &options, |state, twists| {
                let direct = full_twists(state, &poses(state), &sd, 0.0, &mut WarmStart::default());
                let direct = direct.unwrap();
                let scale = direct.iter().map(|t| t.v.norm()).fold(0.0, f64::max);
                for (d, t) in direct.iter().zip(twists) {
                    worst = worst.max((d.v - t.v).norm().max((d.w - t.w).norm()) / scale);
                }
                std::ops::ControlFlow::Continue(())
            })
            .unwrap();
        assert!(worst < 1e-8, "worst relative difference {worst:e}");
        assert!(
            report.factorisations < report.evaluations && report.linear_iterations > 0,
            "{report:?}"
        );
    }
}
