//! What [`advance`](super::advance()) reports: located contacts, counts of steps and evaluations, and
//! the errors that end a call.

use crate::geometry::GeometryError;
use crate::stokesian::{IterativeSdError, SdError};

/// What became of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactOutcome {
    /// The call stopped at it ([`OnContact::Stop`](super::OnContact::Stop)).
    Stopped,
    /// The bodies merged.
    Merged,
    /// The contact did not stick; the bodies go on separately.
    Bounced,
}

/// A located contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactEvent {
    /// Scene time of the contact, `a/u0`.
    pub t: f64,
    /// Labels of the two bodies (before any merge).
    pub bodies: [i64; 2],
    /// Ids of the closest spheres, one of each body.
    pub spheres: [usize; 2],
    /// Their surface gap, units of `a`: at most `delta`, and below it only by the gap's
    /// change over [`LOCATE_TOLERANCE`](super::LOCATE_TOLERANCE) of a step for a located contact
    /// (typically within [`CONTACT_PRECISION`](super::CONTACT_PRECISION) of `delta`).
    pub gap: f64,
    /// What followed.
    pub outcome: ContactOutcome,
}

/// What a call to [`advance`](super::advance()) did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AdvanceReport {
    /// Simulated time advanced by this call, `a/u0` (the requested duration unless a
    /// contact stopped it); the scene's absolute time is [`Scene::time`](super::Scene::time).
    pub t_reached: f64,
    /// Accepted steps (shortened ones included).
    pub steps: usize,
    /// Steps shortened to end at a contact or to avoid an overlap.
    pub shortened_steps: usize,
    /// Steps rejected by the adaptive error control.
    pub rejected_steps: usize,
    /// Velocity evaluations (each one a mobility problem, or a rung-1 product).
    pub evaluations: usize,
    /// GMRES iterations of the iterative solves: the matrix-free ones of periodic scenes
    /// from [`ITERATIVE_FROM_SPHERES`](crate::stokesian::ITERATIVE_FROM_SPHERES) spheres,
    /// and the dense free-space ones preconditioned by an earlier factorisation
    /// ([`SequenceMobility`](crate::stokesian::SequenceMobility), from
    /// [`REUSE_FROM_UNKNOWNS`](crate::stokesian::REUSE_FROM_UNKNOWNS) unknowns); 0 when every
    /// solve was direct.
    pub linear_iterations: usize,
    /// Dense far-field factorisations of the whole scene (`O(N^3)` each; rung-1 products
    /// and the body-level ladder's separate near groups not counted).
    pub factorisations: usize,
    /// Contacts, in time order.
    pub events: Vec<ContactEvent>,
    /// Merges performed.
    pub merges: usize,
    /// Smallest surface gap between different bodies over the accepted states (infinite
    /// for one body).
    pub min_gap: f64,
    /// True when a contact (with [`OnContact::Stop`](super::OnContact::Stop)) or the observer ended the call early.
    pub stopped: bool,
}

/// Why [`advance`](super::advance()) failed. The scene is left at its last accepted state.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// The scene's arrays are inconsistent (lengths, indices, labels, quaternion norms).
    #[error("invalid scene: {0}")]
    Input(String),
    /// An option is out of range.
    #[error("invalid option: {0}")]
    Options(String),
    /// The spheres do not form a valid configuration (overlap, non-finite values).
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// The hydrodynamics failed, e.g. the body resistance is not positive definite.
    #[error(transparent)]
    Sd(#[from] SdError),
    /// The matrix-free periodic solve of a large scene failed (GMRES did not converge, too
    /// many lubricated pairs, a singular preconditioner block).
    #[error(transparent)]
    Iterative(#[from] IterativeSdError),
    /// A velocity became non-finite (an unstable step or a degenerate resistance).
    #[error("non-finite body velocities at t = {t}")]
    NotFinite {
        /// Scene time of the failed evaluation.
        t: f64,
    },
    /// No shortening of a step avoided an overlap of two bodies that may not merge.
    #[error("bodies {bodies:?} cannot avoid overlapping at t = {t} (gap {gap:e} a); use a model with lubrication or let them merge")]
    Overlap {
        /// Scene time of the last accepted state.
        t: f64,
        /// Labels of the bodies.
        bodies: [i64; 2],
        /// Their current gap, units of `a`.
        gap: f64,
    },
    /// In a periodic cell: a body (given, or the result of a merge) is not shorter than
    /// half the cell's shortest side (see `dynamics/cell.rs`); a merge refused for this
    /// leaves the scene at the contact, unmerged.
    #[error("body {body} is {length:.3} a long (largest surface-to-surface distance, or reach from its reference point), not less than half the shortest cell side {half_side:.3} a; use a larger --box")]
    BodyTooLong {
        /// Label of the body (for a refused merge: the smaller label of the two).
        body: i64,
        /// Its length, units of `a`.
        length: f64,
        /// Half the shortest cell side, units of `a`.
        half_side: f64,
    },
    /// The adaptive step fell below `MIN_FRACTION * dt`: the error control cannot be met.
    #[error("the adaptive step fell to {h:e} at t = {t}; loosen the tolerance")]
    StepUnderflow {
        /// Scene time.
        t: f64,
        /// The rejected step.
        h: f64,
    },
}
