//! A validated set of equal spheres grouped into rigid bodies.

use nalgebra::Vector3;

/// How far (in units of `a`) two spheres of the same rigid body may overlap and still be
/// treated as touching: generators place contacts at centre distance `2a` up to rounding.
pub const INTRA_BODY_OVERLAP_TOLERANCE: f64 = 1e-6;

/// Why a set of spheres is not a valid scene.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// The scene holds no sphere.
    #[error("the scene has no spheres")]
    Empty,
    /// A coordinate is NaN or infinite.
    #[error("sphere {sphere} has a non-finite coordinate")]
    NonFinite {
        /// Index of the sphere (0-based, in input order).
        sphere: usize,
    },
    /// The body labels and positions have different lengths.
    #[error("{positions} positions but {labels} body labels")]
    LabelCount {
        /// Number of positions.
        positions: usize,
        /// Number of body labels.
        labels: usize,
    },
    /// Two spheres of different bodies overlap or touch (surface gap `<= 0`).
    #[error(
        "spheres {i} and {j} of different bodies overlap: surface gap {gap:.6e} a (must be > 0)"
    )]
    Overlap {
        /// First sphere (0-based).
        i: usize,
        /// Second sphere (0-based).
        j: usize,
        /// Surface gap `|x_i - x_j| - 2` in units of `a` (negative: overlap).
        gap: f64,
    },
    /// Two spheres of one body overlap by more than [`INTRA_BODY_OVERLAP_TOLERANCE`].
    #[error(
        "spheres {i} and {j} of one body overlap: surface gap {gap:.6e} a (sintered spheres are not supported)"
    )]
    IntraBodyOverlap {
        /// First sphere (0-based).
        i: usize,
        /// Second sphere (0-based).
        j: usize,
        /// Surface gap in units of `a`.
        gap: f64,
    },
}

/// Equal spheres (radius 1) with centres `positions` and a rigid body per sphere.
///
/// Bodies are numbered `0..n_bodies()` in increasing order of the caller's labels, so the
/// rows of every body-level matrix follow the labels' order.
#[derive(Debug, Clone)]
pub struct Configuration {
    positions: Vec<Vector3<f64>>,
    body_of: Vec<usize>,
    body_labels: Vec<i64>,
}

impl Configuration {
    /// Validates the spheres: finite, at least one, no overlap between spheres of different
    /// bodies, and none inside a body beyond [`INTRA_BODY_OVERLAP_TOLERANCE`].
    /// Overlaps are found with an `O(N)` cell grid of cell size 2.
    pub fn new(positions: Vec<Vector3<f64>>, labels: &[i64]) -> Result<Self, GeometryError> {
        if positions.is_empty() {
            return Err(GeometryError::Empty);
        }
        if labels.len() != positions.len() {
            return Err(GeometryError::LabelCount {
                positions: positions.len(),
                labels: labels.len(),
            });
        }
        if let Some(sphere) = positions
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            return Err(GeometryError::NonFinite { sphere });
        }
        let mut body_labels = labels.to_vec();
        body_labels.sort_unstable();
        body_labels.dedup();
        let body_of = labels
            .iter()
            .map(|l| {
                body_labels
                    .binary_search(l)
                    .expect("label is in the sorted set")
            })
            .collect();
        let config = Self {
            positions,
            body_of,
            body_labels,
        };
        config.check_overlaps()?;
        Ok(config)
    }

    /// All spheres in one rigid body (label 0).
    pub fn single_body(positions: Vec<Vector3<f64>>) -> Result<Self, GeometryError> {
        let labels = vec![0; positions.len()];
        Self::new(positions, &labels)
    }

    /// Sphere centres in units of `a`.
    pub fn positions(&self) -> &[Vector3<f64>] {
        &self.positions
    }

    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Always false: a configuration holds at least one sphere.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Body index (`0..n_bodies()`) of each sphere.
    pub fn body_of(&self) -> &[usize] {
        &self.body_of
    }

    /// The caller's label of each body, in body-index order.
    pub fn body_labels(&self) -> &[i64] {
        &self.body_labels
    }

    /// Number of rigid bodies.
    pub fn n_bodies(&self) -> usize {
        self.body_labels.len()
    }

    /// Centroid of each body's sphere centres (the reference point of body velocities).
    pub fn body_centres(&self) -> Vec<Vector3<f64>> {
        let mut sum = vec![Vector3::zeros(); self.n_bodies()];
        let mut count = vec![0usize; self.n_bodies()];
        for (p, &b) in self.positions.iter().zip(&self.body_of) {
            sum[b] += p;
            count[b] += 1;
        }
        sum.iter().zip(&count).map(|(s, &c)| s / c as f64).collect()
    }

    /// Every pair `(i, j)`, `i < j`, with centre distance below `cutoff`, found with a cell
    /// grid (`O(N)` for bounded density).
    pub fn pairs_within(&self, cutoff: f64) -> Vec<(usize, usize)> {
        point_pairs_within(&self.positions, cutoff, cutoff.max(2.0))
    }

    /// Spheres of different bodies must not touch (gap `<= 0` is refused: the lubrication
    /// resistance is singular there); spheres of one body may overlap by up to
    /// [`INTRA_BODY_OVERLAP_TOLERANCE`]. The search radius is a rounding above `2` so that
    /// an exact contact is among the pairs.
    fn check_overlaps(&self) -> Result<(), GeometryError> {
        for (i, j) in self.pairs_within(2.0 * (1.0 + f64::EPSILON)) {
            let gap = (self.positions[j] - self.positions[i]).norm() - 2.0;
            if self.body_of[i] != self.body_of[j] && gap <= 0.0 {
                return Err(GeometryError::Overlap { i, j, gap });
            }
            if gap < -INTRA_BODY_OVERLAP_TOLERANCE {
                return Err(GeometryError::IntraBodyOverlap { i, j, gap });
            }
        }
        Ok(())
    }
}

/// The 13 cube offsets of one half of a cube's neighbourhood: of every pair `o, -o` of the
/// 26 non-zero offsets, the one that comes first in lexicographic order after zero, so two
/// neighbouring cubes meet once.
const HALF_SHELL: [[i64; 3]; 13] = {
    let mut offsets = [[0; 3]; 13];
    let mut n = 0;
    let mut code = 14; // (0, 0, 0) is code 13 of the 27 in base 3
    while code < 27 {
        offsets[n] = [code / 9 - 1, code / 3 % 3 - 1, code % 3 - 1];
        n += 1;
        code += 1;
    }
    offsets
};

/// Every pair `(i, j)`, `i < j`, of `points` closer than `cutoff`, sorted: a cell list of
/// cubes of side `bin >= cutoff`. The points are sorted by cube; each occupied cube is
/// paired with itself and with the occupied cubes among the 13 of [`HALF_SHELL`], found by
/// binary search, so the work is `O(N log N)` for points spread at a density of a few per
/// cube, and no hashing.
pub(crate) fn point_pairs_within(
    points: &[Vector3<f64>],
    cutoff: f64,
    bin: f64,
) -> Vec<(usize, usize)> {
    debug_assert!(
        bin >= cutoff && bin > 0.0,
        "bin {bin} below the cutoff {cutoff}"
    );
    // Far-out positions saturate their cube index at i64::MAX (NaN at 0).
    let cube =
        |p: &Vector3<f64>| -> [i64; 3] { std::array::from_fn(|k| (p[k] / bin).floor() as i64) };
    let mut sorted: Vec<([i64; 3], usize)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| (cube(p), i))
        .collect();
    sorted.sort_unstable();
    // Runs of one cube: `cubes[c]` holds `sorted[starts[c]..starts[c + 1]]`.
    let mut cubes = Vec::new();
    let mut starts = Vec::new();
    for (k, (key, _)) in sorted.iter().enumerate() {
        if cubes.last() != Some(key) {
            cubes.push(*key);
            starts.push(k);
        }
    }
    starts.push(sorted.len());
    let members = |c: usize| &sorted[starts[c]..starts[c + 1]];
    let mut pairs = Vec::new();
    let mut try_pair = |i: usize, j: usize| {
        if (points[j] - points[i]).norm() < cutoff {
            pairs.push((i.min(j), i.max(j)));
        }
    };
    for (c, key) in cubes.iter().enumerate() {
        let own = members(c);
        for (k, &(_, i)) in own.iter().enumerate() {
            for &(_, j) in &own[k + 1..] {
                try_pair(i, j);
            }
        }
        for offset in HALF_SHELL {
            // Wrapping: the neighbour of a saturated index must not overflow (a panic once);
            // a wrapped cube is paired once all the same, since `o` and `-o` are never both
            // in the half shell.
            let neighbour: [i64; 3] = std::array::from_fn(|k| key[k].wrapping_add(offset[k]));
            let Ok(d) = cubes.binary_search(&neighbour) else {
                continue;
            };
            for &(_, i) in own {
                for &(_, j) in members(d) {
                    try_pair(i, j);
                }
            }
        }
    }
    pairs.sort_unstable();
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    #[test]
    fn far_out_spheres_are_searched_without_overflow() {
        // Cell indices of spheres at 1e300 a saturate at i64::MAX; their neighbour cells
        // must not overflow (this panicked once), and the pair 2.5 a apart near 1e18 a
        // (representable to 128 a, so both at the same position: a touching pair) and
        // the far-out sphere are judged as usual.
        let far = Configuration::new(vec![v(1e300, 0., 0.), v(0., 0., 0.)], &[0, 1]);
        assert!(far.is_ok());
        let c = Configuration::new(vec![v(1e300, 0., 0.), v(-1e300, 1e300, 0.)], &[0, 0]);
        assert_eq!(c.unwrap().pairs_within(3.0), Vec::<(usize, usize)>::new());
        let same = Configuration::new(vec![v(1e18, 0., 0.), v(1e18 + 2.5, 0., 0.)], &[0, 1]);
        assert!(matches!(same, Err(GeometryError::Overlap { .. })));
    }

    #[test]
    fn bodies_follow_label_order() {
        let c = Configuration::new(
            vec![v(0., 0., 0.), v(5., 0., 0.), v(10., 0., 0.)],
            &[7, -2, 7],
        )
        .unwrap();
        assert_eq!(c.body_of(), &[1, 0, 1]);
        assert_eq!(c.body_labels(), &[-2, 7]);
        assert_eq!(c.body_centres()[1], v(5., 0., 0.));
    }

    #[test]
    fn overlap_between_bodies_names_the_pair() {
        let err = Configuration::new(
            vec![v(0., 0., 0.), v(30., 0., 0.), v(1.9, 0., 0.)],
            &[0, 1, 2],
        )
        .unwrap_err();
        match err {
            GeometryError::Overlap { i, j, gap } => {
                assert_eq!((i, j), (0, 2));
                assert!((gap + 0.1).abs() < 1e-12);
            }
            e => panic!("wrong error {e}"),
        }
    }

    #[test]
    fn touching_inside_a_body_is_allowed_overlap_is_not() {
        assert!(Configuration::single_body(vec![v(0., 0., 0.), v(2.0 - 1e-9, 0., 0.)]).is_ok());
        assert!(matches!(
            Configuration::single_body(vec![v(0., 0., 0.), v(1.5, 0., 0.)]),
            Err(GeometryError::IntraBodyOverlap { .. })
        ));
    }

    #[test]
    fn non_finite_and_empty_are_rejected() {
        assert_eq!(
            Configuration::single_body(vec![]).unwrap_err(),
            GeometryError::Empty
        );
        assert_eq!(
            Configuration::single_body(vec![v(0., f64::NAN, 0.)]).unwrap_err(),
            GeometryError::NonFinite { sphere: 0 }
        );
    }

    #[test]
    fn pair_search_matches_brute_force() {
        let pos: Vec<_> = (0..60)
            .map(|k| {
                let t = k as f64;
                v(
                    2.1 * (t * 0.37).sin() * t.sqrt(),
                    3.0 * (t * 1.3).cos(),
                    0.7 * t,
                )
            })
            .collect();
        let labels: Vec<i64> = (0..60).collect();
        let c = Configuration {
            positions: pos.clone(),
            body_of: (0..60).collect(),
            body_labels: labels,
        };
        let mut brute = Vec::new();
        for i in 0..60 {
            for j in i + 1..60 {
                if (pos[j] - pos[i]).norm() < 5.0 {
                    brute.push((i, j));
                }
            }
        }
        assert_eq!(c.pairs_within(5.0), brute);
    }

    #[test]
    fn cell_list_matches_brute_force_at_every_density() {
        // Points in a box of side 12 about a negative corner, from sparse (one per cube of
        // side 3) to dense (tens per cube), searched with cubes equal to and larger than
        // the cut-off: the half-shell search must find each pair once, in order.
        let mut rng = crate::random::Rng::new(7);
        for (n, cutoff, bin) in [(40, 2.5, 3.0), (400, 2.0, 2.0), (900, 1.5, 4.0)] {
            let points: Vec<_> = (0..n)
                .map(|_| v(12.0, 12.0, 12.0).map(|s| s * rng.uniform() - 7.0))
                .collect();
            let mut brute = Vec::new();
            for i in 0..n {
                for j in i + 1..n {
                    if (points[j] - points[i]).norm() < cutoff {
                        brute.push((i, j));
                    }
                }
            }
            assert!(brute.len() > n / 4, "{n} points: too few pairs to test");
            assert_eq!(
                point_pairs_within(&points, cutoff, bin),
                brute,
                "{n} points"
            );
        }
    }
}
