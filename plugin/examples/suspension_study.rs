//! Documented run (not a test): the settling speed of random suspensions against volume
//! fraction, thesis Fig. 6.2 — 15 random sequential addition samples of 125 spheres per
//! `phi` (the thesis' method), `rpy-ft` and `sd-ft`, corrected for the cell size by
//! Sangani & Mo (thesis eqs. 6.2-6.3), against Batchelor (1972), Barnea & Mizrahi (1973,
//! thesis eq. 6.4) and the exact pair-level theory (`easd::studies::suspension`).
//!
//! `cargo run --release -p easd --example suspension_study -- [OUT_DIR] [SETS] [N]`
//! (default `docs/figures`, 15, 125). Writes `random_suspension.csv` and
//! `random_suspension.png` into OUT_DIR and prints the table recorded in
//! `docs/periodic.md`.

use easd::periodic::{
    random_suspension, sangani_mo_corrected_speed, PeriodicCell, PeriodicError, HASIMOTO_CUBIC,
};
use easd::render::chart::{Axis, Chart, Mark, Series};
use easd::stokesian::{Boundary, Model, SdOptions, FT_CUTOFF};
use easd::studies::suspension::{
    barnea_mizrahi_speed, batchelor_speed, mean_settling_speed, pair_level_random_settling_speed,
    rpy_random_settling_speed,
};
use rayon::prelude::*;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

type Result<T> = std::result::Result<T, Box<dyn std::error::Error + Send + Sync>>;

/// Volume fractions. RSA jams near 0.38; a sample that random addition cannot complete
/// (`Crowded`, after `1000 N` rejected tries) is skipped and counted.
const PHIS: [f64; 10] = [0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.33, 0.35];

/// Smallest surface gap of the samples (as in the tests).
const GAP: f64 = 0.01;

/// Ewald tolerance of the mobility entries.
const TOLERANCE: f64 = 1e-7;

const MODELS: [Model; 2] = [Model::RpyFt, Model::SdFt];

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = PathBuf::from(args.first().map_or("docs/figures", String::as_str));
    let sets: usize = args.get(1).map_or(Ok(15), |s| s.parse())?;
    let n: usize = args.get(2).map_or(Ok(125), |s| s.parse())?;
    std::fs::create_dir_all(&out)?;
    let start = Instant::now();
    let speeds = sample_speeds(n, sets)?;
    let mut csv = std::fs::File::create(out.join("random_suspension.csv"))?;
    writeln!(
        csv,
        "phi,model,mean,stderr,corrected,batchelor,barnea_mizrahi,pair_theory_corrected"
    )?;
    println!(
        "{n} spheres x {sets} sets per phi, {:.0} s on {} threads",
        start.elapsed().as_secs_f64(),
        rayon::current_num_threads()
    );
    let [rpy, sd] = tabulate(&speeds, n, sets, &mut csv)?;
    speed_chart(rpy, sd).save(&out.join("random_suspension.png"))?;
    println!("chart: Sangani-Mo corrected (ratio 1; Hasimoto constant {HASIMOTO_CUBIC})");
    Ok(())
}

/// The side of the cubic cell of `n` unit spheres at volume fraction `phi`,
/// `L = (4 pi n / (3 phi))^(1/3)`.
fn cell_side(n: usize, phi: f64) -> f64 {
    (n as f64 * 4.0 * std::f64::consts::PI / (3.0 * phi)).cbrt()
}

/// The mean settling speed of each sample under each of [`MODELS`], by the index of its
/// volume fraction in [`PHIS`]: `sets` random sequential addition samples of `n` spheres
/// per fraction, in parallel; samples that random addition could not complete are left
/// out.
fn sample_speeds(n: usize, sets: usize) -> Result<Vec<(usize, Vec<f64>)>> {
    let jobs: Vec<(usize, u64)> = (0..PHIS.len())
        .flat_map(|p| (0..sets as u64).map(move |k| (p, k)))
        .collect();
    let speeds: Vec<Option<(usize, Vec<f64>)>> = jobs
        .par_iter()
        .map(|&(p, k)| -> Result<Option<(usize, Vec<f64>)>> {
            let phi = PHIS[p];
            let side = cell_side(n, phi);
            let cell = PeriodicCell::cubic(side)?;
            let x = match random_suspension(n, &cell, GAP, 6_000 + 100 * p as u64 + k) {
                Ok(x) => x,
                Err(PeriodicError::Crowded { .. }) => return Ok(None),
                Err(e) => return Err(e.into()),
            };
            let u = MODELS
                .iter()
                .map(|&model| {
                    let options = SdOptions {
                        model,
                        boundary: Boundary::Periodic {
                            cell,
                            tolerance: TOLERANCE,
                        },
                        ..SdOptions::default()
                    };
                    mean_settling_speed(&x, &options)
                })
                .collect::<std::result::Result<Vec<_>, _>>()?;
            Ok(Some((p, u)))
        })
        .collect::<Result<_>>()?;
    Ok(speeds.into_iter().flatten().collect())
}

/// Writes to `csv` and prints, per volume fraction and model, the mean speed of the
/// samples, its standard error, its Sangani-Mo correction and the corrected pair-level
/// theory, with Batchelor's and Barnea & Mizrahi's speeds. Returns
/// the corrected means `(phi, U)` of each model.
fn tabulate(
    speeds: &[(usize, Vec<f64>)],
    n: usize,
    sets: usize,
    csv: &mut impl Write,
) -> Result<[Vec<(f64, f64)>; 2]> {
    println!(
        "phi    L      model   mean     stderr   corrected  pair-theory  Batchelor  Barnea-Mizrahi"
    );
    let mut corrected_points: [Vec<(f64, f64)>; 2] = Default::default();
    for (p, &phi) in PHIS.iter().enumerate() {
        let side = cell_side(n, phi);
        for (m, model) in MODELS.iter().enumerate() {
            let u: Vec<f64> = speeds
                .iter()
                .filter(|(q, _)| *q == p)
                .map(|(_, v)| v[m])
                .collect();
            if u.len() < 2 {
                println!(
                    "{phi:<6} {side:<6.2} {model:<7} random addition could not place {n} spheres"
                );
                continue;
            }
            if m == 0 && u.len() < sets {
                println!(
                    "phi {phi}: {} of {sets} samples (the others crowded)",
                    u.len()
                );
            }
            let count = u.len() as f64;
            let mean = u.iter().sum::<f64>() / count;
            let var = u.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (count - 1.0);
            let stderr = (var / count).sqrt();
            // F/T far fields carry no stresslets: the viscosity ratio of eq. 6.2 is 1
            // (docs/periodic.md, "Random suspensions").
            let corrected = sangani_mo_corrected_speed(mean, phi, n, 1.0);
            let theory = match model {
                Model::RpyFt => rpy_random_settling_speed(n, side, GAP),
                _ => pair_level_random_settling_speed(n, side, GAP, Some(FT_CUTOFF)),
            };
            let theory = sangani_mo_corrected_speed(theory, phi, n, 1.0);
            writeln!(
                csv,
                "{phi},{model},{mean:.6},{stderr:.6},{corrected:.6},{:.6},{:.6},{theory:.6}",
                batchelor_speed(phi),
                barnea_mizrahi_speed(phi)
            )?;
            println!(
                "{phi:<6} {side:<6.2} {model:<7} {mean:.4}   {stderr:.4}   {corrected:.4}     {theory:.4}       {:+.4}    {:.4}",
                batchelor_speed(phi),
                barnea_mizrahi_speed(phi)
            );
            corrected_points[m].push((phi, corrected));
        }
    }
    Ok(corrected_points)
}

/// The chart of thesis Fig. 6.2: the corrected means of `rpy-ft` and `sd-ft` against
/// Batchelor's line and Barnea & Mizrahi's curve.
fn speed_chart(rpy: Vec<(f64, f64)>, sd: Vec<(f64, f64)>) -> Chart {
    let curve = |f: fn(f64) -> f64, upto: f64| -> Vec<(f64, f64)> {
        (0..=80)
            .map(|k| k as f64 * upto / 80.0)
            .map(|phi| (phi, f(phi)))
            .collect()
    };
    Chart::new(
        "Random suspensions: settling speed against volume fraction",
        Axis::linear("volume fraction phi"),
        Axis::linear("mean settling speed U / U0 (Sangani-Mo corrected)"),
    )
    .size(640, 480)
    .series(Series::new(
        "Batchelor 1 - 6.55 phi",
        curve(batchelor_speed, 1.0 / 6.55),
        Mark::Dashed,
    ))
    .series(Series::line(
        "Barnea & Mizrahi (eq. 6.4)",
        curve(barnea_mizrahi_speed, 0.4),
    ))
    .series(Series::points("rpy-ft", rpy))
    .series(Series::points("sd-ft", sd))
}
