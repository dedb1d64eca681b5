//! Checks of the multipole rung against exact theory and the Rotne-Prager level.

use super::basis::{rigid_coupling, size};
use super::propagator::PairBlocks;
use super::*;
use crate::mobility::pair_mobility_ft;
use crate::stokesian::{pair_correction, PairFarField};
use faer::Mat;
use nalgebra::{SMatrix, Vector3};
use std::f64::consts::PI;

/// `C^T M^-1 C` of the spheres at `positions` as a dense `6N x 6N` matrix.
fn sphere_friction(positions: &[Vector3<f64>], order: usize) -> Mat<f64> {
    let far = MultipoleFarField::new(positions, order).expect("positive definite");
    let n = 6 * positions.len();
    let mut z = Mat::<f64>::identity(n, n);
    far.solve_in_place(z.as_mut());
    z
}

#[test]
fn one_sphere_is_stokes_law_at_every_order() {
    // An isolated sphere: F = U (6 pi eta a = 1), T = (4/3) Omega, and no coupling.
    for order in 1..=MAX_ORDER {
        let z = sphere_friction(&[Vector3::new(0.3, -2.0, 1.0)], order);
        for a in 0..6 {
            for b in 0..6 {
                let exact = match (a == b, a < 3) {
                    (true, true) => 1.0,
                    (true, false) => 4.0 / 3.0,
                    _ => 0.0,
                };
                assert!((z[(a, b)] - exact).abs() < 1e-13, "L {order} ({a}, {b})");
            }
        }
    }
}

#[test]
fn force_and_torque_densities_couple_through_the_rotne_prager_yamakawa_tensor() {
    // The RPY tensor is the double surface average of the Oseen tensor over the two
    // spheres (Rotne & Prager 1969; Wajnryb et al. 2013): the Galerkin block between the
    // uniform density F/(4 pi) and the torque density 3/(8 pi) T x n is exactly the
    // engine's `rpy-ft` pair mobility, at every order and separation r >= 2.
    let scale = [1.0 / (4.0 * PI), 3.0 / (8.0 * PI)];
    for order in [1, 3, 5] {
        let k = size(order);
        let mut blocks = PairBlocks::new(order);
        let mut block = vec![0.0; k * k];
        for d in [
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(0.3, -1.9, 1.1),
            Vector3::new(-4.0, 2.5, 6.0),
        ] {
            // Receiver at the origin, source at d; the engine's argument is receiver minus
            // source.
            blocks.block(&d, &mut block);
            let rpy = pair_mobility_ft(&-d);
            let mut galerkin = SMatrix::<f64, 6, 6>::zeros();
            for &(a, sa, va) in &rigid_coupling() {
                for &(b, sb, vb) in &rigid_coupling() {
                    galerkin[(sa, sb)] +=
                        scale[sa / 3] * scale[sb / 3] * va * vb * block[a * k + b];
                }
            }
            let error = (galerkin - rpy).abs().max();
            assert!(error < 1e-12, "L {order}, d {d:?}: {error:e}");
        }
    }
}

#[test]
fn the_coaxial_pair_friction_equals_the_full_galerkin_solve() {
    // The class-by-class coaxial solve of two spheres (pair.rs) against the lab-frame
    // solve of the whole two-sphere Galerkin system (rotated blocks, far_field.rs): two
    // independent paths through the tables, the rotations and the rigid coupling.
    for order in [2, 4] {
        for d in [Vector3::new(1.2, -1.4, 0.5), Vector3::new(0.0, 0.0, -3.0)] {
            let d = d * (2.0001_f64.max(d.norm()) / d.norm());
            let full = sphere_friction(&[Vector3::zeros(), d], order);
            let coaxial = two_sphere_friction(order, &d);
            for a in 0..12 {
                for b in 0..12 {
                    let error = (full[(a, b)] - coaxial[(a, b)]).abs();
                    assert!(error < 1e-11, "L {order} ({a}, {b}): {error:e}");
                }
            }
        }
    }
}

#[test]
fn two_sphere_friction_converges_to_the_exact_functions_with_the_order() {
    // Without the correction the truncated friction approaches the exact two-sphere
    // resistance as L grows, geometrically for separated spheres: at r = 3 the largest
    // entry of Z_exact - Z_L falls by 0.17-0.22 per order (9.5e-2 at L = 1, 1.1e-4 at
    // L = 5); the test asks for a factor 4 per order.
    let d = Vector3::new(0.0, 3.0, 0.0);
    let errors: Vec<f64> = (1..=MAX_ORDER)
        .map(|order| {
            pair_correction(&d, 0.0, PairFarField::Multipole(order))
                .abs()
                .max()
        })
        .collect();
    for pair in errors.windows(2) {
        assert!(pair[1] < 0.25 * pair[0], "{errors:?}");
    }
}

#[test]
fn beyond_the_lubrication_cutoff_the_correction_is_below_one_millionth() {
    // The cutoff's definition: a pair left out loses less than 1e-6 of any entry.
    for order in 2..=MAX_ORDER {
        let r = lubrication_cutoff(order);
        for distance in [r, 1.5 * r] {
            let d = Vector3::new(0.6, -0.48, 0.64) * distance;
            let tail = pair_correction(&d, 0.0, PairFarField::Multipole(order))
                .abs()
                .max();
            assert!(tail < 1e-6, "L {order} at {distance}: {tail:e}");
        }
    }
}
