//! Settling of one rigid aggregate under gravity (thesis 8.1): a unit force per sphere
//! along gravity, no torque about the centroid.
//!
//! In free space the terminal states come from the body's own mobility
//! ([`super::terminal`]: every steady state, its stability and basin), and the body is
//! also stepped in time by [`super::advance`] (rung 1, any integrator) from its input
//! orientation, as the cross-check that decides which stable state this start reaches.
//!
//! # Stop rule
//! The trajectory is stationary when, over the last window `T_w` of simulated time, the
//! body-frame velocity and angular velocity (a helix is steady in the body frame) vary by
//! at most `tolerance |V_b|` (the angular velocity times the body radius `l`). The window is
//! [`RELAXATION_WINDOWS`] times the body's slowest time scale from the linearisation
//! ([`TerminalStates::slowest_time_scale`]): near a steady state the deviation decays (or
//! grows) as `exp(-t/tau)`, so over `5 tau` it changes by more than 99% of itself, and a
//! stop certifies a distance of about `tolerance` from the steady state whatever the step.
//! A window shorter than [`MIN_WINDOW_STEPS`] steps is widened to them (a step that does
//! not resolve the relaxation). The run has converged when the trajectory is stationary
//! next to a stable steady state, within [`AGREEMENT`] tolerances of it; the reported
//! values are then that state's, in closed form. In a periodic cell (no rung 1: the lattice
//! breaks rotation invariance) the window is `window_time` or [`FALLBACK_WINDOW`] and the
//! values are the trajectory's end.

use super::body_frame::BodyFrameMobility;
use super::integrators::Integrator;
use super::options::BodyCoupling;
use super::report::DynamicsError;
use super::scene::Scene;
use super::stop_rule::{
    confirm, deviation_from, integrate, Confirmation, AGREEMENT, FALLBACK_WINDOW, MIN_WINDOW_STEPS,
    RELAXATION_WINDOWS,
};
use super::terminal::{
    reached_from, terminal_states, Stability, SteadyMotion, TerminalError, TerminalOptions,
    TerminalState, TerminalStates,
};
use super::velocities::prepare;
use crate::geometry::Configuration;
use crate::stokesian::{SdError, SdOptions};
use nalgebra::{UnitQuaternion, Vector3};

/// Default `t_end`: the larger of this (`a/u0`) and [`T_END_TIME_SCALES`] slowest time
/// scales, at most [`MAX_DEFAULT_T_END`].
pub const DEFAULT_T_END: f64 = 1000.0;

/// See [`DEFAULT_T_END`].
pub const T_END_TIME_SCALES: f64 = 100.0;

/// The default `t_end` is at most this (`a/u0`): a nearly symmetric body has a nearly
/// neutral orientation dynamics (time scales without bound); its run ends here with
/// `converged: false` and the time scale in the reason.
pub const MAX_DEFAULT_T_END: f64 = 5.0e4;

/// The step (`a/u0`) where none is given and the body has no orientation dynamics to take
/// one from (a periodic cell), and the shortest default step in free space.
pub const DEFAULT_DT: f64 = 0.1;

/// The longest default step, `a/u0`: [`FALLBACK_WINDOW`] in [`MIN_WINDOW_STEPS`] steps
/// (a body that barely turns).
pub const MAX_DEFAULT_DT: f64 = FALLBACK_WINDOW / MIN_WINDOW_STEPS;

/// What a settling run needs besides the geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct SettleOptions {
    /// Time step in `a/u0` (`u0`: settling speed of one sphere); `None`: the body's own
    /// ([`default_dt`]).
    pub dt: Option<f64>,
    /// Largest simulated time in `a/u0` (`None`: [`DEFAULT_T_END`]).
    pub t_end: Option<f64>,
    /// The integrator.
    pub integrator: Integrator,
    /// Direction of gravity (normalised; default `-y`).
    pub gravity: Vector3<f64>,
    /// The stop window in simulated time (`a/u0`); `None`: [`RELAXATION_WINDOWS`] slowest
    /// time scales of the body (see the module doc).
    pub window_time: Option<f64>,
    /// Largest relative change of the body-frame velocities over the window (default
    /// 1e-8).
    pub tolerance: f64,
    /// The hydrodynamic model.
    pub sd: SdOptions,
    /// For the adaptive `bs32`: the largest local error of a step (sphere displacement,
    /// units of `a`).
    pub step_tolerance: f64,
    /// Step the body in time (default); `false`: the terminal states only, the start's
    /// state from the orientation dynamics (free space only).
    pub integrate: bool,
    /// Seeded starts for the basins.
    pub seeds: usize,
}

impl Default for SettleOptions {
    fn default() -> Self {
        Self {
            dt: None,
            t_end: None,
            integrator: Integrator::Rk4,
            gravity: -Vector3::y(),
            window_time: None,
            tolerance: 1e-8,
            sd: SdOptions::default(),
            step_tolerance: 1e-6,
            integrate: true,
            seeds: TerminalOptions::default().seeds,
        }
    }
}

/// One recorded step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SettleSample {
    /// Time, `a/u0`.
    pub t: f64,
    /// Centroid, units of `a`.
    pub position: Vector3<f64>,
    /// Rotation from the input frame.
    pub orientation: UnitQuaternion<f64>,
    /// Velocity, `u0`.
    pub velocity: Vector3<f64>,
    /// Angular velocity, `u0/a`.
    pub angular_velocity: Vector3<f64>,
}

impl SettleSample {
    /// Velocity and angular velocity in the body frame.
    pub(super) fn body_frame(&self) -> (Vector3<f64>, Vector3<f64>) {
        let to_body = self.orientation.inverse();
        (to_body * self.velocity, to_body * self.angular_velocity)
    }
}

/// The outcome of a settling run.
#[derive(Debug, Clone, PartialEq)]
pub struct SettleSummary {
    /// A stable terminal state was confirmed (see the module doc).
    pub converged: bool,
    /// Why not, when not converged.
    pub reason: Option<String>,
    /// The terminal motion: the reached state's when converged; else the trajectory's end
    /// (or, without time stepping, the most likely stable state).
    pub motion: SteadyMotion,
    /// Rotation from the input frame to the settled one (for a state of the analysis: the
    /// smallest such rotation, see [`TerminalState::orientation`]).
    pub orientation: UnitQuaternion<f64>,
    /// Every steady state (free space).
    pub terminal: Option<TerminalStates>,
    /// The state of `terminal` this start reached.
    pub reached: Option<usize>,
    /// The step used, `a/u0` (when integrating).
    pub dt: Option<f64>,
    /// The stop window used, `a/u0` (when integrating).
    pub window: Option<f64>,
    /// Largest relative difference between the trajectory's end and the reached state
    /// (body-frame velocity, angular velocity times the body radius, over `|V_b|`).
    pub fixed_point_deviation: Option<f64>,
    /// Every stable state (free space, when integrating and not every orientation is
    /// steady) confirmed by its own trajectory.
    pub confirmations: Vec<Confirmation>,
    /// When the stop rule was met (`None`: not within `t_end`, or not integrated).
    pub t_stationary: Option<f64>,
    /// Steps taken.
    pub steps: usize,
    /// Every step, from `t = 0` (empty when not integrated).
    pub samples: Vec<SettleSample>,
}

impl SettleSummary {
    /// The reached steady state.
    pub fn state(&self) -> Option<&TerminalState> {
        Some(&self.terminal.as_ref()?.states[self.reached?])
    }
}

/// Why a settling run failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettleError {
    /// The hydrodynamics failed.
    #[error(transparent)]
    Sd(#[from] SdError),
    /// An option is out of range.
    #[error("{0}")]
    Options(String),
    /// The scene has more than one body (two-body dynamics is not built yet).
    #[error("settle handles one rigid body; the file has {0}")]
    SeveralBodies(usize),
    /// The time integration failed (e.g. non-finite velocities: reduce the step).
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// The terminal states could not be found.
    #[error(transparent)]
    Terminal(#[from] TerminalError),
}

pub(super) fn check_options(o: &SettleOptions) -> Result<Vector3<f64>, SettleError> {
    let bad = |what: String| Err(SettleError::Options(what));
    if let Some(dt) = o.dt.filter(|dt| !(dt.is_finite() && *dt > 0.0)) {
        return bad(format!("dt must be finite and > 0, got {dt}"));
    }
    if let Some(t_end) = o.t_end.filter(|t| !(t.is_finite() && *t > 0.0)) {
        return bad(format!("t_end must be finite and > 0, got {t_end}"));
    }
    if let (Some(dt), Some(t_end)) = (o.dt, o.t_end) {
        if t_end < dt {
            return bad(format!("need dt <= t_end (dt = {dt}, t_end = {t_end})"));
        }
    }
    if let Some(w) = o.window_time.filter(|w| !(w.is_finite() && *w > 0.0)) {
        return bad(format!("window time must be finite and > 0, got {w}"));
    }
    if !(o.tolerance.is_finite() && o.tolerance > 0.0) {
        return bad(format!(
            "tolerance must be finite and > 0, got {}",
            o.tolerance
        ));
    }
    if o.seeds == 0 {
        return bad("seeds must be at least 1".into());
    }
    let g = o
        .gravity
        .try_normalize(0.0)
        .filter(|g| g.iter().all(|c| c.is_finite()));
    g.ok_or_else(|| {
        SettleError::Options(format!(
            "gravity must be a finite non-zero vector, got [{}, {}, {}]",
            o.gravity.x, o.gravity.y, o.gravity.z
        ))
    })
}

/// Settles the single rigid body of `config` (see the module doc).
pub fn settle(
    config: &Configuration,
    options: &SettleOptions,
) -> Result<SettleSummary, SettleError> {
    let o = options;
    let g = check_options(o)?;
    if config.n_bodies() != 1 {
        return Err(SettleError::SeveralBodies(config.n_bodies()));
    }
    let mut scene = Scene::from_configuration(config)?;
    scene.force_per_sphere = g;
    prepare(&mut scene, &o.sd, BodyCoupling::Dense)?;
    let offsets = &scene.bodies[0].offsets;
    let size = 1.0 + offsets.iter().map(|d| d.norm()).fold(0.0, f64::max);
    let force = g * offsets.len() as f64;
    let terminal = terminal_analysis(&scene, &force, size, o.seeds)?;
    let time_scale = terminal
        .as_ref()
        .and_then(TerminalStates::slowest_time_scale);
    let t_end = o.t_end.unwrap_or_else(|| default_t_end(time_scale));
    let dt = o.dt.unwrap_or_else(|| default_dt(terminal.as_ref(), t_end));
    if !o.integrate {
        let (Some(analysis), Some(cache)) = (terminal, &scene.rung1) else {
            return Err(SettleError::Options(
                "the terminal states without time stepping need one body in free space".into(),
            ));
        };
        return Ok(fixed_point_summary(analysis, &cache.mobility, &force, &g));
    }
    let window = stop_window(o, dt, time_scale);
    let template = scene.clone();
    let (samples, t_stationary) = integrate(&mut scene, o, dt, t_end, window, size)?;
    let confirmations = match &terminal {
        Some(analysis) if !analysis.every_orientation_steady => {
            confirm(&template, analysis, o, dt, t_end, window, size)?
        }
        _ => Vec::new(),
    };
    let run = StepRun {
        dt,
        t_end,
        window,
        time_scale,
        size,
        t_stationary,
        samples,
    };
    Ok(match terminal {
        Some(analysis) => confirmed_summary(analysis, confirmations, run, &g, o.tolerance),
        None => stationary_summary(run, &g),
    })
}

/// The terminal-state analysis of the scene's one body under `force` (`size`: its
/// bounding radius plus one), when the scene has the rung-1 mobility it needs (free space);
/// `None` otherwise.
fn terminal_analysis(
    scene: &Scene,
    force: &Vector3<f64>,
    size: f64,
    seeds: usize,
) -> Result<Option<TerminalStates>, SettleError> {
    Ok(match &scene.rung1 {
        Some(cache) => Some(terminal_states(
            &cache.mobility,
            force,
            size,
            &TerminalOptions { seeds },
        )?),
        None => None,
    })
}

/// The horizon when none is given: [`T_END_TIME_SCALES`] slowest time scales of the
/// terminal-state analysis, kept within `[DEFAULT_T_END, MAX_DEFAULT_T_END]`;
/// [`DEFAULT_T_END`] without an analysis.
fn default_t_end(time_scale: Option<f64>) -> f64 {
    time_scale.map_or(DEFAULT_T_END, |t| {
        (T_END_TIME_SCALES * t).clamp(DEFAULT_T_END, MAX_DEFAULT_T_END)
    })
}

/// The step where none is given: the body's own ([`TerminalStates::step`], a tenth of a
/// radian at its fastest turning) within `[DEFAULT_DT, MAX_DEFAULT_DT]`, [`DEFAULT_DT`]
/// without an analysis (a periodic cell); at most a [`MIN_WINDOW_STEPS`]th of `t_end`. The
/// stop rule does not depend on the step (module doc) and the reported state of a
/// converged run is the analysis' own, so the step only has to resolve the path to it: a
/// body that turns slowly (a large aggregate, a slow helix) needs far fewer steps than
/// [`DEFAULT_DT`] would take.
pub fn default_dt(terminal: Option<&TerminalStates>, t_end: f64) -> f64 {
    terminal
        .map_or(DEFAULT_DT, |t| t.step().clamp(DEFAULT_DT, MAX_DEFAULT_DT))
        .min(t_end / MIN_WINDOW_STEPS)
}

/// The stop window: `window_time`, else [`RELAXATION_WINDOWS`] slowest time scales
/// ([`FALLBACK_WINDOW`] without an analysis), at least [`MIN_WINDOW_STEPS`] steps of `dt`.
fn stop_window(o: &SettleOptions, dt: f64, time_scale: Option<f64>) -> f64 {
    o.window_time
        .unwrap_or(time_scale.map_or(FALLBACK_WINDOW, |t| RELAXATION_WINDOWS * t))
        .max(MIN_WINDOW_STEPS * dt)
}

/// The summary of a stepped run without a terminal-state analysis (a periodic cell):
/// stationarity alone decides, and the motion reported is the last sample's.
fn stationary_summary(run: StepRun, g: &Vector3<f64>) -> SettleSummary {
    let last = *run.samples.last().expect("at least the initial sample");
    let steps = run.samples.len() - 1;
    let (v_b, w_b) = last.body_frame();
    let (t_end, window) = (run.t_end, run.window);
    SettleSummary {
        converged: run.t_stationary.is_some(),
        reason: run
            .t_stationary
            .is_none()
            .then(|| format!("not stationary within t_end = {t_end} a/u0 (window {window} a/u0)")),
        motion: SteadyMotion::new(&last.orientation, &v_b, &w_b, g, run.size),
        orientation: last.orientation,
        terminal: None,
        reached: None,
        dt: Some(run.dt),
        window: Some(window),
        fixed_point_deviation: None,
        confirmations: Vec::new(),
        t_stationary: run.t_stationary,
        steps,
        samples: run.samples,
    }
}

/// What the time-stepping part of [`settle`] produced, with the step and horizons it ran
/// under.
struct StepRun {
    dt: f64,
    t_end: f64,
    window: f64,
    time_scale: Option<f64>,
    size: f64,
    t_stationary: Option<f64>,
    samples: Vec<SettleSample>,
}

/// The summary without time stepping: the stable state the start reaches under the
/// linearised orientation dynamics (`--fixed-point-only`).
fn fixed_point_summary(
    analysis: TerminalStates,
    mobility: &BodyFrameMobility,
    force: &Vector3<f64>,
    g: &Vector3<f64>,
) -> SettleSummary {
    let reached = reached_from(mobility, force, &analysis, g);
    let shown = &analysis.states[reached.unwrap_or(0)];
    SettleSummary {
        converged: reached.is_some(),
        reason: reached.is_none().then(|| {
            "the start reaches no stable state of the orientation dynamics within its horizon"
                .into()
        }),
        motion: shown.motion,
        orientation: shown.orientation,
        terminal: Some(analysis),
        reached,
        dt: None,
        window: None,
        fixed_point_deviation: None,
        confirmations: Vec::new(),
        t_stationary: None,
        steps: 0,
        samples: Vec::new(),
    }
}

/// The summary of a stepped run checked against the terminal-state analysis: converged
/// when the run became stationary next to a stable steady state and agrees with it.
fn confirmed_summary(
    analysis: TerminalStates,
    confirmations: Vec<Confirmation>,
    run: StepRun,
    g: &Vector3<f64>,
    tolerance: f64,
) -> SettleSummary {
    let last = *run.samples.last().expect("at least the initial sample");
    let (v_b, w_b) = last.body_frame();
    let n_end = last.orientation.inverse() * g;
    let nearest = analysis.nearest(&n_end).expect("at least one state");
    let state = &analysis.states[nearest];
    let deviation = deviation_from(&last, state, run.size);
    let stable = analysis.every_orientation_steady || state.stability == Stability::Stable;
    let reason = match (run.t_stationary, stable) {
        (None, _) => Some(format!(
            "not stationary within t_end = {} a/u0 (window {:.4} a/u0, tolerance {tolerance:e}; slowest time scale {:.4e} a/u0)",
            run.t_end,
            run.window,
            run.time_scale.unwrap_or(f64::NAN)
        )),
        (Some(_), false) => Some(format!(
            "stationary next to a {} steady state, not a stable one",
            state.stability.name()
        )),
        (Some(_), true) if deviation > AGREEMENT * tolerance => Some(format!(
            "stationary, but {deviation:e} from the nearest stable steady state"
        )),
        _ => None,
    };
    let (motion, orientation, reached) = match &reason {
        None => (state.motion, state.orientation, Some(nearest)),
        Some(_) => (
            SteadyMotion::new(&last.orientation, &v_b, &w_b, g, run.size),
            last.orientation,
            None,
        ),
    };
    SettleSummary {
        converged: reason.is_none(),
        reason,
        motion,
        orientation,
        terminal: Some(analysis),
        reached,
        dt: Some(run.dt),
        window: Some(run.window),
        fixed_point_deviation: Some(deviation),
        confirmations,
        t_stationary: run.t_stationary,
        steps: run.samples.len() - 1,
        samples: run.samples,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::Motion;
    use crate::random::Rng;

    fn options() -> SettleOptions {
        SettleOptions {
            dt: Some(0.2),
            ..SettleOptions::default()
        }
    }

    fn rotated(body: &[Vector3<f64>], q: &UnitQuaternion<f64>) -> Configuration {
        Configuration::single_body(body.iter().map(|p| q * p).collect()).unwrap()
    }

    /// A seeded random rotation (axis uniform on the sphere, angle uniform in [0, 2 pi)).
    fn random_rotation(rng: &mut Rng) -> UnitQuaternion<f64> {
        let axis = nalgebra::Unit::new_normalize(rng.unit_vector());
        UnitQuaternion::from_axis_angle(&axis, 2.0 * std::f64::consts::PI * rng.uniform())
    }

    /// Touching spheres on a right-handed helix about z (radius 1.5 a, 1.2 rad a sphere):
    /// a body chiral by construction.
    fn sphere_helix(n: usize) -> Vec<Vector3<f64>> {
        let (r, phi) = (1.5, 1.2f64);
        let chord = 2.0 * r * (phi / 2.0).sin();
        let rise = (4.0 - chord * chord).sqrt();
        (0..n)
            .map(|k| {
                let t = phi * k as f64;
                Vector3::new(r * t.cos(), r * t.sin(), rise * k as f64)
            })
            .collect()
    }

    #[test]
    fn the_l_trimer_settles_to_one_velocity_whatever_the_step() {
        // The measurement: with the thesis' 200-step window AB4 at dt 0.05 and
        // 0.005 stopped at different velocities (1.7955 and 1.8255). Now both are
        // converged onto the same steady state; the stop certifies 1e-8 of it, so the two
        // trajectories' ends agree to 1e-6 (asserted) and the reported values, the state's
        // own, agree to rounding.
        let l = vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(2.0, 2.0, 0.0),
        ];
        let config = rotated(&l, &UnitQuaternion::from_euler_angles(0.3, 0.2, 0.1));
        let run = |dt: f64| {
            let o = SettleOptions {
                dt: Some(dt),
                integrator: Integrator::Ab4,
                ..SettleOptions::default()
            };
            settle(&config, &o).unwrap()
        };
        let (coarse, fine) = (run(0.05), run(0.005));
        for s in [&coarse, &fine] {
            assert!(s.converged, "{:?}", s.reason);
            assert_eq!(s.motion.motion, Motion::Translating);
            assert!(s.fixed_point_deviation.unwrap() <= AGREEMENT * 1e-8);
        }
        let dv = (coarse.motion.terminal_velocity - fine.motion.terminal_velocity).norm();
        assert!(dv < 1e-6 * fine.motion.terminal_speed, "{dv:e}");
        let end = |s: &SettleSummary| s.samples.last().unwrap().velocity;
        let d_end = (end(&coarse) - end(&fine)).norm();
        // The world velocities at the ends differ by the heading too (a translating state
        // keeps the heading its path gave it; the paths agree to the integrator's error).
        assert!(d_end < 1e-6 * fine.motion.terminal_speed, "{d_end:e}");
    }

    #[test]
    fn aggregates_reach_their_stable_state_from_three_random_starts() {
        // examples/aggregate32.xyz and five generated aggregates, each from three seeded
        // random orientations. Every run converges; its long integration ends on the fixed
        // point (1e-6: the stop rule certifies 1e-8 times AGREEMENT) and on the state the
        // orientation dynamics (1) alone predicts from that start (the fixed-point-only
        // run); a body with one stable state reaches it from every start (speed, kind and
        // rotation rate to 1e-6: the analyses of the rotated inputs differ only by the
        // frame covariance of the resistance, ~1e-10).
        use crate::generate::{dlca, tunable, DlcaOptions};
        let xyz = crate::geometry::parse_xyz(include_str!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../examples/aggregate32.xyz"
        )))
        .unwrap();
        let bodies = [
            xyz.positions,
            dlca(12, 1, &DlcaOptions::default()).unwrap(),
            dlca(20, 2, &DlcaOptions::default()).unwrap(),
            dlca(28, 3, &DlcaOptions::default()).unwrap(),
            tunable(16, 2.2, 1.3, 4).unwrap(),
            tunable(24, 2.2, 1.3, 5).unwrap(),
        ];
        let mut rng = Rng::new(12);
        for (b, body) in bodies.iter().enumerate() {
            let mut found = Vec::new();
            let mut n_stable = 0;
            for _ in 0..3 {
                let config = rotated(body, &random_rotation(&mut rng));
                let s = settle(&config, &options()).unwrap();
                assert!(s.converged, "body {b}: {:?}", s.reason);
                assert!(s.fixed_point_deviation.unwrap() < 1e-6);
                let predicted = settle(
                    &config,
                    &SettleOptions {
                        integrate: false,
                        ..options()
                    },
                )
                .unwrap();
                assert_eq!(predicted.reached, s.reached, "body {b}");
                let end = s.samples.last().unwrap();
                let state = s.state().unwrap();
                let drift = state.velocity_body.dot(&state.gravity_body);
                let along = end.velocity.dot(&-Vector3::y());
                assert!((along - drift).abs() < 1e-6 * drift, "{along} vs {drift}");
                n_stable = s.terminal.as_ref().unwrap().stable().count();
                // Every stable state is also confirmed by its own trajectory.
                assert_eq!(s.confirmations.len(), n_stable);
                assert!(
                    s.confirmations.iter().all(|c| c.confirmed),
                    "{:?}",
                    s.confirmations
                );
                found.push((
                    s.motion.motion,
                    s.motion.terminal_speed,
                    s.motion.rotation_rate,
                ));
            }
            if n_stable == 1 {
                for f in &found {
                    assert_eq!(f.0, found[0].0, "body {b}: {found:?}");
                    assert!((f.1 / found[0].1 - 1.0).abs() < 1e-6, "body {b}: {found:?}");
                    assert!((f.2 - found[0].2).abs() < 1e-6 * found[0].1, "{found:?}");
                }
            }
        }
    }

    #[test]
    fn a_helix_of_spheres_settles_on_a_helix_at_the_fixed_points_rate() {
        // A body chiral by construction turns steadily about gravity; the rotation rate
        // of the closed form equals that of the integrated trajectory's end to 1e-6
        // (relative; the stop certifies 1e-8 of the body-frame velocities).
        let body = sphere_helix(6);
        let s = settle(&Configuration::single_body(body).unwrap(), &options()).unwrap();
        assert!(s.converged, "{:?}", s.reason);
        assert_eq!(s.motion.motion, Motion::Helical);
        let end = s.samples.last().unwrap();
        let integrated = end.angular_velocity.norm();
        assert!(
            (integrated / s.motion.rotation_rate - 1.0).abs() < 1e-6,
            "{integrated} vs {}",
            s.motion.rotation_rate
        );
        // W parallel to gravity at the end of the trajectory (a screw about the vertical).
        assert!(end.angular_velocity.cross(&Vector3::y()).norm() < 1e-6 * integrated);
        assert!(s.motion.helix_radius > 0.0 && s.motion.helix_pitch.unwrap() > 0.0);
    }

    #[test]
    fn the_default_step_is_the_bodys_own_and_changes_no_answer() {
        // A chiral helix and a generated aggregate, each settled with the default step
        // and with the old fixed 0.1 a/u0. The default is the body's own step within
        // [DEFAULT_DT, MAX_DEFAULT_DT] (larger than 0.1 for both, so the runs differ), the
        // body turns by at most TURN_PER_STEP in any of its steps (|W| <= |F| ||C||_F), and
        // both runs converge onto the same state, confirmed, with the same closed-form
        // motion (speed and rotation rate to 1e-12: the state is the analysis' own).
        use crate::dynamics::TURN_PER_STEP;
        use crate::generate::tunable;
        let bodies = [sphere_helix(6), tunable(24, 2.2, 1.3, 5).unwrap()];
        for (b, body) in bodies.into_iter().enumerate() {
            let config = Configuration::single_body(body).unwrap();
            let own = settle(&config, &SettleOptions::default()).unwrap();
            let fixed = SettleOptions {
                dt: Some(DEFAULT_DT),
                ..SettleOptions::default()
            };
            let old = settle(&config, &fixed).unwrap();
            let analysis = own.terminal.as_ref().unwrap();
            let dt = own.dt.unwrap();
            assert_eq!(
                dt,
                analysis.step().clamp(DEFAULT_DT, MAX_DEFAULT_DT),
                "body {b}"
            );
            assert!(dt > 2.0 * DEFAULT_DT, "body {b}: step {dt}");
            let widest = own
                .samples
                .iter()
                .map(|s| s.angular_velocity.norm() * dt)
                .fold(0.0, f64::max);
            assert!(widest <= TURN_PER_STEP, "body {b}: {widest} rad in a step");
            for s in [&own, &old] {
                assert!(s.converged, "body {b}: {:?}", s.reason);
                assert!(s.confirmations.iter().all(|c| c.confirmed), "body {b}");
            }
            assert_eq!(own.reached, old.reached, "body {b}");
            let (m, m0) = (&own.motion, &old.motion);
            assert!((m.terminal_speed / m0.terminal_speed - 1.0).abs() < 1e-12);
            assert!((m.rotation_rate - m0.rotation_rate).abs() < 1e-12 * m0.terminal_speed);
            assert!(own.steps < old.steps / 2, "body {b}: {} steps", own.steps);
        }
    }

    #[test]
    fn a_doublet_settles_broadside_at_the_exact_speed() {
        // No coupling of rotation and translation for a doublet (C = 0: every orientation
        // is steady): broadside it falls at V = 2 / (2 (Y^A_11 + Y^A_12)) without turning
        // (exact two-sphere theory at the contact gap floor 1e-6 of the engine).
        let doublet = vec![Vector3::new(-1.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0)];
        let summary = settle(&Configuration::single_body(doublet).unwrap(), &options()).unwrap();
        let s = crate::lubrication::resistance_scalars(2.0 + 1e-6);
        let want = 1.0 / (s.ya11 + s.ya12);
        assert!(summary.converged, "{:?}", summary.reason);
        assert_eq!(summary.motion.motion, Motion::Translating);
        assert!(summary.terminal.as_ref().unwrap().every_orientation_steady);
        // C = 0: no turning to resolve, so the default step is the longest (at most a
        // tenth of the horizon); without an analysis (a periodic cell) it is DEFAULT_DT.
        let t_end = DEFAULT_T_END;
        let analysis = summary.terminal.as_ref().unwrap();
        assert_eq!(default_dt(Some(analysis), t_end), MAX_DEFAULT_DT);
        assert_eq!(default_dt(Some(analysis), 20.0), 2.0);
        assert_eq!(default_dt(None, t_end), DEFAULT_DT);
        assert!(
            (summary.motion.terminal_speed / want - 1.0).abs() < 1e-6,
            "{} vs {want}",
            summary.motion.terminal_speed
        );
        assert!(summary.orientation.angle() < 1e-9);
    }

    #[test]
    fn a_straight_chain_translates_without_turning() {
        // Five touching spheres on a line, tilted: C = 0 by the chain's mirror planes, so
        // every orientation is steady and the chain translates (obliquely) as released.
        let q = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.6);
        let chain: Vec<_> = (0..5)
            .map(|k| Vector3::new(2.0 * k as f64, 0.0, 0.0))
            .collect();
        let s = settle(&rotated(&chain, &q), &options()).unwrap();
        assert!(s.converged, "{:?}", s.reason);
        assert_eq!(s.motion.motion, Motion::Translating);
        assert!(s.orientation.angle() < 1e-9);
        let end = s.samples.last().unwrap();
        assert!(
            end.angular_velocity.norm() < 1e-9,
            "{}",
            end.angular_velocity.norm()
        );
        assert!((end.velocity - s.motion.terminal_velocity).norm() < 1e-9);
    }

    #[test]
    fn a_doublet_settles_in_a_periodic_cell_at_the_periodic_drag_and_across_the_boundary() {
        // A touching doublet along x falling along -y in a cubic cell: the lattice keeps
        // the doublet's mirror planes x = 0 and z = 0, so translation does not couple to
        // rotation and the terminal speed is 2 / (fixed drag of the periodic resistance).
        // Translating the start across the boundary changes nothing (the Ewald sum is
        // invariant under lattice shifts). Both to 1e-6 (the doublet does not turn; the
        // speed is constant to rounding). The side is 13, not 12: at 12 each sphere's own
        // image lies exactly at the 12 a lubrication cut-off, where rounding lubricates one
        // sphere with its image and not the other and breaks the mirror symmetry (by a
        // rotation rate of ~1e-8, a property of the hard cut-off).
        let cell = crate::periodic::PeriodicCell::cubic(13.0).unwrap();
        let sd = SdOptions {
            model: crate::stokesian::Model::SdFt,
            boundary: crate::stokesian::Boundary::Periodic {
                cell,
                tolerance: 1e-8,
            },
            ..SdOptions::default()
        };
        let doublet = |centre: Vector3<f64>| {
            let offsets = [
                Vector3::new(-1.0, 0.0, 0.0),
                Vector3::new(1.0 + 1e-6, 0.0, 0.0),
            ];
            Configuration::single_body(offsets.iter().map(|d| centre + d).collect()).unwrap()
        };
        let settle_options = SettleOptions {
            sd,
            window_time: Some(10.0),
            ..options()
        };
        let inside = settle(&doublet(Vector3::new(6.0, 6.0, 6.0)), &settle_options).unwrap();
        let across = settle(&doublet(Vector3::new(12.5, 0.5, 6.0)), &settle_options).unwrap();
        let system =
            crate::stokesian::StokesianSystem::new(&doublet(Vector3::new(6.0, 6.0, 6.0)), &sd)
                .unwrap();
        let drag = crate::stokesian::drag_along(&system.body_resistance(), &-Vector3::y())
            .unwrap()
            .fixed;
        let want = 2.0 / drag;
        for summary in [&inside, &across] {
            assert!(summary.converged && summary.terminal.is_none());
            assert!(
                (summary.motion.terminal_speed / want - 1.0).abs() < 1e-6,
                "{} vs {want}",
                summary.motion.terminal_speed
            );
            assert!(
                summary.orientation.angle() < 1e-9,
                "turned by {}",
                summary.orientation.angle()
            );
        }
    }

    #[test]
    fn a_run_too_short_to_settle_says_so() {
        // t_end of one step: the stop rule cannot hold, so the run is not converged and
        // names the reason, whatever the closed form knows.
        let body = sphere_helix(5);
        let o = SettleOptions {
            t_end: Some(0.2),
            ..options()
        };
        let s = settle(&Configuration::single_body(body).unwrap(), &o).unwrap();
        assert!(!s.converged);
        assert!(s.reason.unwrap().contains("not stationary"));
        assert_eq!(s.t_stationary, None);
    }

    #[test]
    fn a_nearly_symmetric_body_ends_at_the_default_cap_and_says_why() {
        // A straight chain kinked by 1e-4 a: its orientation dynamics is nearly neutral
        // (time scales ~1e5 a/u0), so the default t_end stops at MAX_DEFAULT_T_END and the
        // run reports converged: false with the time scale, instead of running for ever
        // or calling the body settled.
        let mut chain: Vec<_> = (0..5)
            .map(|k| Vector3::new(2.0 * k as f64, 0.0, 0.0))
            .collect();
        chain[2].y = 1e-4;
        chain[4].z = 2e-4;
        let o = SettleOptions {
            dt: Some(1.0),
            ..options()
        };
        let s = settle(&Configuration::single_body(chain).unwrap(), &o).unwrap();
        assert!(!s.converged);
        assert!(s.reason.unwrap().contains("slowest time scale"));
        let t_end = s.samples.last().unwrap().t;
        assert!((t_end - MAX_DEFAULT_T_END).abs() < 1e-6, "{t_end}");
    }

    #[test]
    fn bad_options_and_several_bodies_are_errors() {
        let one = Configuration::single_body(vec![Vector3::zeros()]).unwrap();
        for bad in [
            SettleOptions {
                dt: Some(-1.0),
                ..options()
            },
            SettleOptions {
                gravity: Vector3::zeros(),
                ..options()
            },
            SettleOptions {
                gravity: Vector3::new(f64::NAN, -1.0, 0.0),
                ..options()
            },
            SettleOptions {
                tolerance: 0.0,
                ..options()
            },
            SettleOptions {
                window_time: Some(-1.0),
                ..options()
            },
        ] {
            assert!(matches!(settle(&one, &bad), Err(SettleError::Options(_))));
        }
        let two = Configuration::new(vec![Vector3::zeros(), Vector3::new(5.0, 0.0, 0.0)], &[0, 1])
            .unwrap();
        assert_eq!(settle(&two, &options()), Err(SettleError::SeveralBodies(2)));
    }
}
