//! Documented run (not a test): terminal settling states of aggregate ensembles
//! (docs/dynamics.md, "Terminal states"), and posdrag's predicted orientation and drag
//! against the stable states.
//!
//! `cargo run --release -p easd --example terminal_study -- [OUT_DIR] [SEEDS] [MODELS]`
//! (default `docs/figures`, 4 seeds, `sd-fts,rpy-fts`). For DLCA and tunable (D_f 2.2,
//! k_f 1.3) aggregates of 8 to 128 spheres: the cost of the one resistance evaluation and
//! of the search for every steady state after it, the stable states (translating or
//! helical, rotation rate, helix radius against R_gyr, pitch, basins), the slowest
//! relaxation time and the time the default `settle` takes to become stationary, and
//! posdrag's angle from the most likely stable state and its drag error. Writes
//! `terminal_states.csv`, `posdrag_vs_settled.png` (posdrag's drag error in percent
//! against N, log N; one marker per aggregate, one colour per family and model, lines
//! blue, green, orange; lines through the means) and prints the tables recorded in
//! docs/dynamics.md.

use easd::characterize::{projected_area, radius_of_gyration};
use easd::correlations::{posdrag, Posdrag};
use easd::dynamics::{
    settle, terminal_states, BodyFrameMobility, Motion, SettleOptions, TerminalOptions,
    TerminalState, TerminalStates,
};
use easd::generate::{dlca, tunable, DlcaOptions};
use easd::geometry::Configuration;
use easd::render::chart::{Axis, Chart, Series, PALETTE};
use easd::stokesian::{Model, SdOptions};
use nalgebra::Vector3;
use std::path::PathBuf;
use std::time::Instant;

struct Row {
    family: &'static str,
    n: usize,
    model: Model,
    helical: bool,
    stable: usize,
    rate: f64,
    radius_over_rgyr: f64,
    posdrag_angle_deg: f64,
    posdrag_area_ratio: f64,
    posdrag_drag_error: f64,
}

/// The aggregate families of the study.
const FAMILIES: [&str; 2] = ["dlca", "tunable"];

/// The aggregate sizes (numbers of spheres) of the study.
const SIZES: [usize; 5] = [8, 16, 32, 64, 128];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let out = PathBuf::from(args.get(1).map_or("docs/figures", String::as_str));
    let seeds: u64 = args.get(2).map_or(Ok(4), |s| s.parse())?;
    let models: Vec<Model> = args
        .get(3)
        .map_or("sd-fts,rpy-fts", String::as_str)
        .split(',')
        .map(str::parse)
        .collect::<Result<_, _>>()?;
    std::fs::create_dir_all(&out)?;
    let g = -Vector3::y();
    let mut csv = String::from(
        "family,n,seed,model,resistance_s,search_s,steady_states,stable_states,state,basin,rotation_rate,helix_radius,rgyr,helix_pitch,right_handed,relaxation_time,t_stationary,posdrag_angle_deg,area_over_posdrag_area,posdrag_drag,settled_drag\n",
    );
    let mut rows = Vec::new();
    for family in FAMILIES {
        for n in SIZES {
            for seed in 0..seeds {
                let aggregate = Aggregate::new(family, n, seed, &g)?;
                for &model in &models {
                    rows.push(aggregate.study(model, &mut csv)?);
                }
            }
        }
    }
    std::fs::write(out.join("terminal_states.csv"), csv)?;
    print_summary(&rows, &models);
    drag_error_chart(&rows, &models).save(&out.join("posdrag_vs_settled.png"))?;
    let slowest = rows.iter().map(|r| r.rate).fold(f64::INFINITY, f64::min);
    println!("smallest rotation rate of a likely state: {slowest:.3e} u0/a");
    Ok(())
}

/// One generated aggregate of the study, with what every model's run compares against:
/// its size, radius of gyration and posdrag's prediction.
struct Aggregate {
    family: &'static str,
    n: usize,
    seed: u64,
    /// Gravity (unit force per sphere along it).
    g: Vector3<f64>,
    body: Vec<Vector3<f64>>,
    config: Configuration,
    /// Largest centroid distance of a sphere centre plus one, units of `a`.
    size: f64,
    rgyr: f64,
    predicted: Posdrag,
    /// Gravity in posdrag's predicted body frame.
    n_posdrag: Vector3<f64>,
}

impl Aggregate {
    /// Generates aggregate `seed` of `n` spheres of `family` and predicts its settling
    /// under `g` with posdrag.
    fn new(
        family: &'static str,
        n: usize,
        seed: u64,
        g: &Vector3<f64>,
    ) -> Result<Self, Box<dyn std::error::Error>> {
        let body = match family {
            "dlca" => dlca(n, 100 * n as u64 + seed, &DlcaOptions::default())?,
            _ => tunable(n, 2.2, 1.3, 100 * n as u64 + seed)?,
        };
        let config = Configuration::single_body(body.clone())?;
        let centroid = config.body_centres()[0];
        let size = 1.0
            + body
                .iter()
                .map(|p| (p - centroid).norm())
                .fold(0.0, f64::max);
        let rgyr = radius_of_gyration(&body);
        let predicted = posdrag(&body, g)?;
        let n_posdrag = predicted.orientation.inverse() * g;
        Ok(Self {
            family,
            n,
            seed,
            g: *g,
            body,
            config,
            size,
            rgyr,
            predicted,
            n_posdrag,
        })
    }

    /// The study's row of the aggregate under `model`: the stable states of `analysis`,
    /// the motion of the most `likely` one, and posdrag's angle from it, projected area
    /// ratio and drag error against `settled_drag` (the likely state's).
    fn row(
        &self,
        model: Model,
        analysis: &TerminalStates,
        likely: &TerminalState,
        settled_drag: f64,
    ) -> Row {
        let m = &likely.motion;
        let angle = likely
            .gravity_body
            .dot(&self.n_posdrag)
            .abs()
            .min(1.0)
            .acos();
        Row {
            family: self.family,
            n: self.n,
            model,
            helical: m.motion == Motion::Helical,
            stable: analysis.stable().count(),
            rate: m.rotation_rate,
            radius_over_rgyr: m.helix_radius / self.rgyr,
            posdrag_angle_deg: angle.to_degrees(),
            posdrag_area_ratio: projected_area(&self.body, &likely.gravity_body)
                / self.predicted.projected_area,
            posdrag_drag_error: self.predicted.drag / settled_drag - 1.0,
        }
    }

    /// The terminal states of the aggregate under `model`, its default `settle` run and
    /// posdrag's errors against the most likely stable state; appends the CSV line to
    /// `csv` and prints the line of the run.
    fn study(&self, model: Model, csv: &mut String) -> Result<Row, Box<dyn std::error::Error>> {
        let (family, n, seed, rgyr) = (self.family, self.n, self.seed, self.rgyr);
        let predicted = &self.predicted;
        let sd = SdOptions {
            model,
            ..SdOptions::default()
        };
        let start = Instant::now();
        let mobility = BodyFrameMobility::new(&self.config, &sd)?;
        let resistance_s = start.elapsed().as_secs_f64();
        let start = Instant::now();
        let force = self.g * n as f64;
        let analysis = terminal_states(&mobility, &force, self.size, &TerminalOptions::default())?;
        let search_s = start.elapsed().as_secs_f64();
        let likely = analysis.stable().next().ok_or("no stable state")?;
        let settled = settle(
            &self.config,
            &SettleOptions {
                sd,
                ..SettleOptions::default()
            },
        )?;
        let m = &likely.motion;
        let drift = likely.velocity_body.dot(&likely.gravity_body);
        let settled_drag = n as f64 / drift;
        let row = self.row(model, &analysis, likely, settled_drag);
        csv.push_str(&format!(
            "{family},{n},{seed},{},{resistance_s},{search_s},{},{},{},{},{},{},{rgyr},{},{},{},{},{},{},{},{settled_drag}\n",
            model.name(),
            analysis.states.len(),
            row.stable,
            m.motion.name(),
            likely.basin_fraction,
            m.rotation_rate,
            m.helix_radius,
            m.helix_pitch.map_or(String::new(), |p| p.to_string()),
            m.right_handed.map_or(String::new(), |r| r.to_string()),
            likely.relaxation_time().map_or(String::new(), |t| t.to_string()),
            settled.t_stationary.map_or(String::new(), |t| t.to_string()),
            row.posdrag_angle_deg,
            row.posdrag_area_ratio,
            predicted.drag,
        ));
        println!(
            "{family:7} N {n:3} seed {seed} {:7}: resistance {resistance_s:.3} s, search {:.1} ms; {} steady, {} stable; likely {} (basin {:.2}), rate {:.2e}, R/Rg {:.3}, pitch {}, tau {:.1}, t_stat {:?} (converged {}), posdrag {:.1} deg (area ratio {:.4}), drag {:+.1}%",
            model.name(),
            search_s * 1e3,
            analysis.states.len(),
            row.stable,
            m.motion.name(),
            likely.basin_fraction,
            m.rotation_rate,
            row.radius_over_rgyr,
            m.helix_pitch.map_or("-".into(), |p| format!("{p:.1}")),
            likely.relaxation_time().unwrap_or(f64::NAN),
            settled.t_stationary.map(|t| t.round()),
            settled.converged,
            row.posdrag_angle_deg,
            row.posdrag_area_ratio,
            100.0 * row.posdrag_drag_error,
        );
        Ok(row)
    }
}

/// Prints the table of docs/dynamics.md: per family, model and size, the helical and
/// two-stable counts, the median helix radius over `R_gyr`, posdrag's angles and area
/// ratios, and its mean and largest drag errors.
fn print_summary(rows: &[Row], models: &[Model]) {
    println!("\nfamily  model    N  aggregates helical two-stable  median-R/Rg  posdrag<10deg  median|angle|  min area ratio  mean drag err  max |drag err|");
    for family in FAMILIES {
        for &model in models {
            for n in SIZES {
                let group: Vec<&Row> = rows
                    .iter()
                    .filter(|r| r.family == family && r.model == model && r.n == n)
                    .collect();
                let count = group.len();
                let mut ratio: Vec<f64> = group
                    .iter()
                    .filter(|r| r.helical)
                    .map(|r| r.radius_over_rgyr)
                    .collect();
                ratio.sort_by(f64::total_cmp);
                let mut angles: Vec<f64> = group.iter().map(|r| r.posdrag_angle_deg).collect();
                angles.sort_by(f64::total_cmp);
                let errors: Vec<f64> = group.iter().map(|r| r.posdrag_drag_error).collect();
                let area = group
                    .iter()
                    .map(|r| r.posdrag_area_ratio)
                    .fold(f64::INFINITY, f64::min);
                println!(
                    "{family:7} {:7} {n:4} {count:5} {:7} {:7} {:12} {:8} {:14.1} {area:14.4} {:+13.1}% {:13.1}%",
                    model.name(),
                    group.iter().filter(|r| r.helical).count(),
                    group.iter().filter(|r| r.stable > 1).count(),
                    ratio
                        .get(ratio.len() / 2)
                        .map_or("-".into(), |r| format!("{r:.4}")),
                    group.iter().filter(|r| r.posdrag_angle_deg < 10.0).count(),
                    angles[angles.len() / 2],
                    100.0 * errors.iter().sum::<f64>() / count as f64,
                    100.0 * errors.iter().map(|e| e.abs()).fold(0.0, f64::max),
                );
            }
        }
    }
}

/// The chart of posdrag's drag error against `N`: a marker per aggregate, one colour per
/// family and model, a line through the means.
fn drag_error_chart(rows: &[Row], models: &[Model]) -> Chart {
    let mut chart = Chart::new(
        "posdrag against the settled state: drag error",
        Axis::log("number of spheres N"),
        Axis::linear("posdrag drag error (%)"),
    );
    let groups = FAMILIES
        .iter()
        .flat_map(|f| models.iter().map(move |m| (*f, *m)));
    for (k, (family, model)) in groups.enumerate() {
        let group: Vec<&Row> = rows
            .iter()
            .filter(|r| r.family == family && r.model == model)
            .collect();
        let colour = PALETTE[k % PALETTE.len()];
        let points = group
            .iter()
            .map(|r| (r.n as f64, 100.0 * r.posdrag_drag_error))
            .collect();
        let means = SIZES
            .iter()
            .map(|&n| {
                let e: Vec<f64> = group
                    .iter()
                    .filter(|r| r.n == n)
                    .map(|r| r.posdrag_drag_error)
                    .collect();
                (n as f64, 100.0 * e.iter().sum::<f64>() / e.len() as f64)
            })
            .collect();
        let label = format!("{family} {model}");
        chart = chart
            .series(Series::points(&label, points).colour(colour))
            .series(Series::line("", means).colour(colour));
    }
    chart
}
