//! The periodic cell: an orthorhombic box of sides `L_x, L_y, L_z` (a cube when equal),
//! minimum-image displacements, lattice and reciprocal-lattice vectors, and the checks a
//! periodic scene must pass (no sphere overlaps another sphere's image, no sphere its own).

use nalgebra::Vector3;

use super::real_space::later_neighbours;
use super::PeriodicError;

/// An orthorhombic periodic cell with its origin at `0`; lengths in units of `a`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicCell {
    sides: Vector3<f64>,
}

impl PeriodicCell {
    /// A cubic cell of side `side`.
    pub fn cubic(side: f64) -> Result<Self, PeriodicError> {
        Self::orthorhombic(Vector3::repeat(side))
    }

    /// An orthorhombic cell. Every side must be finite and at least `2` (one diameter):
    /// a smaller side makes a sphere overlap its own image.
    pub fn orthorhombic(sides: Vector3<f64>) -> Result<Self, PeriodicError> {
        for &side in sides.iter() {
            if !(side.is_finite() && side >= 2.0) {
                return Err(PeriodicError::CellTooSmall { side });
            }
        }
        Ok(Self { sides })
    }

    /// The side lengths.
    pub fn sides(&self) -> Vector3<f64> {
        self.sides
    }

    /// The shortest side.
    pub fn min_side(&self) -> f64 {
        self.sides.min()
    }

    /// Cell volume `V = L_x L_y L_z`.
    pub fn volume(&self) -> f64 {
        self.sides.product()
    }

    /// The image of `d` in `[-L/2, L/2)` per axis: the minimum-image displacement.
    pub fn minimum_image(&self, d: &Vector3<f64>) -> Vector3<f64> {
        Vector3::from_fn(|k, _| {
            let l = self.sides[k];
            d[k] - l * (d[k] / l).round()
        })
    }

    /// `x` wrapped into the cell `[0, L)` per axis.
    pub fn wrap(&self, x: &Vector3<f64>) -> Vector3<f64> {
        Vector3::from_fn(|k, _| x[k].rem_euclid(self.sides[k]))
    }

    /// Lattice vectors `n = (i L_x, j L_y, k L_z)` with `|n| < radius`, the origin first.
    pub fn lattice_vectors(&self, radius: f64) -> Vec<Vector3<f64>> {
        let m = Vector3::from_fn(|k, _| (radius / self.sides[k]).ceil() as i64);
        let mut out = vec![Vector3::zeros()];
        for i in -m.x..=m.x {
            for j in -m.y..=m.y {
                for k in -m.z..=m.z {
                    if (i, j, k) == (0, 0, 0) {
                        continue;
                    }
                    let n = Vector3::new(
                        i as f64 * self.sides.x,
                        j as f64 * self.sides.y,
                        k as f64 * self.sides.z,
                    );
                    if n.norm() < radius {
                        out.push(n);
                    }
                }
            }
        }
        out
    }

    /// Half of the reciprocal lattice: `k = 2 pi (i/L_x, j/L_y, k/L_z)` with
    /// `0 < |k| < radius`, one of each pair `{k, -k}` (the first non-zero index positive).
    pub fn half_reciprocal_vectors(&self, radius: f64) -> Vec<Vector3<f64>> {
        let two_pi = 2.0 * std::f64::consts::PI;
        let unit = self.sides.map(|l| two_pi / l);
        let m = unit.map(|u| (radius / u).ceil() as i64);
        let mut out = Vec::new();
        for i in 0..=m.x {
            for j in -m.y..=m.y {
                for k in -m.z..=m.z {
                    let positive = i > 0 || (i == 0 && (j > 0 || (j == 0 && k > 0)));
                    if !positive {
                        continue;
                    }
                    let v = Vector3::new(i as f64 * unit.x, j as f64 * unit.y, k as f64 * unit.z);
                    if v.norm() < radius {
                        out.push(v);
                    }
                }
            }
        }
        out
    }

    /// Checks that no two spheres (or images) overlap: the minimum-image centre distance of
    /// spheres of different bodies must exceed `2`, and of one body be at least
    /// `2 - overlap_tolerance`. `O(N^2)`, as the dense Ewald sum that follows.
    pub fn check_overlaps(
        &self,
        positions: &[Vector3<f64>],
        body_of: &[usize],
        overlap_tolerance: f64,
    ) -> Result<(), PeriodicError> {
        // Candidates closer than a diameter (and a rounding margin) by cell list, O(N).
        let candidates = later_neighbours(self, positions, 2.0 * (1.0 + 1e-12));
        for (i, mut list) in candidates.into_iter().enumerate() {
            list.sort_unstable();
            for j in list {
                let r = self.minimum_image(&(positions[j] - positions[i])).norm();
                let same = body_of[i] == body_of[j];
                let bad = if same {
                    r < 2.0 - overlap_tolerance
                } else {
                    r <= 2.0
                };
                if bad {
                    return Err(PeriodicError::ImageOverlap { i, j, gap: r - 2.0 });
                }
            }
        }
        Ok(())
    }

    /// Positions with each body made whole: spheres of one body are placed, in order of
    /// nearest minimum-image distance to the spheres already placed (Prim's spanning tree,
    /// `O(n^2)` per body of `n` spheres), at the image closest to their tree neighbour, and
    /// the body is shifted so that its first sphere lies in the cell. Idempotent for a body
    /// given whole and smaller than half the cell.
    pub fn unwrap_bodies(
        &self,
        positions: &[Vector3<f64>],
        body_of: &[usize],
    ) -> Vec<Vector3<f64>> {
        let n_bodies = body_of.iter().copied().max().map_or(0, |b| b + 1);
        let mut out = positions.to_vec();
        for body in 0..n_bodies {
            let members: Vec<usize> = (0..positions.len())
                .filter(|&i| body_of[i] == body)
                .collect();
            let Some(&first) = members.first() else {
                continue;
            };
            out[first] = self.wrap(&positions[first]);
            // best[m] = (distance, placed neighbour) of each unplaced member.
            let mut placed = vec![false; members.len()];
            placed[0] = true;
            let mut best: Vec<(f64, usize)> = members
                .iter()
                .map(|&i| {
                    let d = self
                        .minimum_image(&(positions[i] - positions[first]))
                        .norm();
                    (d, first)
                })
                .collect();
            for _ in 1..members.len() {
                let (m, _) = best
                    .iter()
                    .enumerate()
                    .filter(|(m, _)| !placed[*m])
                    .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0))
                    .expect("an unplaced member remains");
                placed[m] = true;
                let i = members[m];
                let parent = best[m].1;
                out[i] = out[parent] + self.minimum_image(&(positions[i] - positions[parent]));
                for (q, &k) in members.iter().enumerate() {
                    if !placed[q] {
                        let d = self.minimum_image(&(positions[k] - positions[i])).norm();
                        if d < best[q].0 {
                            best[q] = (d, i);
                        }
                    }
                }
            }
        }
        out
    }
}
