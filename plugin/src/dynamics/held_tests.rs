//! Bodies held at rest ([`Scene::held`]) against the exact two-sphere resistance: with
//! sphere 2 held, sphere 1 under a load `[F, T]` moves with `R_11 [U, Omega] = [F, T]`, the
//! F/T self block of the exact two-sphere resistance (Jeffrey & Onishi 1984; the engine's
//! series, `lubrication::pair_resistance`). SD is exact for two spheres inside the
//! lubrication cutoff (its far field is the inverse of the same two-sphere far field that
//! the correction subtracts), so the held-body solve must reproduce `R_11^-1` itself.

use super::options::{AdvanceOptions, BodyCoupling, OnContact};
use super::scene::Scene;
use super::velocities::body_velocities;
use crate::geometry::Configuration;
use crate::lubrication::{pair_resistance, resistance_scalars};
use crate::stokesian::{Model, SdOptions};
use nalgebra::{Matrix6, Vector3, Vector6};

/// Two spheres, sphere 1 at `above` relative to sphere 2 at the origin (label 1, held).
fn pair_with_held_second(above: Vector3<f64>) -> Scene {
    let config = Configuration::new(vec![above, Vector3::zeros()], &[0, 1]).unwrap();
    let mut scene = Scene::from_configuration(&config).unwrap();
    scene.held = vec![1];
    scene
}

fn sd(model: Model) -> SdOptions {
    SdOptions {
        model,
        ..SdOptions::default()
    }
}

#[test]
fn a_sphere_falling_onto_a_held_sphere_moves_with_the_inverse_of_x11a() {
    // Along the line of centres the free sphere neither turns nor drifts: U = F / X^A_11(s).
    // The series and the SD assembly agree to rounding; 1e-9 relative.
    for s in [2.001, 2.05, 2.5, 3.5] {
        for model in [Model::SdFts, Model::SdFt] {
            let mut scene = pair_with_held_second(Vector3::new(0.0, s, 0.0));
            let twists = body_velocities(&mut scene, &sd(model), BodyCoupling::Dense).unwrap();
            let exact = 1.0 / resistance_scalars(s).xa11;
            assert!(
                (-twists[0].v.y - exact).abs() < 1e-9 * exact,
                "s = {s} {model:?}: {} against {exact}",
                -twists[0].v.y
            );
            assert!(twists[0].v.xz().norm() < 1e-12 && twists[0].w.norm() < 1e-12);
            assert_eq!(
                twists[1].v.norm() + twists[1].w.norm(),
                0.0,
                "the held sphere"
            );
        }
    }
}

#[test]
fn a_sphere_falling_past_a_held_sphere_moves_with_the_exact_self_resistance() {
    // Beside the held sphere (oblique line of centres) the free sphere translates and turns
    // together: [U, Omega] = R_11^-1 [F, 0] with R_11 the F/T rows and columns of sphere 1
    // in the exact 22x22 resistance. Sphere 1 is `d` from sphere 2, and `pair_resistance`
    // takes the vector from sphere 1 to sphere 2.
    let d = Vector3::new(2.2, 0.7, -0.4);
    let mut scene = pair_with_held_second(d);
    let twists = body_velocities(&mut scene, &sd(Model::SdFts), BodyCoupling::Dense).unwrap();
    let r = pair_resistance(&(-d));
    let r11 = Matrix6::from_fn(|i, j| r[(i, j)]);
    let load = Vector6::new(0.0, -1.0, 0.0, 0.0, 0.0, 0.0);
    let exact = r11.cholesky().unwrap().solve(&load);
    let got = Vector6::new(
        twists[0].v.x,
        twists[0].v.y,
        twists[0].v.z,
        twists[0].w.x,
        twists[0].w.y,
        twists[0].w.z,
    );
    assert!(
        (got - exact).norm() < 1e-9 * exact.norm(),
        "{got:?} against {exact:?}"
    );
    // The held sphere pulls the free one off the vertical: a lateral drift and a rotation
    // that a scene without the hold would not give the same way.
    assert!(exact.fixed_rows::<3>(3).norm() > 1e-3);
}

#[test]
fn a_held_body_stays_put_and_what_lands_on_it_is_held() {
    // A sphere 3 a above a held one falls onto it, merges, and the merged body stays at
    // rest: both sphere positions are unchanged after the merge (exactly: zero twists).
    let mut scene = pair_with_held_second(Vector3::new(0.0, 3.0, 0.0));
    let options = AdvanceOptions {
        sd: sd(Model::SdFts),
        coupling: BodyCoupling::Dense,
        on_contact: OnContact::Merge {
            sticking_probability: 1.0,
            seed: 0,
        },
        ..AdvanceOptions::default()
    };
    let report = super::advance(&mut scene, 200.0, &options).unwrap();
    assert_eq!(report.events.len(), 1, "{report:?}");
    assert_eq!(scene.bodies.len(), 1);
    assert_eq!(scene.held, vec![scene.bodies[0].label]);
    let before = scene.world_positions();
    super::advance(&mut scene, 10.0, &options).unwrap();
    assert_eq!(scene.world_positions(), before);
    // The held sphere never moved.
    assert!(scene.world_positions().iter().any(|p| p.norm() < 1e-15));
}

#[test]
fn a_hold_on_a_missing_body_or_in_a_periodic_cell_is_refused() {
    let mut scene = pair_with_held_second(Vector3::new(0.0, 3.0, 0.0));
    scene.held = vec![7];
    assert!(scene
        .validate()
        .unwrap_err()
        .to_string()
        .contains("held body 7"));
    let mut scene = pair_with_held_second(Vector3::new(0.0, 3.0, 0.0));
    let periodic = SdOptions {
        model: Model::RpyFt,
        boundary: crate::stokesian::Boundary::Periodic {
            cell: crate::periodic::PeriodicCell::cubic(20.0).unwrap(),
            tolerance: 1e-6,
        },
        ..SdOptions::default()
    };
    let error = body_velocities(&mut scene, &periodic, BodyCoupling::Dense).unwrap_err();
    assert!(error.to_string().contains("free-space only"), "{error}");
}
