//! Checks of the multipole rung against exact theory and the Rotne-Prager level.

use super::basis::{self, rigid_coupling, size};
use super::far_field::assemble_lower;
use super::propagator::PairBlocks;
use super::*;
use crate::conjugate_gradients::{
    BlockPreconditionedCg, IterationFailure, SpdRoute, MAX_ITERATIONS,
};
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

/// Rigid translations and rotations about the centroid of all spheres: the six columns of
/// `Sigma` of one body (sphere-major `[U, Omega]`).
fn rigid_columns(positions: &[Vector3<f64>]) -> Mat<f64> {
    let centre = positions.iter().sum::<Vector3<f64>>() / positions.len() as f64;
    Mat::from_fn(6 * positions.len(), 6, |row, col| {
        let (arm, slot) = (positions[row / 6] - centre, row % 6);
        let axis = Vector3::from_fn(|i, _| f64::from(u8::from(i == col % 3)));
        match (col < 3, slot < 3) {
            (true, true) => axis[slot],
            (false, true) => axis.cross(&arm)[slot],
            (false, false) => axis[slot - 3],
            (true, false) => 0.0,
        }
    })
}

#[test]
fn refinement_and_conjugate_gradients_give_the_factored_friction() {
    // Touching spheres at order 3 against the Cholesky factor of the same matrix: 64
    // spheres (2 880 unknowns) by conjugate gradients, the body friction by the
    // variational estimate (residual 1e-7, error its square) and the sphere-level solve
    // (residual 1e-10): 1e-9 relative, 100x the estimates' expected 1e-11, far below any
    // model error (1e-4); 32 spheres (1 440 unknowns) by the single-precision factor with
    // refinement, the friction's residual 1e-7 or less and the solve at double precision's
    // floor: 1e-12.
    for (spheres, route, tolerance) in [(64, "iterative", 1e-9), (32, "refined", 1e-12)] {
        let positions = crate::geometry::random_cluster(spheres, 7, 0.0, 0.0);
        let order = 3;
        let far = MultipoleFarField::new(&positions, order).expect("positive definite");
        let expected = match route {
            "iterative" => matches!(far.route(), SpdRoute::Iterative { .. }),
            _ => far.route() == SpdRoute::Refined,
        };
        assert!(expected, "{spheres} spheres: {:?}", far.route());
        let factor = crate::dense::DenseCholesky::factor(assemble_lower(&positions, order))
            .expect("positive definite");
        let sigma = rigid_columns(&positions);
        let mut half = far.lifted(sigma.as_ref());
        factor.solve_lower_in_place(half.as_mut());
        let direct = half.transpose() * &half;
        let scale = (0..6).map(|i| direct[(i, i)]).fold(0.0, f64::max);
        let friction = far.friction(sigma.as_ref()).expect("converges");
        let mut sphere_level = sigma.clone();
        far.solve_in_place(sphere_level.as_mut());
        let solved = sigma.transpose() * &sphere_level;
        for i in 0..6 {
            for j in 0..6 {
                for (name, value) in [("friction", friction[(i, j)]), ("solve", solved[(i, j)])] {
                    let error = (value - direct[(i, j)]).abs() / scale;
                    assert!(error < tolerance, "{route} {name} ({i}, {j}): {error:.1e}");
                }
            }
        }
    }
}

#[test]
fn conjugate_gradients_report_failure_instead_of_an_iterate() {
    // Too few iterations for the tolerance: NotConverged with the residual reached. The
    // diagonal block made indefinite (one degree-2 diagonal entry -1e3 in every sphere's
    // block, the spheres staying equal): refused by the preconditioner with unknown 0. A
    // matrix made indefinite through one coupling of two spheres' degree-2 unknowns (1e3,
    // far above their diagonal entries of order one), loaded with opposite signs on them:
    // the first search direction has negative curvature, NotPositiveDefinite.
    let positions = crate::geometry::random_cluster(6, 3, 0.0, 0.0);
    let order = 2;
    let lower = assemble_lower(&positions, order);
    let galerkin =
        BlockPreconditionedCg::new(lower.clone(), size(order), size(1)).expect("positive definite");
    let b = Mat::<f64>::from_fn(6 * size(order), 2, |i, j| {
        ((i * 7 + j * 3) % 5) as f64 - 2.0
    });
    match galerkin.solve(b.as_ref(), 1e-12, 3) {
        Err(IterationFailure::NotConverged { residual }) => {
            assert!(
                residual > 1e-12 && residual < 1.0,
                "residual {residual:.1e}"
            )
        }
        other => panic!(
            "expected NotConverged, got {:?}",
            other.map(|s| s.iterations)
        ),
    }
    let degree_two = basis::index(2, basis::Kind::Toroidal, 1);
    let (unknown, partner) = (size(order) + degree_two, 2 * size(order) + degree_two);
    let mut indefinite_block = lower.clone();
    for sphere in 0..6 {
        let entry = sphere * size(order) + degree_two;
        indefinite_block[(entry, entry)] = -1e3;
    }
    assert_eq!(
        BlockPreconditionedCg::new(indefinite_block, size(order), size(1)).err(),
        Some(0),
        "the one-sphere block"
    );
    let mut indefinite = lower;
    indefinite[(partner, unknown)] = 1e3;
    let galerkin = BlockPreconditionedCg::new(indefinite, size(order), size(1))
        .expect("the diagonal blocks and the degree-1 part are untouched");
    let load = Mat::<f64>::from_fn(6 * size(order), 1, |i, _| match i {
        i if i == unknown => 1.0,
        i if i == partner => -1.0,
        _ => 0.0,
    });
    match galerkin.solve(load.as_ref(), 1e-10, MAX_ITERATIONS) {
        Err(IterationFailure::NotPositiveDefinite { iteration }) => assert_eq!(iteration, 1),
        other => panic!(
            "expected NotPositiveDefinite, got {:?}",
            other.map(|s| s.iterations)
        ),
    }
}
