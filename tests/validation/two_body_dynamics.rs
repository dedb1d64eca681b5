//! Two rigid bodies settling together (thesis 8.2): convergence orders of every integrator
//! on the full mobility problem, frame invariance, contact location, merging, and the
//! engine's refusal to step into overlap (a property test over random encounters).

use easd::dynamics::{
    advance, AdvanceOptions, ContactOutcome, DynamicsError, Integrator, OnContact, Scene,
    TrimerScene, DEFAULT_CONTACT_DISTANCE,
};
use easd::geometry::Configuration;
use easd::stokesian::{Model, NearFieldOptions, SdOptions};
use nalgebra::{Unit, UnitQuaternion, Vector3};
use proptest::prelude::*;

/// A linear trimer of touching spheres centred at `centre` along `axis`.
fn trimer(centre: Vector3<f64>, axis: Vector3<f64>) -> Vec<Vector3<f64>> {
    let axis = axis.normalize() * 2.0;
    (-1..=1).map(|k| centre + axis * f64::from(k)).collect()
}

/// Two bodies: spheres of `a` get label 0, of `b` label 1.
fn scene(a: Vec<Vector3<f64>>, b: Vec<Vector3<f64>>) -> Scene {
    let labels: Vec<i64> = a.iter().map(|_| 0).chain(b.iter().map(|_| 1)).collect();
    let positions = a.into_iter().chain(b).collect();
    Scene::from_configuration(&Configuration::new(positions, &labels).unwrap()).unwrap()
}

/// Vertical trimer above a horizontal one (thesis 8.2.2's set-up), offset by `dx`, `dz`.
fn encounter(dx: f64, dz: f64) -> Scene {
    scene(
        trimer(Vector3::zeros(), Vector3::x()),
        trimer(Vector3::new(dx, 6.0, dz), Vector3::y()),
    )
}

fn options(integrator: Integrator, dt: f64) -> AdvanceOptions {
    AdvanceOptions {
        integrator,
        dt,
        on_contact: OnContact::Stop,
        tolerance: f64::INFINITY,
        ..AdvanceOptions::default()
    }
}

/// Every pair lubricated: the default cutoff switches a pair's near-field correction on
/// and off as its distance crosses 8 a, a jump in the velocities (about 1e-7 here) that
/// caps any measured convergence order.
fn smooth_options(integrator: Integrator, dt: f64) -> AdvanceOptions {
    AdvanceOptions {
        sd: SdOptions {
            near_field: NearFieldOptions {
                cutoff: Some(1e3),
                ..NearFieldOptions::default()
            },
            ..SdOptions::default()
        },
        ..options(integrator, dt)
    }
}

/// Sphere positions after `t` of a smooth two-body problem: a bent trimer beside an
/// inclined linear trimer, 2.5 a apart at closest, both turning and drifting (no contact).
fn smooth(integrator: Integrator, dt: f64, t: f64) -> Vec<Vector3<f64>> {
    let bent = vec![
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(2.0, 0.0, 0.0),
        Vector3::new(2.0, 2.0, 0.0),
    ];
    let mut s = scene(
        bent,
        trimer(Vector3::new(7.5, 1.0, 1.0), Vector3::new(1.0, 1.0, 0.5)),
    );
    let report = advance(&mut s, t, &smooth_options(integrator, dt)).unwrap();
    assert!(report.events.is_empty() && report.min_gap > 1.0);
    s.world_positions()
}

fn max_distance(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max)
}

#[test]
fn every_integrator_converges_at_its_order_on_two_settling_bodies() {
    // Largest sphere-position error against RK4 at dt = 0.025, at steps 0.4 and 0.2 to
    // t = 8 (bs32 with an infinite tolerance: fixed steps). Measured order within 0.3 of
    // the theoretical one (the bound).
    let t = 8.0;
    let reference = smooth(Integrator::Rk4, 0.025, t);
    for integrator in Integrator::ALL {
        let e1 = max_distance(&smooth(integrator, 0.4, t), &reference);
        let e2 = max_distance(&smooth(integrator, 0.2, t), &reference);
        let measured = (e1 / e2).log2();
        let order = integrator.order() as f64;
        eprintln!("{integrator}: measured order {measured:.2} (errors {e1:.2e}, {e2:.2e})");
        assert!(
            (measured - order).abs() < 0.3,
            "{integrator}: order {measured:.2} (errors {e1:.2e}, {e2:.2e})"
        );
    }
}

#[test]
fn the_adaptive_step_meets_its_tolerance() {
    // bs32 with tolerance 1e-7 a per step against the fine reference: the global error is
    // the sum of local errors over the steps taken, bounded here by 100 tolerances.
    let t = 8.0;
    let reference = smooth(Integrator::Rk4, 0.025, t);
    let mut s = scene(
        vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(2.0, 2.0, 0.0),
        ],
        trimer(Vector3::new(7.5, 1.0, 1.0), Vector3::new(1.0, 1.0, 0.5)),
    );
    let o = AdvanceOptions {
        tolerance: 1e-7,
        ..smooth_options(Integrator::Bs32, 1.0)
    };
    let report = advance(&mut s, t, &o).unwrap();
    let error = max_distance(&s.world_positions(), &reference);
    assert!(error < 100.0 * 1e-7, "error {error:e}, {report:?}");
    assert!(report.steps < 200, "{report:?}");
}

#[test]
fn motion_is_covariant_under_rotation_and_translation_of_the_scene() {
    // Rotating and shifting the whole scene and gravity rotates and shifts the trajectory:
    // 1e-9 relative to the 10 a travelled (the SD evaluation reproduces to ~1e-10 between
    // frames, see body_frame.rs).
    let rotation =
        UnitQuaternion::from_axis_angle(&Unit::new_normalize(Vector3::new(1.0, -2.0, 0.5)), 1.1);
    let shift = Vector3::new(3.0, -7.0, 2.0);
    let mut a = encounter(1.5, 0.4);
    let mut b = encounter(1.5, 0.4);
    for body in &mut b.bodies {
        body.centre = rotation * body.centre + shift;
        body.orientation = rotation * body.orientation;
    }
    b.force_per_sphere = rotation * a.force_per_sphere;
    let o = options(Integrator::Rk4, 0.2);
    advance(&mut a, 10.0, &o).unwrap();
    advance(&mut b, 10.0, &o).unwrap();
    let moved: Vec<_> = a
        .world_positions()
        .iter()
        .map(|p| rotation * p + shift)
        .collect();
    let d = max_distance(&moved, &b.world_positions());
    assert!(d < 1e-8, "{d:e}");
}

#[test]
fn contacts_are_located_in_time_at_the_contact_distance() {
    // Head-on encounter: the vertical trimer lands on the horizontal one. The contact time
    // at dt = 0.2 and 0.1 approaches the one at dt = 0.0125 (error falling with the step,
    // 1e-3 a/u0 at most: RK4's time-step error through the stiff lubricated approach), and
    // every located gap lies within 1e-6 relative below delta (bisection to 1e-9 of a step).
    let contact = |dt: f64| {
        let mut s = encounter(0.5, 0.0);
        let report = advance(&mut s, 100.0, &options(Integrator::Rk4, dt)).unwrap();
        assert_eq!(report.events.len(), 1);
        let e = report.events[0];
        assert_eq!(e.outcome, ContactOutcome::Stopped);
        assert!(
            e.gap <= DEFAULT_CONTACT_DISTANCE && e.gap > DEFAULT_CONTACT_DISTANCE * (1.0 - 1e-6),
            "{e:?}"
        );
        assert_eq!(report.t_reached, e.t);
        e.t
    };
    let reference = contact(0.0125);
    let errors: Vec<f64> = [0.2, 0.1]
        .iter()
        .map(|&dt| (contact(dt) - reference).abs())
        .collect();
    assert!(errors[0] < 1e-3 && errors[1] < errors[0], "{errors:?}");
}

#[test]
fn a_merge_keeps_every_sphere_and_the_merged_body_settles_on_rung_one() {
    let mut s = encounter(0.5, 0.0);
    let o = AdvanceOptions {
        on_contact: OnContact::Merge {
            sticking_probability: 1.0,
            seed: 1,
        },
        ..options(Integrator::Rk4, 0.1)
    };
    let report = advance(&mut s, 30.0, &o).unwrap();
    assert_eq!(report.merges, 1);
    assert_eq!(report.events[0].outcome, ContactOutcome::Merged);
    assert_eq!(s.bodies.len(), 1);
    let mut ids = s.sphere_ids();
    ids.sort_unstable();
    assert_eq!(ids, (0..6).collect::<Vec<_>>());
    assert!((report.t_reached - 30.0).abs() < 1e-9);
    // After the merge: one rigid body, valid and unit-quaternion.
    s.validate().unwrap();
    assert!((s.bodies[0].orientation.into_inner().norm() - 1.0).abs() < 1e-12);
}

#[test]
fn a_contact_that_does_not_stick_is_reported_once_and_never_overlaps() {
    // p = 0: the pair goes on under lubrication (sd-fts), pressed together; it must never
    // overlap and the contact is not reported again while the gap stays closed.
    let mut s = encounter(0.5, 0.0);
    let o = AdvanceOptions {
        on_contact: OnContact::Merge {
            sticking_probability: 0.0,
            seed: 1,
        },
        ..options(Integrator::Rk4, 0.1)
    };
    let report = advance(&mut s, 20.0, &o).unwrap();
    assert_eq!(report.events.len(), 1, "{report:?}");
    assert_eq!(report.events[0].outcome, ContactOutcome::Bounced);
    assert_eq!(s.bodies.len(), 2);
    assert!(
        report.min_gap > 0.5 * DEFAULT_CONTACT_DISTANCE,
        "{report:?}"
    );
    s.validate().unwrap();
}

#[test]
fn without_lubrication_contact_forces_keep_a_non_sticking_pair_apart() {
    // rpy-ft has no lubrication: nothing hydrodynamic keeps a non-sticking pair from
    // overlapping, so the normal contact forces of a bounced pair must.
    let mut s = encounter(0.5, 0.0);
    let o = AdvanceOptions {
        sd: SdOptions {
            model: Model::RpyFt,
            ..SdOptions::default()
        },
        on_contact: OnContact::Merge {
            sticking_probability: 0.0,
            seed: 1,
        },
        ..options(Integrator::Rk4, 0.2)
    };
    let report = advance(&mut s, 30.0, &o).unwrap();
    assert_eq!(report.events[0].outcome, ContactOutcome::Bounced);
    // Held at the contact distance (half of it allowed for the integration error of
    // sliding along curved surfaces).
    assert!(
        report.min_gap > 0.5 * DEFAULT_CONTACT_DISTANCE,
        "{report:?}"
    );
    s.validate().unwrap();
}

#[test]
fn bad_options_are_errors_not_states() {
    let mut s = encounter(0.5, 0.0);
    for o in [
        options(Integrator::Rk4, f64::NAN),
        options(Integrator::Rk4, -1.0),
        AdvanceOptions {
            contact_distance: 0.0,
            ..options(Integrator::Rk4, 0.1)
        },
        AdvanceOptions {
            on_contact: OnContact::Merge {
                sticking_probability: 1.5,
                seed: 0,
            },
            ..options(Integrator::Rk4, 0.1)
        },
    ] {
        assert!(matches!(
            advance(&mut s, 1.0, &o),
            Err(DynamicsError::Options(_))
        ));
    }
    assert_eq!(s.time, 0.0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Random encounters (offsets, orientations, integrator, steps up to 1 a/u0): the
    /// engine never accepts an overlapping state; a contact is reported at the contact
    /// distance, or the bodies pass.
    #[test]
    fn random_two_body_encounters_never_overlap(
        dx in -3.0f64..3.0,
        dz in -3.0f64..3.0,
        tilt in 0.0f64..std::f64::consts::PI,
        which in 0usize..5,
        dt in 0.05f64..1.0,
    ) {
        let mut s = scene(
            trimer(Vector3::zeros(), Vector3::new(1.0, 0.0, tilt.cos())),
            trimer(Vector3::new(dx, 7.0, dz), Vector3::new(tilt.sin(), 1.0, 0.0)),
        );
        let integrator = Integrator::ALL[which];
        let o = AdvanceOptions { tolerance: 1e-5, ..options(integrator, dt) };
        let report = advance(&mut s, 40.0, &o).unwrap();
        prop_assert!(report.min_gap > 0.0);
        s.validate().unwrap();
        for e in &report.events {
            prop_assert!(e.gap > 0.0 && e.gap <= DEFAULT_CONTACT_DISTANCE);
        }
    }
}

#[test]
fn a_step_far_beyond_the_stability_limit_is_shortened_not_taken() {
    // Head-on at gap 0.002 a: lubrication closes the gap at a rate of about 2.8 per a/u0
    // (docs/dynamics.md, stability map), so Euler steps of 2 a/u0 would overshoot into
    // overlap. The engine must shorten them and stop at the located contact instead.
    let mut s = TrimerScene::Collision {
        dx: 0.0,
        dz: 0.0,
        d_min: 0.002,
    }
    .build()
    .unwrap();
    let report = advance(&mut s, 20.0, &options(Integrator::Euler, 2.0)).unwrap();
    assert!(report.shortened_steps > 0, "{report:?}");
    assert_eq!(report.events.len(), 1);
    assert!(report.min_gap > 0.0);
    s.validate().unwrap();
}

#[test]
fn non_finite_velocities_are_an_error_and_leave_the_state_alone() {
    // A force per sphere of 1e308 sums to an infinite body force: the mobility problem
    // returns non-finite velocities, which must be reported, not integrated.
    let mut s = encounter(0.5, 0.0);
    s.force_per_sphere = Vector3::new(0.0, -1e308, 0.0);
    let before = s.world_positions();
    let err = advance(&mut s, 1.0, &options(Integrator::Rk4, 0.1)).unwrap_err();
    assert!(matches!(err, DynamicsError::NotFinite { .. }), "{err}");
    assert_eq!(s.world_positions(), before);
    assert_eq!(s.time, 0.0);
}

#[test]
fn a_host_stepping_call_by_call_gets_the_same_trajectory() {
    // The Adams history lives in the scene: 20 calls of one step each reproduce one call
    // of 20 steps (to rounding of the accumulated time, 1e-12 a), so a host keeps the
    // multistep order. (Adaptive steps are cut at call boundaries instead.)
    for integrator in [Integrator::Ab2, Integrator::Ab4] {
        let o = AdvanceOptions {
            tolerance: 1e-6,
            ..options(integrator, 0.2)
        };
        let mut once = encounter(2.5, 0.5);
        advance(&mut once, 4.0, &o).unwrap();
        let mut stepped = encounter(2.5, 0.5);
        while stepped.time < 4.0 - 1e-9 {
            advance(&mut stepped, 0.2, &o).unwrap();
        }
        let d = max_distance(&once.world_positions(), &stepped.world_positions());
        assert!(d < 1e-12, "{integrator}: {d:e}");
    }
}
