//! Benchmark (not a test): one RK4 step of dilute DLCA aggregates settling in a periodic
//! cell (issue 14, item 4), against the number of spheres. Aggregates of `SIZE` spheres
//! (ten DLCA shapes, each placed many times in random orientations, no two spheres of
//! different aggregates closer than 1 a of surface gap) fill a cubic cell at monomer volume fraction `PHI = 0.01`; every sphere carries
//! the same force along -y. From [`easd::stokesian::ITERATIVE_FROM_SPHERES`] spheres the
//! engine steps the cell matrix-free (PME far field, sparse lubrication, GMRES), below it
//! with the dense periodic solve. Each size runs in a child process, so the peak resident
//! memory (VmHWM) it reports is its own; the child runs one `advance` of [`STEPS`] steps of
//! `dt` and times each step (its evaluations of the body velocities and the contact
//! checks): the first step, whose first solve starts from zero (as every step of a host
//! that sends one Advance per step), and the mean of the later ones, whose solves start
//! from the earlier steps' solutions.
//!
//! `cargo run --release -p easd --example bench_periodic_steps [-- N1,N2,... [MODEL [EWALD [DIR]]]]`
//! (defaults `1000,2000,5000,10000`, `sd-ft` (`rpy-ft` is the far field alone), and the
//! engine's Ewald entry tolerance [`DEFAULT_EWALD_TOLERANCE`]). Prints a Markdown table,
//! the rows as CSV (`n,model,bodies,box,seconds,evaluations,peak_mib,gmres_iterations,later_step_seconds`:
//! `seconds` the first step, evaluations and iterations of the whole run) and the fitted
//! exponents of the step times and of the memory; with `DIR`, also writes the CSV to
//! `DIR/periodic_steps.csv` and the chart of them against `N` to `DIR/periodic_steps.png`.
//!
//! The speed against the accuracy of the Ewald tolerance (`sd-ft`):
//! `cargo run --release -p easd --example bench_periodic_steps -- --accuracy [N1,N2,... [TOL1,TOL2,... [DIR]]]`
//! (defaults `1000,2000,5000` and `1e-4,...,1e-8`): per size and tolerance, the largest
//! error of the body velocities at the start of the step against those at Ewald 1e-10, and
//! the wall time and GMRES iterations of one RK4 step (in this process); a Markdown table,
//! the rows as CSV and, with `DIR`, `DIR/periodic_tolerance.{csv,png}`.
//!
//! A host that sends one Advance per step, through the service's engine in this process
//! (`easd::service::Engine::handle`, no transport):
//! `cargo run --release -p easd --example bench_periodic_steps -- --requests [N [REQUESTS]]`
//! (defaults 10 000 and 3): the same cell (`sd-ft`, the engine's Ewald tolerance), each
//! request one RK4 step of `dt` from the state the last answer gave (with the velocities of
//! the state reached, as every answer), timed per request, once with the engine carrying a
//! scene's solutions from one request to the next (the default) and once with
//! `set_carry_solves(false)` (every request from zero).

mod common;

use common::{child_numbers, peak_memory_mib, scaling_exponent, sizes};

use easd::dynamics::{
    advance_observed, AdvanceOptions, AdvanceReport, Body, BodyCoupling, Integrator, Scene, Twist,
};
use easd::generate::{dlca, DlcaOptions};
use easd::periodic::PeriodicCell;
use easd::random::Rng;
use easd::render::chart::{Axis, Chart, Corner, Mark, Series, PALETTE};
use easd::service::Engine;
use easd::stokesian::{Boundary, Model, SdOptions, DEFAULT_EWALD_TOLERANCE};
use easd_protocol::{EntryKind, ModelCode, RequestHeader, RequestKind, Status, WireEntry};
use nalgebra::{UnitQuaternion, Vector3};
use std::ops::ControlFlow;
use std::time::Instant;

/// Monomer volume fraction of the cell.
const PHI: f64 = 0.01;
/// Spheres per aggregate.
const SIZE: usize = 20;
/// Distinct DLCA shapes.
const SHAPES: u64 = 10;
/// Time step, `a/u0`.
const DT: f64 = 0.1;

/// The cell of `n` spheres at volume fraction [`PHI`] and its aggregates.
fn scene(n: usize, model: Model, ewald_tolerance: f64) -> (Scene, SdOptions) {
    let bodies = n / SIZE;
    let side = ((bodies * SIZE) as f64 * 4.0 * std::f64::consts::PI / 3.0 / PHI).cbrt();
    let cell = PeriodicCell::cubic(side).expect("cell");
    let shapes: Vec<Vec<Vector3<f64>>> = (0..SHAPES)
        .map(|seed| dlca(SIZE, seed, &DlcaOptions::default()).expect("dlca"))
        .collect();
    let reach = |shape: &[Vector3<f64>]| 1.0 + shape.iter().map(|x| x.norm()).fold(0.0, f64::max);
    let mut rng = Rng::new(2026 + n as u64);
    // Centre, reach and world sphere centres of every placed body.
    let mut placed: Vec<(Vector3<f64>, f64, Vec<Vector3<f64>>)> = Vec::new();
    let mut scene_bodies = Vec::with_capacity(bodies);
    while scene_bodies.len() < bodies {
        let shape = &shapes[scene_bodies.len() % SHAPES as usize];
        let r = reach(shape);
        let at = Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * side;
        let orientation = UnitQuaternion::from_scaled_axis(
            rng.unit_vector() * (std::f64::consts::PI * rng.uniform()),
        );
        let spheres: Vec<Vector3<f64>> = shape.iter().map(|x| at + orientation * x).collect();
        // No two spheres of different aggregates closer than 1 a of surface gap (the
        // bounding spheres of these open aggregates may overlap).
        let clear = placed.iter().all(|(c, rc, others)| {
            cell.minimum_image(&(at - c)).norm() > r + rc
                || spheres.iter().all(|x| {
                    others
                        .iter()
                        .all(|y| cell.minimum_image(&(x - y)).norm() > 3.0)
                })
        });
        if !clear {
            continue;
        }
        placed.push((at, r, spheres));
        let label = scene_bodies.len();
        scene_bodies.push(Body {
            label: label as i64,
            centre: at,
            orientation,
            offsets: shape.clone(),
            sphere_ids: (SIZE * label..SIZE * (label + 1)).collect(),
            torque: Vector3::zeros(),
        });
    }
    let mut scene = Scene::new(scene_bodies).expect("scene");
    scene.force_per_sphere = Vector3::new(0.0, -1.0, 0.0);
    let sd = SdOptions {
        model,
        boundary: Boundary::Periodic {
            cell,
            tolerance: ewald_tolerance,
        },
        ..SdOptions::default()
    };
    (scene, sd)
}

/// RK4 steps in a run of the cell of [`STEPS`] steps: the first starts every GMRES solve
/// from zero or from its own stages, the later ones from the earlier steps' solutions.
const STEPS: usize = 3;

/// `steps` RK4 steps of the cell of `n` spheres in one `advance`: the cell's side, the
/// number of bodies, the wall time of each step (s) and what the run did.
fn run(
    n: usize,
    model: Model,
    ewald_tolerance: f64,
    steps: usize,
) -> (f64, usize, Vec<f64>, AdvanceReport) {
    let (mut scene, sd) = scene(n, model, ewald_tolerance);
    let side = match sd.boundary {
        Boundary::Periodic { cell, .. } => cell.sides()[0],
        Boundary::Free => unreachable!("the benchmark is periodic"),
    };
    let options = AdvanceOptions {
        integrator: Integrator::Rk4,
        dt: DT,
        sd,
        coupling: BodyCoupling::Dense,
        ..AdvanceOptions::default()
    };
    let mut times = Vec::with_capacity(steps);
    let mut last = Instant::now();
    let report = advance_observed(&mut scene, steps as f64 * DT, &options, |_, _| {
        times.push(last.elapsed().as_secs_f64());
        last = Instant::now();
        ControlFlow::Continue(())
    })
    .expect("advance");
    (side, scene.bodies.len(), times, report)
}

/// One run of [`STEPS`] steps in this process: prints `bodies box first_step_seconds
/// evaluations peak_mib gmres_iterations later_step_seconds` (evaluations and iterations of
/// the whole run; the later steps' mean time).
fn child(n: usize, model: Model, ewald_tolerance: f64) {
    let (side, bodies, times, report) = run(n, model, ewald_tolerance, STEPS);
    let later = times[1..].iter().sum::<f64>() / (times.len() - 1) as f64;
    println!(
        "{bodies} {side} {} {} {} {} {later}",
        times[0],
        report.evaluations,
        peak_memory_mib(),
        report.linear_iterations
    );
}

/// Sphere radius (m), viscosity (Pa s) and force per sphere (N) of the requests mode:
/// `u0 = F / (6 pi eta a)`, the engine's time unit `a / u0`.
const RADIUS: f64 = 1e-6;
const VISCOSITY: f64 = 1e-3;
const FORCE: f64 = 1e-12;

/// The cell of `n` spheres as an Advance request of one RK4 step of [`DT`] (SI units).
fn advance_request(n: usize) -> (RequestHeader, Vec<WireEntry>) {
    let (scene, sd) = scene(n, Model::SdFt, DEFAULT_EWALD_TOLERANCE);
    let Boundary::Periodic { cell, .. } = sd.boundary else {
        unreachable!("the benchmark is periodic")
    };
    let time_unit = RADIUS / (FORCE / (6.0 * std::f64::consts::PI * VISCOSITY * RADIUS));
    let mut header = RequestHeader::new(RequestKind::Advance, RADIUS, VISCOSITY);
    header.model = ModelCode::SdFt as u32;
    header.boundary = 1;
    header.box_length = cell.sides()[0] * RADIUS;
    header.dt = DT * time_unit;
    header.duration = header.dt;
    let mut spheres = Vec::new();
    let mut bodies = Vec::new();
    for body in &scene.bodies {
        let id = body.label as u64;
        for (offset, &sphere) in body.offsets.iter().zip(&body.sphere_ids) {
            let x = body.centre + body.orientation * offset;
            spheres.push(WireEntry {
                kind: EntryKind::Sphere as u32,
                id: sphere as u64,
                body: id,
                position: (x * RADIUS).into(),
                force: [0.0, -FORCE, 0.0],
                ..WireEntry::default()
            });
        }
        let q = body.orientation;
        bodies.push(WireEntry {
            kind: EntryKind::Body as u32,
            id,
            position: (body.centre * RADIUS).into(),
            orientation: [q.w, q.i, q.j, q.k],
            ..WireEntry::default()
        });
    }
    spheres.extend(bodies);
    (header, spheres)
}

/// `requests` Advance requests of one step each, every one from the state the last
/// answer gave (its forces set again: answers carry none), on one engine; the wall time
/// (s) and the GMRES iterations (the reply's message) of each.
fn host_loop(n: usize, requests: usize, carry: bool) -> Vec<(f64, usize)> {
    let (header, mut entries) = advance_request(n);
    let mut engine = Engine::new();
    engine.set_carry_solves(carry);
    let mut out = Vec::new();
    (0..requests)
        .map(|_| {
            let start = Instant::now();
            let reply = engine.handle(&header, &entries, &mut out);
            let seconds = start.elapsed().as_secs_f64();
            assert_eq!(
                reply.header.status,
                Status::Ok as u32,
                "{}",
                reply.header.message_text()
            );
            entries.clone_from(&out);
            for e in entries
                .iter_mut()
                .filter(|e| e.kind == EntryKind::Sphere as u32)
            {
                e.force = [0.0, -FORCE, 0.0];
            }
            let message = reply.header.message_text();
            let iterations = message
                .split("matrix-free periodic solves: ")
                .nth(1)
                .and_then(|rest| rest.split(' ').next()?.parse().ok())
                .expect("the reply names its GMRES iterations");
            (seconds, iterations)
        })
        .collect()
}

/// Entry tolerance of the reference velocities of the accuracy mode.
const REFERENCE_TOLERANCE: f64 = 1e-10;

/// The accuracy mode for one `n`: the body velocities at each Ewald tolerance against
/// those at [`REFERENCE_TOLERANCE`] (largest difference over the bodies relative to the
/// largest speed, translation and rotation apart), and one RK4 step at that tolerance
/// (wall time and GMRES iterations). Returns `(tolerance, velocity error, angular error,
/// step seconds, iterations)` per tolerance.
fn accuracy(n: usize, model: Model, tolerances: &[f64]) -> Vec<[f64; 5]> {
    let velocities = |tolerance: f64| {
        let (mut scene, sd) = scene(n, model, tolerance);
        easd::dynamics::body_velocities(&mut scene, &sd, BodyCoupling::Dense).expect("velocities")
    };
    let reference = velocities(REFERENCE_TOLERANCE);
    let largest = |part: fn(&Twist) -> Vector3<f64>| {
        reference.iter().map(|t| part(t).norm()).fold(0.0, f64::max)
    };
    let error = |twists: &[Twist], part: fn(&Twist) -> Vector3<f64>| {
        let difference = twists
            .iter()
            .zip(&reference)
            .map(|(a, b)| (part(a) - part(b)).norm())
            .fold(0.0, f64::max);
        difference / largest(part)
    };
    tolerances
        .iter()
        .map(|&tolerance| {
            let twists = velocities(tolerance);
            let (_, _, times, report) = run(n, model, tolerance, 1);
            let step_seconds = times[0];
            [
                tolerance,
                error(&twists, |t| t.v),
                error(&twists, |t| t.w),
                step_seconds,
                report.linear_iterations as f64,
            ]
        })
        .collect()
}

/// Prints the accuracy table of every `n` and, with `dir`, writes
/// `periodic_tolerance.csv` and `periodic_tolerance.png` there.
fn accuracy_study(ns: &[usize], model: Model, tolerances: &[f64], dir: Option<&String>) {
    println!("| spheres | Ewald tolerance | body velocity error | angular velocity error | one RK4 step (s) | GMRES iterations |");
    println!("|---|---|---|---|---|---|");
    let mut csv = String::from(
        "n,model,ewald_tolerance,velocity_error,angular_error,step_seconds,gmres_iterations\n",
    );
    let mut chart = Chart::new(
        &format!(
            "One RK4 step against the error of the body velocities, Ewald tolerance {:.0e} ... {:.0e}, {}",
            tolerances[0],
            tolerances[tolerances.len() - 1],
            model.name()
        ),
        Axis::log("wall time of one RK4 step (s)"),
        Axis::log(&format!(
            "largest body velocity error / largest speed (against Ewald {REFERENCE_TOLERANCE:.0e})"
        )),
    )
    .size(860, 560)
    .legend(Corner::UpperRight);
    for (k, &n) in ns.iter().enumerate() {
        let rows = accuracy(n, model, tolerances);
        for [tolerance, v, w, seconds, iterations] in &rows {
            println!("| {n} | {tolerance:.0e} | {v:.1e} | {w:.1e} | {seconds:.2} | {iterations} |");
            csv += &format!(
                "{n},{},{tolerance:e},{v:e},{w:e},{seconds:.4},{iterations}\n",
                model.name()
            );
        }
        let points = rows.iter().map(|r| (r[3], r[1])).collect();
        chart = chart.series(
            Series::new(&format!("{n} spheres"), points, Mark::LinePoints)
                .colour(PALETTE[k % PALETTE.len()]),
        );
    }
    println!("\n{csv}");
    if let Some(dir) = dir {
        let dir = std::path::Path::new(dir);
        std::fs::write(dir.join("periodic_tolerance.csv"), csv).expect("csv written");
        chart
            .save(&dir.join("periodic_tolerance.png"))
            .expect("chart written");
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--accuracy") {
        let ns = sizes(args.get(1), "1000,2000,5000");
        let tolerances: Vec<f64> = args
            .get(2)
            .map_or("1e-4,1e-5,1e-6,1e-7,1e-8", String::as_str)
            .split(',')
            .map(|t| t.parse().expect("tolerance"))
            .collect();
        return accuracy_study(&ns, Model::SdFt, &tolerances, args.get(3));
    }
    if args.first().map(String::as_str) == Some("--requests") {
        let n = args.get(1).map_or(10_000, |n| n.parse().expect("n"));
        let requests = args.get(2).map_or(3, |r| r.parse().expect("requests"));
        for carry in [true, false, true, false] {
            let shown: Vec<String> = host_loop(n, requests, carry)
                .iter()
                .map(|(seconds, iterations)| format!("{seconds:.2} s ({iterations})"))
                .collect();
            println!(
                "{n} spheres, one Advance per step, solutions carried: {carry}; per request (GMRES iterations): {}",
                shown.join(", ")
            );
        }
        return;
    }
    if args.first().map(String::as_str) == Some("--child") {
        let n = args[1].parse().expect("n");
        let model = args[2].parse().expect("model");
        let tolerance = args[3].parse().expect("tolerance");
        return child(n, model, tolerance);
    }
    let ns = sizes(args.first(), "1000,2000,5000,10000");
    let model: Model = args
        .get(1)
        .map_or(Ok(Model::SdFt), |m| m.parse())
        .expect("model");
    let tolerance: f64 = args
        .get(2)
        .map_or(DEFAULT_EWALD_TOLERANCE, |t| t.parse().expect("tolerance"));
    println!("| spheres | bodies | box (a) | first RK4 step (s) | a later step (s) | evaluations ({STEPS} steps) | GMRES iterations ({STEPS} steps) | peak memory (MiB) |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut rows = Vec::new();
    for n in ns {
        match child_numbers(&[&n.to_string(), model.name(), &tolerance.to_string()], 7) {
            Ok(v) => {
                println!(
                    "| {n} | {} | {:.1} | {:.2} | {:.2} | {} | {} | {:.0} |",
                    v[0], v[1], v[2], v[6], v[3], v[5], v[4]
                );
                rows.push((n, v));
            }
            Err(e) => println!("| {n} | failed: {e} | | | | | | |"),
        }
    }
    let mut csv = String::from(
        "n,model,bodies,box,seconds,evaluations,peak_mib,gmres_iterations,later_step_seconds\n",
    );
    for (n, v) in &rows {
        csv += &format!(
            "{n},{},{},{:.3},{:.4},{},{:.0},{},{:.4}\n",
            model.name(),
            v[0],
            v[1],
            v[2],
            v[3],
            v[4],
            v[5],
            v[6]
        );
    }
    println!("\n{csv}");
    let series =
        |k: usize| -> Vec<(f64, f64)> { rows.iter().map(|(n, v)| (*n as f64, v[k])).collect() };
    let (time, later, memory) = (series(2), series(6), series(4));
    let (time_exponent, later_exponent, memory_exponent) = (
        scaling_exponent(&time),
        scaling_exponent(&later),
        scaling_exponent(&memory),
    );
    println!("first step ~ N^{time_exponent:.2}, a later step ~ N^{later_exponent:.2}, peak memory ~ N^{memory_exponent:.2}");
    if let Some(dir) = args.get(3) {
        let dir = std::path::Path::new(dir);
        std::fs::write(dir.join("periodic_steps.csv"), csv).expect("csv written");
        let chart = Chart::new(
            &format!("One RK4 step of DLCA aggregates ({SIZE} spheres) in a periodic cell, phi = {PHI}, {}", model.name()),
            Axis::log("number of spheres N"),
            Axis::log("wall time of one step (s) / peak memory (MiB)"),
        )
        .size(860, 560)
        .legend(Corner::UpperLeft)
        .series(
            Series::new(&format!("first RK4 step, s: N^{time_exponent:.2}"), time, Mark::LinePoints)
                .colour(PALETTE[0]),
        )
        .series(
            Series::new(&format!("a later step of the run, s: N^{later_exponent:.2}"), later, Mark::LinePoints)
                .colour(PALETTE[2]),
        )
        .series(
            Series::new(&format!("peak memory, MiB: N^{memory_exponent:.2}"), memory, Mark::LinePoints)
                .colour(PALETTE[1]),
        );
        chart
            .save(&dir.join("periodic_steps.png"))
            .expect("chart written");
    }
}
