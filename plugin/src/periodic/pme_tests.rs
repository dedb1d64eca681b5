//! The matrix-free PME operator against the dense Ewald sum, and its failure modes.

use super::*;
use crate::random::Rng;
use nalgebra::Vector3;

fn random_loads(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = Rng::new(seed);
    (0..6 * n).map(|_| 2.0 * rng.uniform() - 1.0).collect()
}

/// `max_i |(M f)_i - (M_dense f)_i| / sum_j |f_j|`: the error per mobility entry the
/// tolerance bounds (an entry error `e` changes an output by at most `e |f|_1`).
fn entry_error(cell: PeriodicCell, x: &[Vector3<f64>], options: &PmeOptions, seed: u64) -> f64 {
    let op = PeriodicOperator::new(cell, x, options).unwrap();
    let dense = EwaldSum::new(cell, choose_parameters(&cell, 1e-12, None).unwrap()).dense_ft(x);
    let f = random_loads(x.len(), seed);
    let mut y = vec![0.0; f.len()];
    op.apply(&f, &mut y);
    let norm1: f64 = f.iter().map(|v| v.abs()).sum();
    (0..f.len())
        .map(|r| {
            let want: f64 = (0..f.len()).map(|c| dense[(r, c)] * f[c]).sum();
            (y[r] - want).abs() / norm1
        })
        .fold(0.0, f64::max)
}

#[test]
fn pme_equals_the_dense_ewald_sum_to_the_tolerance() {
    // Random suspensions (phi about 0.05 and 0.15) in a cube and a box; the PME error per
    // entry (Ewald truncation + window + aliasing) must stay below the tolerance asked.
    for (cell, n, seed) in [
        (PeriodicCell::cubic(16.0).unwrap(), 40, 1),
        (
            PeriodicCell::orthorhombic(Vector3::new(10.0, 12.0, 14.0)).unwrap(),
            60,
            2,
        ),
    ] {
        let x = random_suspension(n, &cell, 0.05, seed).unwrap();
        for tolerance in [1e-4, 1e-6, 1e-8] {
            let options = PmeOptions {
                tolerance,
                ..PmeOptions::default()
            };
            let error = entry_error(cell, &x, &options, seed);
            eprintln!("PME entry error at tolerance {tolerance:e}: {error:e}");
            assert!(error < tolerance, "tol {tolerance:e}: {error:e}");
        }
    }
}

#[test]
fn an_under_resolved_grid_is_refused() {
    let cell = PeriodicCell::cubic(16.0).unwrap();
    let x = random_suspension(10, &cell, 0.1, 4).unwrap();
    let options = PmeOptions {
        tolerance: 1e-6,
        grid: Some(6),
        ..PmeOptions::default()
    };
    assert!(matches!(
        PeriodicOperator::new(cell, &x, &options),
        Err(PeriodicError::GridTooCoarse { grid: 6, .. })
    ));
}

#[test]
fn conjugate_gradients_inverts_the_mobility_and_reports_failure() {
    let cell = PeriodicCell::cubic(14.0).unwrap();
    let x = random_suspension(50, &cell, 0.05, 7).unwrap();
    let op = PeriodicOperator::new(cell, &x, &PmeOptions::default()).unwrap();
    let b = random_loads(50, 8);
    let mut sol = vec![0.0; b.len()];
    let info = conjugate_gradients(&op, &b, &mut sol, 1e-10, 200).unwrap();
    let mut check = vec![0.0; b.len()];
    op.apply(&sol, &mut check);
    let res: f64 = check
        .iter()
        .zip(&b)
        .map(|(p, q)| (p - q).powi(2))
        .sum::<f64>()
        .sqrt()
        / b.iter().map(|v| v * v).sum::<f64>().sqrt();
    // The recursive residual tracks the true one to rounding (a few 1e-15 per iteration).
    assert!(
        res < 1e-9,
        "true residual {res:e} after {} iterations",
        info.iterations
    );
    assert!(info.iterations > 1 && info.residual <= 1e-10);
    let mut sol = vec![0.0; b.len()];
    assert!(matches!(
        conjugate_gradients(&op, &b, &mut sol, 1e-14, 3),
        Err(SolveError::NotConverged { iterations: 3, .. })
    ));
}
