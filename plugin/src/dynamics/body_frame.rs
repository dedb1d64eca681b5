//! Rung 1 of the model ladder (DESIGN section 3): one rigid body alone in free space. Its
//! resistance about the centroid is computed once in the body frame; in any orientation
//! `Q` the world resistance is `G R_b G^T` with `G = diag(Q, Q)` (frame covariance of the
//! resistance, a test of `tests/validation/invariants.rs`), so each step costs a 6x6
//! product instead of a new SD evaluation, with no loss of accuracy.

use crate::geometry::Configuration;
use crate::stokesian::{SdError, SdOptions, StokesianSystem};
use nalgebra::{Matrix6, UnitQuaternion, Vector3, Vector6};

/// The body-frame mobility `M_b = R_b^-1` of one rigid body.
#[derive(Debug, Clone)]
pub struct BodyFrameMobility {
    mobility: Matrix6<f64>,
}

impl BodyFrameMobility {
    /// Evaluates the resistance of `config` (one body) once, in its own frame, about the
    /// centroid of its sphere centres.
    pub fn new(config: &Configuration, options: &SdOptions) -> Result<Self, SdError> {
        let r = StokesianSystem::new(config, options)?.body_resistance();
        let r = Matrix6::from_fn(|i, j| r[(i, j)]);
        let mobility = r
            .cholesky()
            .ok_or(SdError::BodyResistanceNotPositiveDefinite)?
            .inverse();
        Ok(Self { mobility })
    }

    /// The body-frame mobility `M_b` about the centroid: rows and columns
    /// `U_x, U_y, U_z, W_x, W_y, W_z` against `F_x, ..., T_z`.
    pub fn matrix(&self) -> &Matrix6<f64> {
        &self.mobility
    }

    /// World-frame velocity `V` and angular velocity `W` of the body in orientation `q`
    /// (body frame to world) under the world-frame external force and torque (torque about
    /// the centroid): `xi = G M_b G^T f`.
    pub fn velocities(
        &self,
        q: &UnitQuaternion<f64>,
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let inverse = q.inverse();
        let mut f = Vector6::zeros();
        f.fixed_rows_mut::<3>(0).copy_from(&(inverse * force));
        f.fixed_rows_mut::<3>(3).copy_from(&(inverse * torque));
        let xi = self.mobility * f;
        (
            q * Vector3::new(xi[0], xi[1], xi[2]),
            q * Vector3::new(xi[3], xi[4], xi[5]),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::random_cluster;

    #[test]
    fn rung_one_equals_a_full_evaluation_in_every_orientation() {
        // Velocities from the once-computed body-frame mobility against a new SD evaluation
        // of the rotated, shifted spheres. Separated spheres (gaps >= 0.01 a): 1e-10, the
        // issue's bound. Touching spheres: their pair terms reach 1/(4 * 1e-6) at the
        // intra-body gap floor and cancel in the rigid projection, so the evaluation itself
        // only reproduces to about 1e-10 between frames; bound 5e-10.
        let options = SdOptions::default();
        for (body, bound) in [
            (random_cluster(12, 4, 0.01, 0.5), 1e-10),
            (random_cluster(12, 4, 0.0, 0.0), 5e-10),
        ] {
            let config = Configuration::single_body(body.clone()).unwrap();
            let rung1 = BodyFrameMobility::new(&config, &options).unwrap();
            let force = Vector3::new(0.0, -12.0, 0.0);
            let torque = Vector3::new(0.3, 0.0, -0.2);
            for (axis, angle) in [(Vector3::x(), 0.7), (Vector3::new(1.0, 2.0, -1.0), 2.1)] {
                let q =
                    UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
                let (v, w) = rung1.velocities(&q, &force, &torque);
                let rotated: Vec<_> = body
                    .iter()
                    .map(|p| q * p + Vector3::new(5.0, -3.0, 1.0))
                    .collect();
                let full =
                    StokesianSystem::new(&Configuration::single_body(rotated).unwrap(), &options)
                        .unwrap();
                let mut external = [0.0; 6];
                external[..3].copy_from_slice(force.as_slice());
                external[3..].copy_from_slice(torque.as_slice());
                let xi = full.body_velocities(&external).unwrap();
                let scale = v.norm().max(w.norm());
                let dv = (v - Vector3::new(xi[0], xi[1], xi[2])).norm() / scale;
                let dw = (w - Vector3::new(xi[3], xi[4], xi[5])).norm() / scale;
                assert!(
                    dv < bound && dw < bound,
                    "relative differences {dv:e}, {dw:e}"
                );
            }
        }
    }
}
