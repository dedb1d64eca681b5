//! The state of several rigid bodies in free space: a pose per body (reference point and
//! unit quaternion, body frame to world), the body-frame sphere offsets, and the external
//! loads (a force per sphere, e.g. gravity, and an optional torque per body).
//!
//! A sphere of body `b` sits at `x_b + Q_b d` for its body-frame offset `d` (thesis A.4:
//! orientation as unit quaternion). The reference point `x_b` is the caller's choice; the
//! hydrodynamics works about the centroid and converts (see [`super::velocities`]).

use super::body_ladder::LadderCache;
use super::history::History;
use super::report::DynamicsError;
use super::velocities::Rung1Cache;
use crate::geometry::{Configuration, GeometryError};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// How far a given quaternion's norm may be from 1 before it is refused rather than
/// normalised: a host that stores `f32` quaternions gets about `1e-7`. Defined once, in
/// the protocol, which hosts share.
pub use easd_protocol::QUATERNION_TOLERANCE as QUATERNION_NORM_TOLERANCE;

/// One rigid body.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The caller's label; unique within a scene. A merged body takes the smaller label.
    pub label: i64,
    /// Reference point (world frame, units of `a`); the body's translation is its velocity.
    pub centre: Vector3<f64>,
    /// Rotation from the body frame to the world frame.
    pub orientation: UnitQuaternion<f64>,
    /// Sphere centres relative to `centre`, in the body frame.
    pub offsets: Vec<Vector3<f64>>,
    /// A stable id per sphere (the sphere's index in the caller's input); kept by merges.
    pub sphere_ids: Vec<usize>,
    /// External torque about `centre` (world frame, `6 pi eta a^2 u0`).
    pub torque: Vector3<f64>,
}

impl Body {
    /// World positions of the body's spheres.
    pub fn world_positions(&self) -> Vec<Vector3<f64>> {
        self.offsets
            .iter()
            .map(|d| self.centre + self.orientation * d)
            .collect()
    }

    /// Largest distance of a sphere centre from the reference point, plus the radius 1.
    pub fn bounding_radius(&self) -> f64 {
        self.offsets.iter().map(|d| d.norm()).fold(0.0, f64::max) + 1.0
    }
}

/// Rigid bodies in an unbounded quiescent fluid, the state [`super::advance`] evolves.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The bodies, in label order after construction (merges keep the order).
    pub bodies: Vec<Body>,
    /// External force on every sphere (world frame, `6 pi eta a u0`); default `(0, -1, 0)`:
    /// unit force along gravity, so an isolated sphere settles at `u0 = 1`.
    pub force_per_sphere: Vector3<f64>,
    /// Simulated time, `a/u0`.
    pub time: f64,
    /// Labels of the bodies held at rest (a collector, a body on a wall): they neither
    /// translate nor rotate, whatever force and torque that takes, and the others move in
    /// the flow they disturb; a body merged with a held one is held. Free space and the
    /// whole scene's dense solve only (default: none).
    pub held: Vec<i64>,
    /// Label pairs of bodies that touched without sticking; not reported again until
    /// their gap exceeds twice the contact distance.
    pub(crate) non_sticking: Vec<(i64, i64)>,
    pub(crate) rung1: Option<Rung1Cache>,
    pub(crate) ladder: Option<LadderCache>,
    pub(crate) history: Option<History>,
    pub(crate) adaptive_step: Option<f64>,
}

impl PartialEq for Scene {
    /// Equal states; caches are ignored.
    fn eq(&self, other: &Self) -> bool {
        self.bodies == other.bodies
            && self.force_per_sphere == other.force_per_sphere
            && self.time == other.time
            && self.held == other.held
            && self.non_sticking == other.non_sticking
    }
}

impl Scene {
    /// A scene of the given bodies at `t = 0` under unit gravity along `-y`. Checks
    /// unique labels, at least one sphere per body, equal id and offset counts, finite
    /// values and no overlap between bodies.
    pub fn new(bodies: Vec<Body>) -> Result<Self, DynamicsError> {
        let scene = Scene {
            bodies,
            force_per_sphere: -Vector3::y(),
            time: 0.0,
            held: Vec::new(),
            non_sticking: Vec::new(),
            rung1: None,
            ladder: None,
            history: None,
            adaptive_step: None,
        };
        scene.validate()?;
        Ok(scene)
    }

    /// One body per body of `config`, with reference point at its centroid, identity
    /// orientation (the body frame is the input frame) and sphere ids in input order.
    pub fn from_configuration(config: &Configuration) -> Result<Self, DynamicsError> {
        let centres = config.body_centres();
        let mut bodies: Vec<Body> = config
            .body_labels()
            .iter()
            .zip(&centres)
            .map(|(&label, &centre)| Body {
                label,
                centre,
                orientation: UnitQuaternion::identity(),
                offsets: Vec::new(),
                sphere_ids: Vec::new(),
                torque: Vector3::zeros(),
            })
            .collect();
        for (i, (p, &b)) in config.positions().iter().zip(config.body_of()).enumerate() {
            bodies[b].offsets.push(p - centres[b]);
            bodies[b].sphere_ids.push(i);
        }
        Self::new(bodies)
    }

    /// Builds a scene from flat arrays, as a host sends them: per body a reference point
    /// `centres[b]` and a quaternion `quaternions[b] = [w, x, y, z]` (body to world; norm
    /// within [`QUATERNION_NORM_TOLERANCE`] of 1, then normalised), per sphere its body
    /// index `body_of[i]` and world position `positions[i]`. Body `b` gets label `b`;
    /// sphere `i` gets id `i`; offsets are `Q_b^-1 (p_i - x_b)`.
    pub fn from_arrays(
        centres: &[[f64; 3]],
        quaternions: &[[f64; 4]],
        body_of: &[usize],
        positions: &[[f64; 3]],
    ) -> Result<Self, DynamicsError> {
        if centres.len() != quaternions.len() {
            return Err(DynamicsError::Input(format!(
                "{} centres but {} quaternions",
                centres.len(),
                quaternions.len()
            )));
        }
        if body_of.len() != positions.len() {
            return Err(DynamicsError::Input(format!(
                "{} sphere positions but {} body indices",
                positions.len(),
                body_of.len()
            )));
        }
        let mut bodies = Vec::with_capacity(centres.len());
        for (b, (c, q)) in centres.iter().zip(quaternions).enumerate() {
            let raw = Quaternion::new(q[0], q[1], q[2], q[3]);
            let norm = raw.norm();
            if !(norm.is_finite() && (norm - 1.0).abs() <= QUATERNION_NORM_TOLERANCE) {
                return Err(DynamicsError::Input(format!(
                    "body {b}: quaternion norm {norm} is not 1 (tolerance {QUATERNION_NORM_TOLERANCE:e})"
                )));
            }
            bodies.push(Body {
                label: b as i64,
                centre: Vector3::from(*c),
                orientation: UnitQuaternion::from_quaternion(raw),
                offsets: Vec::new(),
                sphere_ids: Vec::new(),
                torque: Vector3::zeros(),
            });
        }
        for (i, (p, &b)) in positions.iter().zip(body_of).enumerate() {
            let body = bodies.get_mut(b).ok_or_else(|| {
                DynamicsError::Input(format!(
                    "sphere {i}: body index {b} out of range ({} bodies)",
                    centres.len()
                ))
            })?;
            let offset = body.orientation.inverse() * (Vector3::from(*p) - body.centre);
            body.offsets.push(offset);
            body.sphere_ids.push(i);
        }
        Self::new(bodies)
    }

    /// Number of spheres.
    pub fn n_spheres(&self) -> usize {
        self.bodies.iter().map(|b| b.offsets.len()).sum()
    }

    /// World positions of every sphere, body after body.
    pub fn world_positions(&self) -> Vec<Vector3<f64>> {
        self.bodies.iter().flat_map(Body::world_positions).collect()
    }

    /// Smallest surface gap `|x_i - x_j| - 2` between spheres of different bodies, units
    /// of `a` (infinite for one body); all pairs, for reporting rather than stepping.
    pub fn min_gap(&self) -> f64 {
        let p = self.world_positions();
        let body = self.sphere_body();
        let mut gap = f64::INFINITY;
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                if body[i] != body[j] {
                    gap = gap.min((p[i] - p[j]).norm() - 2.0);
                }
            }
        }
        gap
    }

    /// Body index (position in [`Scene::bodies`]) of every sphere, body after body.
    pub fn sphere_body(&self) -> Vec<usize> {
        self.bodies
            .iter()
            .enumerate()
            .flat_map(|(b, body)| std::iter::repeat_n(b, body.offsets.len()))
            .collect()
    }

    /// Sphere ids, body after body (the order of [`Scene::world_positions`]).
    pub fn sphere_ids(&self) -> Vec<usize> {
        self.bodies
            .iter()
            .flat_map(|b| b.sphere_ids.iter().copied())
            .collect()
    }

    /// The spheres as a [`Configuration`], body after body, labelled by body label.
    pub fn configuration(&self) -> Result<Configuration, GeometryError> {
        let labels: Vec<i64> = self
            .bodies
            .iter()
            .flat_map(|b| std::iter::repeat_n(b.label, b.offsets.len()))
            .collect();
        Configuration::new(self.world_positions(), &labels)
    }

    /// Checks the invariants listed at [`Scene::new`].
    pub fn validate(&self) -> Result<(), DynamicsError> {
        let mut labels: Vec<i64> = self.bodies.iter().map(|b| b.label).collect();
        labels.sort_unstable();
        if labels.windows(2).any(|w| w[0] == w[1]) {
            return Err(DynamicsError::Input("body labels must be unique".into()));
        }
        for b in &self.bodies {
            if b.offsets.is_empty() || b.offsets.len() != b.sphere_ids.len() {
                return Err(DynamicsError::Input(format!(
                    "body {}: needs at least one sphere and one id per sphere",
                    b.label
                )));
            }
            let finite = b
                .centre
                .iter()
                .chain(b.torque.iter())
                .all(|c| c.is_finite())
                && b.offsets.iter().all(|d| d.iter().all(|c| c.is_finite()));
            if !finite {
                return Err(DynamicsError::Input(format!(
                    "body {}: non-finite centre, offset or torque",
                    b.label
                )));
            }
        }
        if let Some(label) = self.held.iter().find(|l| !labels.contains(l)) {
            return Err(DynamicsError::Input(format!(
                "held body {label} is not a body of the scene"
            )));
        }
        if !self.force_per_sphere.iter().all(|c| c.is_finite()) || !self.time.is_finite() {
            return Err(DynamicsError::Input(
                "force per sphere and time must be finite".into(),
            ));
        }
        self.configuration()?;
        Ok(())
    }

    /// Forgets the cached rung-1 mobility, multistep history and adaptive step (call after
    /// editing [`Scene::bodies`] by hand; [`super::advance`] also detects stale caches).
    pub fn clear_caches(&mut self) {
        self.rung1 = None;
        self.ladder = None;
        self.history = None;
        self.adaptive_step = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_round_trip_through_the_scene() {
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.7);
        let qa = q.quaternion();
        let world = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 10.0, 0.0]];
        let scene = Scene::from_arrays(
            &[[1.0, 0.0, 0.0], [0.0, 10.0, 0.0]],
            &[[qa.w, qa.i, qa.j, qa.k], [1.0, 0.0, 0.0, 0.0]],
            &[0, 0, 1],
            &world,
        )
        .unwrap();
        for (p, w) in scene.world_positions().iter().zip(&world) {
            assert!((p - Vector3::from(*w)).norm() < 1e-14);
        }
        assert_eq!(scene.sphere_body(), vec![0, 0, 1]);
        assert_eq!(scene.sphere_ids(), vec![0, 1, 2]);
        assert!(matches!(
            Scene::from_arrays(&[[0.0; 3]], &[[2.0, 0.0, 0.0, 0.0]], &[0], &[[0.0; 3]]),
            Err(DynamicsError::Input(_))
        ));
        assert!(matches!(
            Scene::from_arrays(&[[0.0; 3]], &[[1.0, 0.0, 0.0, 0.0]], &[1], &[[0.0; 3]]),
            Err(DynamicsError::Input(_))
        ));
        assert!(matches!(
            Scene::from_arrays(
                &[[0.0; 3], [1.0, 0.0, 0.0]],
                &[[1.0, 0.0, 0.0, 0.0]; 2],
                &[0, 1],
                &[[0.0; 3], [1.0, 0.0, 0.0]]
            ),
            Err(DynamicsError::Geometry(GeometryError::Overlap { .. }))
        ));
    }
}
