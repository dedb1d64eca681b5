//! The run's charts: number of aggregates (relative to the start) and mean size against
//! time, one line per kernel, drawn with the engine's chart module
//! ([`easd::render::chart`]).

use easd::render::chart::{Axis, Chart, Series as Line};
use std::path::Path;

/// One kernel's line: `(time s, N / N0, mean size in monomers)`.
pub struct Series {
    /// Legend text.
    pub label: &'static str,
    /// Points.
    pub points: Vec<(f64, f64, f64)>,
}

/// Draws `N / N0` against time into `number` and the mean size against time into `size`
/// (on a logarithmic axis: the kernels' sizes span two decades).
pub fn number_and_size(number: &Path, size: &Path, series: &[Series]) -> Result<(), String> {
    let draw = |path: &Path, title: &str, y: Axis, pick: fn(&(f64, f64, f64)) -> f64| {
        let chart = series.iter().fold(
            Chart::new(title, Axis::linear("time t (s)"), y),
            |chart, s| {
                let points = s.points.iter().map(|p| (p.0, pick(p))).collect();
                chart.series(Line::line(s.label, points))
            },
        );
        chart
            .save(path)
            .map_err(|e| format!("cannot draw {}: {e}", path.display()))
    };
    draw(
        number,
        "Number of aggregates",
        Axis::linear("number of aggregates N / N0"),
        |p| p.1,
    )?;
    draw(
        size,
        "Mean aggregate size",
        Axis::log("mean size (monomers per aggregate)"),
        |p| p.2,
    )
}
