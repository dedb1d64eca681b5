//! Settling of one rigid aggregate under gravity (thesis 8.1): a unit force per sphere
//! along gravity, no torque about the centroid, time stepping by [`super::advance`] (rung 1
//! for one body, any integrator), and the thesis' stationarity test: the velocity varies by
//! less than 1% over the last 200 steps, or, with a window in simulated time (the
//! criterion for adaptive steps), over the last `window_time`.

use super::advance::advance_observed;
use super::integrators::Integrator;
use super::lie::Twist;
use super::options::AdvanceOptions;
use super::report::DynamicsError;
use super::scene::Scene;
use super::velocities::body_velocities;
use crate::geometry::Configuration;
use crate::stokesian::{SdError, SdOptions};
use nalgebra::{UnitQuaternion, Vector3};
use std::ops::ControlFlow;

/// What a settling run needs besides the geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct SettleOptions {
    /// Time step in `a/u0` (`u0`: settling speed of one sphere).
    pub dt: f64,
    /// Largest simulated time in `a/u0`.
    pub t_end: f64,
    /// The integrator.
    pub integrator: Integrator,
    /// Direction of gravity (normalised; default `-y`).
    pub gravity: Vector3<f64>,
    /// Steps over which the velocity must be steady (thesis: 200).
    pub window: usize,
    /// If set, the window is this simulated time (`a/u0`) instead of a step count: the
    /// thesis' 200-step window shrinks with the time step, and a slowly turning aggregate
    /// can pass it long before it stops turning.
    pub window_time: Option<f64>,
    /// Largest relative deviation of the velocity over the window (thesis: 1%).
    pub tolerance: f64,
    /// The hydrodynamic model.
    pub sd: SdOptions,
    /// For the adaptive `bs32`: the largest local error of a step (sphere displacement,
    /// units of `a`).
    pub step_tolerance: f64,
}

impl Default for SettleOptions {
    fn default() -> Self {
        Self {
            dt: 0.1,
            t_end: 1000.0,
            integrator: Integrator::Rk4,
            gravity: -Vector3::y(),
            window: 200,
            window_time: None,
            tolerance: 0.01,
            sd: SdOptions::default(),
            step_tolerance: 1e-6,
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

/// The outcome of a settling run.
#[derive(Debug, Clone, PartialEq)]
pub struct SettleSummary {
    /// Velocity at the end, `u0`.
    pub terminal_velocity: Vector3<f64>,
    /// Its magnitude.
    pub terminal_speed: f64,
    /// Rotation from the input frame to the final one.
    pub orientation: UnitQuaternion<f64>,
    /// When the stationarity test was first met (`None`: not within `t_end`).
    pub t_stationary: Option<f64>,
    /// Steps taken.
    pub steps: usize,
    /// Every step, from `t = 0`.
    pub samples: Vec<SettleSample>,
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
}

/// Settles the single rigid body of `config` (see the module doc).
pub fn settle(
    config: &Configuration,
    options: &SettleOptions,
) -> Result<SettleSummary, SettleError> {
    let o = options;
    if !(o.dt.is_finite() && o.dt > 0.0 && o.t_end.is_finite() && o.t_end >= o.dt) {
        return Err(SettleError::Options(format!(
            "need 0 < dt <= t_end, both finite (dt = {}, t_end = {})",
            o.dt, o.t_end
        )));
    }
    let g = o
        .gravity
        .try_normalize(0.0)
        .filter(|g| g.iter().all(|c| c.is_finite()));
    let g =
        g.ok_or_else(|| SettleError::Options("gravity must be a finite non-zero vector".into()))?;
    let window = match o.window_time {
        Some(time) if time.is_finite() && time > 0.0 => (time / o.dt).ceil() as usize,
        Some(time) => {
            return Err(SettleError::Options(format!(
                "window time must be positive, got {time}"
            )))
        }
        None => o.window,
    };
    if window == 0 || o.tolerance.is_nan() || o.tolerance <= 0.0 {
        return Err(SettleError::Options(
            "window and tolerance must be positive".into(),
        ));
    }
    if config.n_bodies() != 1 {
        return Err(SettleError::SeveralBodies(config.n_bodies()));
    }
    let mut scene = Scene::from_configuration(config)?;
    scene.force_per_sphere = g;
    let sample = |scene: &Scene, twist: &Twist| SettleSample {
        t: scene.time,
        position: scene.bodies[0].centre,
        orientation: scene.bodies[0].orientation,
        velocity: twist.v,
        angular_velocity: twist.w,
    };
    let first = body_velocities(&mut scene, &o.sd)?[0];
    let mut samples = vec![sample(&scene, &first)];
    let mut t_stationary = None;
    let steps = (o.t_end / o.dt).round();
    let advance_options = AdvanceOptions {
        integrator: o.integrator,
        dt: o.dt,
        sd: o.sd,
        tolerance: o.step_tolerance,
        ..AdvanceOptions::default()
    };
    let stationary = |samples: &[SettleSample]| -> bool {
        let now = samples.last().expect("at least one sample");
        let recent = match o.window_time {
            Some(time) => {
                let from = now.t - time * (1.0 + 1e-9);
                if from < 0.0 {
                    return false;
                }
                &samples[samples.partition_point(|s| s.t < from)..]
            }
            None if samples.len() > window => &samples[samples.len() - window - 1..],
            None => return false,
        };
        let deviation = recent
            .iter()
            .map(|s| (s.velocity - now.velocity).norm())
            .fold(0.0, f64::max);
        deviation <= o.tolerance * now.velocity.norm()
    };
    advance_observed(
        &mut scene,
        steps * o.dt,
        &advance_options,
        |scene, twists| {
            samples.push(sample(scene, &twists[0]));
            if stationary(&samples) {
                t_stationary = Some(scene.time);
                return ControlFlow::Break(());
            }
            ControlFlow::Continue(())
        },
    )?;
    let last = *samples.last().expect("at least the initial sample");
    Ok(SettleSummary {
        terminal_velocity: last.velocity,
        terminal_speed: last.velocity.norm(),
        orientation: last.orientation,
        t_stationary,
        steps: samples.len() - 1,
        samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{dlca, DlcaOptions};

    fn options() -> SettleOptions {
        SettleOptions {
            dt: 0.2,
            t_end: 2000.0,
            ..SettleOptions::default()
        }
    }

    #[test]
    fn same_terminal_speed_from_different_initial_orientations() {
        // Thesis Fig. 8.1: an aggregate released in three orientations settles at one speed.
        // Tolerance 1%: the stationarity test itself allows 1% of velocity drift.
        let body = dlca(16, 3, &DlcaOptions::default()).unwrap();
        let mut speeds = Vec::new();
        for (axis, angle) in [
            (Vector3::x(), 0.0),
            (Vector3::z(), 1.2),
            (Vector3::new(1.0, 1.0, 0.0), 2.5),
        ] {
            let q = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
            let rotated: Vec<_> = body.iter().map(|p| q * p).collect();
            let summary =
                settle(&Configuration::single_body(rotated).unwrap(), &options()).unwrap();
            assert!(summary.t_stationary.is_some(), "stationary within t_end");
            let last = summary.samples.last().unwrap();
            assert!(
                last.angular_velocity.norm() * 10.0 < 0.01 * last.velocity.norm(),
                "no longer turning"
            );
            assert!((summary.orientation.into_inner().norm() - 1.0).abs() < 1e-12);
            speeds.push(summary.terminal_speed);
        }
        for s in &speeds {
            assert!((s / speeds[0] - 1.0).abs() < 0.01, "{speeds:?}");
        }
    }

    #[test]
    fn a_doublet_settles_broadside_at_the_exact_speed() {
        // No coupling of rotation and translation for a doublet: it falls at
        // V = 2 / (2 (Y^A_11 + Y^A_12)) without turning (exact two-sphere theory).
        let doublet = vec![Vector3::new(-1.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0)];
        let summary = settle(&Configuration::single_body(doublet).unwrap(), &options()).unwrap();
        let s = crate::lubrication::resistance_scalars(2.0 + 1e-6);
        let want = 1.0 / (s.ya11 + s.ya12);
        assert!(
            (summary.terminal_speed / want - 1.0).abs() < 1e-6,
            "{} vs {want}",
            summary.terminal_speed
        );
        assert!(summary.orientation.angle() < 1e-9);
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
        let settle_options = SettleOptions { sd, ..options() };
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
            assert!(
                (summary.terminal_speed / want - 1.0).abs() < 1e-6,
                "{} vs {want}",
                summary.terminal_speed
            );
            assert!(
                summary.orientation.angle() < 1e-9,
                "turned by {}",
                summary.orientation.angle()
            );
        }
    }

    #[test]
    fn a_time_window_makes_stationarity_independent_of_the_step() {
        // With the thesis' 200-step window the detected state depends on dt; with a window
        // of fixed simulated time the terminal speeds at dt and dt/2 agree to 0.5% (the
        // 1% test tolerance bounds the residual drift).
        let body = dlca(32, 9, &DlcaOptions::default()).unwrap();
        let config = Configuration::single_body(body).unwrap();
        let speed = |dt: f64| {
            let o = SettleOptions {
                dt,
                window_time: Some(40.0),
                ..options()
            };
            settle(&config, &o).unwrap().terminal_speed
        };
        let (a, b) = (speed(0.2), speed(0.1));
        assert!((a / b - 1.0).abs() < 5e-3, "{a} vs {b}");
    }

    #[test]
    fn bad_options_and_several_bodies_are_errors() {
        let one = Configuration::single_body(vec![Vector3::zeros()]).unwrap();
        let bad = SettleOptions {
            dt: -1.0,
            ..options()
        };
        assert!(matches!(settle(&one, &bad), Err(SettleError::Options(_))));
        let two = Configuration::new(vec![Vector3::zeros(), Vector3::new(5.0, 0.0, 0.0)], &[0, 1])
            .unwrap();
        assert_eq!(settle(&two, &options()), Err(SettleError::SeveralBodies(2)));
    }
}
