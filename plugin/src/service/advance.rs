//! The advance request: the engine's [`crate::dynamics::advance`] on the host's scene.
//!
//! External loads: one force shared by every sphere (gravity, as in the thesis) and an
//! external torque per body; other loads are refused with `Unsupported`. Time is in
//! seconds (the engine's time unit, [`easd_protocol::units`]); `dt = 0` picks a step in
//! which a lone sphere moves 0.05 radii. Failures keep the service's promise: an unstable
//! or overlapping step is a `Discard` (retry with a smaller `dt`), never a state.
//!
//! In a periodic cell (`boundary = periodic`, cubic `box_length`) bodies given split by
//! the boundary are joined by minimum image first; the answer holds every body whole
//! (its spheres at `centre + Q d`, possibly outside the cell by up to the body's size) with
//! its reference point wrapped into the cell. Contacts are by nearest image and merged
//! bodies are whole (`dynamics/cell.rs`). A body not shorter than half the cell (given, or
//! from a merge) is `BadHeader`; bodies overlapping through the boundary are `Overlap`.

use super::engine::Watch;
use super::scene_loads::{iterative_error, map_geometry_error, sd_error};
use crate::dynamics::{
    advance_observed_with, body_velocities_with, AdvanceOptions, BodyCoupling, ContactOutcome,
    DynamicsError, Integrator, OnContact as EngineOnContact, Scene as DynamicScene, SolveMemory,
};
use crate::stokesian::{Boundary, SdOptions};
use easd_protocol::units::Scales;
use easd_protocol::{
    EntryKind, ErrorCode, IntegratorCode, OnContactCode, ProtocolError, ResponseHeader, Status,
    ValidatedScene, WireContact, WireEntry,
};
use nalgebra::Vector3;
use std::ops::ControlFlow;

/// Displacement of a lone sphere in one default step, radii.
const DEFAULT_STEP_DISPLACEMENT: f64 = 0.05;

/// Advances the scene and writes the new state (spheres with their new body ids, then the
/// surviving bodies) with the velocities of the new state. `watch` is asked after every
/// step; when it stops the run, the answer is the state reached with status Warning
/// (with zero velocities when its host left: that answer is never sent). The matrix-free
/// solves start from `memory` and leave their latest solution there (the velocities of
/// the state reached, [`crate::dynamics::SolveMemory`]).
#[allow(clippy::too_many_arguments)]
pub(super) fn answer_advance(
    scene: &ValidatedScene,
    config: &crate::geometry::Configuration,
    sd: &SdOptions,
    request: &[WireEntry],
    out: &mut Vec<WireEntry>,
    header: &mut ResponseHeader,
    watch: &Watch,
    memory: &mut SolveMemory,
) -> Result<(), ProtocolError> {
    let unsupported = |what: &str| ProtocolError::new(ErrorCode::Unsupported, what.to_owned());
    let force = scene.sphere_force[0];
    if scene.sphere_force.iter().any(|f| *f != force)
        || scene.sphere_torque.iter().any(|t| *t != [0.0; 3])
        || scene.body_force.iter().any(|f| *f != [0.0; 3])
    {
        return Err(unsupported(
            "advance needs the same external force on every sphere (gravity), no sphere torques and no body forces",
        ));
    }
    let force = Vector3::from(force);
    if scene.step.duration <= 0.0 {
        return Err(ProtocolError::new(
            ErrorCode::BadHeader,
            "advance needs duration > 0",
        ));
    }
    let sd = *sd;
    let options = advance_options(scene, &sd, &force);
    let mut dynamic = engine_scene(scene, config, &sd, force)?;
    Watch::check_plan(scene.step.duration, options.dt)?;
    let mut stopped = None;
    let mut steps = 0u64;
    // The run's last matrix-free solve is at the state reached: the velocities written
    // with it start there (about one product instead of a solve from zero).
    let duration = scene.step.duration;
    let iterations_before = memory.iterations();
    let outcome = advance_observed_with(&mut dynamic, duration, &options, memory, |_, _| {
        steps += 1;
        stopped = watch.stop_reason(steps);
        match stopped {
            Some(_) => ControlFlow::Break(()),
            None => ControlFlow::Continue(()),
        }
    });
    let report = match outcome {
        Ok(report) => report,
        Err(
            error @ (DynamicsError::NotFinite { .. }
            | DynamicsError::Overlap { .. }
            | DynamicsError::StepUnderflow { .. }),
        ) => {
            header.status = Status::Discard as u32;
            header.code = ErrorCode::StepRejected as u32;
            header.set_message(&format!(
                "{error}; the entries hold the last accepted state"
            ));
            header.time_reached = dynamic.time;
            write_state(scene, &mut dynamic, &sd, request, out, None)?;
            return Ok(());
        }
        Err(error) => return Err(dynamics_error(error, scene)),
    };
    header.time_reached = report.t_reached;
    header.steps = report.steps as u64;
    if let Some(reason) = stopped {
        header.status = Status::Warning as u32;
        header.set_message(&format!(
            "stopped at {:.6e} s of {:.6e} s after {} steps: {reason}; the entries hold the state reached",
            report.t_reached, scene.step.duration, report.steps
        ));
    }
    push_contacts(header, scene, &report.events);
    // Nobody reads the answer of a host that left: no final velocity evaluation.
    let velocities = (!watch.abandoned()).then_some(&mut *memory);
    write_state(scene, &mut dynamic, &sd, request, out, velocities)?;
    if !memory.is_empty() {
        let solved = memory.iterations() - iterations_before;
        let note = format!("matrix-free periodic solves: {solved} GMRES iterations");
        let message = match header.message_text() {
            text if text.is_empty() => note,
            text => format!("{text}; {note}"),
        };
        header.set_message(&message);
    }
    Ok(())
}

/// The engine's step options for an Advance request: its integrator, its `dt` (or one that
/// moves a lone sphere [`DEFAULT_STEP_DISPLACEMENT`] radii), contacts as asked.
fn advance_options(scene: &ValidatedScene, sd: &SdOptions, force: &Vector3<f64>) -> AdvanceOptions {
    let speed = force.norm().max(f64::MIN_POSITIVE);
    AdvanceOptions {
        integrator: match scene.step.integrator {
            IntegratorCode::Default | IntegratorCode::Rk4 => Integrator::Rk4,
            IntegratorCode::Euler => Integrator::Euler,
            IntegratorCode::Ab2 => Integrator::Ab2,
            IntegratorCode::Ab4 => Integrator::Ab4,
            IntegratorCode::Adaptive => Integrator::Bs32,
        },
        dt: if scene.step.dt > 0.0 {
            scene.step.dt
        } else {
            (DEFAULT_STEP_DISPLACEMENT / speed).min(scene.step.duration)
        },
        sd: *sd,
        contact_distance: scene.step.contact_distance,
        on_contact: match scene.step.on_contact {
            OnContactCode::Stop => EngineOnContact::Stop,
            OnContactCode::Merge => EngineOnContact::Merge {
                sticking_probability: scene.step.sticking_probability,
                seed: scene.step.seed,
            },
        },
        ..AdvanceOptions::default()
    }
}

/// The request's bodies as an engine scene: bodies whole (in a cell: joined by minimum
/// image), reference points at the centroids, the gravity force and body torques applied.
fn engine_scene(
    scene: &ValidatedScene,
    config: &crate::geometry::Configuration,
    sd: &SdOptions,
    force: Vector3<f64>,
) -> Result<DynamicScene, ProtocolError> {
    let whole: Vec<Vector3<f64>> = match &sd.boundary {
        Boundary::Free => config.positions().to_vec(),
        Boundary::Periodic { cell, .. } => cell.unwrap_bodies(config.positions(), config.body_of()),
    };
    let mut sums = vec![(Vector3::zeros(), 0usize); config.n_bodies()];
    for (p, &b) in whole.iter().zip(config.body_of()) {
        sums[b].0 += p;
        sums[b].1 += 1;
    }
    let centres: Vec<[f64; 3]> = sums
        .iter()
        .map(|(s, n)| (s / (*n).max(1) as f64).into())
        .collect();
    let positions: Vec<[f64; 3]> = whole.iter().map(|p| (*p).into()).collect();
    let mut dynamic =
        DynamicScene::from_arrays(&centres, &scene.orientation, &scene.sphere_body, &positions)
            .map_err(|e| dynamics_error(e, scene))?;
    dynamic.force_per_sphere = force;
    for (body, torque) in dynamic.bodies.iter_mut().zip(&scene.body_torque) {
        body.torque = Vector3::from(*torque);
    }
    Ok(dynamic)
}

/// The contact events of an advance, with host ids and gaps in metres, into the header.
fn push_contacts(
    header: &mut ResponseHeader,
    scene: &ValidatedScene,
    events: &[crate::dynamics::ContactEvent],
) {
    let a = scene.scales.radius;
    for event in events {
        let body_id = |label: i64| {
            scene
                .body_ids
                .get(label as usize)
                .copied()
                .unwrap_or(u64::MAX)
        };
        header.push_contact(WireContact {
            time: event.t,
            sphere_a: scene.sphere_ids[event.spheres[0]],
            sphere_b: scene.sphere_ids[event.spheres[1]],
            body_a: body_id(event.bodies[0]),
            body_b: body_id(event.bodies[1]),
            gap: event.gap * a,
            merged: u32::from(event.outcome == ContactOutcome::Merged),
            reserved: 0,
        });
    }
}

/// Writes spheres (new positions and body ids) and surviving bodies, with their velocities
/// when `velocities` holds the run's solve memory (else zero). A merged body keeps the
/// smaller label, i.e. the earlier body entry, and that entry's host id.
fn write_state(
    scene: &ValidatedScene,
    dynamic: &mut DynamicScene,
    sd: &SdOptions,
    request: &[WireEntry],
    out: &mut Vec<WireEntry>,
    velocities: Option<&mut SolveMemory>,
) -> Result<(), ProtocolError> {
    let scales: Scales = scene.scales;
    let a = scales.radius;
    let twists = if let Some(memory) = velocities {
        Some(
            body_velocities_with(dynamic, sd, BodyCoupling::Dense, memory).map_err(|e| match e {
                DynamicsError::Input(m) => ProtocolError::new(
                    ErrorCode::NonFinite,
                    format!("the state reached is not finite ({m}): a step of dt under these forces leaves the range of f64; send a smaller dt or force"),
                ),
                e => dynamics_error(e, scene),
            })?,
        )
    } else {
        None
    };
    let sphere_entries: Vec<&WireEntry> = request
        .iter()
        .filter(|e| e.kind == EntryKind::Sphere as u32)
        .collect();
    let body_entries: Vec<&WireEntry> = request
        .iter()
        .filter(|e| e.kind == EntryKind::Body as u32)
        .collect();
    let mut spheres = vec![WireEntry::default(); sphere_entries.len()];
    let mut bodies = Vec::with_capacity(dynamic.bodies.len());
    for (b, body) in dynamic.bodies.iter().enumerate() {
        let (v, w) = twists
            .as_ref()
            .map_or((Vector3::zeros(), Vector3::zeros()), |t| (t[b].v, t[b].w));
        let label = body.label as usize;
        for (offset, &sphere) in body.offsets.iter().zip(&body.sphere_ids) {
            let arm = body.orientation * offset;
            spheres[sphere] = WireEntry {
                body: scene.body_ids[label],
                position: ((body.centre + arm) * a).into(),
                velocity: ((v + w.cross(&arm)) * a).into(),
                angular_velocity: w.into(),
                force: [0.0; 3],
                torque: [0.0; 3],
                ..*sphere_entries[sphere]
            };
        }
        let q = body.orientation;
        bodies.push(WireEntry {
            position: (body.centre * a).into(),
            orientation: [q.w, q.i, q.j, q.k],
            velocity: (v * a).into(),
            angular_velocity: w.into(),
            force: [0.0; 3],
            torque: [0.0; 3],
            ..*body_entries[label]
        });
    }
    out.extend(spheres);
    out.extend(bodies);
    Ok(())
}

/// A dynamics failure that is not a step rejection, as a protocol error.
fn dynamics_error(error: DynamicsError, scene: &ValidatedScene) -> ProtocolError {
    match error {
        DynamicsError::Geometry(e) => map_geometry_error(&e, scene),
        DynamicsError::Sd(e) => sd_error(e),
        DynamicsError::Iterative(e) => iterative_error(e),
        DynamicsError::Input(m) | DynamicsError::Options(m) => {
            ProtocolError::new(ErrorCode::BadHeader, m)
        }
        e @ DynamicsError::BodyTooLong { .. } => {
            ProtocolError::new(ErrorCode::BadHeader, e.to_string())
        }
        other => ProtocolError::new(ErrorCode::StepRejected, other.to_string()),
    }
}
