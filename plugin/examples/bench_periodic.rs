//! Benchmark (not a test): the periodic F/T mobility of a random suspension at volume
//! fraction 0.1, matrix-free (cell-list real space + spectral-Ewald PME) against the dense
//! Ewald matrix, measured in the same run: build time, time of one product `M f`, a
//! conjugate-gradient solve `M f = u` to 1e-6, and peak memory. Times are the best of
//! REPEATS runs in a warm process; each case runs in a child process so that its peak
//! resident memory (VmHWM) is its own.
//!
//! Also prints the product rows as CSV (`n,method,seconds,iterations,peak_mib`, the
//! format of `docs/figures/periodic_scaling.csv`).
//!
//! `cargo run --release -p easd --example bench_periodic [-- N1,N2,... [REPEATS [DENSE_MAX [CG_MAX]]]]`
//! (defaults `1000,10000 3 2000 20000`: dense only up to DENSE_MAX spheres, the CG solve
//! only up to CG_MAX). Prints a Markdown table and the fitted exponent of the
//! PME product time in `N`.

mod common;

use common::{best_of, peak_memory_mib};

use easd::periodic::{
    choose_parameters, conjugate_gradients, random_suspension, EwaldSum, PeriodicCell,
    PeriodicOperator, PmeOptions,
};
use easd::random::Rng;

const PHI: f64 = 0.1;
const TOLERANCE: f64 = 1e-6;

fn scene(n: usize) -> (PeriodicCell, Vec<nalgebra::Vector3<f64>>, Vec<f64>) {
    let side = (n as f64 * 4.0 * std::f64::consts::PI / 3.0 / PHI).cbrt();
    let cell = PeriodicCell::cubic(side).expect("cell");
    let x = random_suspension(n, &cell, 0.0, 2012 + n as u64).expect("suspension");
    let mut rng = Rng::new(7);
    let f = (0..6 * n).map(|_| 2.0 * rng.uniform() - 1.0).collect();
    (cell, x, f)
}

/// Child: one case; prints `build apply solve iterations grid peak_mib`.
fn child(case: &str, n: usize, repeats: usize, solve_too: bool) {
    let (cell, x, f) = scene(n);
    let mut y = vec![0.0; f.len()];
    match case {
        "pme" => {
            let options = PmeOptions {
                tolerance: TOLERANCE,
                ..PmeOptions::default()
            };
            let build = best_of(repeats, || {
                PeriodicOperator::new(cell, &x, &options).is_ok()
            });
            let op = PeriodicOperator::new(cell, &x, &options).expect("operator");
            let apply = best_of(repeats, || op.apply(&f, &mut y));
            let mut iterations = 0;
            let solve = if !solve_too {
                f64::NAN
            } else {
                best_of(repeats, || {
                    let mut sol = vec![0.0; f.len()];
                    iterations = conjugate_gradients(&op, &f, &mut sol, 1e-6, 500)
                        .expect("converges")
                        .iterations;
                })
            };
            let grid = op.info().grid.grid[0];
            println!(
                "{build} {apply} {solve} {iterations} {grid} {}",
                peak_memory_mib()
            );
        }
        _ => {
            let sum = EwaldSum::new(
                cell,
                choose_parameters(&cell, TOLERANCE, None).expect("Ewald"),
            );
            let build = best_of(1, || sum.dense_ft(&x));
            let m = sum.dense_ft(&x);
            let apply = best_of(repeats, || {
                faer::linalg::matmul::matmul(
                    faer::MatMut::from_column_major_slice_mut(&mut y, f.len(), 1),
                    faer::Accum::Replace,
                    m.as_ref(),
                    faer::MatRef::from_column_major_slice(&f, f.len(), 1),
                    1.0,
                    faer::get_global_parallelism(),
                )
            });
            println!("{build} {apply} nan 0 0 {}", peak_memory_mib());
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() > 1 && args[1] == "--child" {
        child(
            &args[2],
            args[3].parse().unwrap(),
            args[4].parse().unwrap(),
            args[5] == "solve",
        );
        return;
    }
    let sizes = common::sizes(args.get(1), "1000,10000");
    let repeats: usize = args.get(2).map_or(3, |s| s.parse().expect("REPEATS"));
    let dense_max: usize = args.get(3).map_or(2000, |s| s.parse().expect("DENSE_MAX"));
    let cg_max: usize = args.get(4).map_or(20000, |s| s.parse().expect("CG_MAX"));
    println!("phi = {PHI}, tolerance {TOLERANCE:e}, best of {repeats}\n");
    println!("| N | method | build (s) | M f (s) | CG solve (s) | CG iterations | grid | peak memory (MiB) |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut fit = Vec::new();
    let mut csv = Vec::new();
    for &n in &sizes {
        for case in ["pme", "dense"] {
            if case == "dense" && n > dense_max {
                continue;
            }
            let solve = if n <= cg_max { "solve" } else { "no-solve" };
            let child = [case, &n.to_string(), &repeats.to_string(), solve];
            let v = match common::child_numbers(&child, 6) {
                Ok(v) => v,
                Err(stderr) => {
                    println!("| {n} | {case} | failed: {stderr} |");
                    continue;
                }
            };
            if case == "pme" {
                fit.push((n as f64, v[1]));
            }
            let method = if case == "pme" {
                "pme-product"
            } else {
                "dense-ewald-product"
            };
            csv.push(format!("{n},{method},{},1,{:.0}", v[1], v[5]));
            println!(
                "| {n} | {case} | {:.3} | {:.4} | {} | {} | {} | {:.0} |",
                v[0],
                v[1],
                if v[2].is_nan() {
                    "-".into()
                } else {
                    format!("{:.3}", v[2])
                },
                if v[3] == 0.0 {
                    "-".into()
                } else {
                    format!("{}", v[3])
                },
                if v[4] == 0.0 {
                    "-".into()
                } else {
                    format!("{}^3", v[4])
                },
                v[5]
            );
        }
    }
    println!("\nn,method,seconds,iterations,peak_mib");
    for row in &csv {
        println!("{row}");
    }
    if fit.len() >= 2 {
        println!(
            "\nPME product time ~ N^{:.2} (least squares over the PME rows)",
            common::scaling_exponent(&fit)
        );
    }
}
