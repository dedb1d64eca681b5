//! The service's engine side: one request in, one response out, with no transport.
//!
//! [`Engine::handle`] validates the request ([`easd_protocol::validate_scene`] for the
//! fields, [`Configuration::new`] for overlaps), solves it in engine units and writes the
//! answer in SI. The iceoryx2 loop ([`super::serve`]) and the in-process tests call the
//! same function, so a service answer and an in-process call are the same arithmetic.
//!
//! Response entries: every sphere in request order, then every body in request order
//! (after an advance with merges, only the surviving bodies).

use super::advance::answer_advance;
use super::body_cache::BodyCache;
use super::carried_solves::{CarriedSolves, HostId, SceneKey};
use super::scene_loads::{
    external_loads, iterative_error, map_geometry_error, model_for, per_body, sd_error,
};
use crate::dynamics::{settle, SettleOptions, SolveMemory, DEFAULT_DT, MIN_WINDOW_STEPS};
use crate::geometry::Configuration;
use crate::mobility::Truncation;
use crate::periodic::PeriodicCell;
use crate::stokesian::{
    Boundary, IterativeSd, IterativeSdOptions, Model, NearFieldOptions, SdOptions, StokesianSystem,
};
use easd_protocol::limits::{DEFAULT_WALL_BUDGET_S, MAX_SPHERES, MAX_STEPS};
use easd_protocol::units::Scales;
use easd_protocol::{
    validate_header, validate_scene, BoundaryCode, EntryKind, ErrorCode, ModelCode, ProtocolError,
    RequestHeader, RequestKind, ResponseHeader, Status, ValidatedScene, WireEntry,
    PROTOCOL_VERSION,
};
use nalgebra::{UnitQuaternion, Vector3};
use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Body velocities and per-sphere hydrodynamic loads of a solved scene, engine units.
pub(super) struct Solution {
    /// `[V, W]` per body (about the centroid).
    pub xi: Vec<f64>,
    /// Hydrodynamic force on each sphere.
    pub force: Vec<Vector3<f64>>,
    /// Hydrodynamic torque on each sphere.
    pub torque: Vec<Vector3<f64>>,
}

/// The answer to one request.
#[derive(Debug, Clone, Copy)]
pub struct Reply {
    /// The response header.
    pub header: ResponseHeader,
    /// The host asked the service to stop.
    pub shutdown: bool,
}

impl Reply {
    /// The refusal of `request` with `error`: status Error, the code and message, no
    /// model, events or other result fields (and no entries).
    pub fn refusal(request: &RequestHeader, error: &ProtocolError) -> Self {
        let mut header = ResponseHeader {
            kind: request.kind,
            request_id: request.request_id,
            status: Status::Error as u32,
            code: error.code as u32,
            ..ResponseHeader::default()
        };
        header.set_message(&error.message);
        Self {
            header,
            shutdown: false,
        }
    }
}

pub use crate::stokesian::ITERATIVE_FROM_SPHERES;

/// The engine behind a service: stateless apart from its cache of single-body
/// resistances, keyed by body-frame geometry (never by host labels), and each host's latest
/// matrix-free solutions of its last scene (`service/carried_solves.rs`). One engine serves
/// every worker of a service at once (`&self`; both are behind locks held only to look up
/// or insert). An answer never depends on what the body cache holds (a cached body is
/// built from its key's offsets, so a hit and a miss give the same bits); a matrix-free
/// periodic solve depends on the carried solutions only within the GMRES tolerance (an
/// Advance's contacts and merge draws can follow that difference), and nothing does after
/// [`Engine::set_carry_solves`]`(false)`.
pub struct Engine {
    cache: Mutex<BodyCache>,
    solves: CarriedSolves,
    iterative_from: usize,
    wall_budget: Duration,
}

/// Why the caller of [`Engine::handle_watched`] interrupts a request between two steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interruption {
    /// The host left or died: nobody will read the answer, so the state reached is
    /// written without the final velocity evaluation (a full solve of the scene).
    HostLeft,
    /// The service is stopping (SIGINT, SIGTERM or Shutdown): the answer is the state
    /// reached with its velocities.
    Stopping,
}

impl Interruption {
    /// The reason as the response message gives it.
    pub fn reason(self) -> &'static str {
        match self {
            Self::HostLeft => "the host left or died",
            Self::Stopping => "the service is stopping (SIGINT, SIGTERM or Shutdown)",
        }
    }
}

/// What may stop a long request between two of its steps: the step budget
/// ([`MAX_STEPS`]), the engine's wall budget and the caller's `interrupted` (the host
/// left, or the service was asked to stop).
pub(super) struct Watch<'a> {
    start: Instant,
    wall_budget: Duration,
    interrupted: &'a dyn Fn() -> Option<Interruption>,
    abandoned: Cell<bool>,
}

impl Watch<'_> {
    /// Whether the request stopped because its host left ([`Interruption::HostLeft`]).
    pub(super) fn abandoned(&self) -> bool {
        self.abandoned.get()
    }

    /// Why the request stops after `steps` steps, if it does.
    pub(super) fn stop_reason(&self, steps: u64) -> Option<String> {
        if steps >= MAX_STEPS {
            Some(format!("the step budget of {MAX_STEPS} steps is spent"))
        } else if self.start.elapsed() > self.wall_budget {
            Some(format!(
                "the wall budget of {:.0} s is spent",
                self.wall_budget.as_secs_f64()
            ))
        } else {
            let interruption = (self.interrupted)()?;
            self.abandoned.set(interruption == Interruption::HostLeft);
            Some(interruption.reason().to_owned())
        }
    }

    /// Refuses a plan of more than [`MAX_STEPS`] steps of `dt` over `duration` with
    /// `TooLarge`, before any step is taken.
    pub(super) fn check_plan(duration: f64, dt: f64) -> Result<(), ProtocolError> {
        let planned = (duration / dt).ceil();
        if planned > MAX_STEPS as f64 {
            return Err(ProtocolError::new(
                ErrorCode::TooLarge,
                format!(
                    "duration {duration:e} s in steps of {dt:e} s is {planned:.3e} steps (limit {MAX_STEPS}); send shorter requests or a larger dt"
                ),
            ));
        }
        Ok(())
    }
}

impl Default for Engine {
    fn default() -> Self {
        Self::with_iterative_from(ITERATIVE_FROM_SPHERES)
    }
}

impl Engine {
    /// A new engine with an empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// An engine that solves periodic F/T mobility requests of `spheres` or more spheres
    /// matrix-free (the default is [`ITERATIVE_FROM_SPHERES`]).
    pub fn with_iterative_from(spheres: usize) -> Self {
        Self {
            cache: Mutex::new(BodyCache::default()),
            solves: CarriedSolves::new(true),
            iterative_from: spheres,
            wall_budget: Duration::from_secs_f64(DEFAULT_WALL_BUDGET_S),
        }
    }

    /// Sets the wall-clock budget of one request (default [`DEFAULT_WALL_BUDGET_S`]): an
    /// advance still running then stops at the next step with status Warning.
    pub fn set_wall_budget(&mut self, budget: Duration) {
        self.wall_budget = budget;
    }

    /// Whether matrix-free solves start from the previous request's solutions of the same
    /// scene (default true; `service/carried_solves.rs`, docs/protocol.md). False makes
    /// every answer the same bits whatever the requests before it (`easd serve
    /// --fresh-solves`).
    pub fn set_carry_solves(&mut self, carry: bool) {
        self.solves = CarriedSolves::new(carry);
    }

    /// Answers one request; `out` receives the response entries. Never panics: a failure
    /// inside the engine becomes an `Internal` error response.
    pub fn handle(
        &self,
        request: &RequestHeader,
        entries: &[WireEntry],
        out: &mut Vec<WireEntry>,
    ) -> Reply {
        self.handle_watched(HostId::IN_PROCESS, request, entries, out, &|| None)
    }

    /// [`Engine::handle`] of a request from `host` (its carried solves are its own) that
    /// asks `interrupted` between the steps of an advance: an [`Interruption`] ends the
    /// advance there, answered with status Warning and the state reached (without
    /// velocities when the host left).
    pub fn handle_watched(
        &self,
        host: HostId,
        request: &RequestHeader,
        entries: &[WireEntry],
        out: &mut Vec<WireEntry>,
        interrupted: &dyn Fn() -> Option<Interruption>,
    ) -> Reply {
        let start = Instant::now();
        let watch = Watch {
            start,
            wall_budget: self.wall_budget,
            interrupted,
            abandoned: Cell::new(false),
        };
        out.clear();
        let mut header = ResponseHeader {
            kind: request.kind,
            request_id: request.request_id,
            ..ResponseHeader::default()
        };
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            self.dispatch(host, request, entries, out, &mut header, &watch)
        }));
        let internal = || {
            ProtocolError::new(
                ErrorCode::Internal,
                "internal failure while handling the request (a bug: please report it with the request)",
            )
        };
        let mut reply = match outcome {
            Ok(Ok(shutdown)) => Reply { header, shutdown },
            Ok(Err(error)) => Reply::refusal(request, &error),
            Err(_) => Reply::refusal(request, &internal()),
        };
        if reply.header.status == Status::Error as u32 {
            out.clear();
        }
        reply.header.wall_ns = start.elapsed().as_nanos() as u64;
        reply
    }

    fn dispatch(
        &self,
        host: HostId,
        request: &RequestHeader,
        entries: &[WireEntry],
        out: &mut Vec<WireEntry>,
        header: &mut ResponseHeader,
        watch: &Watch,
    ) -> Result<bool, ProtocolError> {
        match validate_header(request)? {
            RequestKind::Hello => {
                header.max_spheres = MAX_SPHERES as u32;
                header.set_message(&format!(
                    "easd {} protocol {PROTOCOL_VERSION}; requests: hello mobility resistance advance characterise validate shutdown; models: auto rpy-ft rpy-fts sd-ft sd-fts sd-fts-inter mp-l1 mp-l2 mp-l3 mp-l4 (free space); boundary: free, periodic (all models)",
                    env!("CARGO_PKG_VERSION")
                ));
                return Ok(false);
            }
            RequestKind::Shutdown => return Ok(true),
            _ => {}
        }
        let scene = validate_scene(request, entries)?;
        let periodic = scene.boundary == BoundaryCode::Periodic;
        if periodic && scene.kind == RequestKind::Characterise {
            return Err(ProtocolError::new(
                ErrorCode::Unsupported,
                "characterise is free-space only in this version; periodic scenes take mobility, resistance, advance and validate",
            ));
        }
        let positions: Vec<Vector3<f64>> =
            scene.positions.iter().map(|p| Vector3::from(*p)).collect();
        let labels: Vec<i64> = scene.sphere_body.iter().map(|&b| b as i64).collect();
        let config =
            Configuration::new(positions, &labels).map_err(|e| map_geometry_error(&e, &scene))?;
        let boundary = boundary_for(&scene)?;
        let model = chosen_model(&scene, &config, &boundary, header)?;
        let options = SdOptions {
            model: model.unwrap_or_default(),
            boundary,
            ..SdOptions::default()
        };
        let model = options.model;
        match scene.kind {
            RequestKind::Validate => {
                let none = Solution {
                    xi: Vec::new(),
                    force: Vec::new(),
                    torque: Vec::new(),
                };
                write_entries(&scene, &config, entries, &none, out);
            }
            RequestKind::Mobility => {
                let solution = self
                    .solves
                    .around(SceneKey::of(host, &scene, model), |memory| {
                        self.mobility(&scene, &config, &options, header, memory)
                    })?;
                write_entries(&scene, &config, entries, &solution, out);
            }
            RequestKind::Resistance => {
                let xi = per_body(&scene.body_velocity, &scene.body_angular_velocity);
                let system = system(&config, &options, header)?;
                let loads = system.sphere_loads(&xi, &[0.0; 5]).map_err(sd_error)?;
                let solution = Solution {
                    xi,
                    force: loads.force,
                    torque: loads.torque,
                };
                write_entries(&scene, &config, entries, &solution, out);
            }
            RequestKind::Characterise => {
                characterise(&scene, &config, model, entries, out, header)?
            }
            RequestKind::Advance => {
                self.solves
                    .around(SceneKey::of(host, &scene, model), |memory| {
                        answer_advance(
                            &scene, &config, &options, entries, out, header, watch, memory,
                        )
                    })?
            }
            RequestKind::Hello | RequestKind::Shutdown => unreachable!("answered above"),
        }
        Ok(false)
    }

    /// The Mobility answer: one body in free space from the body cache, a large periodic
    /// F/T scene by the iterative solve (started from `memory`), anything else by the
    /// dense SD system.
    fn mobility(
        &self,
        scene: &ValidatedScene,
        config: &Configuration,
        options: &SdOptions,
        header: &mut ResponseHeader,
        memory: &mut SolveMemory,
    ) -> Result<Solution, ProtocolError> {
        let model = options.model;
        let periodic = scene.boundary == BoundaryCode::Periodic;
        let external = external_loads(scene, config);
        Ok(if config.n_bodies() == 1 && !periodic {
            BodyCache::mobility(&self.cache, config, &scene.orientation[0], &external, model)?
        } else if let (Boundary::Periodic { cell, .. }, Truncation::Ft, true) = (
            options.boundary,
            model.truncation(),
            config.len() >= self.iterative_from,
        ) {
            iterative_mobility(config, cell, model, &external, header, memory)?
        } else {
            let system = system(config, options, header)?;
            let xi = system.body_velocities(&external).map_err(sd_error)?;
            let loads = system.sphere_loads(&xi, &[0.0; 5]).map_err(sd_error)?;
            Solution {
                xi,
                force: loads.force,
                torque: loads.torque,
            }
        })
    }
}

/// The wire code of the model used.
fn model_code(model: Model) -> u32 {
    (match model {
        Model::RpyFt => ModelCode::RpyFt,
        Model::RpyFts => ModelCode::RpyFts,
        Model::SdFt => ModelCode::SdFt,
        Model::SdFts => ModelCode::SdFts,
        Model::SdFtsInter => ModelCode::SdFtsInter,
        Model::MpL1 => ModelCode::MpL1,
        Model::MpL2 => ModelCode::MpL2,
        Model::MpL3 => ModelCode::MpL3,
        Model::MpL4 => ModelCode::MpL4,
    }) as u32
}

/// Ewald tolerance of periodic far fields (largest error of a mobility entry).
use crate::stokesian::DEFAULT_EWALD_TOLERANCE as EWALD_TOLERANCE;

/// The engine boundary of a scene: free space, or its cubic cell.
fn boundary_for(scene: &ValidatedScene) -> Result<Boundary, ProtocolError> {
    match scene.boundary {
        BoundaryCode::Free => Ok(Boundary::Free),
        BoundaryCode::Periodic => Ok(Boundary::Periodic {
            cell: PeriodicCell::cubic(scene.box_length).map_err(|e| {
                ProtocolError::new(ErrorCode::BadHeader, format!("box_length: {e}"))
            })?,
            tolerance: EWALD_TOLERANCE,
        }),
    }
}

/// The periodic mobility problem solved matrix-free from `memory`'s solutions (which it
/// then holds this one); the response message reports the GMRES iterations and residual
/// (and the scene's warnings, with a Warning status).
fn iterative_mobility(
    config: &Configuration,
    cell: PeriodicCell,
    model: Model,
    external: &[f64],
    header: &mut ResponseHeader,
    memory: &mut SolveMemory,
) -> Result<Solution, ProtocolError> {
    let options =
        IterativeSdOptions::in_place_of_dense(model, NearFieldOptions::default(), EWALD_TOLERANCE);
    let sd = IterativeSd::new(config, cell, &options).map_err(iterative_error)?;
    let solution = memory
        .solve(&sd, config.positions(), &cell, external)
        .map_err(iterative_error)?;
    let mut message = format!(
        "matrix-free periodic solve: {} GMRES iterations, relative residual {:.1e}",
        solution.info.iterations, solution.info.residual
    );
    if !sd.warnings().is_empty() {
        header.status = Status::Warning as u32;
        message = format!("{}; {message}", sd.warnings().join("; "));
    }
    header.set_message(&message);
    Ok(Solution {
        xi: solution.xi,
        force: solution.loads.force,
        torque: solution.loads.torque,
    })
}

/// Builds the SD operator; its warnings (e.g. a periodic cell under 3 l_max, thesis 8.1)
/// become a Warning status with the message.
fn system(
    config: &Configuration,
    options: &SdOptions,
    header: &mut ResponseHeader,
) -> Result<StokesianSystem, ProtocolError> {
    let system = StokesianSystem::new(config, options).map_err(sd_error)?;
    if !system.warnings().is_empty() {
        header.status = Status::Warning as u32;
        header.set_message(&system.warnings().join("; "));
    }
    Ok(system)
}

/// The model a request is answered with (`None` for Validate), `auto` resolved by
/// tolerance and reported in the header.
fn chosen_model(
    scene: &ValidatedScene,
    config: &Configuration,
    boundary: &Boundary,
    header: &mut ResponseHeader,
) -> Result<Option<Model>, ProtocolError> {
    Ok(if scene.kind == RequestKind::Validate {
        None
    } else {
        let (model, estimated_error) = model_for(scene, config, boundary)?;
        header.model = model_code(model);
        if let Some(error) = estimated_error {
            header.estimated_error = error;
            header.set_message(&format!(
                "auto chose {model}, estimated error {error:.2e} (tolerance {:.0e})",
                scene.tolerance.unwrap_or_default()
            ));
        }
        Some(model)
    })
}

/// Per body alone in free space: its terminal settling state under the external force on
/// its spheres (equal on every sphere, as gravity), found from its own mobility and
/// confirmed by time stepping from the request's pose ([`settle`]). Body entries carry the
/// terminal velocity (for a helix: the mean over one turn), the angular velocity of the
/// state and the settled orientation; sphere entries their velocities in that pose. The
/// message names each body's state (helix radius and pitch, stable states and basins);
/// `time_reached` is the largest stationary time when every body converged, else 0 with
/// status Warning and the reason.
fn characterise(
    scene: &ValidatedScene,
    config: &Configuration,
    model: crate::stokesian::Model,
    entries: &[WireEntry],
    out: &mut Vec<WireEntry>,
    header: &mut ResponseHeader,
) -> Result<(), ProtocolError> {
    let n_bodies = config.n_bodies();
    let centres = config.body_centres();
    let a = scene.scales.radius;
    let mut xi = vec![0.0; 6 * n_bodies];
    let mut mean = vec![Vector3::zeros(); n_bodies];
    let mut settled = scene.orientation.clone();
    let mut steps = 0u64;
    let mut time = 0.0f64;
    let mut all_converged = true;
    let mut notes = Vec::with_capacity(n_bodies);
    let mut spheres_of = vec![Vec::new(); n_bodies];
    for (s, &b) in scene.sphere_body.iter().enumerate() {
        spheres_of[b].push(s);
    }
    for (b, members) in spheres_of.iter().enumerate() {
        let id = scene.body_ids[b];
        let (summary, strength) = settle_body(scene, config, &centres[b], members, b, model)?;
        let q0 = quaternion(&scene.orientation[b]);
        let q = summary.orientation * q0;
        settled[b] = [q.w, q.i, q.j, q.k];
        let m = &summary.motion;
        // The state's own velocities in the settled pose (engine units: a/s, rad/s).
        let (v, w) = match (summary.state(), summary.samples.last()) {
            (Some(s), _) => (
                summary.orientation * s.velocity_body,
                summary.orientation * s.angular_velocity_body,
            ),
            (None, Some(last)) => (last.velocity, last.angular_velocity),
            (None, None) => (m.terminal_velocity, Vector3::zeros()),
        };
        xi[6 * b..6 * b + 3].copy_from_slice((v * strength).as_slice());
        xi[6 * b + 3..6 * b + 6].copy_from_slice((w * strength).as_slice());
        mean[b] = m.terminal_velocity * strength;
        steps += summary.steps as u64;
        notes.push(body_note(id, &summary, strength, a));
        match (summary.converged, summary.t_stationary) {
            (true, Some(t)) => time = time.max(t / strength),
            (true, None) => {}
            (false, _) => all_converged = false,
        }
        if summary.confirmations.iter().any(|c| !c.confirmed) {
            header.status = Status::Warning as u32;
        }
    }
    header.steps = steps;
    header.time_reached = if all_converged { time } else { 0.0 };
    if !all_converged {
        header.status = Status::Warning as u32;
    }
    header.set_message(&notes.join("; "));
    let solution = Solution {
        xi,
        force: Vec::new(),
        torque: Vec::new(),
    };
    let mut settled_scene = scene.clone();
    settled_scene.orientation = settled;
    write_entries(&settled_scene, config, entries, &solution, out);
    let bodies = out.iter_mut().filter(|e| e.kind == EntryKind::Body as u32);
    for (entry, v) in bodies.zip(&mean) {
        entry.velocity = (v * a).into();
    }
    Ok(())
}

/// Body `b` (spheres `members`, centroid `centre`) settled alone under the request's force
/// per sphere, with its force scale `|f|` (`settle` works in `a/u0`, `u0 = |f|`).
fn settle_body(
    scene: &ValidatedScene,
    config: &Configuration,
    centre: &Vector3<f64>,
    members: &[usize],
    b: usize,
    model: crate::stokesian::Model,
) -> Result<(crate::dynamics::SettleSummary, f64), ProtocolError> {
    let f = Vector3::from(scene.sphere_force[members[0]]);
    let equal = members
        .iter()
        .all(|&s| Vector3::from(scene.sphere_force[s]) == f);
    let no_torque = members.iter().all(|&s| scene.sphere_torque[s] == [0.0; 3])
        && scene.body_force[b] == [0.0; 3]
        && scene.body_torque[b] == [0.0; 3];
    if !equal || !no_torque || f.norm() == 0.0 {
        return Err(ProtocolError::new(
            ErrorCode::BadHeader,
            format!(
                "characterise needs the same non-zero external force on every sphere of a body and no external torque (body {})",
                scene.body_ids[b]
            ),
        ));
    }
    let strength = f.norm();
    let positions: Vec<Vector3<f64>> = members
        .iter()
        .map(|&s| config.positions()[s] - centre)
        .collect();
    let body = Configuration::single_body(positions).map_err(|e| map_geometry_error(&e, scene))?;
    // settle() works in a/u0 with u0 = |f| (unit force per sphere): times scale by |f|.
    let mut options = SettleOptions {
        gravity: f / strength,
        sd: SdOptions {
            model,
            ..SdOptions::default()
        },
        ..SettleOptions::default()
    };
    if scene.step.dt > 0.0 {
        options.dt = Some(scene.step.dt * strength);
    }
    if scene.step.duration > 0.0 {
        options.t_end = Some(scene.step.duration * strength);
    }
    let t_end = options.t_end.unwrap_or(crate::dynamics::MAX_DEFAULT_T_END);
    // A default step is at least DEFAULT_DT or a tenth of t_end: no more steps than this.
    let shortest = options
        .dt
        .unwrap_or(DEFAULT_DT.min(t_end / MIN_WINDOW_STEPS));
    Watch::check_plan(t_end / strength, shortest / strength)?;
    let id = scene.body_ids[b];
    let summary = settle(&body, &options)
        .map_err(|e| ProtocolError::new(ErrorCode::ModelFailure, format!("body {id}: {e}")))?;
    Ok((summary, strength))
}

/// One body's terminal state in SI for the response message.
fn body_note(id: u64, summary: &crate::dynamics::SettleSummary, strength: f64, a: f64) -> String {
    if !summary.converged {
        return format!(
            "body {id}: not converged ({})",
            summary.reason.as_deref().unwrap_or("unknown")
        );
    }
    let m = &summary.motion;
    let mut note = format!(
        "body {id}: {} at {:.6e} m/s",
        m.motion.name(),
        m.terminal_speed * strength * a
    );
    if let Some(pitch) = m.helix_pitch {
        note.push_str(&format!(
            ", {:.4e} rad/s, helix radius {:.4e} m, pitch {:.4e} m",
            m.rotation_rate * strength,
            m.helix_radius * a,
            pitch * a
        ));
    }
    if let Some(t) = summary.t_stationary {
        note.push_str(&format!(", t_stationary {:.4e} s", t / strength));
    }
    if let Some(terminal) = &summary.terminal {
        let basins: Vec<String> = terminal
            .stable()
            .map(|s| format!("{:.2}", s.basin_fraction))
            .collect();
        note.push_str(&format!(
            ", {} stable (basins {})",
            basins.len(),
            basins.join(" ")
        ));
        let unconfirmed = summary
            .confirmations
            .iter()
            .filter(|c| !c.confirmed)
            .count();
        if unconfirmed > 0 {
            note.push_str(&format!(", {unconfirmed} not confirmed by time stepping"));
        }
    }
    note
}

/// A unit quaternion from `[w, x, y, z]` (already normalised by validation).
pub(super) fn quaternion(q: &[f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// Writes the response entries (spheres, then bodies) in SI from engine-unit results.
/// Missing results (empty vectors) are written as zeros.
fn write_entries(
    scene: &ValidatedScene,
    config: &Configuration,
    request: &[WireEntry],
    solution: &Solution,
    out: &mut Vec<WireEntry>,
) {
    let scales: Scales = scene.scales;
    let (fu, tu, a) = (scales.force_unit(), scales.torque_unit(), scales.radius);
    let centres = config.body_centres();
    let body_xi = |b: usize| -> (Vector3<f64>, Vector3<f64>) {
        match solution.xi.get(6 * b..6 * b + 6) {
            Some(x) => (
                Vector3::new(x[0], x[1], x[2]),
                Vector3::new(x[3], x[4], x[5]),
            ),
            None => (Vector3::zeros(), Vector3::zeros()),
        }
    };
    let n_bodies = scene.body_ids.len();
    let mut body_force = vec![Vector3::zeros(); n_bodies];
    let mut body_torque = vec![Vector3::zeros(); n_bodies];
    let spheres = request
        .iter()
        .filter(|e| e.kind == EntryKind::Sphere as u32);
    for (s, entry) in spheres.enumerate() {
        let b = scene.sphere_body[s];
        let (v, w) = body_xi(b);
        let arm = config.positions()[s] - centres[b];
        let f = solution.force.get(s).copied().unwrap_or_default();
        let t = solution.torque.get(s).copied().unwrap_or_default();
        body_force[b] += f;
        body_torque[b] += t + arm.cross(&f);
        out.push(WireEntry {
            velocity: ((v + w.cross(&arm)) * a).into(),
            angular_velocity: w.into(),
            force: (f * fu).into(),
            torque: (t * tu).into(),
            ..*entry
        });
    }
    let bodies = request.iter().filter(|e| e.kind == EntryKind::Body as u32);
    for (b, entry) in bodies.enumerate() {
        let (v, w) = body_xi(b);
        out.push(WireEntry {
            position: (centres[b] * a).into(),
            orientation: scene.orientation[b],
            velocity: (v * a).into(),
            angular_velocity: w.into(),
            force: (body_force[b] * fu).into(),
            torque: (body_torque[b] * tu).into(),
            ..*entry
        });
    }
}
