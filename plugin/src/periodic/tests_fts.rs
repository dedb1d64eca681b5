//! Tests of the dense periodic F/T/S Ewald mobility: independence of the splitting, the
//! free-space limit, symmetry, positive definiteness, agreement with the F/T sum, frame
//! invariance and the error estimate.

use super::tests::{max_difference, scene};
use super::*;
use crate::mobility::{pair_mobility_fts, self_mobility_fts, BlockFts, Truncation};
use crate::tensor::{FTS_DOF, FT_DOF};
use nalgebra::{DMatrix, Vector3};

fn sum_for(cell: PeriodicCell, tolerance: f64, xi: Option<f64>) -> EwaldSum {
    EwaldSum::new(
        cell,
        choose_parameters_for(&cell, tolerance, xi, Truncation::Fts).unwrap(),
    )
}

#[test]
fn every_fts_block_is_independent_of_the_splitting_parameter() {
    // Real and wave parts trade places as xi changes; only their sum is physical. With a
    // tolerance of 1e-10 per entry two sums may differ by 2e-10 whatever xi; a wrong sign,
    // factor or self term in any block shows as an O(1e-3..1) difference.
    for cell in [
        PeriodicCell::cubic(9.0).unwrap(),
        PeriodicCell::orthorhombic(Vector3::new(8.0, 10.0, 13.0)).unwrap(),
    ] {
        let x = scene(&cell, 6, 3);
        let base = default_xi(&cell);
        let reference = sum_for(cell, 1e-10, Some(base)).dense_fts(&x).unwrap();
        for factor in [0.5, 0.8, 1.6, 2.5] {
            let other = sum_for(cell, 1e-10, Some(factor * base))
                .dense_fts(&x)
                .unwrap();
            let diff = max_difference(&reference, &other);
            eprintln!("cell {:?}, xi factor {factor}: {diff:e}", cell.sides());
            assert!(diff < 2e-10, "xi factor {factor}: {diff:e}");
        }
    }
}

#[test]
fn the_strain_self_term_makes_the_one_sphere_block_independent_of_xi() {
    // The self block alone (one sphere per cell), where only the self terms and the image
    // sums enter; the strain-strain self term is the one new constant of the F/T/S sum.
    let cell = PeriodicCell::cubic(5.0).unwrap();
    let x = Vector3::new(1.0, 2.0, 3.0);
    let reference = sum_for(cell, 1e-11, Some(0.3))
        .block_fts(&x, &x, true)
        .unwrap();
    for xi in [0.5, 0.8, 1.2] {
        let block = sum_for(cell, 1e-11, Some(xi))
            .block_fts(&x, &x, true)
            .unwrap();
        let diff = (block - reference).abs().max();
        eprintln!("one sphere, xi {xi}: {diff:e}");
        assert!(diff < 2e-11, "xi {xi}: {diff:e}");
    }
    // The test is sensitive: the strain self term itself changes by O(1) over these xi.
    let change = kernels_fts::wave_self_strain(1.2) - kernels_fts::wave_self_strain(0.3);
    assert!(change.abs() > 1.0, "{change}");
}

#[test]
fn blocks_of_reversed_pairs_are_transposes() {
    // M_ji = M_ij^T (the mobility is symmetric in the basis-5 convention) is built into
    // the dense matrix by mirroring; here it is checked on independently computed blocks.
    let cell = PeriodicCell::orthorhombic(Vector3::new(7.0, 9.0, 8.0)).unwrap();
    let sum = sum_for(cell, 1e-10, None);
    let (a, b) = (Vector3::new(0.5, 1.0, 2.0), Vector3::new(3.2, 6.1, 7.4));
    let ab = sum.block_fts(&a, &b, false).unwrap();
    let ba = sum.block_fts(&b, &a, false).unwrap();
    let diff = (ab - ba.transpose()).abs().max();
    assert!(diff < 1e-14, "{diff:e}");
    let own = sum.block_fts(&a, &a, true).unwrap();
    assert!((own - own.transpose()).abs().max() < 1e-14);
}

#[test]
fn the_periodic_fts_mobility_is_symmetric_positive_definite() {
    let cell = PeriodicCell::cubic(8.0).unwrap();
    let x = scene(&cell, 10, 11);
    let m = sum_for(cell, 1e-8, None).dense_fts(&x).unwrap();
    let m = DMatrix::from_fn(m.nrows(), m.ncols(), |r, c| m[(r, c)]);
    assert_eq!(m, m.transpose());
    let smallest = m.symmetric_eigen().eigenvalues.min();
    assert!(smallest > 0.0, "smallest eigenvalue {smallest}");
}

#[test]
fn the_ft_rows_and_columns_are_the_ft_sum() {
    // Same parameters, same F/T kernels; only the order of the wave sum's additions
    // differs, so the F/T part agrees to rounding.
    let cell = PeriodicCell::orthorhombic(Vector3::new(9.0, 9.0, 11.0)).unwrap();
    let x = scene(&cell, 7, 4);
    let sum = sum_for(cell, 1e-9, None);
    let fts = sum.dense_fts(&x).unwrap();
    let ft = sum.dense_ft(&x);
    let mut worst = 0.0f64;
    for i in 0..x.len() {
        for j in 0..x.len() {
            for p in 0..FT_DOF {
                for q in 0..FT_DOF {
                    let a = fts[(i * FTS_DOF + p, j * FTS_DOF + q)];
                    worst = worst.max((a - ft[(i * FT_DOF + p, j * FT_DOF + q)]).abs());
                }
            }
        }
    }
    assert!(worst < 1e-14, "{worst:e}");
}

#[test]
fn shifting_every_sphere_and_wrapping_changes_no_fts_entry() {
    let cell = PeriodicCell::orthorhombic(Vector3::new(9.0, 9.0, 11.0)).unwrap();
    let x = scene(&cell, 6, 2);
    let shift = Vector3::new(3.7, -12.1, 25.3);
    let moved: Vec<_> = x.iter().map(|p| cell.wrap(&(p + shift))).collect();
    let sum = sum_for(cell, 1e-9, None);
    let diff = max_difference(&sum.dense_fts(&x).unwrap(), &sum.dense_fts(&moved).unwrap());
    // Only rounding of the phases (|k.x| up to ~100) differs.
    assert!(diff < 1e-12, "{diff:e}");
}

#[test]
fn a_large_cell_recovers_the_free_space_fts_pair() {
    // The images' field is smooth near the cell origin and even about it, so it adds to the
    // self and the pair block the same constant up to O(|r|^2/L^3) (translation: the
    // uniform -2.837/L cancels in M_ii - M_ij), O(|r|/L^3) (strain from a force: the
    // gradient of that field) and O(1/L^3) terms that cancel between M_ii and M_ij; what
    // is left of M_ii - M_ij - (free value) must fall as L^-3. Measured: the largest entry
    // is 22.76/L^3 at every L (|r|^2 = 6.3); asserted: below 40/L^3 (the F/T bound), and
    // doubling L divides it by 8 to 1 % (the next order, O(|r|^4/L^5), is 1e-3 here).
    let (a, b) = (Vector3::new(1.0, 2.0, 3.0), Vector3::new(3.1, 3.3, 2.2));
    let free = self_mobility_fts() - pair_mobility_fts(&(a - b));
    let mut previous: Option<f64> = None;
    for side in [100.0, 200.0, 400.0] {
        let sum = sum_for(PeriodicCell::cubic(side).unwrap(), 1e-11, None);
        let periodic = sum.block_fts(&a, &a, true).unwrap() - sum.block_fts(&a, &b, false).unwrap();
        let diff: BlockFts = periodic - free;
        let worst = diff.abs().max();
        eprintln!("L = {side}: {worst:e} = {:.3} / L^3", worst * side.powi(3));
        assert!(worst < 40.0 / side.powi(3), "L = {side}: {worst:e}");
        if let Some(last) = previous {
            assert!(
                (last / worst / 8.0 - 1.0).abs() < 0.01,
                "rate {}",
                last / worst
            );
        }
        previous = Some(worst);
    }
}

#[test]
fn the_fts_error_estimate_bounds_the_achieved_error() {
    // As for F/T: against a 1e-13 reference the achieved error of a looser sum is below its
    // (conservative) estimate, and not by more than 1e4.
    let cell = PeriodicCell::cubic(10.0).unwrap();
    let x = scene(&cell, 5, 5);
    let reference = sum_for(cell, 1e-13, None).dense_fts(&x).unwrap();
    for tolerance in [1e-3, 1e-5, 1e-7] {
        let sum = sum_for(cell, tolerance, None);
        let estimate = sum.info().parameters.error_estimate();
        let achieved = max_difference(&reference, &sum.dense_fts(&x).unwrap());
        assert!(estimate <= tolerance * (1.0 + 1e-9));
        assert!(
            achieved <= estimate,
            "tol {tolerance:e}: achieved {achieved:e} > estimate {estimate:e}"
        );
        assert!(
            achieved > 1e-4 * estimate,
            "tol {tolerance:e}: estimate {estimate:e} far too loose for {achieved:e}"
        );
    }
}

#[test]
fn ft_parameters_are_refused_for_an_fts_sum() {
    let cell = PeriodicCell::cubic(10.0).unwrap();
    let sum = EwaldSum::new(cell, choose_parameters(&cell, 1e-8, None).unwrap());
    assert_eq!(
        sum.dense_fts(&[Vector3::zeros()]).err(),
        Some(PeriodicError::ParametersNotForStresslets)
    );
}

#[test]
fn the_mean_strain_self_mobility_is_einsteins_times_one_minus_phi() {
    // Exact for any cell: the trace over the five strain modes of the free-space E <- S
    // kernel vanishes off the sphere (its Fourier trace is the polynomial
    // 8 pi c (1 - k^2/5)), so the images contribute to the trace only through the missing
    // k = 0 mode, -8 pi c/V: (1/5) tr M_SS = 9/10 - (6/5) pi/V = (9/10)(1 - phi). This
    // checks the strain self term and the E <- S sums independently of the xi tests.
    for cell in [
        PeriodicCell::cubic(5.0).unwrap(),
        PeriodicCell::cubic(9.0).unwrap(),
        PeriodicCell::orthorhombic(Vector3::new(6.0, 8.0, 11.0)).unwrap(),
    ] {
        let x = Vector3::new(0.4, -1.0, 2.0);
        let block = sum_for(cell, 1e-11, None).block_fts(&x, &x, true).unwrap();
        let mean: f64 = (FT_DOF..FTS_DOF).map(|k| block[(k, k)]).sum::<f64>() / 5.0;
        let phi = 4.0 * std::f64::consts::PI / 3.0 / cell.volume();
        let want = 0.9 * (1.0 - phi);
        assert!(
            (mean - want).abs() < 1e-10,
            "{:?}: {mean} vs {want}",
            cell.sides()
        );
    }
}
