//! Benchmark (not a test): time stepping of a settling DLCA aggregate with rung 1 against
//! the full mobility problem at every evaluation, and two-trimer collision runs, best of
//! REPEATS in a warm process.
//!
//! `cargo run --release -p easd --example bench_dynamics [-- REPEATS]`
//!
//! The full path is forced by a tracer sphere 10^4 a away (two bodies) and the dense body
//! coupling: every velocity evaluation then assembles and factors the SD system of all 129
//! spheres. The last case,
//! four DLCA-64 aggregates in one near group (256 spheres), times an evaluation of the
//! stepping, which reuses an earlier factorisation, against one direct solve of its start.

mod common;

use common::best_of;

use easd::dynamics::{
    advance, AdvanceOptions, AdvanceReport, BodyCoupling, Integrator, OnContact, Scene, TrimerScene,
};
use easd::generate::{dlca, DlcaOptions};
use easd::geometry::Configuration;
use easd::stokesian::{SdOptions, StokesianSystem};
use nalgebra::{DVector, Vector3};

fn main() {
    let repeats: usize = std::env::args()
        .nth(1)
        .map_or(3, |r| r.parse().expect("repeats"));
    let body = dlca(128, 7, &DlcaOptions::default()).expect("dlca");
    let rk4 = AdvanceOptions {
        integrator: Integrator::Rk4,
        dt: 0.1,
        ..AdvanceOptions::default()
    };
    println!("| case | steps | time | per step |\n|---|---|---|---|");
    let one = Scene::from_configuration(&Configuration::single_body(body.clone()).expect("valid"))
        .expect("scene");
    let (setup, _) = timed_advance(repeats, &one, 0.0, &rk4);
    let steps = 1000;
    let (t, _) = timed_advance(repeats, &one, steps as f64 * rk4.dt, &rk4);
    let rung1_step = (t - setup) / steps as f64;
    println!(
        "| DLCA-128 settling, RK4, rung 1 (one SD evaluation: {:.1} ms) | {steps} | {t:.3} s | {:.1} us |",
        1e3 * setup,
        1e6 * rung1_step
    );
    let mut positions = body.clone();
    positions.push(Vector3::new(1e4, 0.0, 0.0));
    let mut labels = vec![0i64; body.len()];
    labels.push(1);
    let two = Scene::from_configuration(&Configuration::new(positions, &labels).expect("valid"))
        .expect("scene");
    let dense = AdvanceOptions {
        coupling: BodyCoupling::Dense,
        ..rk4
    };
    let steps = 3;
    let (t, _) = timed_advance(repeats.min(2), &two, steps as f64 * rk4.dt, &dense);
    println!(
        "| DLCA-128 settling, RK4, full SD each evaluation (+ far tracer) | {steps} | {t:.3} s | {:.1} ms ({:.0}x rung 1) |",
        1e3 * t / steps as f64,
        t / steps as f64 / rung1_step
    );
    let stop = AdvanceOptions {
        on_contact: OnContact::Stop,
        ..rk4
    };
    for dx in [0.5, 1.5] {
        let scene = TrimerScene::Collision {
            dx,
            dz: 0.0,
            d_min: 4.0,
        }
        .build()
        .expect("scene");
        let (t, r) = timed_advance(repeats, &scene, 40.0, &stop);
        println!(
            "| two trimers, dx = {dx}, RK4 dt 0.1 to contact or t = 40 ({} evaluations) | {} | {:.3} s | {:.3} ms |",
            r.evaluations,
            r.steps,
            t,
            1e3 * t / r.steps as f64
        );
    }
    reused_factorisation(repeats);
}

/// The best wall time of `repeats` advances of a copy of `scene` by `duration`, and the
/// last one's report.
fn timed_advance(
    repeats: usize,
    scene: &Scene,
    duration: f64,
    options: &AdvanceOptions,
) -> (f64, AdvanceReport) {
    let mut report = None;
    let t = best_of(repeats, || {
        let mut s = scene.clone();
        report = Some(advance(&mut s, duration, options).expect("advance"));
    });
    (t, report.expect("ran at least once"))
}

/// Four DLCA-64 aggregates a radius apart (one near group), settling by RK4 with the
/// default model: the time per evaluation against one direct solve of the start.
fn reused_factorisation(repeats: usize) {
    let (centred, radius) = common::centred_dlca(&[64; 4], 21);
    let mut positions = Vec::new();
    let mut labels = Vec::new();
    for (k, shape) in centred.iter().enumerate() {
        let at = Vector3::new((k % 2) as f64, (k / 2) as f64, 0.0) * (2.0 * radius + 1.0);
        positions.extend(shape.iter().map(|p| p + at));
        labels.extend([k as i64; 64]);
    }
    let config = Configuration::new(positions, &labels).expect("no overlap");
    let scene = Scene::from_configuration(&config).expect("scene");
    let options = AdvanceOptions {
        dt: 0.25,
        ..AdvanceOptions::default()
    };
    let sd: SdOptions = options.sd;
    let load = DVector::from_fn(6 * 4, |k, _| if k % 6 == 1 { -64.0 } else { 0.0 });
    let direct = best_of(repeats, || {
        let resistance = StokesianSystem::new(&config, &sd)
            .expect("system")
            .body_resistance();
        resistance.cholesky().expect("SPD").solve(&load)
    });
    let (t, r) = timed_advance(repeats.min(2), &scene, 1.0, &options);
    println!(
        "| 4 x DLCA-64 (256 spheres, one near group), RK4 dt 0.25 to t = 1 ({} evaluations, {} factorisations, {} GMRES iterations) | {} | {t:.3} s | {:.1} ms per evaluation, one direct solve {:.1} ms |",
        r.evaluations,
        r.factorisations,
        r.linear_iterations,
        r.steps,
        1e3 * t / r.evaluations as f64,
        1e3 * direct
    );
}
