//! Benchmark (not a test): time stepping of a settling DLCA aggregate with rung 1 against
//! the full mobility problem at every evaluation, and two-trimer collision runs, best of
//! REPEATS in a warm process.
//!
//! `cargo run --release -p easd --example bench_dynamics [-- REPEATS]`
//!
//! The full path is forced by a tracer sphere 10^4 a away (two bodies): every velocity
//! evaluation then assembles and factors the SD system of all 129 spheres.

mod common;

use common::best_of;

use easd::dynamics::{advance, AdvanceOptions, Integrator, OnContact, Scene, TrimerScene};
use easd::generate::{dlca, DlcaOptions};
use easd::geometry::Configuration;
use nalgebra::Vector3;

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
    let setup = best_of(repeats, || {
        let mut s = one.clone();
        advance(&mut s, 0.0, &rk4).expect("advance")
    });
    let steps = 1000;
    let t = best_of(repeats, || {
        let mut s = one.clone();
        advance(&mut s, steps as f64 * rk4.dt, &rk4).expect("advance")
    });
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
    let steps = 3;
    let t = best_of(repeats.min(2), || {
        let mut s = two.clone();
        advance(&mut s, steps as f64 * rk4.dt, &rk4).expect("advance")
    });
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
        let mut report = None;
        let t = best_of(repeats, || {
            let mut s = scene.clone();
            report = Some(advance(&mut s, 40.0, &stop).expect("advance"));
        });
        let r = report.expect("ran");
        println!(
            "| two trimers, dx = {dx}, RK4 dt 0.1 to contact or t = 40 ({} evaluations) | {} | {:.3} s | {:.3} ms |",
            r.evaluations,
            r.steps,
            t,
            1e3 * t / r.steps as f64
        );
    }
}
