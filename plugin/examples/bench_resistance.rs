//! Benchmark (not a test): wall time and peak memory of the 6x6 rigid-body resistance of
//! random aggregates for each model, and of the far field it rests on (assembly and
//! Cholesky factorisation of the F/T/S grand mobility), faer against nalgebra, measured in
//! the same run. Times are the best of REPEATS runs in a warm process.
//!
//! `cargo run --release -p easd --example bench_resistance [-- N1,N2,... [REPEATS]]`
//!
//! Each (N, model) runs in a child process so that its peak resident memory (VmHWM) is its
//! own. Prints a Markdown table.

mod common;

use common::{best_of, peak_memory_mib};

use easd::geometry::{random_cluster, Configuration};
use easd::mobility::{grand_mobility, Truncation};
use easd::stokesian::{FarField, Model, SdOptions, StokesianSystem};
use std::process::Command;

/// Child: time one case and print `seconds peak_mib`.
fn child(case: &str, n: usize, repeats: usize) {
    let positions = random_cluster(n, 2012 + n as u64, 0.0, 0.0);
    let seconds = if let Some(solver) = case.strip_prefix("far-field-") {
        // Assembly and Cholesky factorisation of the F/T/S grand mobility.
        match solver {
            "faer" => best_of(repeats, || {
                FarField::new(&positions, Truncation::Fts).is_ok()
            }),
            _ => best_of(repeats, || {
                let m = grand_mobility(&positions, Truncation::Fts);
                let dense = nalgebra::DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)]);
                dense.cholesky().is_some()
            }),
        }
    } else {
        let model: Model = case.parse().expect("model name");
        let config = Configuration::single_body(positions).expect("valid aggregate");
        let options = SdOptions {
            model,
            ..SdOptions::default()
        };
        best_of(repeats, || {
            StokesianSystem::new(&config, &options)
                .expect("SD")
                .body_resistance()
        })
    };
    println!("{seconds} {}", peak_memory_mib());
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("--child") {
        child(&args[2], args[3].parse().unwrap(), args[4].parse().unwrap());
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
    cases.push("far-field-faer".into());
    cases.push("far-field-nalgebra".into());
    println!(
        "| case | {} |",
        sizes
            .iter()
            .map(|n| format!("N = {n}"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    println!("|---|{}", "---|".repeat(sizes.len()));
    let exe = std::env::current_exe().expect("own path");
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
            cells.push(format!("{:.4} s, {:.0} MiB", s, mib));
        }
        println!("| {case} | {} |", cells.join(" | "));
    }
}
