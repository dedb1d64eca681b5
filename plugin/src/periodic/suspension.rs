//! Random suspensions in a periodic cell for tests and benchmarks: random sequential
//! addition of spheres with a minimum surface gap (minimum image), uniform in the cell.
//! Not an equilibrium hard-sphere sample (that would need Monte Carlo relaxation), which
//! is fine for accuracy and cost measurements.

use super::cell::PeriodicCell;
use super::PeriodicError;
use crate::random::Rng;
use nalgebra::Vector3;

/// `n` centres in `cell` with every minimum-image surface gap at least `min_gap`; fails
/// with [`PeriodicError::Crowded`] after `1000 n`
/// rejected tries (the volume fraction is too high for random addition, about 0.38 at
/// most).
pub fn random_suspension(
    n: usize,
    cell: &PeriodicCell,
    min_gap: f64,
    seed: u64,
) -> Result<Vec<Vector3<f64>>, PeriodicError> {
    let mut rng = Rng::new(seed);
    let sides = cell.sides();
    let closest2 = (2.0 + min_gap).powi(2);
    let mut points: Vec<Vector3<f64>> = Vec::with_capacity(n);
    let mut rejected = 0usize;
    while points.len() < n {
        let x = Vector3::from_fn(|k, _| rng.uniform() * sides[k]);
        if points
            .iter()
            .all(|p| cell.minimum_image(&(x - p)).norm_squared() >= closest2)
        {
            points.push(x);
        } else {
            rejected += 1;
            if rejected > 1000 * n.max(1) {
                return Err(PeriodicError::Crowded {
                    placed: points.len(),
                    wanted: n,
                });
            }
        }
    }
    Ok(points)
}
