//! Benchmark (not a test): the periodic SD mobility solve (sd-ft, or rpy-ft) of a settling random
//! suspension, every sphere its own body and the same force `(0, 0, -1)` on each, at
//! volume fraction PHI (default 0.1): the matrix-free iterative solve
//! ([`easd::stokesian::IterativeSd`], PME far field, GMRES to relative residual 1e-3 by default), once
//! with the block-triangular and once with the two-level preconditioner, against the dense engine
//! ([`easd::stokesian::StokesianSystem`], dense Ewald matrix and Cholesky) where it fits.
//! Both far fields use the same Ewald entry tolerance (default 1e-4). Times are wall times of build +
//! solve (one run each); each case runs in a child process so that its peak resident
//! memory (VmHWM) is its own. The dense child also runs the iterative solve (two-level) and prints the
//! largest velocity difference between the two, relative to the largest velocity.
//!
//! `cargo run --release -p easd --example bench_periodic_sd [-- N1,N2,... [CUTOFF [DENSE_MAX [MODEL [PHI [EWALD,GMRES]]]]]]`
//! (defaults `1000,10000`, the engine's lubrication cut-off (12 a for F/T), dense only up to
//! DENSE_MAX = 2000 spheres, MODEL `sd-ft`; `rpy-ft` is the far-field-only problem; PHI 0.1;
//! Ewald entry tolerance 1e-4 and GMRES relative residual 1e-3). Prints a Markdown table, the same rows as CSV
//! (`n,method,seconds,iterations,peak_mib`) and the fitted exponent of each preconditioner's time.

mod common;

use common::peak_memory_mib;

use easd::geometry::Configuration;
use easd::periodic::{random_suspension, GmresOptions, PeriodicCell};
use easd::stokesian::{
    Boundary, IterativeSd, IterativeSdOptions, Model, NearFieldOptions, Preconditioner, SdOptions,
    StokesianSystem,
};
use std::time::Instant;

const DEFAULT_PHI: f64 = 0.1;
const DEFAULT_EWALD_TOLERANCE: f64 = 1e-4;
const DEFAULT_SOLVER_TOLERANCE: f64 = 1e-3;
/// Smallest surface gap of the random sequential addition (units of `a`).
const MIN_GAP: f64 = 0.01;

fn scene(n: usize, phi: f64) -> (Configuration, PeriodicCell) {
    let side = (n as f64 * 4.0 * std::f64::consts::PI / 3.0 / phi).cbrt();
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

/// One benchmark case: the model, the size, the lubrication cut-off and the volume fraction.
#[derive(Clone, Copy)]
struct Case {
    model: Model,
    n: usize,
    cutoff: Option<f64>,
    phi: f64,
    /// Ewald entry tolerance of both far fields.
    ewald: f64,
    /// GMRES relative residual.
    solver: f64,
}

/// The iterative solve: `(velocities, seconds, iterations, lubricated pairs)`.
fn iterative(case: Case, preconditioner: Preconditioner) -> (Vec<f64>, f64, usize, usize) {
    let (config, cell) = scene(case.n, case.phi);
    let options = IterativeSdOptions {
        model: case.model,
        near_field: near_field(case.cutoff),
        ewald_tolerance: case.ewald,
        solver: GmresOptions {
            tolerance: case.solver,
            restart: 30,
            max_iterations: 300,
        },
        preconditioner,
    };
    let start = Instant::now();
    let sd = IterativeSd::new(&config, cell, &options).expect("iterative SD");
    let (xi, info) = sd
        .body_velocities(&settling_force(case.n))
        .expect("converges");
    (
        xi,
        start.elapsed().as_secs_f64(),
        info.iterations,
        sd.lubricated_pairs(),
    )
}

/// The dense solve with the iterative one (two-level) beside it: prints
/// `seconds 0 pairs peak_mib difference`.
fn dense_child(case: Case) {
    let (config, cell) = scene(case.n, case.phi);
    let options = SdOptions {
        model: case.model,
        near_field: near_field(case.cutoff),
        boundary: Boundary::Periodic {
            cell,
            tolerance: case.ewald,
        },
    };
    let start = Instant::now();
    let system = StokesianSystem::new(&config, &options).expect("dense SD");
    let dense = system
        .body_velocities(&settling_force(case.n))
        .expect("dense solve");
    let seconds = start.elapsed().as_secs_f64();
    let peak = peak_memory_mib();
    let (xi, ..) = iterative(case, Preconditioner::TwoLevel);
    let scale = dense.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let error = xi
        .iter()
        .zip(&dense)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / scale;
    println!("{seconds} 0 {} {peak} {error}", system.lubricated_pairs());
}

/// Child: one method (`block-triangular`, `two-level` or `dense`); prints
/// `seconds iterations pairs peak_mib error`.
fn child(method: &str, case: Case) {
    let preconditioner = match method {
        "block-triangular" => Preconditioner::BlockTriangular,
        "two-level" => Preconditioner::TwoLevel,
        _ => return dense_child(case),
    };
    let (_, seconds, iterations, pairs) = iterative(case, preconditioner);
    println!("{seconds} {iterations} {pairs} {} nan", peak_memory_mib());
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() > 1 && args[1] == "--child" {
        let case = Case {
            n: args[3].parse().expect("N"),
            cutoff: args[4].parse().ok(),
            model: args[5].parse().expect("MODEL"),
            phi: args[6].parse().expect("PHI"),
            ewald: args[7].parse().expect("EWALD"),
            solver: args[8].parse().expect("GMRES"),
        };
        child(&args[2], case);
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
    let phi: f64 = args.get(5).map_or(DEFAULT_PHI, |s| s.parse().expect("PHI"));
    let (ewald, solver) =
        args.get(6)
            .map_or((DEFAULT_EWALD_TOLERANCE, DEFAULT_SOLVER_TOLERANCE), |s| {
                let (e, g) = s.split_once(',').expect("EWALD,GMRES");
                (e.parse().expect("EWALD"), g.parse().expect("GMRES"))
            });
    let model_name = model.to_string();
    println!(
        "{model}, phi = {phi}, min gap {MIN_GAP}, Ewald tolerance {ewald:e}, GMRES tolerance {solver:e}, lubrication cut-off {cutoff_name}\n"
    );
    println!("| N | method | build + solve (s) | GMRES iterations | lubricated pairs | peak memory (MiB) | difference to dense |");
    println!("|---|---|---|---|---|---|---|");
    let mut fits: [Vec<(f64, f64)>; 2] = [Vec::new(), Vec::new()];
    let mut csv = Vec::new();
    let methods = ["block-triangular", "two-level", "dense"];
    for &n in &sizes {
        for (m, method) in methods.into_iter().enumerate() {
            if method == "dense" && n > dense_max {
                continue;
            }
            let args = [
                method,
                &n.to_string(),
                &cutoff_name,
                &model_name,
                &phi.to_string(),
                &ewald.to_string(),
                &solver.to_string(),
            ];
            let v = match common::child_numbers(&args, 5) {
                Ok(v) => v,
                Err(stderr) => {
                    println!("| {n} | {method} | failed: {stderr} |");
                    continue;
                }
            };
            if let Some(fit) = fits.get_mut(m) {
                fit.push((n as f64, v[0]));
            }
            let iterations = if method == "dense" {
                "-".to_string()
            } else {
                format!("{}", v[1])
            };
            let difference = if v[4].is_nan() {
                "-".to_string()
            } else {
                format!("{:.1e}", v[4])
            };
            println!(
                "| {n} | {method} | {:.3} | {iterations} | {} | {:.0} | {difference} |",
                v[0], v[2], v[3],
            );
            csv.push(format!(
                "{n},{method}-{model}-rc{cutoff_name},{:.4},{},{:.0}",
                v[0], v[1], v[3]
            ));
        }
    }
    println!("\nn,method,seconds,iterations,peak_mib");
    for row in &csv {
        println!("{row}");
    }
    for (fit, method) in fits.iter().zip(methods) {
        if fit.len() >= 2 {
            println!(
                "\n{method}: build + solve time ~ N^{:.2} (least squares over its rows)",
                common::scaling_exponent(fit)
            );
        }
    }
}
