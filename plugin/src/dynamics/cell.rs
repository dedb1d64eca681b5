//! Several rigid bodies in a periodic cell: what the time stepping does besides calling the
//! periodic hydrodynamics.
//!
//! - Bodies stay whole: a body is its reference point and body-frame offsets
//!   (`x_b + Q_b d`), so its spheres are never split by the boundary; only the reference
//!   point is wrapped into the cell `[0, L)` per axis ([`wrap_scene`], after every accepted
//!   step and at the start of a call). Wrapping moves a body by a lattice vector, which
//!   changes nothing physical: the periodic mobility and every gap are lattice invariant
//!   (the engine's Ewald sum takes minimum images; `stokesian/boundary.rs`). An Adams
//!   history is moved with the body so that the multistep order survives the crossing.
//! - Gaps are those of the nearest images (`dynamics/contacts.rs`); a merge joins the
//!   second body's nearest image to the first ([`super::merge::merge_bodies`]), so the
//!   merged body's spheres are contiguous, and its new reference point is wrapped.
//! - [`check_scene`] refuses what a cell of several bodies cannot hold: a body whose
//!   length `l_max` (largest surface-to-surface distance, `max |x_i - x_j| + 2`) or whose
//!   reach from its reference point (the bounding radius) is not below half the shortest
//!   side `L_min / 2`, and bodies that overlap through the boundary. Below half the side
//!   the nearest image of any body is unique whenever two surfaces touch, a body cannot
//!   touch its own image, and the 27 candidate images of `contacts.rs` (every image within
//!   `3 L_min / 2`) hold every image that can come within a contact distance. A merge that
//!   would make a body that long is refused the same way ([`merged_length`]). One body
//!   alone keeps the engine's own limit (shorter than the cell along every axis).
//!
//! The thesis (8.1) asks for cells of `3 l_max` for the settling behaviour and `10-20 l_max`
//! for absolute drags; the `L_min / 2` limit is the geometric one, below which the scene is
//! not well defined, not an accuracy rule.

use super::history::History;
use super::report::DynamicsError;
use super::scene::{Body, Scene};
use crate::geometry::GeometryError;
use crate::periodic::PeriodicCell;
use crate::stokesian::{Boundary, SdOptions};
use nalgebra::Vector3;

/// The periodic cell of a model's boundary, if any.
pub(crate) fn cell_of(sd: &SdOptions) -> Option<PeriodicCell> {
    match sd.boundary {
        Boundary::Free => None,
        Boundary::Periodic { cell, .. } => Some(cell),
    }
}

/// `x` wrapped into `[0, L)` per axis (`rem_euclid` of a tiny negative coordinate rounds to
/// `L` itself, which is mapped to 0).
pub(crate) fn wrap_point(cell: &PeriodicCell, x: &Vector3<f64>) -> Vector3<f64> {
    let sides = cell.sides();
    let mut w = cell.wrap(x);
    for k in 0..3 {
        if w[k] >= sides[k] {
            w[k] -= sides[k];
        }
    }
    w
}

/// Largest surface-to-surface distance of spheres at `points`: `max |x_i - x_j| + 2`.
fn length_of(points: &[Vector3<f64>]) -> f64 {
    let mut longest: f64 = 0.0;
    for (i, p) in points.iter().enumerate() {
        for q in &points[i + 1..] {
            longest = longest.max((p - q).norm());
        }
    }
    longest + 2.0
}

/// The larger of a body's length `l_max` and its bounding radius about its reference point.
fn reach(body: &Body) -> f64 {
    length_of(&body.world_positions()).max(body.bounding_radius())
}

fn too_long(body: i64, length: f64, cell: &PeriodicCell) -> DynamicsError {
    DynamicsError::BodyTooLong {
        body,
        length,
        half_side: 0.5 * cell.min_side(),
    }
}

/// Refuses bodies too long for the cell and bodies overlapping (through the boundary or
/// not); see the module doc. An overlap is reported with the sphere ids of the closest
/// pair, as [`GeometryError::Overlap`].
pub(crate) fn check_scene(scene: &Scene, cell: &PeriodicCell) -> Result<(), DynamicsError> {
    if scene.bodies.len() < 2 {
        // One body meets only its own images: the engine's own check (a body shorter than
        // the cell along every axis, `stokesian/boundary.rs`) is the whole condition.
        return Ok(());
    }
    for body in &scene.bodies {
        let length = reach(body);
        if length >= 0.5 * cell.min_side() {
            return Err(too_long(body.label, length, cell));
        }
    }
    let offsets: Vec<&[Vector3<f64>]> = scene.bodies.iter().map(|b| b.offsets.as_slice()).collect();
    let poses = super::velocities::poses(scene);
    let snapshot = super::contacts::Snapshot::at(&offsets, &poses, Some(*cell));
    let radii: Vec<f64> = scene.bodies.iter().map(Body::bounding_radius).collect();
    let worst = snapshot
        .pair_gaps(&radii, 0.0)
        .into_iter()
        .filter(|g| g.gap <= 0.0)
        .min_by(|a, b| a.gap.total_cmp(&b.gap));
    match worst {
        Some(g) => Err(DynamicsError::Geometry(GeometryError::Overlap {
            i: scene.bodies[g.bodies.0].sphere_ids[g.spheres.0],
            j: scene.bodies[g.bodies.1].sphere_ids[g.spheres.1],
            gap: g.gap,
        })),
        None => Ok(()),
    }
}

/// Refuses the merge of bodies `a` and `b` (the image of `b` moved by `shift`) when the
/// merged body would be too long for the cell.
pub(crate) fn merged_length(
    scene: &Scene,
    (a, b): (usize, usize),
    shift: &Vector3<f64>,
    cell: &PeriodicCell,
) -> Result<(), DynamicsError> {
    let points: Vec<Vector3<f64>> = scene.bodies[a]
        .world_positions()
        .into_iter()
        .chain(scene.bodies[b].world_positions().iter().map(|p| p + shift))
        .collect();
    let length = length_of(&points);
    match length < 0.5 * cell.min_side() {
        true => Ok(()),
        false => Err(too_long(
            scene.bodies[a].label.min(scene.bodies[b].label),
            length,
            cell,
        )),
    }
}

/// Wraps every body's reference point into the cell; a multistep history moves with it.
pub(crate) fn wrap_scene(scene: &mut Scene, cell: &PeriodicCell) {
    for b in 0..scene.bodies.len() {
        let x = scene.bodies[b].centre;
        let wrapped = wrap_point(cell, &x);
        if wrapped != x {
            scene.bodies[b].centre = wrapped;
            if let Some(history) = scene.history.as_mut() {
                history.move_body(b, wrapped - x, wrapped);
            }
        }
    }
}

impl History {
    /// Moves body `b` by the lattice vector `shift` in every past state, the newest set to
    /// `now` exactly (so that [`History::continues`] still recognises the scene).
    pub(crate) fn move_body(&mut self, b: usize, shift: Vector3<f64>, now: Vector3<f64>) {
        for (k, (poses, _)) in self.past_mut().iter_mut().enumerate() {
            if let Some(pose) = poses.get_mut(b) {
                pose.x = if k == 0 { now } else { pose.x + shift };
            }
        }
    }
}

impl Scene {
    /// [`Scene::from_configuration`] in a periodic cell: every body of `config` is first
    /// made whole by minimum image ([`PeriodicCell::unwrap_bodies`]: a body given split by
    /// the boundary is joined), then its reference point (the centroid) is wrapped into the
    /// cell. Sphere ids stay the input order.
    pub fn from_configuration_in_cell(
        config: &crate::geometry::Configuration,
        cell: &PeriodicCell,
    ) -> Result<Self, DynamicsError> {
        let whole = cell.unwrap_bodies(config.positions(), config.body_of());
        let labels: Vec<i64> = config
            .body_of()
            .iter()
            .map(|&b| config.body_labels()[b])
            .collect();
        let mut scene =
            Self::from_configuration(&crate::geometry::Configuration::new(whole, &labels)?)?;
        wrap_scene(&mut scene, cell);
        Ok(scene)
    }

    /// Smallest surface gap between spheres of different bodies, by nearest image in a
    /// periodic cell (`boundary`), units of `a`; infinite for one body. For reporting.
    pub fn min_gap_in(&self, boundary: &Boundary) -> f64 {
        let cell = match boundary {
            Boundary::Free => return self.min_gap(),
            Boundary::Periodic { cell, .. } => *cell,
        };
        let offsets: Vec<&[Vector3<f64>]> =
            self.bodies.iter().map(|b| b.offsets.as_slice()).collect();
        let radii: Vec<f64> = self.bodies.iter().map(Body::bounding_radius).collect();
        super::contacts::Snapshot::at(&offsets, &super::velocities::poses(self), Some(cell))
            .closest_where(&radii, |_| true)
            .map_or(f64::INFINITY, |g| g.gap)
    }
}
