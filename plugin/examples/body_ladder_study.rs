//! Documented run (not a test): the body-level ladder's error and cost against its near
//! threshold (docs/performance.md, "Many bodies: the body-level ladder").
//!
//! `cargo run --release -p easd --example body_ladder_study -- [OUT_DIR] [SCENES]`
//! (default `docs/figures`, 8 scenes). Two parts:
//! 1. Pairs of DLCA aggregates (8 + 16 and 4 + 32 spheres, random orientations) at bounding
//!    gaps `g` of 0.25 to 4 larger bounding radii, coupled only through their far fields
//!    (each its own group): the error of the body velocities against the full dense solve,
//!    the largest over orientations. This is the error the ladder makes at its threshold.
//! 2. Scenes like the main job's (10 DLCA aggregates of 2-10 spheres in a column of radius
//!    4 a and height 60 a, at least 1 a apart): error and wall time of one evaluation of the
//!    body velocities for `near_gap` 0.25 ... 4 and the dense solve.
//!
//! 3. The main job's run on the engine alone (one such column, RK4, `dt = 0.25 a/u0`, 150
//!    `a/u0`, merging on contact) with the default ladder and with the dense solve: wall
//!    time, merges, and at every 10th step the ladder's body velocities against the dense
//!    solve of the same state.
//!
//! Model `sd-fts-inter` (the main job's). Writes `body_ladder.csv`, `body_ladder.png` (part 1:
//! the error against the gap, one line per pair, the default threshold marked) and prints
//! the tables.

use easd::dynamics::DEFAULT_NEAR_GAP;
use easd::dynamics::{
    advance_observed, body_velocities, AdvanceOptions, Body, BodyCoupling, Scene, Twist,
};
use easd::generate::{dlca, DlcaOptions};
use easd::random::Rng;
use easd::render::chart::{Axis, Chart, Mark, Series};
use easd::stokesian::{Model, SdOptions};
use nalgebra::{UnitQuaternion, Vector3};
use std::fmt::Write as _;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::time::Instant;

fn body(label: i64, shape: &[Vector3<f64>], at: Vector3<f64>, q: UnitQuaternion<f64>) -> Body {
    let centre = shape.iter().sum::<Vector3<f64>>() / shape.len() as f64;
    Body {
        label,
        centre: at,
        orientation: q,
        offsets: shape.iter().map(|x| x - centre).collect(),
        sphere_ids: (0..shape.len())
            .map(|i| 1000 * label as usize + i)
            .collect(),
        torque: Vector3::zeros(),
    }
}

/// Bounding radius about the centroid ([`Body::bounding_radius`] of the centred body).
fn radius(shape: &[Vector3<f64>]) -> f64 {
    body(0, shape, Vector3::zeros(), UnitQuaternion::identity()).bounding_radius()
}

/// Largest body velocity error relative to the fastest body.
fn error(reference: &[Twist], other: &[Twist]) -> f64 {
    let scale = reference.iter().map(|t| t.v.norm()).fold(0.0, f64::max);
    reference
        .iter()
        .zip(other)
        .map(|(a, b)| (a.v - b.v).norm().max((a.w - b.w).norm()))
        .fold(0.0, f64::max)
        / scale
}

fn random_rotation(rng: &mut Rng) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(rng.unit_vector() * (std::f64::consts::PI * rng.uniform()))
}

/// The body velocities and the wall time of one evaluation once the per-body caches exist
/// (as in time stepping, where they are built once per geometry).
fn velocities(scene: &Scene, sd: &SdOptions, coupling: BodyCoupling) -> (Vec<Twist>, f64) {
    let mut scene = scene.clone();
    body_velocities(&mut scene, sd, coupling).expect("velocities");
    let start = Instant::now();
    let twists = body_velocities(&mut scene, sd, coupling).expect("velocities");
    (twists, start.elapsed().as_secs_f64())
}

/// A main-job-like column of aggregates (host-example `aggregate` placement rules).
fn column(seed: u64) -> Scene {
    let mut rng = Rng::new(seed);
    let mut placed: Vec<Vec<Vector3<f64>>> = Vec::new();
    let mut bodies = Vec::new();
    while bodies.len() < 10 {
        let n = 2 + rng.below(9);
        let shape = dlca(
            n,
            seed * 1000 + bodies.len() as u64,
            &DlcaOptions::default(),
        )
        .unwrap();
        let q = random_rotation(&mut rng);
        let (r, phi) = (
            4.0 * rng.uniform().sqrt(),
            std::f64::consts::TAU * rng.uniform(),
        );
        let at = Vector3::new(r * phi.cos(), 60.0 * rng.uniform(), r * phi.sin());
        let candidate = body(bodies.len() as i64, &shape, at, q);
        let spheres = candidate.world_positions();
        if placed
            .iter()
            .flatten()
            .all(|p| spheres.iter().all(|s| (s - p).norm() > 3.0))
        {
            placed.push(spheres);
            bodies.push(candidate);
        }
    }
    Scene::new(bodies).unwrap()
}

/// The bounding gaps of part 1 (larger bounding radii) and the `near_gap` thresholds of
/// part 2.
const GAPS: [f64; 5] = [0.25, 0.5, 1.0, 2.0, 4.0];

fn main() {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "docs/figures".into()));
    let scenes: u64 = args.next().map_or(8, |s| s.parse().expect("SCENES"));
    let sd = SdOptions {
        model: Model::SdFtsInter,
        ..SdOptions::default()
    };
    let mut csv = String::from("part,case,near_gap,error,wall_s\n");
    let chart = far_coupling_errors(&sd, &mut csv);
    column_errors(&sd, scenes, &mut csv);
    main_job_runs(&sd, &mut csv);
    std::fs::create_dir_all(&out).expect("output folder");
    std::fs::write(out.join("body_ladder.csv"), csv).expect("write CSV");
    chart.save(&out.join("body_ladder.png")).expect("write PNG");
}

/// Part 1: for each pair of aggregates and each bounding gap, the worst error over eight
/// random orientations of the body velocities with the pair coupled through its far
/// fields only; prints the table, appends to `csv` and returns the chart.
fn far_coupling_errors(sd: &SdOptions, csv: &mut String) -> Chart {
    let mut chart = Chart::new(
        "Body-level ladder: far coupling error",
        Axis::log("bounding-sphere gap g / larger bounding radius"),
        Axis::log("worst body velocity error (% of the faster body)"),
    );

    println!("| pair | g = 0.25 | g = 0.5 | g = 1 | g = 2 | g = 4 |\n|---|---|---|---|---|---|");
    for (na, nb) in [(8, 16), (4, 32)] {
        let a = dlca(na, 11, &DlcaOptions::default()).unwrap();
        let b = dlca(nb, 12, &DlcaOptions::default()).unwrap();
        let (ra, rb) = (radius(&a), radius(&b));
        let mut row = format!("| {na} + {nb} |");
        let mut line = Vec::new();
        for g in GAPS {
            let mut rng = Rng::new(5);
            let mut worst: f64 = 0.0;
            for _ in 0..8 {
                let direction = rng.unit_vector();
                let d = ra + rb + g * ra.max(rb);
                let scene = Scene::new(vec![
                    body(0, &a, Vector3::zeros(), random_rotation(&mut rng)),
                    body(1, &b, direction * d, random_rotation(&mut rng)),
                ])
                .unwrap();
                let (dense, _) = velocities(&scene, sd, BodyCoupling::Dense);
                let ladder = BodyCoupling::Ladder { near_gap: 0.99 * g };
                let (far, _) = velocities(&scene, sd, ladder);
                worst = worst.max(error(&dense, &far));
            }
            let _ = write!(row, " {:.2}% |", 100.0 * worst);
            line.push((g, 100.0 * worst));
            let _ = writeln!(csv, "pair,{na}+{nb},{g},{worst:.3e},");
        }
        println!("{row}");
        let label = format!("DLCA {na} + DLCA {nb}");
        chart = chart.series(Series::new(&label, line, Mark::LinePoints));
    }
    let threshold = vec![(DEFAULT_NEAR_GAP, 0.01), (DEFAULT_NEAR_GAP, 2.0)];
    chart = chart.series(Series::new("default near_gap", threshold, Mark::Dashed));

    chart
}

/// Part 2: over `scenes` main-job-like columns, the worst and median error and the mean
/// wall time of one evaluation for each near threshold, and the dense solve's wall time;
/// prints the table and appends to `csv`.
fn column_errors(sd: &SdOptions, scenes: u64, csv: &mut String) {
    println!(
        "\n| near_gap | worst error | median error | mean wall per evaluation |\n|---|---|---|---|"
    );
    let columns: Vec<Scene> = (1..=scenes).map(column).collect();
    let dense: Vec<(Vec<Twist>, f64)> = columns
        .iter()
        .map(|s| velocities(s, sd, BodyCoupling::Dense))
        .collect();
    let dense_wall = dense.iter().map(|d| d.1).sum::<f64>() / scenes as f64;
    for g in GAPS {
        let mut errors = Vec::new();
        let mut wall = 0.0;
        for (scene, (reference, _)) in columns.iter().zip(&dense) {
            let (twists, t) = velocities(scene, sd, BodyCoupling::Ladder { near_gap: g });
            wall += t / scenes as f64;
            errors.push(error(reference, &twists));
        }
        errors.sort_by(f64::total_cmp);
        let worst = errors[errors.len() - 1];
        let median = errors[errors.len() / 2];
        println!(
            "| {g} | {:.2}% | {:.2}% | {:.2} ms |",
            100.0 * worst,
            100.0 * median,
            1e3 * wall
        );
        let _ = writeln!(csv, "column,ladder,{g},{worst:.3e},{wall:.3e}");
    }
    println!("| dense | 0 | 0 | {:.2} ms |", 1e3 * dense_wall);
    let _ = writeln!(csv, "column,dense,,0,{dense_wall:.3e}");
}

/// Part 3: the main job's run of one column with the default ladder and with the dense
/// solve: wall time (less the checks), steps, merges and the ladder's worst velocity
/// error against the dense solve every 10th step; prints the table and appends to `csv`.
fn main_job_runs(sd: &SdOptions, csv: &mut String) {
    println!("\n| coupling | wall | steps | merges | worst velocity error (every 10th step) |\n|---|---|---|---|---|");
    for coupling in [BodyCoupling::default(), BodyCoupling::Dense] {
        let mut scene = column(1);
        let options = AdvanceOptions {
            dt: 0.25,
            sd: *sd,
            coupling,
            ..AdvanceOptions::default()
        };
        let mut step = 0;
        let mut worst: f64 = 0.0;
        let start = Instant::now();
        let mut checking = std::time::Duration::ZERO;
        let report = advance_observed(&mut scene, 150.0, &options, |state, twists| {
            step += 1;
            if step % 10 == 0 && coupling != BodyCoupling::Dense {
                let check = Instant::now();
                let (dense, _) = velocities(state, sd, BodyCoupling::Dense);
                worst = worst.max(error(&dense, twists));
                checking += check.elapsed();
            }
            ControlFlow::Continue(())
        })
        .expect("advance");
        let wall = (start.elapsed() - checking).as_secs_f64();
        let name = match coupling {
            BodyCoupling::Dense => "dense".to_string(),
            BodyCoupling::Ladder { near_gap } => format!("ladder, near_gap {near_gap}"),
        };
        println!(
            "| {name} | {wall:.2} s | {} | {} | {:.2}% |",
            report.steps,
            report.merges,
            100.0 * worst
        );
        let _ = writeln!(csv, "run,{name},,{worst:.3e},{wall:.3e}");
    }
}
