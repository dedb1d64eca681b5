//! Benchmark (not a test): where reusing an earlier far-field factorisation pays
//! (`easd::stokesian::SequenceMobility`, the threshold `REUSE_FROM_UNKNOWNS`). For scenes
//! of B DLCA aggregates (4 to 10 spheres) on a grid, 0.6 a apart at the closest, one body
//! mobility problem after a small move of every body (up to 0.04 a and
//! 0.04 rad) is solved directly (assembly, factorisation, body resistance, Cholesky) and
//! with the factorisation of the unmoved scene as preconditioner; best of REPEATS.
//!
//! `cargo run --release -p easd --example bench_reused_factorisation [-- BODIES REPEATS
//! MODEL]` (BODIES comma-separated, default `10,20,40,60`; MODEL default `sd-fts`).

mod common;

use common::best_of;
use easd::geometry::Configuration;
use easd::stokesian::{Model, SdOptions, SequenceMobility, StokesianSystem};
use nalgebra::{DVector, UnitQuaternion, Vector3};

/// `bodies` DLCA aggregates on a grid three wide in `x` (spacing: the largest bounding
/// diameter plus 0.6 a), moved by `moved` times a small rigid motion per body.
fn scene(bodies: usize, moved: f64) -> Configuration {
    let sizes: Vec<usize> = (0..bodies).map(|b| 4 + (b * 5) % 7).collect();
    let (shapes, radius) = common::centred_dlca(&sizes, 100);
    let spacing = 2.0 * radius + 0.6;
    let mut positions = Vec::new();
    let mut labels = Vec::new();
    for (b, shape) in shapes.iter().enumerate() {
        let angle = 0.02 * moved * (b % 3) as f64;
        let turn = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), angle);
        let shift = moved * Vector3::new(0.01 * ((b * 3) % 5) as f64, -0.02 * (b % 4) as f64, 0.0);
        let at = spacing * Vector3::new((b % 3) as f64, (b / 3) as f64, 0.0) + shift;
        positions.extend(shape.iter().map(|p| turn * p + at));
        labels.extend(std::iter::repeat_n(b as i64, shape.len()));
    }
    Configuration::new(positions, &labels).expect("no overlap")
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let bodies = common::sizes(args.get(1), "10,20,40,60");
    let repeats: usize = args.get(2).map_or(3, |r| r.parse().expect("repeats"));
    let sd = SdOptions {
        model: args
            .get(3)
            .map_or(Ok(Model::SdFts), |m| m.parse())
            .expect("a model name"),
        ..SdOptions::default()
    };
    println!(
        "| spheres | direct | reused | GMRES iterations | direct / reused |\n|---|---|---|---|---|"
    );
    for b in bodies {
        let start = scene(b, 0.0);
        let moved = scene(b, 1.0);
        let load: Vec<f64> = (0..6 * b)
            .map(|k| if k % 6 == 1 { -1.0 } else { 0.0 })
            .collect();
        let direct = best_of(repeats, || {
            let resistance = StokesianSystem::new(&moved, &sd)
                .expect("system")
                .body_resistance();
            resistance
                .cholesky()
                .expect("SPD")
                .solve(&DVector::from_column_slice(&load))
        });
        let mut iterations = 0;
        let mut reused = f64::INFINITY;
        for _ in 0..repeats {
            let reference = SequenceMobility::new(&start, &sd, None)
                .expect("a reusable model")
                .into_reference();
            let t = std::time::Instant::now();
            let mut next =
                SequenceMobility::new(&moved, &sd, Some(reference)).expect("a reusable model");
            std::hint::black_box(next.solve(&load).expect("solve"));
            reused = reused.min(t.elapsed().as_secs_f64());
            assert_eq!(next.factorisations(), 0, "the reference serves");
            iterations = next.iterations();
        }
        println!(
            "| {} | {:.1} ms | {:.1} ms | {iterations} | {:.2} |",
            start.len(),
            1e3 * direct,
            1e3 * reused,
            direct / reused
        );
    }
}
