//! A rigid body's principal frame, the frame in which `auto` keeps what it learnt about a
//! body geometry, so that the same body turned another way is the same body.
//!
//! With sphere offsets `p_i` from the centroid, the gyration tensor `G = sum_i p_i p_i^T`
//! has eigenvectors `e_1, e_2, e_3` (ascending eigenvalues). Each axis is defined up to its
//! sign: an axis takes the sign that makes the third moment `sum_i (p_i . e_k)^3` positive,
//! the first two such axes fix the third (`e_3 = e_1 x e_2` and its cyclic forms), so
//! `Q = [e_1 e_2 e_3]` is a rotation and `q_i = Q^T p_i` are the body's coordinates in its
//! own frame, the same (to rounding) however the body is turned. A frame exists only when
//! the eigenvalues are distinct and at least two third moments are not zero (to rounding):
//! a sphere, a chain, a regular cluster or a body with a mirror line in its plane has none.
//! A planar body has one (its normal is `e_1`, fixed by the two in-plane axes).

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// Relative size below which an eigenvalue gap or a third moment counts as zero: far above
/// rounding (1e-16 relative), far below the differences of real aggregate shapes.
const DEGENERATE: f64 = 1e-8;

/// The principal frame of a body whose sphere offsets from its centroid are `offsets`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PrincipalFrame {
    /// Rotation from the principal frame to the offsets' frame, `p_i = rotation q_i`.
    pub rotation: Matrix3<f64>,
    /// The offsets in the principal frame, `q_i`, in the order given.
    pub offsets: Vec<Vector3<f64>>,
}

impl PrincipalFrame {
    /// The frame of `offsets` (relative to their centroid), `None` where it is not defined
    /// (module doc).
    pub(crate) fn of(offsets: &[Vector3<f64>]) -> Option<Self> {
        let gyration: Matrix3<f64> = offsets.iter().map(|p| p * p.transpose()).sum();
        let eigen = SymmetricEigen::new(gyration);
        let mut order = [0, 1, 2];
        order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
        let values = order.map(|k| eigen.eigenvalues[k]);
        let scale = values[2];
        let distinct = scale.is_finite()
            && scale > 0.0
            && values[1] - values[0] > DEGENERATE * scale
            && values[2] - values[1] > DEGENERATE * scale;
        if !distinct {
            return None;
        }
        let mut axes = order.map(|k| eigen.eigenvectors.column(k).into_owned());
        // Signs from the third moments; an axis whose moment vanishes is fixed by the
        // other two (right-handed), and two must be fixed.
        let mut signed = [false; 3];
        for (axis, signed) in axes.iter_mut().zip(&mut signed) {
            let (moment, size) = offsets
                .iter()
                .map(|p| p.dot(axis))
                .fold((0.0, 0.0), |(m, s), x: f64| {
                    (m + x * x * x, s + (x * x * x).abs())
                });
            if moment.abs() > DEGENERATE * size {
                *signed = true;
                if moment < 0.0 {
                    *axis = -*axis;
                }
            }
        }
        match signed {
            [true, true, _] => axes[2] = axes[0].cross(&axes[1]),
            [true, false, true] => axes[1] = axes[2].cross(&axes[0]),
            [false, true, true] => axes[0] = axes[1].cross(&axes[2]),
            _ => return None,
        }
        let rotation = Matrix3::from_columns(&axes);
        let offsets = offsets.iter().map(|p| rotation.transpose() * p).collect();
        Some(Self { rotation, offsets })
    }
}

/// An irregular five-sphere body (it has a principal frame), about its centroid.
#[cfg(test)]
pub(crate) fn irregular_body() -> Vec<Vector3<f64>> {
    let raw = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(2.0, 0.0, 0.0),
        Vector3::new(2.0, 2.0, 0.0),
        Vector3::new(2.0, 2.0, 2.0),
        Vector3::new(3.7, 3.1, 1.2),
    ];
    let centre = raw.iter().sum::<Vector3<f64>>() / raw.len() as f64;
    raw.iter().map(|p| p - centre).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    fn body() -> Vec<Vector3<f64>> {
        irregular_body()
    }

    #[test]
    fn the_same_body_turned_has_the_same_principal_coordinates() {
        // Rotation invariance is the point: 1e-12 is rounding on coordinates of size 3.
        let frame = PrincipalFrame::of(&body()).unwrap();
        for (axis, angle) in [(Vector3::x_axis(), 0.3), (Vector3::z_axis(), 2.9)] {
            let q = UnitQuaternion::from_axis_angle(&axis, angle);
            let turned: Vec<_> = body().iter().map(|p| q * p).collect();
            let other = PrincipalFrame::of(&turned).unwrap();
            for (a, b) in frame.offsets.iter().zip(&other.offsets) {
                assert!((a - b).norm() < 1e-12, "{a} against {b}");
            }
            // And the rotation maps them back onto the turned body.
            for (q_i, p) in other.offsets.iter().zip(&turned) {
                assert!((other.rotation * q_i - p).norm() < 1e-12);
            }
        }
        assert!(
            (frame.rotation.determinant() - 1.0).abs() < 1e-12,
            "a proper rotation"
        );
    }

    #[test]
    fn a_mirror_image_is_another_body() {
        // Reflection flips the handedness: the third axis then has the opposite third
        // moment, so the principal coordinates differ (a chiral body and its mirror image
        // are not one body turned).
        let frame = PrincipalFrame::of(&body()).unwrap();
        let mirrored: Vec<_> = body()
            .iter()
            .map(|p| Vector3::new(p.x, p.y, -p.z))
            .collect();
        let other = PrincipalFrame::of(&mirrored).unwrap();
        let largest = frame
            .offsets
            .iter()
            .zip(&other.offsets)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(largest > 1e-3, "{largest}");
    }

    #[test]
    fn a_planar_body_turned_has_the_same_principal_coordinates() {
        // An irregular planar tetramer: its normal's third moment is zero; the in-plane
        // axes fix the frame.
        let raw =
            [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (3.9, 2.6)].map(|(x, y)| Vector3::new(x, y, 0.0));
        let centre = raw.iter().sum::<Vector3<f64>>() / 4.0;
        let flat = raw.map(|p| p - centre);
        let frame = PrincipalFrame::of(&flat).unwrap();
        let q = UnitQuaternion::from_euler_angles(0.4, -1.1, 2.0);
        let turned = flat.map(|p| q * p);
        let other = PrincipalFrame::of(&turned).unwrap();
        for (a, b) in frame.offsets.iter().zip(&other.offsets) {
            assert!((a - b).norm() < 1e-12, "{a} against {b}");
        }
    }

    #[test]
    fn symmetric_bodies_have_no_principal_frame() {
        let sphere = [Vector3::zeros()];
        let chain = [-2.0, 0.0, 2.0].map(|x| Vector3::new(x, 0.0, 0.0));
        let square = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
            .map(|(x, y)| Vector3::new(x, y, 0.0));
        // An L-trimer has distinct axes but a mirror line in its plane: of the three third
        // moments only one is not zero.
        let bent = [(0.0, 0.0), (2.0, 0.0), (0.0, 2.0)].map(|(x, y)| Vector3::new(x, y, 0.0));
        let centre = bent.iter().sum::<Vector3<f64>>() / 3.0;
        let bent = bent.map(|p| p - centre);
        for offsets in [&sphere[..], &chain, &square, &bent] {
            assert!(PrincipalFrame::of(offsets).is_none(), "{offsets:?}");
        }
    }
}
