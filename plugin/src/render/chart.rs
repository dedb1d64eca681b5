//! Line and scatter charts drawn with [`plotters`]: a title, labelled axes (linear or
//! base-10 logarithmic), a legend, and series drawn as lines, dashed lines and/or markers.
//! Written as PNG or SVG; the text is set in the embedded DejaVu Sans, so no system font
//! is needed.
//!
//! ```
//! use easd::render::chart::{Axis, Chart, Series};
//!
//! let chart = Chart::new(
//!     "Stokes drag",
//!     Axis::linear("radius a (m)"),
//!     Axis::log("drag force F (N)"),
//! )
//! .series(Series::line("6 pi mu a U", vec![(1.0, 6.0), (2.0, 12.0), (4.0, 24.0)]))
//! .series(Series::points("measured", vec![(1.0, 6.2), (3.0, 17.5)]));
//! let svg = chart.to_svg()?;
//! assert!(svg.contains("drag force F (N)"));
//! let image = chart.to_image()?;
//! assert_eq!((image.width, image.height), (640, 420));
//! # Ok::<(), easd::render::chart::ChartError>(())
//! ```

use std::ops::Range;
use std::path::Path;

use plotters::coord::ranged1d::{KeyPointHint, KeyPointWeight, NoDefaultFormatting};
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

use super::Image;

/// The font every chart's text is set in.
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// The family name the font is registered under.
const FAMILY: &str = "sans-serif";

/// Colours given to series in order (red, blue, green, orange, purple, teal, brown, grey,
/// pink, black).
pub const PALETTE: [[u8; 3]; 10] = [
    [200, 30, 30],
    [30, 90, 200],
    [20, 150, 60],
    [230, 140, 0],
    [140, 40, 160],
    [0, 150, 160],
    [140, 90, 40],
    [120, 120, 120],
    [230, 90, 170],
    [0, 0, 0],
];

/// Why a chart could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum ChartError {
    /// The drawing library failed.
    #[error("drawing the chart: {0}")]
    Draw(String),
    /// Writing the file failed.
    #[error("writing the chart: {0}")]
    Io(#[from] std::io::Error),
    /// Encoding the PNG failed.
    #[error("encoding the chart as PNG: {0}")]
    Png(#[from] png::EncodingError),
    /// The file name ends neither in `.png` nor in `.svg`.
    #[error("chart file {0} must end in .png or .svg")]
    Extension(String),
}

/// Axis scaling.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Linear.
    Linear,
    /// Base-10 logarithmic (non-positive values are left out).
    Log,
}

/// One axis: its label (name and unit, e.g. `"time t (a/u0)"`), scale and range.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Label, with the unit.
    pub label: String,
    /// Scaling.
    pub scale: Scale,
    /// Shown range; `None`: the data's range with a small margin.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// A linear axis labelled `label`.
    pub fn linear(label: &str) -> Self {
        Self {
            label: label.into(),
            scale: Scale::Linear,
            range: None,
        }
    }

    /// A logarithmic axis labelled `label`.
    pub fn log(label: &str) -> Self {
        Self {
            scale: Scale::Log,
            ..Self::linear(label)
        }
    }

    /// The same axis showing `lo..hi`.
    pub fn range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }

    fn shows(&self, v: f64) -> bool {
        v.is_finite() && (self.scale == Scale::Linear || v > 0.0)
    }
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A solid line through the points.
    Line,
    /// A dashed line through the points (theory, fits).
    Dashed,
    /// A filled circle at every point.
    Points,
    /// A solid line and a circle at every point.
    LinePoints,
}

/// One series: legend label, points and style.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; empty: not in the legend.
    pub label: String,
    /// `(x, y)` points in drawing order.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub mark: Mark,
    /// RGB colour; `None`: the next colour of [`PALETTE`].
    pub colour: Option<[u8; 3]>,
}

impl Series {
    /// A series drawn with `mark`.
    pub fn new(label: &str, points: Vec<(f64, f64)>, mark: Mark) -> Self {
        Self {
            label: label.into(),
            points,
            mark,
            colour: None,
        }
    }

    /// A solid line.
    pub fn line(label: &str, points: Vec<(f64, f64)>) -> Self {
        Self::new(label, points, Mark::Line)
    }

    /// Markers only.
    pub fn points(label: &str, points: Vec<(f64, f64)>) -> Self {
        Self::new(label, points, Mark::Points)
    }

    /// The same series in `colour`.
    pub fn colour(mut self, colour: [u8; 3]) -> Self {
        self.colour = Some(colour);
        self
    }
}

/// Where the legend sits inside the plot area.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Corner {
    /// Top left.
    UpperLeft,
    /// Top right.
    UpperRight,
    /// Bottom left.
    LowerLeft,
    /// Bottom right.
    LowerRight,
}

/// A chart: title, two axes, series, legend corner and size in pixels (640 x 420 unless
/// set). The legend goes into the corner with the least data unless one is set.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Title above the plot.
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// Series in drawing order.
    pub series: Vec<Series>,
    /// Legend position; `None`: the corner with the least data.
    pub legend: Option<Corner>,
    /// Width and height, pixels.
    pub size: (u32, u32),
}

impl Chart {
    /// An empty chart.
    pub fn new(title: &str, x: Axis, y: Axis) -> Self {
        Self {
            title: title.into(),
            x,
            y,
            series: Vec::new(),
            legend: None,
            size: (640, 420),
        }
    }

    /// The chart with `series` added.
    pub fn series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// The chart with its legend in `corner`.
    pub fn legend(mut self, corner: Corner) -> Self {
        self.legend = Some(corner);
        self
    }

    /// The chart at `width x height` pixels.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }

    /// The chart as an RGB image.
    pub fn to_image(&self) -> Result<Image, ChartError> {
        let (width, height) = self.size;
        let mut rgb = vec![255; 3 * width as usize * height as usize];
        self.draw(BitMapBackend::with_buffer(&mut rgb, self.size).into_drawing_area())?;
        Ok(Image {
            width: width as usize,
            height: height as usize,
            rgb,
        })
    }

    /// The chart as SVG text.
    pub fn to_svg(&self) -> Result<String, ChartError> {
        let mut svg = String::new();
        self.draw(SVGBackend::with_string(&mut svg, self.size).into_drawing_area())?;
        Ok(svg)
    }

    /// Writes the chart to `path`, as PNG or SVG after its extension.
    pub fn save(&self, path: &Path) -> Result<(), ChartError> {
        match path.extension().and_then(|e| e.to_str()) {
            Some("png") => {
                let file = std::io::BufWriter::new(std::fs::File::create(path)?);
                Ok(self.to_image()?.write_png(file)?)
            }
            Some("svg") => Ok(std::fs::write(path, self.to_svg()?)?),
            _ => Err(ChartError::Extension(path.display().to_string())),
        }
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), ChartError> {
        register_embedded_font();
        root.fill(&WHITE).map_err(|e| failed(&e))?;
        let (x_range, y_range) = self.ranges();
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, font(20))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(
                AxisCoord::new(x_range, self.x.scale),
                AxisCoord::new(y_range, self.y.scale),
            )
            .map_err(|e| failed(&e))?;
        self.draw_mesh(&mut chart)?;
        let mut legend = false;
        for (k, series) in self.series.iter().enumerate() {
            legend |= self.draw_series(&mut chart, k, series)?;
        }
        if legend {
            self.draw_legend(&mut chart)?;
        }
        root.present().map_err(|e| failed(&e))
    }

    /// Draws the axes: their labels, tick labels and grid lines (nine light lines a decade
    /// on a log axis, four between bold ones on a linear one).
    fn draw_mesh<DB: DrawingBackend>(&self, chart: &mut Plot<'_, DB>) -> Result<(), ChartError> {
        chart
            .configure_mesh()
            .x_desc(&self.x.label)
            .y_desc(&self.y.label)
            .label_style(font(14))
            .axis_desc_style(font(16))
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| tick_label(*v))
            .x_max_light_lines(if self.x.scale == Scale::Log { 9 } else { 4 })
            .y_max_light_lines(if self.y.scale == Scale::Log { 9 } else { 4 })
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(210, 210, 210))
            .draw()
            .map_err(|e| failed(&e))
    }

    /// Draws `series`, the `k`-th (its colour, or the palette's `k`-th), keeping the points
    /// the axes show, and gives it a legend entry when it has a label. `true` when it has
    /// one.
    fn draw_series<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut Plot<'a, DB>,
        k: usize,
        series: &Series,
    ) -> Result<bool, ChartError> {
        let [r, g, b] = series.colour.unwrap_or(PALETTE[k % PALETTE.len()]);
        let colour = RGBColor(r, g, b);
        let points: Vec<(f64, f64)> = series
            .points
            .iter()
            .copied()
            .filter(|&(x, y)| self.x.shows(x) && self.y.shows(y))
            .collect();
        let line = colour.stroke_width(2);
        let drawn = match series.mark {
            Mark::Line | Mark::LinePoints => chart
                .draw_series(LineSeries::new(points.iter().copied(), line))
                .map_err(|e| failed(&e))?,
            Mark::Dashed => chart
                .draw_series(DashedLineSeries::new(points.iter().copied(), 8, 5, line))
                .map_err(|e| failed(&e))?,
            Mark::Points => chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 4, colour.filled())))
                .map_err(|e| failed(&e))?,
        };
        let labelled = !series.label.is_empty();
        if labelled {
            let dot = series.mark == Mark::Points;
            drawn.label(&series.label).legend(move |(x, y)| {
                if dot {
                    Circle::new((x + 8, y), 4, colour.filled()).into_dyn()
                } else {
                    PathElement::new(vec![(x, y), (x + 16, y)], line).into_dyn()
                }
            });
        }
        if series.mark == Mark::LinePoints {
            chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                .map_err(|e| failed(&e))?;
        }
        Ok(labelled)
    }

    /// Draws the legend box in the chosen corner (or the emptiest one).
    fn draw_legend<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut Plot<'a, DB>,
    ) -> Result<(), ChartError> {
        chart
            .configure_series_labels()
            .position(
                match self.legend.unwrap_or_else(|| self.emptiest_corner()) {
                    Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
                    Corner::UpperRight => SeriesLabelPosition::UpperRight,
                    Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
                    Corner::LowerRight => SeriesLabelPosition::LowerRight,
                },
            )
            .label_font(font(14))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(|e| failed(&e))
    }

    /// The corner where the legend's box (estimated from its entries) covers the fewest
    /// points, lines sampled between their points.
    fn emptiest_corner(&self) -> Corner {
        let (x_range, y_range) = self.ranges();
        let (x, y) = (
            AxisCoord::new(x_range, self.x.scale),
            AxisCoord::new(y_range, self.y.scale),
        );
        // Position inside the plot, 0..1000 along each axis.
        let at = |p: &(f64, f64)| (x.map(&p.0, (0, 1000)), y.map(&p.1, (0, 1000)));
        let mut samples = Vec::new();
        for series in &self.series {
            let points: Vec<(i32, i32)> = series
                .points
                .iter()
                .filter(|&&(px, py)| self.x.shows(px) && self.y.shows(py))
                .map(at)
                .collect();
            samples.extend(&points);
            if series.mark != Mark::Points {
                for pair in points.windows(2) {
                    let (a, b) = (pair[0], pair[1]);
                    samples.extend(
                        (1..20).map(|k| (a.0 + (b.0 - a.0) * k / 20, a.1 + (b.1 - a.1) * k / 20)),
                    );
                }
            }
        }
        // The legend: 22 px a row and 7.5 px a character in a plot of about
        // (width - 110) x (height - 100) px, in thousandths of the plot.
        let labels = self.series.iter().filter(|s| !s.label.is_empty());
        let rows = labels.clone().count() as f64;
        let chars = labels.map(|s| s.label.chars().count()).max().unwrap_or(0) as f64;
        let (w, h) = (self.size.0 as f64 - 110.0, self.size.1 as f64 - 100.0);
        let wide = ((7.5 * chars + 60.0) / w * 1000.0).min(1000.0) as i32;
        let high = ((22.0 * rows + 20.0) / h * 1000.0).min(1000.0) as i32;
        let corners = [
            (Corner::UpperRight, 1000 - wide..=1000, 1000 - high..=1000),
            (Corner::UpperLeft, 0..=wide, 1000 - high..=1000),
            (Corner::LowerRight, 1000 - wide..=1000, 0..=high),
            (Corner::LowerLeft, 0..=wide, 0..=high),
        ];
        corners
            .into_iter()
            .min_by_key(|(_, xs, ys)| {
                samples
                    .iter()
                    .filter(|(px, py)| xs.contains(px) && ys.contains(py))
                    .count()
            })
            .map_or(Corner::UpperRight, |c| c.0)
    }

    /// The shown ranges: the axes' own, else the data's with a margin (log axes: a
    /// factor, linear: 4% of the span).
    fn ranges(&self) -> (Range<f64>, Range<f64>) {
        let points: Vec<(f64, f64)> = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .filter(|&(x, y)| self.x.shows(x) && self.y.shows(y))
            .collect();
        let range = |axis: &Axis, values: Vec<f64>| {
            if let Some((lo, hi)) = axis.range {
                return lo..hi;
            }
            let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            match axis.scale {
                Scale::Log if lo.is_finite() => {
                    let pad = (hi / lo).powf(0.04).max(1.2);
                    lo / pad..hi * pad
                }
                Scale::Log => 0.1..10.0,
                Scale::Linear if lo.is_finite() && hi > lo => {
                    let pad = 0.04 * (hi - lo);
                    lo - pad..hi + pad
                }
                Scale::Linear if lo.is_finite() => lo - 1.0..lo + 1.0,
                Scale::Linear => 0.0..1.0,
            }
        };
        (
            range(&self.x, points.iter().map(|p| p.0).collect()),
            range(&self.y, points.iter().map(|p| p.1).collect()),
        )
    }
}

/// A chart's drawing context: the plot area with its two axes.
type Plot<'a, DB> = ChartContext<'a, DB, Cartesian2d<AxisCoord, AxisCoord>>;

/// The text font of a chart at `size` points.
fn font(size: u32) -> FontDesc<'static> {
    (FAMILY, size).into_font()
}

/// A drawing error of plotters as a [`ChartError`].
fn failed(e: &dyn std::fmt::Display) -> ChartError {
    ChartError::Draw(e.to_string())
}

/// Registers the embedded font with plotters (once; later calls do nothing).
fn register_embedded_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if register_font(FAMILY, FontStyle::Normal, FONT).is_err() {
            panic!("the embedded font DejaVuSans.ttf does not parse");
        }
    });
}

/// A tick label: up to 4 significant digits, exponent form outside 1e-3..1e5.
fn tick_label(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e5).contains(&v.abs()) {
        let s = format!("{v:.0e}");
        return if (v / s.parse::<f64>().unwrap_or(v) - 1.0).abs() < 1e-9 {
            s
        } else {
            format!("{v:.2e}")
        };
    }
    let decimals = (3 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A linear or logarithmic coordinate, one type for plotters whichever the scale.
struct AxisCoord {
    /// Linear in the value or in its log10.
    linear: RangedCoordf64,
    scale: Scale,
    range: Range<f64>,
}

impl AxisCoord {
    fn new(range: Range<f64>, scale: Scale) -> Self {
        let mapped = match scale {
            Scale::Linear => range.clone(),
            Scale::Log => range.start.log10()..range.end.log10(),
        };
        Self {
            linear: mapped.into(),
            scale,
            range,
        }
    }
}

impl Ranged for AxisCoord {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        match self.scale {
            Scale::Linear => self.linear.map(value, limit),
            Scale::Log => self.linear.map(&value.log10(), limit),
        }
    }

    /// Linear: plotters' round numbers. Log: the decades (every k-th when there are more
    /// than the hint allows) as bold points, with 2..9 times each decade as light ones;
    /// 1, 2 and 5 times the decades when the range holds fewer than three of them.
    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if self.scale == Scale::Linear {
            return self.linear.key_points(hint);
        }
        let Range { start, end } = self.linear.range();
        let (first, last) = (start.ceil() as i32, end.floor() as i32);
        let inside = |v: &f64| (self.range.start..=self.range.end).contains(v);
        let decades: Vec<i32> = (start.floor() as i32..=end.ceil() as i32).collect();
        let with = |mantissas: &[f64]| -> Vec<f64> {
            decades
                .iter()
                .flat_map(|&d| mantissas.iter().map(move |m| m * 10f64.powi(d)))
                .filter(inside)
                .collect()
        };
        if last - first < 2 {
            return with(&[1.0, 2.0, 5.0]);
        }
        if matches!(hint.weight(), KeyPointWeight::Any) {
            return with(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
        }
        let count = (last - first + 1) as usize;
        let every = count.div_ceil(hint.max_num_points().max(1)).max(1) as i32;
        (first..=last)
            .filter(|d| (d - first) % every == 0)
            .map(|d| 10f64.powi(d))
            .collect()
    }

    fn range(&self) -> Range<f64> {
        self.range.clone()
    }
}

impl ValueFormatter<f64> for AxisCoord {
    fn format(value: &f64) -> String {
        tick_label(*value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::coord::ranged1d::BoldPoints;

    fn reds(image: &Image, colour: [u8; 3]) -> usize {
        image.rgb.chunks(3).filter(|p| *p == colour).count()
    }

    #[test]
    fn ticks_are_decades_on_log_axes_and_labels_are_short() {
        let axis = AxisCoord::new(0.002..300.0, Scale::Log);
        let bold = |n| BoldPoints(n);
        assert_eq!(axis.key_points(bold(10)), vec![0.01, 0.1, 1.0, 10.0, 100.0]);
        assert_eq!(axis.key_points(bold(2)), vec![0.01, 10.0]);
        // Light points: 2..9 times each decade inside the range.
        let light = axis.key_points(20usize);
        assert_eq!(
            (light.len(), light[0], light[light.len() - 1]),
            (47, 0.002, 300.0)
        );
        let narrow = AxisCoord::new(0.3..40.0, Scale::Log);
        assert_eq!(
            narrow.key_points(bold(10)),
            vec![0.5, 1.0, 2.0, 5.0, 10.0, 20.0]
        );
        assert_eq!(tick_label(0.30000000000000004), "0.3");
        assert_eq!(tick_label(-2.5), "-2.5");
        assert_eq!(tick_label(1e-5), "1e-5");
        assert_eq!(tick_label(25000.0), "25000");
    }

    #[test]
    fn series_are_drawn_in_their_colours_and_text_is_written() {
        let red = [255, 0, 0];
        let chart = Chart::new("t", Axis::log("x (s)"), Axis::linear("y (m)"))
            .series(Series::line("a", vec![(1.0, 0.0), (100.0, 1.0)]).colour(red))
            .series(Series::points("b", vec![(10.0, 0.5), (-1.0, 0.5)]));
        let image = chart.to_image().unwrap();
        // A 2 px line across most of the plot (~550 px wide) and the legend's sample.
        let line = reds(&image, red);
        assert!(line > 600 && line < 2500, "{line}");
        assert!(reds(&image, PALETTE[1]) > 40, "the marker of b");
        let svg = chart.to_svg().unwrap();
        for text in ["\nx (s)\n", "\ny (m)\n", "\na\n", "\nb\n", "\nt\n"] {
            assert!(svg.contains(text), "{text}");
        }
        // One circle for the positive point, none for x = -1 on the log axis, one in the
        // legend.
        assert_eq!(svg.matches("<circle").count(), 2);
    }

    #[test]
    fn the_legend_goes_where_the_data_is_not() {
        let rising = Series::line("up", vec![(0.0, 0.0), (1.0, 1.0)]);
        let chart = Chart::new("t", Axis::linear("x"), Axis::linear("y")).series(rising);
        assert_eq!(chart.emptiest_corner(), Corner::UpperLeft);
        let falling = Series::line("down", vec![(0.0, 1.0), (1.0, 0.0)]);
        let chart = Chart::new("t", Axis::linear("x"), Axis::linear("y")).series(falling);
        assert_eq!(chart.emptiest_corner(), Corner::UpperRight);
    }

    #[test]
    fn a_file_name_without_png_or_svg_is_refused() {
        let chart = Chart::new("t", Axis::linear("x"), Axis::linear("y"));
        let e = chart.save(Path::new("chart.jpg")).unwrap_err();
        assert!(matches!(e, ChartError::Extension(_)), "{e}");
    }
}
