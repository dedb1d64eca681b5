//! Line and scatter plots on linear or logarithmic axes as an RGB [`Image`] (encode with
//! [`Image::write_png`]): a frame, grid lines at "nice" ticks labelled with a built-in
//! 3x5 pixel digit font, and the series as lines and/or square markers. Titles, axis names
//! and legends belong in the caption of the document that shows the figure.

use super::depth_view::Image;

/// One series.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// `(x, y)` points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// RGB colour.
    pub colour: [u8; 3],
    /// Join the points with a line.
    pub line: bool,
    /// Half-width of a square marker at every point, pixels (0: none).
    pub marker: usize,
}

/// Axis scaling.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Linear.
    Linear,
    /// Base-10 logarithmic (non-positive values are left out).
    Log,
}

/// 3x5 glyphs of `0-9 . - e`, one row of 3 bits per line, top to bottom.
fn glyph(c: char) -> Option<[u8; 5]> {
    Some(match c {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        '.' => [0, 0, 0, 0, 2],
        '-' => [0, 0, 7, 0, 0],
        'e' => [0, 7, 7, 4, 7],
        _ => return None,
    })
}

struct Canvas {
    image: Image,
}

impl Canvas {
    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        let (w, h) = (self.image.width as i64, self.image.height as i64);
        if (0..w).contains(&x) && (0..h).contains(&y) {
            let k = 3 * (y * w + x) as usize;
            self.image.rgb[k..k + 3].copy_from_slice(&c);
        }
    }

    /// A line by Bresenham's algorithm.
    fn line(&mut self, (x0, y0): (i64, i64), (x1, y1): (i64, i64), c: [u8; 3]) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = ((x1 - x0).signum(), (y1 - y0).signum());
        let (mut x, mut y, mut err) = (x0, y0, dx + dy);
        for _ in 0..=(dx - dy) {
            self.put(x, y, c);
            if x == x1 && y == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    /// Text at 2x scale with its top-left corner at `(x, y)`.
    fn text(&mut self, x: i64, y: i64, s: &str) {
        for (k, ch) in s.chars().enumerate() {
            let Some(rows) = glyph(ch) else { continue };
            for (r, bits) in rows.iter().enumerate() {
                for col in 0..3 {
                    if bits >> (2 - col) & 1 == 1 {
                        for (px, py) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                            self.put(
                                x + 8 * k as i64 + 2 * col + px,
                                y + 2 * r as i64 + py,
                                [0; 3],
                            );
                        }
                    }
                }
            }
        }
    }
}

/// Tick positions for `[lo, hi]` (in axis units: values, or log10 of them).
fn ticks(lo: f64, hi: f64, scale: Scale) -> Vec<f64> {
    if scale == Scale::Log {
        return (lo.ceil() as i64..=hi.floor() as i64)
            .map(|e| e as f64)
            .collect();
    }
    let raw = (hi - lo) / 5.0;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * magnitude);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

fn label(value: f64, scale: Scale) -> String {
    match scale {
        Scale::Log => format!("1e{}", value as i64),
        Scale::Linear if value.abs() < 1e-12 => "0".into(),
        Scale::Linear => {
            let s = format!("{value:.3}");
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        }
    }
}

/// The plot of `lines` on a `width x height` image with axes `scales` (x, y). Ranges
/// cover the data (log axes: whole decades).
pub fn line_plot(lines: &[Line], scales: (Scale, Scale), width: usize, height: usize) -> Image {
    let (width, height) = (width.max(120), height.max(100));
    let mut canvas = Canvas {
        image: Image {
            width,
            height,
            rgb: vec![255; 3 * width * height],
        },
    };
    let axis = |v: f64, s: Scale| match s {
        Scale::Linear => Some(v),
        Scale::Log if v > 0.0 => Some(v.log10()),
        Scale::Log => None,
    };
    let points: Vec<Vec<(f64, f64)>> = lines
        .iter()
        .map(|l| {
            l.points
                .iter()
                .filter_map(|&(x, y)| Some((axis(x, scales.0)?, axis(y, scales.1)?)))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect()
        })
        .collect();
    let range = |f: fn(&(f64, f64)) -> f64, s: Scale| {
        let all = points.iter().flatten();
        let lo = all.clone().map(f).fold(f64::INFINITY, f64::min);
        let hi = all.map(f).fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = match (lo.is_finite(), hi > lo) {
            (true, true) => (lo, hi),
            (true, false) => (lo - 1.0, lo + 1.0),
            _ => (0.0, 1.0),
        };
        match s {
            Scale::Log => (lo.floor(), hi.ceil().max(lo.floor() + 1.0)),
            Scale::Linear => (lo - 0.03 * (hi - lo), hi + 0.03 * (hi - lo)),
        }
    };
    let (x0, x1) = range(|p| p.0, scales.0);
    let (y0, y1) = range(|p| p.1, scales.1);
    let (left, right, top, bottom) = (70i64, 15i64, 15i64, 35i64);
    let (w, h) = (width as i64, height as i64);
    let px = |x: f64| left + ((x - x0) / (x1 - x0) * (w - left - right) as f64).round() as i64;
    let py =
        |y: f64| h - bottom - ((y - y0) / (y1 - y0) * (h - top - bottom) as f64).round() as i64;
    let grey = [220, 220, 220];
    for t in ticks(x0, x1, scales.0) {
        canvas.line((px(t), top), (px(t), h - bottom), grey);
        let text = label(t, scales.0);
        canvas.text(px(t) - 4 * text.len() as i64, h - bottom + 8, &text);
    }
    for t in ticks(y0, y1, scales.1) {
        canvas.line((left, py(t)), (w - right, py(t)), grey);
        let text = label(t, scales.1);
        canvas.text(left - 8 - 8 * text.len() as i64, py(t) - 5, &text);
    }
    let black = [0, 0, 0];
    for (a, b) in [
        ((left, top), (w - right, top)),
        ((w - right, top), (w - right, h - bottom)),
        ((w - right, h - bottom), (left, h - bottom)),
        ((left, h - bottom), (left, top)),
    ] {
        canvas.line(a, b, black);
    }
    for (l, pts) in lines.iter().zip(&points) {
        let pixels: Vec<(i64, i64)> = pts.iter().map(|&(x, y)| (px(x), py(y))).collect();
        if l.line {
            for pair in pixels.windows(2) {
                canvas.line(pair[0], pair[1], l.colour);
            }
        }
        let m = l.marker as i64;
        for &(x, y) in &pixels {
            for dy in -m..=m {
                for dx in -m..=m {
                    if m > 0 {
                        canvas.put(x + dx, y + dy, l.colour);
                    }
                }
            }
        }
    }
    canvas.image
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_land_on_their_pixels_and_ticks_are_nice() {
        let red = [255, 0, 0];
        let plot = line_plot(
            &[Line {
                points: vec![(0.0, 0.0), (1.0, 1.0)],
                colour: red,
                line: true,
                marker: 2,
            }],
            (Scale::Linear, Scale::Linear),
            300,
            200,
        );
        assert_eq!(plot.rgb.len(), 3 * 300 * 200);
        let reds = plot.rgb.chunks(3).filter(|c| *c == red).count();
        // A diagonal across the frame plus two 5x5 markers.
        assert!(reds > 150 && reds < 400, "{reds}");
        let t = ticks(0.0, 1.0, Scale::Linear);
        assert_eq!(t.len(), 6);
        assert!((t[5] - 1.0).abs() < 1e-12 && (t[1] - 0.2).abs() < 1e-12);
        assert_eq!(ticks(-2.3, 1.0, Scale::Log), vec![-2.0, -1.0, 0.0, 1.0]);
        assert_eq!(label(0.5, Scale::Linear), "0.5");
        assert_eq!(label(-3.0, Scale::Log), "1e-3");
    }
}
