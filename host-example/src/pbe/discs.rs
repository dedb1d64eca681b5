//! The union of equal discs of radius `r` in the horizontal plane: about the differences of
//! two aggregates' projected sphere centres, the offsets at which, on straight vertical
//! paths, some sphere of one passes within `r - 2` of touching some sphere of the other
//! (`r = 2`: they overlap). Its exact area and uniform points in it.
//!
//! The area follows from Green's theorem, `A = (1/2) oint (x dy - y dx)`, along the part of
//! each circle that no other disc covers: on circle `c + r (cos t, sin t)` an arc
//! `[t1, t2]` contributes `(1/2) [r^2 (t2 - t1) + r c_x (sin t2 - sin t1) - r c_y (cos t2 - cos t1)]`;
//! a disc at distance `s < 2r` covers the arc of half-width `acos(s / 2r)` about its
//! direction.

use easd::random::Rng;
use nalgebra::Vector2;
use std::f64::consts::TAU;

/// Centres closer than this (in units of the radius) are one disc.
const COINCIDENT: f64 = 1e-12;

/// Equal discs of radius `radius` about `centres`.
pub struct DiscUnion {
    centres: Vec<Vector2<f64>>,
    radius: f64,
}

/// A point uniform in the disc of radius `r` about the origin.
pub fn in_disc(r: f64, rng: &mut Rng) -> Vector2<f64> {
    let (rho, phi) = (r * rng.uniform().sqrt(), TAU * rng.uniform());
    Vector2::new(rho * phi.cos(), rho * phi.sin())
}

impl DiscUnion {
    /// Discs of radius `radius > 0` about `centres` (at least one).
    pub fn new(centres: Vec<Vector2<f64>>, radius: f64) -> Self {
        assert!(!centres.is_empty() && radius > 0.0);
        Self { centres, radius }
    }

    /// Whether some disc holds `d`.
    pub fn contains(&self, d: &Vector2<f64>) -> bool {
        let r2 = self.radius * self.radius;
        self.centres.iter().any(|c| (d - c).norm_squared() < r2)
    }

    /// How many discs hold `d`.
    pub fn covering(&self, d: &Vector2<f64>) -> usize {
        let r2 = self.radius * self.radius;
        self.centres
            .iter()
            .filter(|c| (d - *c).norm_squared() < r2)
            .count()
    }

    /// A point uniform in the union: a point uniform in a disc chosen at random (density
    /// `count(d) / (n pi r^2)`), kept with probability `1 / count(d)`.
    pub fn uniform_point(&self, rng: &mut Rng) -> Vector2<f64> {
        loop {
            let d = self.centres[rng.below(self.centres.len())] + in_disc(self.radius, rng);
            // `max(1)`: a point drawn at the very rim of its own disc may round outside it.
            if rng.uniform() * (self.covering(&d).max(1) as f64) < 1.0 {
                return d;
            }
        }
    }

    /// The exact area of the union (module doc).
    pub fn area(&self) -> f64 {
        union_area(&self.centres, self.radius)
    }
}

/// The exact area of the union of the discs of radius `r` about `centres` (module doc), for
/// a radius without building its [`DiscUnion`].
pub fn union_area(centres: &[Vector2<f64>], r: f64) -> f64 {
    let mut sorted = centres.to_vec();
    sorted.sort_by(|a, b| a.x.total_cmp(&b.x));
    let mut twice_area = 0.0;
    let mut covered = Vec::new();
    'circles: for (i, c) in sorted.iter().enumerate() {
        covered.clear();
        // Only discs within 2r in x can meet this one (sorted by x).
        let first = sorted[..i].partition_point(|p| p.x <= c.x - 2.0 * r);
        for (j, p) in sorted.iter().enumerate().skip(first) {
            if p.x >= c.x + 2.0 * r {
                break;
            }
            let gap = p - c;
            let s = gap.norm();
            if j == i || s >= 2.0 * r {
                continue;
            }
            if s < COINCIDENT * r {
                if j < i {
                    continue 'circles; // the earlier copy stands for this disc
                }
                continue;
            }
            let (mid, half) = (gap.y.atan2(gap.x), (s / (2.0 * r)).acos());
            push_wrapped(&mut covered, mid - half, mid + half);
        }
        covered.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut arc = |t1: f64, t2: f64| {
            twice_area += r * r * (t2 - t1) + r * c.x * (t2.sin() - t1.sin())
                - r * c.y * (t2.cos() - t1.cos());
        };
        let mut reached = 0.0;
        for &(t1, t2) in &covered {
            if t1 > reached {
                arc(reached, t1);
            }
            reached = f64::max(reached, t2);
        }
        if reached < TAU {
            arc(reached, TAU);
        }
    }
    0.5 * twice_area
}

/// The angle interval `[t1, t2]` (width at most `pi`) as one or two intervals within `[0, 2 pi]`.
fn push_wrapped(intervals: &mut Vec<(f64, f64)>, t1: f64, t2: f64) {
    let (t1, t2) = (t1.rem_euclid(TAU), t1.rem_euclid(TAU) + (t2 - t1));
    if t2 <= TAU {
        intervals.push((t1, t2));
    } else {
        intervals.push((t1, TAU));
        intervals.push((0.0, t2 - TAU));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Two discs of radius `r` whose centres are `s <= 2r` apart overlap in a lens of area
    /// `2 r^2 acos(s / 2r) - (s / 2) sqrt(4 r^2 - s^2)`.
    fn lens(r: f64, s: f64) -> f64 {
        2.0 * r * r * (s / (2.0 * r)).acos() - 0.5 * s * (4.0 * r * r - s * s).sqrt()
    }

    #[test]
    fn one_disc_two_discs_and_copies_have_their_exact_areas() {
        let at = |x: f64, y: f64| Vector2::new(x, y);
        let one = DiscUnion::new(vec![at(0.3, -0.2)], 2.0);
        assert!((one.area() - 4.0 * PI).abs() < 1e-13);
        for s in [0.0, 1e-3, 0.5, 1.7, 3.2, 3.999, 4.0, 6.0] {
            let two = DiscUnion::new(vec![at(1.0, 1.0), at(1.0 + 0.6 * s, 1.0 - 0.8 * s)], 2.0);
            let exact = 8.0 * PI - if s < 4.0 { lens(2.0, s) } else { 0.0 };
            assert!(
                (two.area() - exact).abs() < 1e-12,
                "s = {s}: {} against {exact}",
                two.area()
            );
        }
        // Three copies of one disc and a fourth apart: two discs' area.
        let copies = DiscUnion::new(
            vec![at(0.0, 0.0), at(5.0, 0.0), at(0.0, 0.0), at(0.0, 0.0)],
            2.0,
        );
        assert!((copies.area() - 8.0 * PI).abs() < 1e-12);
    }

    #[test]
    fn the_area_of_many_discs_is_the_measure_of_the_points_they_cover() {
        // Twelve discs at random, crowded so that triple overlaps and holes occur: the
        // exact area against the grid cells of spacing h whose midpoints they cover
        // (`contains`, the proposal density's membership test, so a wrong one fails). Only
        // cells within h / sqrt 2 of the union's boundary can be miscounted, and that
        // boundary is part of the n circles, so the grid errs by under sqrt 2 h n 2 pi r.
        let mut rng = Rng::new(7);
        let centres: Vec<_> = (0..12)
            .map(|_| Vector2::new(6.0 * rng.uniform(), 6.0 * rng.uniform()))
            .collect();
        let union = DiscUnion::new(centres, 2.0);
        let h = 4e-3;
        let cells = (10.0 / h) as usize;
        let mut inside = 0usize;
        for i in 0..cells {
            for j in 0..cells {
                let d = Vector2::new(-2.0 + (i as f64 + 0.5) * h, -2.0 + (j as f64 + 0.5) * h);
                inside += usize::from(union.contains(&d));
            }
        }
        let grid = inside as f64 * h * h;
        let area = union.area();
        let bound = 2f64.sqrt() * h * 12.0 * TAU * 2.0;
        assert!(
            (area - grid).abs() < bound,
            "exact {area}, grid {grid}, bound {bound}"
        );
    }

    #[test]
    fn uniform_points_fill_the_union_evenly() {
        // Two discs 2 apart: the lens holds lens / A of the union; 40 000 points put a
        // binomial share there whose standard deviation is under 0.25 %: 1 % is four of them.
        let union = DiscUnion::new(vec![Vector2::new(0.0, 0.0), Vector2::new(2.0, 0.0)], 2.0);
        let share = lens(2.0, 2.0) / union.area();
        let mut rng = Rng::new(11);
        let n = 40_000;
        let in_lens = (0..n)
            .filter(|_| union.covering(&union.uniform_point(&mut rng)) == 2)
            .count();
        let measured = in_lens as f64 / n as f64;
        assert!(
            (measured - share).abs() < 1e-2,
            "lens share {measured} against {share}"
        );
    }
}
