//! The stop rule of a settling trajectory and the confirmation of steady states by time
//! stepping (see [`super::settling`]'s module doc, "Stop rule").
//!
//! Stationary: over the last window of simulated time the body-frame velocity and
//! angular velocity (times the body radius; a helix is steady in the body frame) change by
//! at most `tolerance |V_b|`. Near a steady state a deviation decays (or grows) as
//! `exp(-t/tau)`, so over [`RELAXATION_WINDOWS`] slowest time scales it changes by more
//! than 99% of itself: a stop certifies a distance of about `tolerance` from the state,
//! whatever the step.

use super::advance::advance_observed;
use super::lie::Twist;
use super::options::{AdvanceOptions, BodyCoupling};
use super::scene::Scene;
use super::settling::{SettleError, SettleOptions, SettleSample};
use super::terminal::{TerminalState, TerminalStates};
use super::velocities::body_velocities;
use nalgebra::{UnitQuaternion, Vector3};
use std::ops::ControlFlow;

/// The stop window in units of the body's slowest time scale.
pub const RELAXATION_WINDOWS: f64 = 5.0;

/// The shortest window, in steps.
pub const MIN_WINDOW_STEPS: f64 = 10.0;

/// The window (`a/u0`) where the linearisation gives no time scale (a periodic cell, a
/// body for which every orientation is steady) and `window_time` is not set.
pub const FALLBACK_WINDOW: f64 = 50.0;

/// Tilt (rad) of the starts from which every stable state is confirmed by time stepping.
pub const CONFIRMATION_TILT: f64 = 0.05;

/// A stationary trajectory has converged onto a steady state when its end differs from
/// the state's body-frame velocities by at most this many `tolerance |V_b|`.
pub const AGREEMENT: f64 = 10.0;

/// A stable state confirmed by time stepping from [`CONFIRMATION_TILT`] next to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Confirmation {
    /// The state's index in [`super::SettleSummary::terminal`].
    pub state: usize,
    /// The trajectory became stationary, on this state, within [`AGREEMENT`] tolerances.
    pub confirmed: bool,
    /// Relative difference of the trajectory's end from the state (as
    /// [`super::SettleSummary::fixed_point_deviation`]).
    pub deviation: f64,
    /// When it became stationary.
    pub t_stationary: Option<f64>,
}

/// Largest relative difference of a sample's body-frame velocities from a steady state's
/// (angular velocity times the body radius `size`, over the state's speed).
pub(super) fn deviation_from(sample: &SettleSample, state: &TerminalState, size: f64) -> f64 {
    let (v_b, w_b) = sample.body_frame();
    (v_b - state.velocity_body)
        .norm()
        .max((w_b - state.angular_velocity_body).norm() * size)
        / state.velocity_body.norm()
}

/// Confirms every stable state of `analysis` by stepping `template` (the body at rest
/// orientation, its rung-1 mobility cached) from the state tilted by
/// [`CONFIRMATION_TILT`] about a horizontal axis, with the run's stop rule.
pub(super) fn confirm(
    template: &Scene,
    analysis: &TerminalStates,
    o: &SettleOptions,
    dt: f64,
    t_end: f64,
    window: f64,
    size: f64,
) -> Result<Vec<Confirmation>, SettleError> {
    analysis
        .stable_indices()
        .map(|k| {
            let state = &analysis.states[k];
            let n = state.gravity_body;
            let axis = n
                .cross(&Vector3::x())
                .try_normalize(0.5)
                .unwrap_or_else(|| n.cross(&Vector3::y()).normalize());
            let mut scene = template.clone();
            scene.bodies[0].orientation =
                state.orientation * UnitQuaternion::from_scaled_axis(axis * CONFIRMATION_TILT);
            let (samples, t_stationary) = integrate(&mut scene, o, dt, t_end, window, size)?;
            let last = samples.last().expect("at least the initial sample");
            let deviation = deviation_from(last, state, size);
            let n_end = last.orientation.inverse() * o.gravity.normalize();
            Ok(Confirmation {
                state: k,
                confirmed: t_stationary.is_some()
                    && analysis.nearest(&n_end) == Some(k)
                    && deviation <= AGREEMENT * o.tolerance,
                deviation,
                t_stationary,
            })
        })
        .collect()
}

/// Steps `scene` by `dt` until the stop rule (module doc) holds or `t_end`; the samples
/// and the stop time.
pub(super) fn integrate(
    scene: &mut Scene,
    o: &SettleOptions,
    dt: f64,
    t_end: f64,
    window: f64,
    size: f64,
) -> Result<(Vec<SettleSample>, Option<f64>), SettleError> {
    let sample = |scene: &Scene, twist: &Twist| SettleSample {
        t: scene.time,
        position: scene.bodies[0].centre,
        orientation: scene.bodies[0].orientation,
        velocity: twist.v,
        angular_velocity: twist.w,
    };
    let first = body_velocities(scene, &o.sd, BodyCoupling::Dense)?[0];
    let mut samples = vec![sample(scene, &first)];
    let mut t_stationary = None;
    let advance_options = AdvanceOptions {
        integrator: o.integrator,
        dt,
        sd: o.sd,
        tolerance: o.step_tolerance,
        ..AdvanceOptions::default()
    };
    let stationary = |samples: &[SettleSample]| -> bool {
        let now = samples.last().expect("at least one sample");
        let from = now.t - window * (1.0 + 1e-9);
        if from < 0.0 {
            return false;
        }
        let (v_now, w_now) = now.body_frame();
        let bound = o.tolerance * v_now.norm();
        samples[samples.partition_point(|s| s.t < from)..]
            .iter()
            .all(|s| {
                let (v, w) = s.body_frame();
                (v - v_now).norm() <= bound && (w - w_now).norm() * size <= bound
            })
    };
    let steps = (t_end / dt).round();
    advance_observed(scene, steps * dt, &advance_options, |scene, twists| {
        samples.push(sample(scene, &twists[0]));
        if stationary(&samples) {
            t_stationary = Some(scene.time);
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    })?;
    Ok((samples, t_stationary))
}
