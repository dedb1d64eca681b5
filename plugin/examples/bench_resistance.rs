//! Benchmark (not a test): wall time and peak memory of the 6x6 rigid-body resistance of
//! random aggregates for each model, with the baselines measured in the same run:
//! - `sd-fts-direct`: `sd-fts` with every pair correction evaluated directly (series and
//!   22x22 inverse per pair) instead of from the tables;
//! - `sd-fts-mobility`: the mobility problem of the same body under one load (its
//!   velocities; the resistance and a 6x6 solve);
//! - `far-field-faer` / `far-field-nalgebra`: assembly and Cholesky factorisation of the
//!   F/T/S grand mobility alone, faer against nalgebra;
//! - `friction-factored` / `friction-refined` / `friction-iterative`: the far field's body
//!   friction `Sigma^T M^-1 Sigma` (assembly included) by the Cholesky factor, by the
//!   single-precision factor with refinement and by conjugate gradients, whatever the
//!   size: the routes of `GRAND_REFINED_FROM` and `GRAND_ITERATIVE_FROM`;
//! - `product-double` / `product-single`: one product of that matrix's lower triangle with
//!   six columns (`n = 11 N`), in double precision and rounded to single precision: the
//!   step of the conjugate gradients (the single-precision case is skipped with a message
//!   on a processor without AVX2 and FMA);
//! - `vector-product`: one product of that lower triangle with one vector, the step of the
//!   reused factorisation's GMRES (`dense::symmetric_lower_times`);
//! - `solves-double` / `solves-single`: the preconditioner's two triangular solves of one
//!   vector with that matrix's Cholesky factor in double precision, and with the factor of
//!   the matrix rounded to single precision, computed in single (`dense::RoundedFactor`);
//! - `cholesky-faer`: faer's factorisation alone of that matrix (order `n = 11 N`), with its
//!   rate in GFLOP/s (`n^3 / 3` flops); `cholesky-single` the same of the matrix rounded
//!   to single precision (`dense::RoundedFactor::factor`, the rounding timed too), the
//!   factorisation of the refined route;
//! - `dgemm-faer`: faer's `n x n` matrix product at the same `n` (`2 n^3` flops), this
//!   machine's dense rate: the figure of merit of the factorisation is its share of it.
//!
//! Times are the best of REPEATS runs in a warm process, computed on a pool thread
//! ([`easd::workers`]) as the service and the command line compute.
//!
//! `cargo run --release -p easd --example bench_resistance [-- N1,N2,... [REPEATS]]`
//!
//! Each (N, case) runs in a child process so that its peak resident memory (VmHWM) is its
//! own. Prints a Markdown table.

mod common;

use common::{best_of, peak_memory_mib};

use easd::conjugate_gradients::{SpdRoute, SpdSolver};
use easd::dense::{
    symmetric_lower_times, symmetric_lower_times_columns, DenseCholesky, RoundedFactor,
    RoundedLower,
};
use easd::geometry::{random_cluster, Configuration};
use easd::mobility::{grand_mobility, grand_mobility_lower, Truncation};
use easd::rigid::RigidMap;
use easd::stokesian::{
    CorrectionTable, FarField, Model, NearFieldOptions, PairEvaluation, SdOptions, StokesianSystem,
    GRAND_COARSE_PER_SPHERE,
};
use nalgebra::Vector3;
use std::process::Command;

/// Child: time one case and print `seconds peak_mib [gflops]`.
fn child(case: &str, n: usize, repeats: usize) {
    let positions = random_cluster(n, 2012 + n as u64, 0.0, 0.0);
    let order = 11 * n;
    let cube = (order as f64).powi(3);
    match case {
        "cholesky-faer" | "cholesky-single" => {
            let seconds = cholesky_seconds(case == "cholesky-single", &positions, repeats);
            println!(
                "{seconds} {} {}",
                peak_memory_mib(),
                cube / 3.0 / seconds / 1e9
            );
        }
        "correction-table" => {
            let seconds = best_of(repeats, CorrectionTable::build);
            println!("{seconds} {}", peak_memory_mib());
        }
        "dgemm-faer" => {
            let seconds = dgemm_seconds(order, repeats);
            println!(
                "{seconds} {} {}",
                peak_memory_mib(),
                2.0 * cube / seconds / 1e9
            );
        }
        _ => {
            let seconds = if let Some(solver) = case.strip_prefix("far-field-") {
                far_field_seconds(solver, &positions, repeats)
            } else if let Some(precision) = case.strip_prefix("product-") {
                product_seconds(precision == "single", &positions, repeats)
            } else if case == "vector-product" {
                vector_product_seconds(&positions, repeats)
            } else if let Some(precision) = case.strip_prefix("solves-") {
                solves_seconds(precision == "single", &positions, repeats)
            } else if let Some(route) = case.strip_prefix("friction-") {
                friction_seconds(route, &positions, repeats)
            } else if let Some(model) = case.strip_suffix("-mobility") {
                mobility_seconds(model, positions, repeats)
            } else {
                resistance_seconds(case, positions, repeats)
            };
            println!("{seconds} {}", peak_memory_mib());
        }
    }
}

/// faer's Cholesky factorisation of the F/T/S grand mobility of `positions` (its lower
/// triangle), in double precision or with `single` of its rounding to single precision,
/// best of `repeats`.
fn cholesky_seconds(single: bool, positions: &[Vector3<f64>], repeats: usize) -> f64 {
    let lower = grand_mobility_lower(positions, Truncation::Fts);
    match single {
        true => best_of(repeats, || RoundedFactor::factor(&lower).is_some()),
        // The copy of the matrix is timed too: 8 n^2 bytes, under 2 % of the flops' time.
        false => best_of(repeats, || DenseCholesky::factor(lower.clone()).is_ok()),
    }
}

/// faer's product of two `order x order` matrices, best of `repeats`.
fn dgemm_seconds(order: usize, repeats: usize) -> f64 {
    let a = faer::Mat::<f64>::from_fn(order, order, |i, j| ((i * 7 + j * 3) % 11) as f64);
    let mut c = faer::Mat::<f64>::zeros(order, order);
    best_of(repeats, || {
        faer::linalg::matmul::matmul(
            c.as_mut(),
            faer::Accum::Replace,
            a.as_ref(),
            a.as_ref(),
            1.0,
            faer::get_global_parallelism(),
        )
    })
}

/// Assembly and Cholesky factorisation of the F/T/S grand mobility with `solver` (`faer`,
/// or nalgebra otherwise), best of `repeats`.
fn far_field_seconds(solver: &str, positions: &[Vector3<f64>], repeats: usize) -> f64 {
    match solver {
        "faer" => best_of(repeats, || {
            FarField::new(positions, Truncation::Fts).is_ok()
        }),
        _ => best_of(repeats, || {
            let m = grand_mobility(positions, Truncation::Fts);
            let dense = nalgebra::DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)]);
            dense.cholesky().is_some()
        }),
    }
}

/// One product of the F/T/S grand mobility's lower triangle with six columns, from the
/// triangle rounded to single precision with `single`, best of `repeats` (the rounding not
/// timed).
fn product_seconds(single: bool, positions: &[Vector3<f64>], repeats: usize) -> f64 {
    let lower = grand_mobility_lower(positions, Truncation::Fts);
    let n = lower.nrows();
    let x = faer::Mat::<f64>::from_fn(n, 6, |i, c| ((i * 7 + c * 3) % 11) as f64 - 5.0);
    let mut y = faer::Mat::<f64>::zeros(n, 6);
    if !single {
        return best_of(repeats, || {
            symmetric_lower_times_columns(&lower, x.as_ref(), y.as_mut())
        });
    }
    let Some(rounded) = RoundedLower::new(&lower) else {
        eprintln!("product-single: no AVX2 and FMA on this processor, skipped");
        return f64::NAN;
    };
    best_of(repeats, || rounded.times_columns(x.as_ref(), y.as_mut()))
}

/// One product of the F/T/S grand mobility's lower triangle with one vector, best of
/// `repeats`.
fn vector_product_seconds(positions: &[Vector3<f64>], repeats: usize) -> f64 {
    let lower = grand_mobility_lower(positions, Truncation::Fts);
    let n = lower.nrows();
    let x: Vec<f64> = (0..n).map(|i| ((i * 7) % 11) as f64 - 5.0).collect();
    let mut y = vec![0.0; n];
    best_of(repeats, || symmetric_lower_times(&lower, &x, &mut y))
}

/// `L^-T L^-1 v` for one vector with the Cholesky factor of the F/T/S grand mobility, with
/// with `single` the factor of the matrix rounded to single precision, best of `repeats`
/// (factorisation not timed).
fn solves_seconds(single: bool, positions: &[Vector3<f64>], repeats: usize) -> f64 {
    let lower = grand_mobility_lower(positions, Truncation::Fts);
    let n = lower.nrows();
    let v: Vec<f64> = (0..n).map(|i| ((i * 7) % 11) as f64 - 5.0).collect();
    if single {
        let rounded = RoundedFactor::factor(&lower).expect("positive definite");
        return best_of(repeats, || {
            let mut z = v.clone();
            rounded.solve_lower_in_place(&mut z);
            rounded.solve_lower_transpose_in_place(&mut z);
        });
    }
    let cholesky = DenseCholesky::factor(lower).expect("positive definite");
    best_of(repeats, || {
        let mut z = faer::Mat::<f64>::from_fn(n, 1, |i, _| v[i]);
        cholesky.solve_lower_in_place(z.as_mut());
        cholesky.solve_lower_transpose_in_place(z.as_mut());
    })
}

/// The far-field body friction `Sigma^T M^-1 Sigma` of one body (F/T/S, assembly included)
/// by `route`: `factored`, `refined` or `iterative` ([`SpdRoute`]), best of `repeats`.
fn friction_seconds(route: &str, positions: &[Vector3<f64>], repeats: usize) -> f64 {
    let config = Configuration::single_body(positions.to_vec()).expect("valid aggregate");
    let dof = Truncation::Fts.dof();
    let sigma = RigidMap::new(positions, config.body_of(), &config.body_centres(), dof).dense();
    best_of(repeats, || {
        let lower = grand_mobility_lower(positions, Truncation::Fts);
        let route = match route {
            "factored" => SpdRoute::Factored,
            "refined" => SpdRoute::Refined,
            _ => SpdRoute::Iterative {
                per_sphere: dof,
                coarse_per_sphere: GRAND_COARSE_PER_SPHERE,
            },
        };
        SpdSolver::new(lower, route)
            .expect("positive definite")
            .friction(sigma.as_ref())
            .expect("converges")
    })
}

/// One load on one body under `model`: the body velocities from `R_body xi = F` (the
/// resistance, then a 6x6 Cholesky solve), best of `repeats`.
fn mobility_seconds(model: &str, positions: Vec<Vector3<f64>>, repeats: usize) -> f64 {
    let model: Model = model.parse().expect("model name");
    let config = Configuration::single_body(positions).expect("valid aggregate");
    let options = SdOptions {
        model,
        ..SdOptions::default()
    };
    let load = [0.0, 0.0, -1.0, 0.0, 0.0, 0.0];
    best_of(repeats, || {
        StokesianSystem::new(&config, &options)
            .expect("SD")
            .body_velocities(&load)
    })
}

/// The 6x6 rigid-body resistance under the model `case` (its pair corrections evaluated
/// directly with the suffix `-direct`, from the tables otherwise), best of `repeats`.
fn resistance_seconds(case: &str, positions: Vec<Vector3<f64>>, repeats: usize) -> f64 {
    let (model, evaluation) = match case.strip_suffix("-direct") {
        Some(model) => (model, PairEvaluation::Direct),
        None => (case, PairEvaluation::Tabulated),
    };
    let model: Model = model.parse().expect("model name");
    let config = Configuration::single_body(positions).expect("valid aggregate");
    let options = SdOptions {
        model,
        near_field: NearFieldOptions {
            evaluation,
            ..NearFieldOptions::default()
        },
        ..SdOptions::default()
    };
    best_of(repeats, || {
        StokesianSystem::new(&config, &options)
            .expect("SD")
            .body_resistance()
    })
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("--child") {
        // On a pool thread, as the service and the command line compute (easd::workers).
        let workers = easd::workers::Workers::new("bench").expect("a thread pool");
        workers.run(|| child(&args[2], args[3].parse().unwrap(), args[4].parse().unwrap()));
        return;
    }
    let sizes: Vec<usize> = args
        .get(1)
        .map_or("16,64,128,256,512".into(), String::clone)
        .split(',')
        .map(|s| s.parse().expect("sizes N1,N2,..."))
        .collect();
    let repeats: usize = args.get(2).map_or(3, |r| r.parse().expect("repeats"));
    let mut cases: Vec<String> = Model::ALL.iter().map(|m| m.name().to_string()).collect();
    for baseline in [
        "sd-fts-direct",
        "sd-fts-mobility",
        "far-field-faer",
        "far-field-nalgebra",
        "friction-factored",
        "friction-refined",
        "friction-iterative",
        "product-double",
        "product-single",
        "vector-product",
        "solves-double",
        "solves-single",
        "cholesky-faer",
        "cholesky-single",
        "dgemm-faer",
    ] {
        cases.push(baseline.into());
    }
    let exe = std::env::current_exe().expect("own path");
    let table = Command::new(&exe)
        .args(["--child", "correction-table", "0", &repeats.to_string()])
        .output()
        .expect("child runs");
    let table_seconds: f64 = String::from_utf8_lossy(&table.stdout)
        .split_whitespace()
        .next()
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN);
    println!(
        "Pair-correction tables built once per process in {:.1} ms.\n",
        table_seconds * 1e3
    );
    println!(
        "| case | {} |",
        sizes
            .iter()
            .map(|n| format!("N = {n}"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    println!("|---|{}", "---|".repeat(sizes.len()));
    for case in &cases {
        let mut cells = Vec::new();
        for &n in &sizes {
            // The multipole rung's dense Galerkin matrix (up to 105 unknowns per sphere)
            // is timed to N = 128.
            if case.starts_with("mp-") && n > 128 {
                cells.push("(skipped)".to_string());
                continue;
            }
            if case == "far-field-nalgebra" && n > 256 {
                cells.push("(skipped)".to_string());
                continue;
            }
            let out = Command::new(&exe)
                .args(["--child", case, &n.to_string(), &repeats.to_string()])
                .output()
                .expect("child runs");
            let text = String::from_utf8_lossy(&out.stdout);
            let mut parts = text
                .split_whitespace()
                .map(|v| v.parse::<f64>().unwrap_or(f64::NAN));
            let (s, mib) = (
                parts.next().unwrap_or(f64::NAN),
                parts.next().unwrap_or(f64::NAN),
            );
            cells.push(match parts.next() {
                Some(gflops) => format!("{s:.4} s, {mib:.0} MiB, {gflops:.1} GFLOP/s"),
                None => format!("{s:.4} s, {mib:.0} MiB"),
            });
        }
        println!("| {case} | {} |", cells.join(" | "));
    }
}
