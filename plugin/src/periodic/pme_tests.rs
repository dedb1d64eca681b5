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
fn a_product_after_others_is_the_first_product_bit_for_bit() {
    // The grids are reused between products: nothing of one load may leak into the next,
    // and two products running at once each get their own grids.
    let cell = PeriodicCell::cubic(16.0).unwrap();
    let x = random_suspension(40, &cell, 0.5, 5).unwrap();
    let op = PeriodicOperator::new(cell, &x, &PmeOptions::default()).unwrap();
    let (f, g) = (random_loads(x.len(), 8), random_loads(x.len(), 9));
    let product = |load: &[f64]| {
        let mut y = vec![0.0; load.len()];
        op.apply(load, &mut y);
        y
    };
    let first = product(&f);
    let other = product(&g);
    assert_ne!(first, other);
    assert_eq!(product(&f), first);
    let (a, b) = rayon::join(|| product(&f), || product(&g));
    assert_eq!((a, b), (first, other));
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
fn the_window_error_per_entry_is_a_fraction_of_the_tolerance() {
    // The window's share of the error alone, per mobility entry: columns of the wave part
    // (unit loads on sphere components spread over the cell) with the chosen support
    // against the same grid and splitting with eight more points, whose own window error
    // is some 1e-8 of it. Measured 0.17, 0.24, 0.01 and 0.02 of the tolerance at 1e-4,
    // 1e-6, 1e-8 and 1e-10 (the Gaussian window this one replaced: 0.56, 1.6, 0.34, 2.3);
    // the bound a third leaves the Ewald truncation, estimated conservatively, the rest.
    // 1 000 spheres at phi = 0.01 make the default grid (18 to 60 points per axis) wide
    // enough for the wider window.
    let cell = PeriodicCell::cubic(74.8).unwrap();
    let x = random_suspension(1000, &cell, 0.5, 11).unwrap();
    for tolerance in [1e-4, 1e-6, 1e-8, 1e-10] {
        let options = PmeOptions {
            tolerance,
            ..PmeOptions::default()
        };
        let info = PeriodicOperator::new(cell, &x, &options).unwrap().info();
        let chosen = info.grid;
        let wider = pme::GridParameters {
            support: chosen.support + 8,
            ..chosen
        };
        assert!(
            chosen.grid.iter().all(|&m| m >= wider.support),
            "{chosen:?}"
        );
        let column = |params, load: usize| {
            let mut f = vec![0.0; 6 * x.len()];
            f[load] = 1.0;
            let mut out = vec![0.0; f.len()];
            pme::SpectralEwald::new(cell, info.ewald.xi, params, &x).apply(&f, &mut out);
            out
        };
        let error = [0, 1, 2, 3, 4, 5, 600, 1201, 3003, 5999]
            .into_iter()
            .map(|load| {
                let (a, b) = (column(chosen, load), column(wider, load));
                a.iter()
                    .zip(&b)
                    .map(|(p, q)| (p - q).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        eprintln!("window error per entry at tolerance {tolerance:e} ({chosen:?}): {error:e}");
        assert!(error < tolerance / 3.0, "tol {tolerance:e}: {error:e}");
    }
}

#[test]
fn a_grid_narrower_than_the_window_is_refused() {
    // At 1e-8 the window has 10 points per axis; with a small splitting parameter a grid
    // of 8 resolves `k_c` of this small cell but would wrap the window around itself.
    let cell = PeriodicCell::cubic(6.0).unwrap();
    let x = random_suspension(4, &cell, 0.5, 3).unwrap();
    let xi = 0.3;
    let ewald = choose_parameters(&cell, 1e-8, Some(xi)).unwrap();
    let needed = pme::needed_grid(&cell, ewald.wave_cutoff);
    assert!(needed.iter().all(|&n| n <= 8), "{needed:?}");
    let options = PmeOptions {
        tolerance: 1e-8,
        xi: Some(xi),
        grid: Some(8),
    };
    assert!(matches!(
        PeriodicOperator::new(cell, &x, &options),
        Err(PeriodicError::GridTooCoarse {
            grid: 8,
            needed: 10
        })
    ));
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
