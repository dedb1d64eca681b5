//! Speed against accuracy of every model on rigid clusters and aggregates (not a test):
//! the error of each 6x6 diagonal entry of the rigid-body resistance and of the
//! torque-free settling mobility along `-y`, against `mp-l4` (the highest order; its own
//! convergence is reported as the `mp-l3` row), median and worst per model and per shape
//! family, with the median wall time of one resistance evaluation.
//!
//! `cargo run --release -p easd --example model_accuracy [-- CSV]` prints a Markdown table,
//! writes every (body, model) row to CSV (default `docs/figures/model_accuracy.csv`) and
//! the chart of error against wall time (log-log), one marker per body in one colour per
//! model, beside it as PNG (`docs/figures/model_accuracy.png`).

use easd::generate::{dlca, tunable, DlcaOptions};
use easd::geometry::Configuration;
use easd::render::chart::{Axis, Chart, Series};
use easd::stokesian::{
    choose_auto, diagonal_error, Boundary, Model, NearFieldOptions, SdOptions, StokesianSystem,
    DEFAULT_TOLERANCE,
};
use nalgebra::{DMatrix, Vector3};
use std::time::Instant;

/// The ensemble: (family, name, centres).
fn ensemble() -> Vec<(&'static str, String, Vec<Vector3<f64>>)> {
    let mut out = Vec::new();
    for n in [8, 16, 32, 64] {
        for seed in [1, 2] {
            let p = dlca(n, seed, &DlcaOptions::default()).expect("dlca");
            out.push(("dlca", format!("dlca-{n}-{seed}"), p));
        }
    }
    out.push((
        "dlca",
        "dlca-24-3".to_string(),
        dlca(24, 3, &DlcaOptions::default()).expect("dlca"),
    ));
    for (n, df) in [
        (16, 1.8),
        (32, 2.2),
        (48, 2.0),
        (64, 1.8),
        (64, 2.5),
        (128, 1.8),
    ] {
        let p = tunable(n, df, 1.3, 7).expect("tunable");
        out.push(("tunable", format!("tunable-{n}-df{df}"), p));
    }
    for n in [2, 3, 6, 10, 15] {
        let p = (0..n)
            .map(|i| Vector3::new(2.0 * i as f64 - (n - 1) as f64, 0.0, 0.0))
            .collect();
        out.push(("chain", format!("chain-{n}"), p));
    }
    let s = 2.0 / 8f64.sqrt();
    let axes = [
        Vector3::x(),
        -Vector3::x(),
        Vector3::y(),
        -Vector3::y(),
        Vector3::z(),
        -Vector3::z(),
    ];
    let compact: [(&str, Vec<Vector3<f64>>); 4] = [
        (
            "triangle",
            vec![
                Vector3::new(-1.0, -0.577_350_269_189_625_8, 0.0),
                Vector3::new(1.0, -0.577_350_269_189_625_8, 0.0),
                Vector3::new(0.0, 1.154_700_538_379_251_5, 0.0),
            ],
        ),
        (
            "tetrahedron",
            vec![
                Vector3::new(s, s, s),
                Vector3::new(s, -s, -s),
                Vector3::new(-s, s, -s),
                Vector3::new(-s, -s, s),
            ],
        ),
        ("octahedron", axes.iter().map(|v| v * 2f64.sqrt()).collect()),
        (
            "star-7",
            std::iter::once(Vector3::zeros())
                .chain(axes.iter().map(|v| v * 2.0))
                .collect(),
        ),
    ];
    for (name, p) in compact {
        out.push(("compact", name.to_string(), p));
    }
    out
}

/// (label, model, lubrication cutoff); `auto` is listed by the model it stands for in
/// [`evaluate`] (`Model::DEFAULT` is never `auto`, so the slot is marked by its label).
fn cases() -> Vec<(String, Model, Option<f64>)> {
    let mut out = vec![
        ("rpy-ft".to_string(), Model::RpyFt, None),
        ("rpy-fts".into(), Model::RpyFts, None),
        ("sd-ft".into(), Model::SdFt, None),
        ("sd-fts (4a)".into(), Model::SdFts, Some(4.0)),
        ("sd-fts (8a)".into(), Model::SdFts, Some(8.0)),
        ("sd-fts-inter".into(), Model::SdFtsInter, None),
    ];
    out.push(("auto (tolerance 1e-2)".into(), Model::MpL1, Some(f64::NAN)));
    for m in [Model::MpL1, Model::MpL2, Model::MpL3, Model::MpL4] {
        out.push((m.name().to_string(), m, None));
    }
    out
}

/// The 6x6 resistance and the wall time; a NaN cutoff marks `auto` (its time includes the
/// ladder).
fn evaluate(p: &[Vector3<f64>], model: Model, cutoff: Option<f64>) -> (DMatrix<f64>, f64) {
    let config = Configuration::single_body(p.to_vec()).expect("valid body");
    let start = Instant::now();
    let (model, cutoff) = match cutoff {
        Some(c) if c.is_nan() => {
            let choice = choose_auto(&config, &Boundary::Free, DEFAULT_TOLERANCE).expect("auto");
            (choice.model, None)
        }
        _ => (model, cutoff),
    };
    let options = SdOptions {
        model,
        near_field: NearFieldOptions {
            cutoff,
            ..NearFieldOptions::default()
        },
        ..SdOptions::default()
    };
    let r = StokesianSystem::new(&config, &options)
        .expect("model")
        .body_resistance();
    (r, start.elapsed().as_secs_f64())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let csv_path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "docs/figures/model_accuracy.csv".into());
    let bodies = ensemble();
    let cases = cases();
    let mut csv = String::from("family,body,n,model,worst_diagonal_error,settling_error,wall_s\n");
    let mut tally = Tally::new(cases.len());
    for (family, name, p) in &bodies {
        tally.add(&cases, family, name, p, &mut csv);
        eprintln!("{name}: done");
    }
    std::fs::write(&csv_path, csv).expect("CSV written");
    tally
        .chart(&cases)
        .save(&std::path::Path::new(&csv_path).with_extension("png"))
        .expect("chart written");
    tally.print(&cases, bodies.len());
}

/// What every case did over the bodies so far.
struct Tally {
    /// Worst relative error of a diagonal entry, per case and body.
    diag: Vec<Vec<f64>>,
    /// Relative error of the settling mobility, per case and body.
    settle: Vec<Vec<f64>>,
    /// Wall time of one evaluation, per case and body.
    times: Vec<Vec<f64>>,
    /// The worst diagonal error of each case and its body.
    worst_body: Vec<(f64, String)>,
    /// mp-l4's own error, extrapolated from its last two steps (geometric convergence).
    reference_error: Vec<f64>,
    /// The convergence rate of the ladder, |l4 - l3| / |l3 - l2|, per body.
    rates: Vec<f64>,
}

impl Tally {
    fn new(cases: usize) -> Self {
        Self {
            diag: vec![Vec::new(); cases],
            settle: vec![Vec::new(); cases],
            times: vec![Vec::new(); cases],
            worst_body: vec![(0.0, String::new()); cases],
            reference_error: Vec::new(),
            rates: Vec::new(),
        }
    }

    /// Evaluates every case on the body `name` (centres `p`) and records its errors
    /// against the last case (mp-l4) and its wall time; appends its CSV rows to `csv`.
    fn add(
        &mut self,
        cases: &[(String, Model, Option<f64>)],
        family: &str,
        name: &str,
        p: &[Vector3<f64>],
        csv: &mut String,
    ) {
        let results: Vec<(DMatrix<f64>, f64)> =
            cases.iter().map(|(_, m, c)| evaluate(p, *m, *c)).collect();
        let truth = &results[cases.len() - 1].0;
        let settling = |r: &DMatrix<f64>| r.clone().try_inverse().expect("SPD")[(1, 1)];
        let s_truth = settling(truth);
        let rung = |model: Model| {
            let k = cases
                .iter()
                .position(|c| c.1 == model && c.2.is_none())
                .expect("a rung");
            &results[k].0
        };
        let last = diagonal_error(rung(Model::MpL3), truth);
        let before = diagonal_error(rung(Model::MpL2), rung(Model::MpL3));
        let rate = last / before;
        if before > 1e-10 {
            self.rates.push(rate);
        }
        // Exact cases (a doublet: every order agrees to rounding) have no rate.
        self.reference_error.push(if before > 1e-10 && rate < 1.0 {
            last * rate / (1.0 - rate)
        } else {
            last
        });
        for (k, (label, _, _)) in cases.iter().enumerate() {
            let (r, t) = &results[k];
            let d = (0..6)
                .map(|i| ((r[(i, i)] - truth[(i, i)]) / truth[(i, i)]).abs())
                .fold(0.0, f64::max);
            let s = ((settling(r) - s_truth) / s_truth).abs();
            self.diag[k].push(d);
            self.settle[k].push(s);
            self.times[k].push(*t);
            if d > self.worst_body[k].0 {
                self.worst_body[k] = (d, name.to_owned());
            }
            *csv += &format!(
                "{family},{name},{},{label},{d:.3e},{s:.3e},{t:.4e}\n",
                p.len()
            );
        }
    }

    /// Error against wall time, one marker per body, one colour per case (mp-l4 left out).
    fn chart(&self, cases: &[(String, Model, Option<f64>)]) -> Chart {
        let mut chart = Chart::new(
            "Rigid-body resistance: error against cost, per body and model",
            Axis::log("wall time of one 6x6 evaluation (s, 2 cores)"),
            Axis::log("worst relative error of a diagonal entry (against mp-l4)"),
        )
        .size(900, 620);
        for (k, (label, _, _)) in cases.iter().enumerate().take(cases.len() - 1) {
            let points = self.times[k]
                .iter()
                .copied()
                .zip(self.diag[k].iter().copied())
                // Exact cases (errors at round-off, e.g. every model but rpy-* on a doublet)
                // are left out of the chart: they would only stretch its axis.
                .filter(|&(_, e)| e > 1e-8)
                .collect();
            chart = chart.series(Series::points(label, points));
        }
        chart
    }

    /// Prints the Markdown table per case, then mp-l4's extrapolated own error and the
    /// ladder's convergence rates over the `bodies` bodies.
    fn print(&self, cases: &[(String, Model, Option<f64>)], bodies: usize) {
        let (diag, settle, times) = (&self.diag, &self.settle, &self.times);
        let (reference_error, rates) = (&self.reference_error, &self.rates);
        println!(
            "{} bodies (N = 2 ... 128); error against mp-l4; wall time of one 6x6 evaluation\n",
            bodies
        );
        println!("| model | median worst-diagonal error | worst (body) | median settling error | worst settling | median wall |");
        println!("|---|---|---|---|---|---|");
        for (k, (label, _, _)) in cases.iter().enumerate().take(cases.len() - 1) {
            println!(
                "| {label} | {:.2e} | {:.2e} ({}) | {:.2e} | {:.2e} | {:.4} s |",
                median(diag[k].clone()),
                self.worst_body[k].0,
                self.worst_body[k].1,
                median(settle[k].clone()),
                settle[k].iter().copied().fold(0.0, f64::max),
                median(times[k].clone()),
            );
        }
        let k = cases.len() - 1;
        println!(
            "| mp-l4 (reference) | 0 | 0 | 0 | 0 | {:.4} s |",
            median(times[k].clone())
        );
        println!(
            "\nmp-l4's own error, extrapolated from its last two steps (|l4 - l3| q/(1 - q), q = |l4 - l3|/|l3 - l2|): median {:.1e}, worst {:.1e}",
            median(reference_error.clone()),
            reference_error.iter().copied().fold(0.0, f64::max)
        );
        println!(
            "convergence rate |l4 - l3| / |l3 - l2| over the {} bodies that are not exact at every order: median {:.2}, from {:.2} to {:.2}",
            rates.len(),
            median(rates.clone()),
            rates.iter().copied().fold(f64::INFINITY, f64::min),
            rates.iter().copied().fold(0.0, f64::max)
        );
    }
}
