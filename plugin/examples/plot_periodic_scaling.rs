//! Log-log chart of the periodic benchmarks: reads `docs/figures/periodic_scaling.csv`
//! (`n,method,seconds,iterations,peak_mib`, rows from `bench_periodic_sd` and
//! `bench_periodic`, see `docs/performance.md`) and writes `periodic_scaling.svg` (time
//! against `N`, one series per method with its fitted power law over `N >= 1000`) beside it.
//!
//! `cargo run --release -p easd --example plot_periodic_scaling [CSV]`

use easd::characterize::fit_power_law;
use easd::render::{log_log_plot_svg, Series};
use std::collections::BTreeMap;
use std::path::PathBuf;

const COLOURS: [&str; 8] = [
    "steelblue",
    "firebrick",
    "darkgreen",
    "darkorange",
    "purple",
    "grey",
    "black",
    "teal",
];

/// Legend text for a CSV method name: `CASE-MODEL-rcCUTOFF` for the mobility solves
/// (`iterative-sd-ft-rc6`: GMRES with PME and a 6 a lubrication cut-off; `rcdefault` is
/// the model's default, 12 a for sd-ft), `pme-product` and `dense-ewald-product`.
fn describe(method: &str) -> String {
    let Some((case_model, rc)) = method.rsplit_once("-rc") else {
        return match method {
            "pme-product" => "one PME product M f".to_owned(),
            "dense-ewald-product" => "one dense Ewald product M f".to_owned(),
            other => other.to_owned(),
        };
    };
    let (case, model) = case_model.split_once('-').unwrap_or((case_model, ""));
    let solver = if case == "iterative" {
        "GMRES + PME"
    } else {
        "dense Ewald"
    };
    if model == "rpy-ft" {
        return format!("{model} solve, {solver}");
    }
    let cutoff = if rc == "default" { "12" } else { rc };
    format!("{model} solve, {solver}, lubrication {cutoff} a")
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let csv = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "docs/figures/periodic_scaling.csv".into()),
    );
    let text = std::fs::read_to_string(&csv)?;
    let mut by_method: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for (line_no, line) in text.lines().enumerate().skip(1) {
        let fields: Vec<&str> = line.split(',').collect();
        let [n, method, seconds, ..] = fields[..] else {
            return Err(format!("{}:{}: expected 5 fields", csv.display(), line_no + 1).into());
        };
        by_method
            .entry(method.to_owned())
            .or_default()
            .push((n.parse()?, seconds.parse()?));
    }
    let mut series = Vec::new();
    for ((method, mut points), colour) in by_method.into_iter().zip(COLOURS.iter().cycle()) {
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (x, y): (Vec<f64>, Vec<f64>) = points.iter().filter(|p| p.0 >= 1000.0).copied().unzip();
        let fit = (x.len() >= 2)
            .then(|| fit_power_law(&x, &y))
            .flatten()
            .map(|f| (f.prefactor, f.exponent));
        let label = match fit {
            Some((_, exponent)) => format!("{}: N^{exponent:.2}", describe(&method)),
            None => describe(&method),
        };
        println!("{label}");
        series.push(Series {
            label,
            points,
            fit,
            colour: (*colour).to_owned(),
        });
    }
    let svg = log_log_plot_svg(
        "Periodic mobility at phi = 0.1: time against N",
        "N (spheres)",
        "time (s)",
        &series,
    );
    let out = csv.with_extension("svg");
    std::fs::write(&out, svg)?;
    println!("wrote {}", out.display());
    Ok(())
}
