//! Documented run (not a test): DLCA ensemble statistics, a picture of one aggregate, and
//! posdrag against Stokesian Dynamics over an ensemble.
//!
//! `cargo run --release -p easd --example aggregate_study -- [OUT_DIR] [SEEDS]`
//! (default `docs/figures`, 6 seeds). Writes `dlca_rgyr.csv`, `dlca_rgyr.svg`
//! (N against R_gyr/a, log-log, with the fitted D_f), `dlca64.png` (depth-coloured view),
//! `posdrag_vs_sd.csv`, and prints the summaries recorded in `docs/aggregates.md`.

use easd::characterize::{ensemble_dimension, radius_of_gyration};
use easd::correlations::posdrag;
use easd::generate::{dlca, DlcaOptions};
use easd::geometry::Configuration;
use easd::render::chart::{Axis, Chart, Mark, Series};
use easd::render::depth_view;
use easd::stokesian::{drag_along, SdOptions, StokesianSystem};
use nalgebra::Vector3;
use std::io::Write;
use std::path::{Path, PathBuf};

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let out = PathBuf::from(args.get(1).map_or("docs/figures", String::as_str));
    let seeds: u64 = args.get(2).map_or(Ok(6), |s| s.parse())?;
    std::fs::create_dir_all(&out)?;
    let options = DlcaOptions::default();
    ensemble_dimension_study(&out, seeds, &options)?;
    picture(&out, &options)?;
    posdrag_against_sd(&out, seeds, &options)?;
    std::io::stdout().flush()?;
    Ok(())
}

/// N against R_gyr over `seeds` DLCA aggregates per size: writes `dlca_rgyr.csv` and the
/// chart with the fitted power law, prints the fit.
fn ensemble_dimension_study(out: &Path, seeds: u64, options: &DlcaOptions) -> Result<()> {
    let sizes = [16usize, 32, 64, 128, 256];
    let mut ensemble = Vec::new();
    let mut csv = String::from("n,seed,rgyr\n");
    for &n in &sizes {
        for seed in 0..seeds {
            let aggregate = dlca(n, 1000 * n as u64 + seed, options)?;
            csv.push_str(&format!("{n},{seed},{}\n", radius_of_gyration(&aggregate)));
            ensemble.push(aggregate);
        }
    }
    std::fs::write(out.join("dlca_rgyr.csv"), csv)?;
    let fit = ensemble_dimension(&ensemble).ok_or("ensemble fit failed")?;
    println!(
        "DLCA ensemble ({} aggregates, N = {:?}): D_f = {:.3}, k_g = {:.3}, r^2 = {:.4}",
        ensemble.len(),
        sizes,
        fit.exponent,
        fit.prefactor,
        fit.r_squared
    );
    let points: Vec<(f64, f64)> = ensemble
        .iter()
        .map(|a| (radius_of_gyration(a), a.len() as f64))
        .collect();
    let (lo, hi) = points
        .iter()
        .fold((f64::MAX, 0.0f64), |(lo, hi), p| (lo.min(p.0), hi.max(p.0)));
    let law = |r: f64| (r, fit.prefactor * r.powf(fit.exponent));
    Chart::new(
        "DLCA ensemble: number of spheres against radius of gyration",
        Axis::log("radius of gyration R_gyr / a (sphere radii)"),
        Axis::log("number of spheres N"),
    )
    .series(Series::points("DLCA aggregates", points))
    .series(Series::new(
        &format!("fit N = {:.2} (R_gyr/a)^{:.2}", fit.prefactor, fit.exponent),
        vec![law(lo), law(hi)],
        Mark::Dashed,
    ))
    .save(&out.join("dlca_rgyr.svg"))?;
    Ok(())
}

/// The depth-coloured view of one DLCA aggregate of 64 spheres (`dlca64.png`).
fn picture(out: &Path, options: &DlcaOptions) -> Result<()> {
    let picture = dlca(64, 64_000, options)?;
    let image = depth_view(&picture, &-Vector3::z(), 600);
    let file = std::fs::File::create(out.join("dlca64.png"))?;
    image.write_png(std::io::BufWriter::new(file))?;
    Ok(())
}

/// posdrag against SD (sd-fts, body held without rotation in the predicted orientation,
/// translating along the settling direction -y) over `seeds` DLCA aggregates of 16, 32
/// and 64 spheres: writes `posdrag_vs_sd.csv`, prints the error statistics.
fn posdrag_against_sd(out: &Path, seeds: u64, options: &DlcaOptions) -> Result<()> {
    let g = -Vector3::y();
    let mut csv = String::from("n,seed,posdrag_drag,sd_drag,relative_error\n");
    let mut errors = Vec::new();
    for &n in &[16usize, 32, 64] {
        for seed in 0..seeds {
            let aggregate = dlca(n, 1000 * n as u64 + seed, options)?;
            let prediction = posdrag(&aggregate, &g)?;
            let settled: Vec<_> = aggregate
                .iter()
                .map(|p| prediction.orientation * p)
                .collect();
            let config = Configuration::single_body(settled)?;
            let r = StokesianSystem::new(&config, &SdOptions::default())?.body_resistance();
            let sd = drag_along(&r, &g)?.fixed;
            let error = prediction.drag / sd - 1.0;
            csv.push_str(&format!("{n},{seed},{},{sd},{error}\n", prediction.drag));
            errors.push(error);
        }
    }
    std::fs::write(out.join("posdrag_vs_sd.csv"), csv)?;
    errors.sort_by(f64::total_cmp);
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    println!(
        "posdrag vs sd-fts over {} DLCA aggregates (N = 16, 32, 64): mean {:+.1}%, rms {:.1}%, min {:+.1}%, median {:+.1}%, max {:+.1}%",
        errors.len(),
        100.0 * mean,
        100.0 * rms,
        100.0 * errors[0],
        100.0 * errors[errors.len() / 2],
        100.0 * errors[errors.len() - 1]
    );
    Ok(())
}
