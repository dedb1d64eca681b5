//! Horizontal offsets of a trajectory sample, drawn by defensive importance sampling
//! (Hesterberg, Technometrics 37, 185, 1995): a quarter of the samples uniform over the
//! disc `|d| < R_s` that holds every grazing straight path, the rest uniform over the
//! region where the pair's spheres pass within one radius of touching on straight paths.
//!
//! With projections `p_k` (lower) and `q_l` (upper) of the sphere centres on the horizontal
//! plane, about each centroid, spheres `k` and `l` overlap on straight vertical paths when
//! `|d - (p_k - q_l)| < 2`; the union of these discs is the straight-path region `G`
//! ([`super::discs`]). Hits also fall outside it, within about one radius: the members
//! drift and turn on their helices during the approach and deflect each other (in a probe
//! of 1 536 trajectories, pairs of 2 to 16 spheres, 11-37 % of each efficiency came from
//! offsets outside `G`, 0-12 % from outside the discs grown to radius 3). So the proposal
//! region `P` is the union of the discs of radius [`PROPOSAL_RADIUS`] about the same
//! centres, of exact area `A_P`, and the sampling density
//! `f(d) = 1/4 u(d) + 3/4 1{d in P} / A_P`, `u = 1{|d| < R_s} / (pi R_s^2)`.
//! Taking the two components in fixed turns (one uniform sample in four) keeps the
//! estimator `E[hit / f]` unbiased (deterministic mixture) for any region `P`; `P` only
//! sets its variance. Every offset in `P` weighs the same, so the estimator's spread is
//! little more than the binomial one of hits in `P` (a mixture over the discs instead
//! weighs a hit where many discs overlap several times less than one at the rim). Small
//! aggregates meeting large ones hit only near the large one's spheres (efficiencies of a
//! few per cent), which `P` holds.

use super::discs::{in_disc, union_area, DiscUnion};
use easd::random::Rng;
use nalgebra::{Vector2, Vector3};
use std::f64::consts::PI;

/// Radius of the proposal discs, `a`: the contact distance 2 of straight paths grown by one
/// monomer radius (module doc).
pub const PROPOSAL_RADIUS: f64 = 3.0;

/// The sampling density of one pair of placed aggregates.
pub struct Offsets {
    /// The proposal region `P`.
    proposal: DiscUnion,
    /// `A_P`, `a^2`.
    proposal_area: f64,
    /// The area of the straight-path region `G`, `a^2`.
    straight_path_area: f64,
    /// `R_s`, the sum of the collision radii.
    reach: f64,
}

/// The horizontal projection `(x, z)`.
fn horizontal(p: &Vector3<f64>) -> Vector2<f64> {
    Vector2::new(p.x, p.z)
}

impl Offsets {
    /// For the lower and upper aggregates' sphere centres about their centroids.
    pub fn new(lower: &[Vector3<f64>], upper: &[Vector3<f64>], reach: f64) -> Self {
        let centres: Vec<_> = lower
            .iter()
            .flat_map(|p| upper.iter().map(move |q| horizontal(p) - horizontal(q)))
            .collect();
        let straight_path_area = union_area(&centres, 2.0);
        let proposal = DiscUnion::new(centres, PROPOSAL_RADIUS);
        Self {
            proposal_area: proposal.area(),
            proposal,
            straight_path_area,
            reach,
        }
    }

    /// Sample `s`: uniform in the disc when `s` is a multiple of 4, else uniform in `P`.
    pub fn draw(&self, s: usize, rng: &mut Rng) -> Vector2<f64> {
        if s % 4 == 0 {
            in_disc(self.reach, rng)
        } else {
            self.proposal.uniform_point(rng)
        }
    }

    /// The area of offsets whose straight vertical paths touch (of `G`), `a^2`.
    pub fn straight_path_area(&self) -> f64 {
        self.straight_path_area
    }

    /// The sampling density `f(d)` (module doc), per unit area (`a^-2`).
    pub fn density(&self, d: &Vector2<f64>) -> f64 {
        let uniform = if d.norm() < self.reach {
            1.0 / (PI * self.reach * self.reach)
        } else {
            0.0
        };
        let proposed = if self.proposal.contains(d) {
            1.0 / self.proposal_area
        } else {
            0.0
        };
        0.25 * uniform + 0.75 * proposed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two touching doublets, crossed, with `R_s = 6`.
    fn doublets() -> Offsets {
        let lower = [Vector3::new(-1.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0)];
        let upper = [Vector3::new(0.0, 0.0, -1.0), Vector3::new(0.0, 0.0, 1.0)];
        Offsets::new(&lower, &upper, 6.0)
    }

    #[test]
    fn the_density_integrates_to_one_over_the_disc() {
        // A midpoint-rule integral of f over the square holding its support (the disc of
        // R_s = 6 and P, whose centres lie within sqrt 2 of the origin).
        let offsets = doublets();
        let h = 0.02;
        let cells = (12.0 / h) as i32;
        let mut total = 0.0;
        for i in 0..cells {
            for j in 0..cells {
                let d = Vector2::new(-6.0 + (i as f64 + 0.5) * h, -6.0 + (j as f64 + 0.5) * h);
                total += offsets.density(&d) * h * h;
            }
        }
        // The disc edges are resolved to about h / R_s: 1% is well above that error.
        assert!((total - 1.0).abs() < 1e-2, "integral {total}");
    }

    #[test]
    fn weighted_draws_measure_any_hit_region_without_bias() {
        // The estimator mean(hit / f) over the draws in their fixed turns is the area of
        // the hit region, whatever it is: here a disc of radius 1 half inside P and a ring
        // sector near the rim of the uniform disc, outside P (area pi + (6^2 - 5.5^2) pi / 4).
        // 200 000 draws: the sample's own standard error, and 4 of it as the tolerance.
        let offsets = doublets();
        let hit = |d: &Vector2<f64>| {
            (d - Vector2::new(4.0, 1.0)).norm() < 1.0
                || (d.norm() > 5.5 && d.norm() < 6.0 && d.x < 0.0 && d.y < 0.0)
        };
        let exact = PI + (36.0 - 30.25) * PI / 4.0;
        let mut rng = Rng::new(3);
        let weights: Vec<f64> = (0..200_000)
            .map(|s| {
                let d = offsets.draw(s, &mut rng);
                if hit(&d) {
                    1.0 / offsets.density(&d)
                } else {
                    0.0
                }
            })
            .collect();
        let n = weights.len() as f64;
        let mean = weights.iter().sum::<f64>() / n;
        let var = weights.iter().map(|w| (w - mean).powi(2)).sum::<f64>() / (n - 1.0);
        let error = (var / n).sqrt();
        assert!(
            (mean - exact).abs() < 4.0 * error,
            "area {mean} +- {error} against {exact}"
        );
        assert!(error < 0.02 * exact, "the test resolves 2 %: {error}");
    }
}
