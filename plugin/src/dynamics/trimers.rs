//! The two-trimer scenes of thesis 8.2: two linear trimers of touching spheres settling
//! along `-y`. Aggregate 1 (label 0) lies along `z` centred at the origin; aggregate 2
//! (label 1) is placed per scene. `d_min` is the surface gap the thesis quotes for the start.
//!
//! - Horizontal 'T' (8.2.1.1, Fig. 8.6): aggregate 2 along `x` at the height of aggregate
//!   1, its end facing the middle of aggregate 1 across `d_min` (thesis: `d_min = a0`).
//! - Horizontal 'L' (8.2.1.3): the same with aggregate 2 facing the end sphere.
//! - Inclined (8.2.1.2): aggregate 2 above, inclined by `phi_h` from the horizontal in the
//!   `x-y` plane with its axis through the centre of aggregate 1 (thesis:
//!   `phi_h = 61.82 deg`, `d_min = 8.19 a0`).
//! - Collision set-up (8.2.2.2, Fig. 8.14): aggregate 2 vertical above aggregate 1, offset
//!   by `dx`, `dz`, its lowest sphere `d_min` above the top of aggregate 1 (thesis: 4 a0).

use super::report::DynamicsError;
use super::scene::{Body, Scene};
use crate::geometry::Configuration;
use nalgebra::Vector3;

/// Centres of a linear trimer of touching spheres at `centre` along `axis`.
pub fn linear_trimer(centre: Vector3<f64>, axis: Vector3<f64>) -> Vec<Vector3<f64>> {
    let step = axis.normalize() * 2.0;
    [-1.0, 0.0, 1.0]
        .iter()
        .map(|&k| centre + step * k)
        .collect()
}

/// A two-trimer scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrimerScene {
    /// Horizontal 'T' at surface gap `d_min`.
    T {
        /// Starting surface gap, `a`.
        d_min: f64,
    },
    /// Horizontal 'L' at surface gap `d_min`.
    L {
        /// Starting surface gap, `a`.
        d_min: f64,
    },
    /// Aggregate 2 above, inclined by `phi_deg` from the horizontal, pointing at aggregate 1.
    Inclined {
        /// Inclination from the horizontal, degrees (0 < phi < 90).
        phi_deg: f64,
        /// Starting surface gap, `a`.
        d_min: f64,
    },
    /// Aggregate 2 vertical above aggregate 1, offset by `dx`, `dz`.
    Collision {
        /// Offset across aggregate 1, `a`.
        dx: f64,
        /// Offset along aggregate 1, `a`.
        dz: f64,
        /// Vertical surface gap at the start, `a`.
        d_min: f64,
    },
}

impl TrimerScene {
    /// The sphere centres of aggregate 2 (aggregate 1 is fixed, see the module doc).
    fn upper(self) -> Vec<Vector3<f64>> {
        match self {
            TrimerScene::T { d_min } => {
                linear_trimer(Vector3::new(4.0 + d_min, 0.0, 0.0), Vector3::x())
            }
            TrimerScene::L { d_min } => {
                linear_trimer(Vector3::new(4.0 + d_min, 0.0, 2.0), Vector3::x())
            }
            TrimerScene::Inclined { phi_deg, d_min } => {
                let phi = phi_deg.to_radians();
                let axis = Vector3::new(phi.cos(), phi.sin(), 0.0);
                linear_trimer(axis * (d_min + 4.0), axis)
            }
            TrimerScene::Collision { dx, dz, d_min } => {
                linear_trimer(Vector3::new(dx, 4.0 + d_min, dz), Vector3::y())
            }
        }
    }

    /// The scene: aggregate 1 label 0, aggregate 2 label 1, identity orientations (body
    /// frames are the input frame), unit force per sphere along `-y`.
    pub fn build(self) -> Result<Scene, DynamicsError> {
        let lower = linear_trimer(Vector3::zeros(), Vector3::z());
        let positions: Vec<_> = lower.into_iter().chain(self.upper()).collect();
        let config = Configuration::new(positions, &[0, 0, 0, 1, 1, 1])?;
        Scene::from_configuration(&config)
    }
}

/// Inclination `phi_h` of a linear trimer from the horizontal `x-z` plane (thesis 8.2.1,
/// Fig. 8.5), degrees in `[-90, 90]`: the angle of its axis (first to last sphere of the
/// body frame) above the horizontal.
pub fn inclination_deg(body: &Body) -> f64 {
    let (Some(first), Some(last)) = (body.offsets.first(), body.offsets.last()) else {
        return 0.0;
    };
    let axis = body.orientation * (last - first);
    match axis.try_normalize(0.0) {
        Some(a) => a.y.clamp(-1.0, 1.0).asin().to_degrees(),
        None => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenes_start_at_the_stated_gap_and_inclination() {
        for (scene, gap) in [
            (TrimerScene::T { d_min: 1.0 }, 1.0),
            (TrimerScene::L { d_min: 1.0 }, 1.0),
            (
                TrimerScene::Inclined {
                    phi_deg: 61.82,
                    d_min: 8.19,
                },
                8.19,
            ),
            (
                TrimerScene::Collision {
                    dx: 0.0,
                    dz: 0.0,
                    d_min: 4.0,
                },
                4.0,
            ),
        ] {
            let s = scene.build().unwrap();
            let p = s.world_positions();
            let min = (0..3)
                .flat_map(|i| (3..6).map(move |j| (i, j)))
                .map(|(i, j)| (p[i] - p[j]).norm() - 2.0)
                .fold(f64::INFINITY, f64::min);
            assert!((min - gap).abs() < 1e-12, "{scene:?}: {min}");
        }
        let inclined = TrimerScene::Inclined {
            phi_deg: 61.82,
            d_min: 8.19,
        }
        .build()
        .unwrap();
        assert!((inclination_deg(&inclined.bodies[1]) - 61.82).abs() < 1e-9);
        assert!(inclination_deg(&inclined.bodies[0]).abs() < 1e-12);
    }
}
