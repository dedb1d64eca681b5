//! Body velocities of a scene in a given set of poses: the mobility problem
//! `R_body xi = [F, T]` of the full Stokesian Dynamics system (thesis eq. 4.6 with the
//! rigid projection of [`crate::stokesian::StokesianSystem`]) at every evaluation, or rung 1
//! ([`BodyFrameMobility`], exact and `O(1)`) when the scene holds one body.
//!
//! The hydrodynamics works about each body's centroid `c`; for the caller's reference
//! point `x`, with `r = x - c`, the torque about the centroid is `T_c = T_x + r x F` and the
//! reference point moves with `V_x = V_c + W x r` (rigid-body kinematics).

use super::advance::DynamicsError;
use super::body_frame::BodyFrameMobility;
use super::lie::{Pose, Twist};
use super::scene::{Body, Scene};
use crate::geometry::Configuration;
use crate::stokesian::{SdOptions, StokesianSystem};
use nalgebra::Vector3;

/// The rung-1 mobility of a one-body scene, with what it was computed for.
#[derive(Debug, Clone)]
pub(crate) struct Rung1Cache {
    sd: SdOptions,
    offsets: Vec<Vector3<f64>>,
    /// Centroid of the offsets (body frame).
    centroid: Vector3<f64>,
    mobility: BodyFrameMobility,
}

impl Rung1Cache {
    fn new(body: &Body, sd: &SdOptions) -> Result<Self, DynamicsError> {
        let config = Configuration::single_body(body.offsets.clone())?;
        let centroid = config.body_centres()[0];
        Ok(Self {
            sd: *sd,
            offsets: body.offsets.clone(),
            centroid,
            mobility: BodyFrameMobility::new(&config, sd)?,
        })
    }

    fn is_for(&self, body: &Body, sd: &SdOptions) -> bool {
        self.sd == *sd && self.offsets == body.offsets
    }
}

/// Refreshes the scene's rung-1 cache: built for a one-body scene (kept while the body's
/// geometry and the model are unchanged), dropped otherwise.
pub(crate) fn prepare(scene: &mut Scene, sd: &SdOptions) -> Result<(), DynamicsError> {
    match scene.bodies.as_slice() {
        [body] => {
            if !scene.rung1.as_ref().is_some_and(|c| c.is_for(body, sd)) {
                scene.rung1 = Some(Rung1Cache::new(body, sd)?);
            }
        }
        _ => scene.rung1 = None,
    }
    Ok(())
}

/// The poses of a scene's bodies.
pub(crate) fn poses(scene: &Scene) -> Vec<Pose> {
    scene
        .bodies
        .iter()
        .map(|b| Pose {
            x: b.centre,
            q: b.orientation,
        })
        .collect()
}

/// Velocities of the scene's bodies if they stood at `poses` (the scene's geometry and
/// loads, other poses). Call [`prepare`] first. Every returned twist is finite.
pub(crate) fn twists_at(
    scene: &Scene,
    poses: &[Pose],
    sd: &SdOptions,
) -> Result<Vec<Twist>, DynamicsError> {
    let f = scene.force_per_sphere;
    let twists = match (&scene.rung1, scene.bodies.as_slice()) {
        (Some(cache), [body]) => {
            let pose = poses[0];
            let force = f * body.offsets.len() as f64;
            let r = -(pose.q * cache.centroid);
            let torque_c = body.torque + r.cross(&force);
            let (v, w) = cache.mobility.velocities(&pose.q, &force, &torque_c);
            vec![Twist {
                v: v + w.cross(&r),
                w,
            }]
        }
        _ => full_twists(scene, poses, sd)?,
    };
    match twists.iter().all(Twist::is_finite) {
        true => Ok(twists),
        false => Err(DynamicsError::NotFinite { t: scene.time }),
    }
}

fn full_twists(scene: &Scene, poses: &[Pose], sd: &SdOptions) -> Result<Vec<Twist>, DynamicsError> {
    let mut positions = Vec::with_capacity(scene.n_spheres());
    let mut labels = Vec::with_capacity(scene.n_spheres());
    for (b, (body, pose)) in scene.bodies.iter().zip(poses).enumerate() {
        positions.extend(body.offsets.iter().map(|d| pose.x + pose.q * d));
        labels.extend(std::iter::repeat_n(b as i64, body.offsets.len()));
    }
    let config = Configuration::new(positions, &labels)?;
    let centroids = config.body_centres();
    let mut external = Vec::with_capacity(6 * scene.bodies.len());
    for ((body, pose), c) in scene.bodies.iter().zip(poses).zip(&centroids) {
        let force = scene.force_per_sphere * body.offsets.len() as f64;
        let torque_c = body.torque + (pose.x - c).cross(&force);
        external.extend(force.iter().chain(torque_c.iter()));
    }
    let xi = StokesianSystem::new(&config, sd)?.body_velocities(&external)?;
    Ok(xi
        .chunks_exact(6)
        .zip(poses)
        .zip(&centroids)
        .map(|((xi, pose), c)| {
            let v = Vector3::new(xi[0], xi[1], xi[2]);
            let w = Vector3::new(xi[3], xi[4], xi[5]);
            Twist {
                v: v + w.cross(&(pose.x - c)),
                w,
            }
        })
        .collect())
}

/// Velocities of every body of `scene` in its current poses under its external loads,
/// with model `sd`: rung 1 for one body (cached in the scene), the full mobility problem
/// otherwise. The reference point of each body moves with `v`.
pub fn body_velocities(scene: &mut Scene, sd: &SdOptions) -> Result<Vec<Twist>, DynamicsError> {
    scene.validate()?;
    prepare(scene, sd)?;
    twists_at(scene, &poses(scene), sd)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    #[test]
    fn rung_one_and_the_full_problem_agree_for_an_off_centre_reference_point() {
        // A bent trimer with reference point away from its centroid, a torque and an
        // oblique force: rung 1 against the full mobility problem (the same SD operator,
        // evaluated in another frame), relative 1e-9 (see body_frame.rs for the bound).
        let q = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.9);
        let body = Body {
            label: 3,
            centre: Vector3::new(1.0, 2.0, 0.5),
            orientation: q,
            offsets: vec![
                Vector3::new(0.3, 0.0, 0.0),
                Vector3::new(2.3, 0.0, 0.0),
                Vector3::new(2.3, 2.05, 0.0),
            ],
            sphere_ids: vec![0, 1, 2],
            torque: Vector3::new(0.1, -0.3, 0.2),
        };
        let mut scene = Scene::new(vec![body]).unwrap();
        scene.force_per_sphere = Vector3::new(0.2, -1.0, 0.1);
        let sd = SdOptions::default();
        let fast = body_velocities(&mut scene, &sd).unwrap()[0];
        let full = full_twists(&scene, &poses(&scene), &sd).unwrap()[0];
        let scale = fast.v.norm();
        assert!((fast.v - full.v).norm() < 1e-9 * scale);
        assert!((fast.w - full.w).norm() < 1e-9 * scale);
    }
}
