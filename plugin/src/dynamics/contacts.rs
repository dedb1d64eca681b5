//! Surface gaps between spheres of different bodies, and where a step might cross the
//! contact distance between its end points.
//!
//! Gaps are `|x_i - x_j| - 2` (units of `a`). Body pairs whose bounding spheres are
//! farther apart than the distance of interest are skipped (a bounding sphere holds every
//! sphere surface of its body, so no closer pair is missed).
//!
//! In a periodic cell each body is whole (its spheres at `x_b + Q_b d`, never split by the
//! boundary) and the gap of two bodies is that of the nearest of their images: body `b` is
//! moved by the lattice vector `n` that takes the centre displacement `x_b - x_a` to its
//! minimum image, and by the 26 neighbouring vectors `n + (i L_x, j L_y, k L_z)`,
//! `i, j, k in {-1, 0, 1}`, each tried when its bounding spheres come within the distance
//! of interest. Any image with surfaces that close has a centre distance of at most
//! `r_a + r_b + within`; the 27 candidates hold every image with centre distance below
//! `3 L_min / 2` (a component of the minimum image is at most `L_k / 2`, so any other image
//! left out has a component of at least `3 L_k / 2`), so for bodies with
//! `r_a + r_b + within < 3 L_min / 2` none is missed: the cell check of `dynamics/cell.rs`
//! keeps every bounding radius below `L_min / 2`.

use super::lie::{Pose, Twist};
use crate::geometry::point_pairs_within;
use crate::periodic::{later_neighbours, PeriodicCell};
use nalgebra::Vector3;

/// The closest spheres of two bodies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PairGap {
    /// Body indices, `a < b`.
    pub bodies: (usize, usize),
    /// Sphere indices within each body.
    pub spheres: (usize, usize),
    /// Surface gap, units of `a`.
    pub gap: f64,
    /// The lattice vector that moves body `b` to the image nearest body `a` (zero in free
    /// space).
    pub shift: Vector3<f64>,
}

/// Sphere centres of each body and the body's reference point, at one instant.
pub(crate) struct Snapshot {
    /// Sphere centres, per body.
    pub spheres: Vec<Vec<Vector3<f64>>>,
    /// Reference points.
    pub centres: Vec<Vector3<f64>>,
    /// The periodic cell, if any.
    pub cell: Option<PeriodicCell>,
}

impl Snapshot {
    /// World sphere centres of bodies with body-frame `offsets` at `poses`, in free space
    /// (`cell = None`) or a periodic cell.
    pub fn at(offsets: &[&[Vector3<f64>]], poses: &[Pose], cell: Option<PeriodicCell>) -> Self {
        Self {
            spheres: offsets
                .iter()
                .zip(poses)
                .map(|(d, p)| d.iter().map(|d| p.x + p.q * d).collect())
                .collect(),
            centres: poses.iter().map(|p| p.x).collect(),
            cell,
        }
    }

    /// The lattice vectors to try for body `b` against body `a` (see the module doc).
    fn image_shifts(&self, a: usize, b: usize) -> Vec<Vector3<f64>> {
        let Some(cell) = &self.cell else {
            return vec![Vector3::zeros()];
        };
        let d = self.centres[b] - self.centres[a];
        let base = cell.minimum_image(&d) - d;
        let l = cell.sides();
        let mut out = Vec::with_capacity(27);
        for i in -1..=1 {
            for j in -1..=1 {
                for k in -1..=1 {
                    let n = Vector3::new(i as f64 * l.x, j as f64 * l.y, k as f64 * l.z);
                    out.push(base + n);
                }
            }
        }
        out
    }

    /// Cubic Hermite interpolation at step fraction `theta` of every sphere centre between
    /// the step's ends, from the end positions and sphere velocities
    /// `u = V + W x (p - x)` (times the step `h`).
    pub fn hermite(
        start: &Snapshot,
        end: &Snapshot,
        twists: (&[Twist], &[Twist]),
        h: f64,
        theta: f64,
    ) -> Self {
        let t = theta;
        let (h00, h10) = (
            2.0 * t * t * t - 3.0 * t * t + 1.0,
            t * t * t - 2.0 * t * t + t,
        );
        let (h01, h11) = (-2.0 * t * t * t + 3.0 * t * t, t * t * t - t * t);
        let blend = |p0: Vector3<f64>, u0: Vector3<f64>, p1: Vector3<f64>, u1: Vector3<f64>| {
            p0 * h00 + u0 * (h10 * h) + p1 * h01 + u1 * (h11 * h)
        };
        let spheres = (0..start.spheres.len())
            .map(|b| {
                let (c0, c1) = (start.centres[b], end.centres[b]);
                let (k0, k1) = (twists.0[b], twists.1[b]);
                start.spheres[b]
                    .iter()
                    .zip(&end.spheres[b])
                    .map(|(&p0, &p1)| {
                        let u0 = k0.v + k0.w.cross(&(p0 - c0));
                        let u1 = k1.v + k1.w.cross(&(p1 - c1));
                        blend(p0, u0, p1, u1)
                    })
                    .collect()
            })
            .collect();
        let centres = (0..start.centres.len())
            .map(|b| {
                blend(
                    start.centres[b],
                    twists.0[b].v,
                    end.centres[b],
                    twists.1[b].v,
                )
            })
            .collect();
        Self {
            spheres,
            centres,
            cell: start.cell,
        }
    }

    /// For every body pair whose surfaces may lie within `within`, its closest spheres
    /// (in a periodic cell: of the nearest images, with the lattice shift of body `b`).
    /// `radii[b]`: the bounding radius of body `b` about its reference point. Exact for
    /// Hermite snapshots too as long as their spheres stay within the bounding radius,
    /// which holds to `O(h^4)`; the caller re-integrates before acting on a sample.
    ///
    /// The body pairs tried are those whose reference points are closer than
    /// `2 max(radii) + within` (a cell list of the reference points, in a cell by minimum
    /// image), a superset of those whose bounding spheres come within `within`, so the work
    /// grows as the number of bodies, not its square; `within = inf` tries every pair.
    pub fn pair_gaps(&self, radii: &[f64], within: f64) -> Vec<PairGap> {
        self.candidates(radii, within)
            .into_iter()
            .filter_map(|(a, b)| self.closest_spheres((a, b), radii, within))
            .collect()
    }

    /// The closest spheres of bodies `a < b` over the images whose bounding spheres come
    /// within `within` (`None` if none does).
    fn closest_spheres(
        &self,
        (a, b): (usize, usize),
        radii: &[f64],
        within: f64,
    ) -> Option<PairGap> {
        let mut best: Option<PairGap> = None;
        for shift in self.image_shifts(a, b) {
            let d = self.centres[b] + shift - self.centres[a];
            if d.norm() - radii[a] - radii[b] > within {
                continue;
            }
            for (i, pi) in self.spheres[a].iter().enumerate() {
                for (j, pj) in self.spheres[b].iter().enumerate() {
                    let gap = (pj + shift - pi).norm() - 2.0;
                    if best.is_none_or(|g| gap < g.gap) {
                        best = Some(PairGap {
                            bodies: (a, b),
                            spheres: (i, j),
                            gap,
                            shift,
                        });
                    }
                }
            }
        }
        best
    }

    /// The body pairs `(a, b)`, `a < b`, ascending, that [`Self::pair_gaps`] tries.
    fn candidates(&self, radii: &[f64], within: f64) -> Vec<(usize, usize)> {
        candidate_pairs(&self.centres, self.cell.as_ref(), radii, within)
    }

    /// The closest body pair among those `keep` accepts, over every pair: the search
    /// widens `within` (by 4 at a time, from the largest bounding radius) until the best
    /// gap found is at most `within`, since a pair left out has a gap above it, or until
    /// every pair was tried. `None` when `keep` accepts no pair.
    pub fn closest_where(&self, radii: &[f64], keep: impl Fn(&PairGap) -> bool) -> Option<PairGap> {
        let largest = radii.iter().fold(1.0, |m: f64, &r| m.max(r));
        // Beyond this every pair is tried anyway: the centres' extent (in a cell, its
        // diagonal) plus both bounding radii.
        let extent = match &self.cell {
            Some(cell) => cell.sides().norm(),
            None => {
                let (lo, hi) = self.centres.iter().fold(
                    (
                        Vector3::repeat(f64::INFINITY),
                        Vector3::repeat(f64::NEG_INFINITY),
                    ),
                    |(lo, hi), c| (lo.inf(c), hi.sup(c)),
                );
                (hi - lo).norm()
            }
        };
        let mut within = largest;
        loop {
            let all = !extent.is_finite() || within > extent + 2.0 * largest;
            let best = self
                .pair_gaps(radii, if all { f64::INFINITY } else { within })
                .into_iter()
                .filter(|g| keep(g))
                .min_by(|x, y| x.gap.total_cmp(&y.gap));
            if all || best.is_some_and(|g| g.gap <= within) {
                return best;
            }
            within *= 4.0;
        }
    }
}

/// The body pairs `(a, b)`, `a < b`, ascending, whose reference points `centres` are closer
/// than `2 max(radii) + within` (in a cell by minimum image): a cell list, every pair when
/// that reach is infinite.
fn candidate_pairs(
    centres: &[Vector3<f64>],
    cell: Option<&PeriodicCell>,
    radii: &[f64],
    within: f64,
) -> Vec<(usize, usize)> {
    let n = centres.len();
    let reach = 2.0 * radii.iter().fold(0.0, |m: f64, &r| m.max(r)) + within;
    if !reach.is_finite() {
        return (0..n)
            .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
            .collect();
    }
    match cell {
        None => point_pairs_within(centres, reach, reach.max(1.0)),
        Some(cell) => {
            let mut pairs: Vec<(usize, usize)> = later_neighbours(cell, centres, reach)
                .into_iter()
                .enumerate()
                .flat_map(|(a, list)| list.into_iter().map(move |b| (a, b)))
                .collect();
            pairs.sort_unstable();
            pairs
        }
    }
}

/// Whether two bodies may come within `within` of each other during a step of `h` from the
/// reference points `start` to `end`, moving with `twists` at its ends, along the paths of
/// [`Snapshot::hermite`]. Body `b`'s interpolated point stays within
/// `travel_b = |x_b(1) - x_b(0)| + (4/27) h (|V_b(0)| + |V_b(1)|)` of its start (the
/// interpolant minus `x_b(0)` is `h01 (x_b(1) - x_b(0)) + h10 h V_b(0) + h11 h V_b(1)`, with
/// `|h01| <= 1` and `|h10|, |h11| <= 4/27` on `[0, 1]`), so when `false` no pair passes the
/// bounding-sphere test of [`Snapshot::pair_gaps`] at any point of the step: every
/// interpolated snapshot is clear. In a cell the distance is the minimum image (a distance
/// on the torus, so the same bound holds).
pub(crate) fn may_close_within(
    start: &[Vector3<f64>],
    end: &[Vector3<f64>],
    twists: (&[Twist], &[Twist]),
    h: f64,
    radii: &[f64],
    within: f64,
    cell: Option<&PeriodicCell>,
) -> bool {
    let grown: Vec<f64> = (0..start.len())
        .map(|b| {
            let travel = (end[b] - start[b]).norm()
                + 4.0 / 27.0 * h * (twists.0[b].v.norm() + twists.1[b].v.norm());
            radii[b] + travel
        })
        .collect();
    candidate_pairs(start, cell, &grown, within)
        .into_iter()
        .any(|(a, b)| {
            let d = start[b] - start[a];
            let d = cell.map_or(d, |c| c.minimum_image(&d));
            // A NaN travel counts as possibly close.
            let gap = d.norm() - grown[a] - grown[b];
            gap.is_nan() || gap <= within
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    #[test]
    fn hermite_is_exact_for_uniform_translation_and_gaps_match_brute_force() {
        let offsets = [Vector3::zeros(), Vector3::new(2.0, 0.0, 0.0)];
        let o: Vec<&[Vector3<f64>]> = vec![&offsets, &offsets];
        let p0 = [
            Pose {
                x: Vector3::zeros(),
                q: UnitQuaternion::identity(),
            },
            Pose {
                x: Vector3::new(0.5, 3.0, 0.0),
                q: UnitQuaternion::identity(),
            },
        ];
        let k = [
            Twist {
                v: Vector3::zeros(),
                w: Vector3::zeros(),
            },
            Twist {
                v: Vector3::new(0.0, -1.0, 0.0),
                w: Vector3::zeros(),
            },
        ];
        let h = 0.8;
        let mut p1 = p0;
        p1[1].x += k[1].v * h;
        let (s0, s1) = (Snapshot::at(&o, &p0, None), Snapshot::at(&o, &p1, None));
        let mid = Snapshot::hermite(&s0, &s1, (&k, &k), h, 0.5);
        let gaps = mid.pair_gaps(&[3.0, 3.0], 1.0);
        // Body 1 at y = 2.6: closest pair (0, 0) or (1, 1), centre distance sqrt(0.25 + 6.76).
        let want = (0.25f64 + 2.6 * 2.6).sqrt() - 2.0;
        assert_eq!(gaps.len(), 1);
        assert!((gaps[0].gap - want).abs() < 1e-14, "{:?}", gaps[0]);
        assert!(mid.pair_gaps(&[3.0, 3.0], -10.0).is_empty());
    }

    #[test]
    fn a_step_said_clear_has_no_pair_within_reach_anywhere_on_its_path() {
        // Six random trimers with random twists over steps of random length, in free
        // space and in a cell. On a fine grid of the step's Hermite path, the smallest
        // bounding-sphere gap of any pair is g_min; at a distance just above it some
        // interpolated snapshot has a pair within reach, so may_close_within must not say
        // the step is clear. Counted: the steps where the start alone is clear at that
        // distance (a bound without the travel would fail those), and the steps the bound
        // does call clear at a distance of 3 a below g_min.
        let mut rng = crate::random::Rng::new(5);
        let offsets = [
            Vector3::zeros(),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(2.0, 2.0, 0.0),
        ];
        let o: Vec<&[Vector3<f64>]> = vec![&offsets; 6];
        let radii = vec![1.0 + 8f64.sqrt(); 6];
        let twist = |rng: &mut crate::random::Rng| Twist {
            v: rng.unit_vector() * 4.0 * rng.uniform(),
            w: rng.unit_vector() * 0.5 * rng.uniform(),
        };
        let (mut moved, mut clear) = (0, 0);
        for trial in 0..60 {
            let cell = (trial % 2 == 1).then(|| PeriodicCell::cubic(40.0).unwrap());
            let p0: Vec<Pose> = (0..6)
                .map(|_| Pose {
                    x: Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 40.0,
                    q: UnitQuaternion::from_scaled_axis(rng.unit_vector() * rng.uniform()),
                })
                .collect();
            let k0: Vec<Twist> = (0..6).map(|_| twist(&mut rng)).collect();
            let k1: Vec<Twist> = (0..6).map(|_| twist(&mut rng)).collect();
            let h = 2.0 * rng.uniform();
            let p1: Vec<Pose> = p0
                .iter()
                .zip(&k0)
                .map(|(p, k)| Pose {
                    x: p.x + (k.v + k1[0].v) * (0.5 * h),
                    q: UnitQuaternion::from_scaled_axis(k.w * h) * p.q,
                })
                .collect();
            let (s0, s1) = (Snapshot::at(&o, &p0, cell), Snapshot::at(&o, &p1, cell));
            let bounding_gap = |s: &Snapshot| {
                let mut g = f64::INFINITY;
                for a in 0..6 {
                    for b in a + 1..6 {
                        let d = s.centres[b] - s.centres[a];
                        let d = cell.map_or(d, |c| c.minimum_image(&d));
                        g = g.min(d.norm() - radii[a] - radii[b]);
                    }
                }
                g
            };
            let path: Vec<Snapshot> = (0..=64)
                .map(|i| Snapshot::hermite(&s0, &s1, (&k0, &k1), h, i as f64 / 64.0))
                .collect();
            let g_min = path.iter().map(bounding_gap).fold(f64::INFINITY, f64::min);
            let centres = |p: &[Pose]| p.iter().map(|p| p.x).collect::<Vec<_>>();
            let (c0, c1) = (centres(&p0), centres(&p1));
            let says = |within: f64| {
                may_close_within(&c0, &c1, (&k0, &k1), h, &radii, within, cell.as_ref())
            };
            let within = g_min + 1e-3;
            assert!(
                path.iter().any(|s| !s.pair_gaps(&radii, within).is_empty()),
                "trial {trial}"
            );
            assert!(says(within), "trial {trial}: clear at {within}");
            moved += usize::from(bounding_gap(&s0) > within);
            clear += usize::from(!says(g_min - 3.0));
        }
        assert!(moved >= 10 && clear >= 10, "{moved} moved, {clear} clear");
    }

    /// What `pair_gaps` must give: every body pair tried (no cell list), the images
    /// within `within` of each.
    fn brute_force(s: &Snapshot, radii: &[f64], within: f64) -> Vec<PairGap> {
        let n = s.centres.len();
        (0..n)
            .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
            .filter_map(|pair| s.closest_spheres(pair, radii, within))
            .collect()
    }

    #[test]
    fn the_cell_list_finds_every_pair_that_brute_force_finds() {
        // 60 random trimers (bent, random orientations) spread over a region of side 40
        // (free space) or in a cell of side 40 (their images across the boundary too):
        // pair_gaps at several distances lists exactly the pairs that trying every body
        // pair gives, and the closest pair (all pairs, or only those touching body 0) is
        // theirs, bit for bit (the same arithmetic on the same spheres).
        let mut rng = crate::random::Rng::new(11);
        let offsets = [
            Vector3::zeros(),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(2.0, 2.0, 0.0),
        ];
        let o: Vec<&[Vector3<f64>]> = vec![&offsets; 60];
        let poses: Vec<Pose> = (0..60)
            .map(|_| Pose {
                x: Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 40.0,
                q: UnitQuaternion::from_scaled_axis(rng.unit_vector() * 3.0 * rng.uniform()),
            })
            .collect();
        let radii = vec![4.0; 60];
        for cell in [None, Some(PeriodicCell::cubic(40.0).unwrap())] {
            let s = Snapshot::at(&o, &poses, cell);
            let all = brute_force(&s, &radii, f64::INFINITY);
            for within in [0.0, 0.5, 3.0, 12.0] {
                let want = brute_force(&s, &radii, within);
                assert!(
                    !want.is_empty() && want.len() < all.len(),
                    "{within}: a real test"
                );
                let got = s.pair_gaps(&radii, within);
                let bodies = |v: &[PairGap]| v.iter().map(|g| g.bodies).collect::<Vec<_>>();
                assert_eq!(
                    bodies(&got),
                    bodies(&want),
                    "within {within}, cell {cell:?}"
                );
                for (g, w) in got.iter().zip(&want) {
                    assert_eq!(g.gap, w.gap);
                }
            }
            let min = |v: &[PairGap]| v.iter().copied().min_by(|x, y| x.gap.total_cmp(&y.gap));
            assert_eq!(s.closest_where(&radii, |_| true), min(&all));
            let of_zero: Vec<PairGap> = all.iter().filter(|g| g.bodies.0 == 0).copied().collect();
            assert_eq!(s.closest_where(&radii, |g| g.bodies.0 == 0), min(&of_zero));
            assert_eq!(s.closest_where(&radii, |_| false), None);
        }
    }
}
