//! Rigid-body dynamics in Stokes flow (thesis 4.3, 8.1, 8.2, A.2): no inertia, so body
//! velocities follow from the mobility problem at each configuration, and positions and
//! orientations are integrated in time; orientations stay on the rotation group.
//!
//! # Entry point
//! A host (CLI, service) builds a [`Scene`] (from a [`crate::geometry::Configuration`] with
//! [`Scene::from_configuration`], or from flat arrays of body centres, quaternions
//! `[w, x, y, z]`, per-sphere body indices and world positions with [`Scene::from_arrays`]),
//! then calls
//!
//! ```text
//! advance(&mut scene, duration, &AdvanceOptions { integrator, dt, sd, contact_distance,
//!                                                on_contact, tolerance })
//!     -> Result<AdvanceReport { t_reached, steps, events, merges, .. }, DynamicsError>
//! ```
//!
//! and reads the new poses from [`Scene::bodies`] (`centre`, `orientation`; the spheres at
//! [`Scene::world_positions`], ids at [`Scene::sphere_ids`]). A host with its own body
//! labels and sphere ids writes them into [`Body::label`] and [`Body::sphere_ids`] after
//! construction (labels must stay unique; `advance` checks). Poses may be edited between
//! calls: the cached rung-1 mobility and Adams history are used only while they provably
//! match the scene. One body uses rung 1 (exact,
//! `O(1)` a step); several use the body-level ladder or the full mobility problem of the
//! chosen model at every evaluation. In a periodic cell (`sd.boundary`) every scene uses
//! the whole scene's periodic solve; bodies stay whole, their reference points are wrapped
//! into the cell and contacts are by nearest image (`cell.rs`). Contacts are located in time and stopped at or merged (see [`advance`]'s
//! module doc, in `advance.rs`).

mod advance;
mod body_frame;
mod body_ladder;
mod cell;
#[cfg(test)]
mod cell_tests;
mod contacts;
#[cfg(test)]
mod held_tests;
mod history;
mod integrators;
mod lie;
mod merge;
mod options;
mod report;
mod scene;
mod settling;
mod settling_cell;
mod steppers;
mod stop_rule;
mod terminal;
mod trimers;
mod velocities;

pub use advance::{
    advance, advance_observed, advance_observed_with, CONTACT_PRECISION, LOCATE_TOLERANCE,
};
pub use body_frame::BodyFrameMobility;
pub use body_ladder::DEFAULT_NEAR_GAP;
pub use integrators::{Integrator, UnknownIntegrator};
pub use lie::{Pose, Twist};
pub use options::{AdvanceOptions, BodyCoupling, OnContact, DEFAULT_CONTACT_DISTANCE};
pub use report::{AdvanceReport, ContactEvent, ContactOutcome, DynamicsError};
pub use scene::{Body, Scene, QUATERNION_NORM_TOLERANCE};
pub use settling::{
    default_dt, settle, SettleError, SettleOptions, SettleSample, SettleSummary, DEFAULT_DT,
    DEFAULT_T_END, MAX_DEFAULT_DT, MAX_DEFAULT_T_END, T_END_TIME_SCALES,
};
pub use settling_cell::{settle_in_cell, CellBody, CellSettleSummary};
pub use stop_rule::{
    Confirmation, AGREEMENT, CONFIRMATION_TILT, FALLBACK_WINDOW, MIN_WINDOW_STEPS,
    RELAXATION_WINDOWS,
};
pub use terminal::{
    reached_from, terminal_states, Motion, Stability, SteadyMotion, TerminalError, TerminalOptions,
    TerminalState, TerminalStates, CAPTURE_RADIUS, ISOTROPIC_COUPLING, TRANSLATING_BELOW,
    TURN_PER_STEP,
};
pub use trimers::{inclination_deg, linear_trimer, TrimerScene};
pub use velocities::{body_velocities, body_velocities_with, SolveMemory};
