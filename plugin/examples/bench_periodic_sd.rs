//! Benchmark (not a test): the periodic SD mobility solve (sd-ft, or rpy-ft) of a settling random
//! suspension, every sphere its own body and the same force `(0, 0, -1)` on each, at
//! volume fraction 0.1: the matrix-free iterative solve ([`easd::stokesian::IterativeSd`],
//! PME far field, GMRES to relative residual 1e-3) against the dense engine
//! ([`easd::stokesian::StokesianSystem`], dense Ewald matrix and Cholesky) where it fits.
//! Both far fields use the Ewald entry tolerance 1e-4. Times are wall times of build +
//! solve (one run each); each case runs in a child process so that its peak resident
//! memory (VmHWM) is its own. The dense child also runs the iterative solve and prints the
//! largest velocity difference between the two, relative to the largest velocity.
//!
//! `cargo run --release -p easd --example bench_periodic_sd [-- N1,N2,... [CUTOFF [DENSE_MAX [MODEL]]]]`
//! (defaults `1000,10000`, the engine's lubrication cut-off (12 a for F/T), dense only up to
//! DENSE_MAX = 2000 spheres, MODEL `sd-ft`; `rpy-ft` is the far-field-only problem). Prints a Markdown table, the same rows as CSV
//! (`n,method,seconds,iterations,peak_mib`) and the fitted exponent of the iterative time.

mod common;

use common::peak_memory_mib;

use easd::geometry::Configuration;
use easd::periodic::{random_suspension, GmresOptions, PeriodicCell};
use easd::stokesian::{
    Boundary, IterativeSd, IterativeSdOptions, Model, NearFieldOptions, Preconditioner, SdOptions,
    StokesianSystem,
};
use std::time::Instant;

const PHI: f64 = 0.1;
const EWALD_TOLERANCE: f64 = 1e-4;
const SOLVER_TOLERANCE: f64 = 1e-3;
/// Smallest surface gap of the random sequential addition (units of `a`).
const MIN_GAP: f64 = 0.01;

fn scene(n: usize) -> (Configuration, PeriodicCell) {
    let side = (n as f64 * 4.0 * std::f64::consts::PI / 3.0 / PHI).cbrt();
    let cell = PeriodicCell::cubic(side).expect("cell");
    let x = random_suspension(n, &cell, MIN_GAP, 2012 + n as u64).expect("suspension");
    let labels: Vec<i64> = (0..n as i64).collect();
    (Configuration::new(x, &labels).expect("configuration"), cell)
}

fn settling_force(n: usize) -> Vec<f64> {
    (0..n)
        .flat_map(|_| [0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
        .collect()
}

fn near_field(cutoff: Option<f64>) -> NearFieldOptions {
    NearFieldOptions {
        cutoff,
        ..NearFieldOptions::default()
    }
}

/// The iterative solve: `(velocities, seconds, iterations, lubricated pairs)`.
fn iterative(model: Model, n: usize, cutoff: Option<f64>) -> (Vec<f64>, f64, usize, usize) {
    let (config, cell) = scene(n);
    let options = IterativeSdOptions {
        model,
        near_field: near_field(cutoff),
        ewald_tolerance: EWALD_TOLERANCE,
        solver: GmresOptions {
            tolerance: SOLVER_TOLERANCE,
            restart: 30,
            max_iterations: 300,
        },
        preconditioner: Preconditioner::BlockTriangular,
    };
    let start = Instant::now();
    let sd = IterativeSd::new(&config, cell, &options).expect("iterative SD");
    let (xi, info) = sd.body_velocities(&settling_force(n)).expect("converges");
    (
        xi,
        start.elapsed().as_secs_f64(),
        info.iterations,
        sd.lubricated_pairs(),
    )
}

/// Child: one case; prints `seconds iterations pairs peak_mib error`.
fn child(model: Model, case: &str, n: usize, cutoff: Option<f64>) {
    match case {
        "iterative" => {
            let (_, seconds, iterations, pairs) = iterative(model, n, cutoff);
            println!("{seconds} {iterations} {pairs} {} nan", peak_memory_mib());
        }
        _ => {
            let (config, cell) = scene(n);
            let options = SdOptions {
                model,
                near_field: near_field(cutoff),
                boundary: Boundary::Periodic {
                    cell,
                    tolerance: EWALD_TOLERANCE,
                },
            };
            let start = Instant::now();
            let system = StokesianSystem::new(&config, &options).expect("dense SD");
            let dense = system
                .body_velocities(&settling_force(n))
                .expect("dense solve");
            let seconds = start.elapsed().as_secs_f64();
            let peak = peak_memory_mib();
            let (xi, ..) = iterative(model, n, cutoff);
            let scale = dense.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let error = xi
                .iter()
                .zip(&dense)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                / scale;
            println!("{seconds} 0 {} {peak} {error}", system.lubricated_pairs());
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() > 1 && args[1] == "--child" {
        let cutoff = args[4].parse().ok();
        let model = args[5].parse().expect("MODEL");
        child(model, &args[2], args[3].parse().expect("N"), cutoff);
        return;
    }
    let sizes = common::sizes(args.get(1), "1000,10000");
    let cutoff: Option<f64> = args
        .get(2)
        .and_then(|s| (s != "default").then(|| s.parse().expect("CUTOFF")));
    let dense_max: usize = args.get(3).map_or(2000, |s| s.parse().expect("DENSE_MAX"));
    let cutoff_name = cutoff.map_or("default".to_string(), |c| c.to_string());
    let model: Model = args
        .get(4)
        .map_or("sd-ft", |s| s.as_str())
        .parse()
        .expect("MODEL");
    let model_name = model.to_string();
    println!(
        "{model}, phi = {PHI}, min gap {MIN_GAP}, Ewald tolerance {EWALD_TOLERANCE:e}, GMRES tolerance {SOLVER_TOLERANCE:e}, lubrication cut-off {cutoff_name}\n"
    );
    println!("| N | method | build + solve (s) | GMRES iterations | lubricated pairs | peak memory (MiB) | difference to dense |");
    println!("|---|---|---|---|---|---|---|");
    let mut fit = Vec::new();
    let mut csv = Vec::new();
    for &n in &sizes {
        for case in ["iterative", "dense"] {
            if case == "dense" && n > dense_max {
                continue;
            }
            let v = match common::child_numbers(
                &[case, &n.to_string(), &cutoff_name, &model_name],
                5,
            ) {
                Ok(v) => v,
                Err(stderr) => {
                    println!("| {n} | {case} | failed: {stderr} |");
                    continue;
                }
            };
            if case == "iterative" {
                fit.push((n as f64, v[0]));
            }
            println!(
                "| {n} | {case} | {:.3} | {} | {} | {:.0} | {} |",
                v[0],
                if case == "iterative" {
                    format!("{}", v[1])
                } else {
                    "-".into()
                },
                v[2],
                v[3],
                if v[4].is_nan() {
                    "-".into()
                } else {
                    format!("{:.1e}", v[4])
                }
            );
            csv.push(format!(
                "{n},{case}-{model}-rc{cutoff_name},{:.4},{},{:.0}",
                v[0], v[1], v[3]
            ));
        }
    }
    println!("\nn,method,seconds,iterations,peak_mib");
    for row in &csv {
        println!("{row}");
    }
    if fit.len() >= 2 {
        println!(
            "\niterative build + solve time ~ N^{:.2} (least squares over the iterative rows)",
            common::scaling_exponent(&fit)
        );
    }
}
