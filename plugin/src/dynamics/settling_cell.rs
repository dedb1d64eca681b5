//! Settling of several rigid bodies in a periodic cell (`easd settle FILE --boundary
//! periodic --box L` with a file of several bodies): the bodies settle together under a
//! unit force per sphere along gravity, stepped by [`super::advance`] with the whole scene's
//! periodic SD solve at every evaluation, merging on contact (sticking probability 1;
//! contacts by nearest image, merged bodies kept whole, `dynamics/cell.rs`).
//!
//! # Stop rule
//! As for one body ([`super::settle`]'s module doc) but over every body: stationary when,
//! over the last window `T_w` of simulated time, no contact happened and every body's
//! body-frame velocity and angular velocity (times the largest bounding radius) changed by
//! at most `tolerance |<U>|`, `<U>` the mean sphere velocity now. A cell of several bodies
//! has no rung-1 analysis of its steady states, so the window is `window_time` or
//! [`FALLBACK_WINDOW`] (at least [`MIN_WINDOW_STEPS`] steps). A lattice of bodies that
//! keeps its arrangement (e.g. the two spheres of a body-centred cubic cell) is stationary;
//! bodies that drift relative to one another are not, and the run ends at `t_end` with
//! `converged: false`.
//!
//! The reported mean velocity is the sphere-weighted mean of the bodies' centroid
//! velocities, `<U> = sum_b n_b V_b / N`, in the frame of zero volume flux of the periodic
//! far field (the `k = 0` mode is left out; docs/periodic.md).

use super::advance::advance_observed_with;
use super::lie::Twist;
use super::options::{AdvanceOptions, BodyCoupling, OnContact};
use super::report::ContactEvent;
use super::scene::Scene;
use super::settling::{default_dt, SettleError, SettleOptions, DEFAULT_T_END};
use super::stop_rule::{FALLBACK_WINDOW, MIN_WINDOW_STEPS};
use super::velocities::{body_velocities_with, SolveMemory};
use crate::geometry::Configuration;
use crate::periodic::PeriodicCell;
use crate::stokesian::Boundary;
use nalgebra::{UnitQuaternion, Vector3};
use std::ops::ControlFlow;

/// One body at the end of a settling run in a cell.
#[derive(Debug, Clone, PartialEq)]
pub struct CellBody {
    /// Label (the smaller of a merged pair's).
    pub label: i64,
    /// Number of spheres.
    pub spheres: usize,
    /// Centroid, wrapped into the cell, units of `a`.
    pub centre: Vector3<f64>,
    /// Rotation from the input frame (identity from a merge on: a merged body's frame is
    /// the world frame at the merge).
    pub orientation: UnitQuaternion<f64>,
    /// Velocity of the centroid, `u0`.
    pub velocity: Vector3<f64>,
    /// Angular velocity, `u0/a`.
    pub angular_velocity: Vector3<f64>,
}

/// The outcome of a settling run of several bodies in a cell.
#[derive(Debug, Clone, PartialEq)]
pub struct CellSettleSummary {
    /// The stop rule was met.
    pub converged: bool,
    /// Why not, when not converged.
    pub reason: Option<String>,
    /// Sphere-weighted mean velocity `<U>` at the end, `u0`.
    pub mean_velocity: Vector3<f64>,
    /// The bodies at the end.
    pub bodies: Vec<CellBody>,
    /// Contacts (all merged), in time order.
    pub events: Vec<ContactEvent>,
    /// The stop window, `a/u0`.
    pub window: f64,
    /// When the stop rule was met.
    pub t_stationary: Option<f64>,
    /// Accepted steps.
    pub steps: usize,
    /// Simulated time reached, `a/u0`.
    pub t_reached: f64,
}

/// One recorded state: time, body labels and body-frame velocities.
struct Sample {
    t: f64,
    labels: Vec<i64>,
    body_frame: Vec<(Vector3<f64>, Vector3<f64>)>,
    mean: Vector3<f64>,
}

fn sample(scene: &Scene, twists: &[Twist]) -> Sample {
    let n = scene.n_spheres() as f64;
    Sample {
        t: scene.time,
        labels: scene.bodies.iter().map(|b| b.label).collect(),
        body_frame: scene
            .bodies
            .iter()
            .zip(twists)
            .map(|(b, k)| {
                let to_body = b.orientation.inverse();
                (to_body * k.v, to_body * k.w)
            })
            .collect(),
        mean: scene
            .bodies
            .iter()
            .zip(twists)
            .map(|(b, k)| k.v * b.offsets.len() as f64)
            .sum::<Vector3<f64>>()
            / n,
    }
}

/// The periodic cell of `o.sd`, or why `o` cannot settle several bodies in a cell (free
/// space, or no time stepping).
fn cell_of(o: &SettleOptions) -> Result<PeriodicCell, SettleError> {
    let Boundary::Periodic { cell, .. } = o.sd.boundary else {
        return Err(SettleError::Options(
            "settling several bodies needs a periodic cell (--boundary periodic --box L)".into(),
        ));
    };
    if !o.integrate {
        return Err(SettleError::Options(
            "the terminal states without time stepping need one body in free space".into(),
        ));
    }
    Ok(cell)
}

/// How a settling run in a cell steps: the options' integrator and SD options, the step
/// `dt`, dense coupling, every contact merged (sticking probability 1).
fn cell_advance_options(o: &SettleOptions, dt: f64) -> AdvanceOptions {
    AdvanceOptions {
        integrator: o.integrator,
        dt,
        sd: o.sd,
        coupling: BodyCoupling::Dense,
        on_contact: OnContact::Merge {
            sticking_probability: 1.0,
            seed: 0,
        },
        tolerance: o.step_tolerance,
        ..AdvanceOptions::default()
    }
}

/// The stop rule of the module doc on the recorded `samples`: over the last `window` of
/// simulated time the bodies kept their labels (no contact) and every body-frame velocity
/// (angular ones times `size`, the largest bounding radius) stayed within
/// `tolerance |<U>|` of the last sample's, `<U>` its mean velocity. `false` before a whole
/// window was simulated.
fn stationary(samples: &[Sample], window: f64, tolerance: f64, size: f64) -> bool {
    let now = samples.last().expect("at least one sample");
    let from = now.t - window * (1.0 + 1e-9);
    if from < 0.0 {
        return false;
    }
    let bound = tolerance * now.mean.norm();
    samples[samples.partition_point(|s| s.t < from)..]
        .iter()
        .all(|s| {
            s.labels == now.labels
                && s.body_frame
                    .iter()
                    .zip(&now.body_frame)
                    .all(|((v, w), (v1, w1))| {
                        (v - v1).norm() <= bound && (w - w1).norm() * size <= bound
                    })
        })
}

/// The bodies of `scene` as reported, moving with `twists` (one per body).
fn cell_bodies(scene: &Scene, twists: &[Twist]) -> Vec<CellBody> {
    scene
        .bodies
        .iter()
        .zip(twists)
        .map(|(b, k)| CellBody {
            label: b.label,
            spheres: b.offsets.len(),
            centre: b.centre,
            orientation: b.orientation,
            velocity: k.v,
            angular_velocity: k.w,
        })
        .collect()
}

/// Settles the bodies of `config` together in the periodic cell of `options.sd` (see the
/// module doc). Bodies given split by the boundary are joined first.
pub fn settle_in_cell(
    config: &Configuration,
    options: &SettleOptions,
) -> Result<CellSettleSummary, SettleError> {
    let o = options;
    let g = super::settling::check_options(o)?;
    let cell = cell_of(o)?;
    let mut scene = Scene::from_configuration_in_cell(config, &cell)?;
    scene.force_per_sphere = g;
    let t_end = o.t_end.unwrap_or(DEFAULT_T_END);
    let dt = o.dt.unwrap_or_else(|| default_dt(None, t_end));
    let window = o
        .window_time
        .unwrap_or(FALLBACK_WINDOW)
        .max(MIN_WINDOW_STEPS * dt);
    let size = scene
        .bodies
        .iter()
        .map(|b| b.bounding_radius())
        .fold(0.0, f64::max);
    // One memory for the three: the advance starts where the first solve ended, the last
    // velocities where the advance's last solve did (matrix-free cells, `SolveMemory`).
    let mut memory = SolveMemory::default();
    let first = body_velocities_with(&mut scene, &o.sd, BodyCoupling::Dense, &mut memory)?;
    let mut samples = vec![sample(&scene, &first)];
    let mut last_twists = first;
    let mut t_stationary = None;
    let steps = (t_end / dt).round();
    let start = scene.time;
    let report = advance_observed_with(
        &mut scene,
        steps * dt,
        &cell_advance_options(o, dt),
        &mut memory,
        |scene, twists| {
            samples.push(sample(scene, twists));
            last_twists.clear();
            last_twists.extend_from_slice(twists);
            if stationary(&samples, window, o.tolerance, size) {
                t_stationary = Some(scene.time);
                return ControlFlow::Break(());
            }
            ControlFlow::Continue(())
        },
    )?;
    if last_twists.len() != scene.bodies.len() {
        last_twists = body_velocities_with(&mut scene, &o.sd, BodyCoupling::Dense, &mut memory)?;
    }
    let mean = samples.last().map_or(Vector3::zeros(), |s| s.mean);
    Ok(CellSettleSummary {
        converged: t_stationary.is_some(),
        reason: t_stationary.is_none().then(|| {
            format!(
                "not stationary within t_end = {t_end} a/u0 (window {window} a/u0, tolerance {:e}): the bodies' arrangement still changes",
                o.tolerance
            )
        }),
        mean_velocity: mean,
        bodies: cell_bodies(&scene, &last_twists),
        events: report.events,
        window,
        t_stationary,
        steps: report.steps,
        t_reached: scene.time - start,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::periodic::PeriodicCell;
    use crate::stokesian::{Model, SdOptions};

    #[test]
    fn a_bcc_cell_settles_stationary_at_one_speed_and_a_free_scene_is_refused() {
        // The two spheres of a BCC cell keep their arrangement: stationary after the
        // window, both at one velocity (rounding, 1e-12), the mean equal to it.
        let side = 12.0;
        let config = Configuration::new(
            vec![Vector3::new(1.0, 1.0, 1.0), Vector3::new(7.0, 7.0, 7.0)],
            &[0, 1],
        )
        .unwrap();
        let sd = SdOptions {
            model: Model::RpyFt,
            boundary: Boundary::Periodic {
                cell: PeriodicCell::cubic(side).unwrap(),
                tolerance: 1e-10,
            },
            ..SdOptions::default()
        };
        let o = SettleOptions {
            dt: Some(0.5),
            t_end: Some(100.0),
            window_time: Some(5.0),
            sd,
            ..SettleOptions::default()
        };
        let s = settle_in_cell(&config, &o).unwrap();
        assert!(s.converged, "{:?}", s.reason);
        assert_eq!(s.bodies.len(), 2);
        assert!((s.bodies[0].velocity - s.bodies[1].velocity).norm() < 1e-12);
        assert!((s.mean_velocity - s.bodies[0].velocity).norm() < 1e-12);
        // Stationary from the first step: the window plus the step that completes it.
        assert!(
            s.t_stationary.unwrap() <= 5.0 + 0.5 + 1e-9,
            "{:?}",
            s.t_stationary
        );
        let free = SettleOptions {
            sd: SdOptions::default(),
            ..o
        };
        assert!(matches!(
            settle_in_cell(&config, &free),
            Err(SettleError::Options(_))
        ));
    }
}
