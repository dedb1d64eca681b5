//! Settling speeds per class: an ensemble of aggregates of prescribed fractal dimension and
//! prefactor (`N = k_f (R_gyr/a)^D_f`, Filippov et al. 2000; `easd::generate::tunable`) is
//! generated per class and each member is sent alone to the service's `Characterise`,
//! which answers its terminal settling velocity and settled orientation.
//!
//! Units: the host sends spheres of radius [`crate::RADIUS`] in a fluid of viscosity
//! [`crate::VISCOSITY`] under the force [`crate::unit_force`] per sphere, with which one
//! sphere settles at one radius per second: speeds divided by the radius are in `u0`, times
//! in `a/u0`.

use super::kernel::ClassSpeed;
use crate::scene::{HostScene, Sphere};
use crate::service::Service;
use easd::characterize::collision_radius;
use easd::generate::tunable;
use easd_protocol::{EntryKind, RequestHeader, RequestKind, Status};
use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// One characterised aggregate.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Member {
    /// Sphere centres in the settled orientation about the centroid, `a`; gravity along `-y`.
    #[serde(with = "points")]
    pub shape: Vec<Vector3<f64>>,
    /// Terminal settling speed, `u0`.
    pub speed: f64,
    /// Collision radius (thesis eq. 5.4), `a`.
    pub radius: f64,
    /// The service confirmed the terminal state (status OK).
    pub converged: bool,
}

/// What an ensemble is generated with.
#[derive(Debug, Clone, Copy)]
pub struct Generation {
    /// Fractal dimension.
    pub df: f64,
    /// Fractal prefactor.
    pub kf: f64,
    /// Seed.
    pub seed: u64,
    /// Wire code of the model.
    pub model: u32,
}

/// Generates member `m` of the class of `size` monomers (its seed depends only on `g.seed`,
/// `size` and `m`) and characterises it.
pub fn characterise_member(
    size: usize,
    m: usize,
    g: &Generation,
    service: &mut Service,
) -> Result<Member, String> {
    let seed = g.seed.wrapping_mul(1_000_003) ^ ((size as u64) << 20) ^ m as u64;
    let shape = tunable(size, g.df, g.kf, seed)
        .map_err(|e| format!("cannot generate an aggregate of {size}: {e}"))?;
    characterise(&shape, g.model, service)
}

/// Sphere centres as `[x, y, z]` triples on the wire between MPI ranks.
mod points {
    use nalgebra::Vector3;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(points: &[Vector3<f64>], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(points.iter().map(|p| [p.x, p.y, p.z]))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vector3<f64>>, D::Error> {
        let triples = Vec::<[f64; 3]>::deserialize(d)?;
        Ok(triples.into_iter().map(Vector3::from).collect())
    }
}

/// Sends one aggregate (sphere centres in `a`) to `Characterise`.
fn characterise(
    shape: &[Vector3<f64>],
    model: u32,
    service: &mut Service,
) -> Result<Member, String> {
    let scene = HostScene {
        spheres: shape
            .iter()
            .enumerate()
            .map(|(i, p)| Sphere {
                id: i as u64,
                body: 0,
                position: (p * crate::RADIUS).into(),
            })
            .collect(),
        bodies: vec![(0, [1.0, 0.0, 0.0, 0.0])],
        force: [0.0, -crate::unit_force(), 0.0],
    };
    let mut header = RequestHeader::new(RequestKind::Characterise, crate::RADIUS, crate::VISCOSITY);
    header.model = model;
    let (reply, entries) = service
        .call(header, &scene.entries())
        .map_err(|e| format!("the service failed: {e}"))?
        .map_err(|r| format!("characterise refused: {r}"))?;
    let body = entries
        .iter()
        .find(|e| e.kind == EntryKind::Body as u32)
        .ok_or("characterise answered no body")?;
    let [w, x, y, z] = body.orientation;
    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
    let centre = shape.iter().sum::<Vector3<f64>>() / shape.len() as f64;
    Ok(Member {
        shape: shape.iter().map(|p| q * (p - centre)).collect(),
        speed: Vector3::from(body.velocity).norm() / crate::RADIUS,
        radius: collision_radius(shape),
        converged: reply.status == Status::Ok as u32,
    })
}

/// Mean and standard deviation (`n - 1` in the denominator; 0 for one value).
fn mean_std(values: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = values.clone().count() as f64;
    let mean = values.clone().sum::<f64>() / n;
    let var = values.map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, var.sqrt())
}

/// The class summary of an ensemble.
pub fn summary(size: usize, members: &[Member]) -> ClassSpeed {
    let (speed, speed_std) = mean_std(members.iter().map(|m| m.speed));
    let (radius, radius_std) = mean_std(members.iter().map(|m| m.radius));
    ClassSpeed {
        size,
        speed,
        speed_std,
        radius,
        radius_std,
        converged: members.iter().filter(|m| m.converged).count(),
        members: members.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_member_crosses_between_ranks_bit_for_bit() {
        // Values that a decimal round trip could alter: 0.1 + 0.2, a subnormal, -0.0.
        let member = Member {
            shape: vec![
                Vector3::new(0.1 + 0.2, -0.0, 5e-324),
                Vector3::new(1.0 / 3.0, -2.5, f64::MAX),
            ],
            speed: std::f64::consts::PI,
            radius: 2.0_f64.sqrt(),
            converged: true,
        };
        let config = bincode::config::standard();
        let bytes = bincode::serde::encode_to_vec(&member, config).unwrap();
        let (back, _): (Member, usize) = bincode::serde::decode_from_slice(&bytes, config).unwrap();
        let bits = |m: &Member| -> Vec<u64> {
            let shape = m.shape.iter().flat_map(|p| p.iter().copied());
            shape.chain([m.speed, m.radius]).map(f64::to_bits).collect()
        };
        assert_eq!(bits(&back), bits(&member));
        assert_eq!(back.converged, member.converged);
    }
}
