//! Tests of the matrix-free periodic SD solve against the dense engine.

use super::*;
use crate::geometry::Configuration;
use crate::periodic::{random_suspension, GmresOptions, PeriodicCell, SolveError};
use crate::random::Rng;
use nalgebra::Vector3;

/// Ewald entry tolerance of both far fields (dense Ewald and PME) in the comparisons.
const EWALD: f64 = 1e-8;
/// GMRES relative residual in the comparisons.
const GMRES: f64 = 1e-10;

fn options(model: Model, preconditioner: Preconditioner) -> IterativeSdOptions {
    IterativeSdOptions {
        model,
        near_field: NearFieldOptions::default(),
        ewald_tolerance: EWALD,
        solver: GmresOptions {
            tolerance: GMRES,
            restart: 60,
            max_iterations: 600,
        },
        preconditioner,
    }
}

/// Random external forces and torques, `[F, T]` per body.
fn loads(bodies: usize, seed: u64) -> Vec<f64> {
    let mut rng = Rng::new(seed);
    (0..6 * bodies).map(|_| 2.0 * rng.uniform() - 1.0).collect()
}

/// A suspension of `n` single spheres at volume fraction `phi`.
fn suspension(n: usize, phi: f64, seed: u64) -> (Configuration, PeriodicCell) {
    let side = (n as f64 * 4.0 * std::f64::consts::PI / 3.0 / phi).cbrt();
    let cell = PeriodicCell::cubic(side).unwrap();
    let x = random_suspension(n, &cell, 0.05, seed).unwrap();
    let labels: Vec<i64> = (0..n as i64).collect();
    (Configuration::new(x, &labels).unwrap(), cell)
}

/// Four touching-sphere bodies (doublet, bent triplet, planar tetramer, single sphere)
/// in a cube of side 14, one of them across the boundary.
fn rigid_bodies() -> (Configuration, PeriodicCell) {
    let cell = PeriodicCell::cubic(14.0).unwrap();
    let v = Vector3::new;
    let positions = vec![
        // Doublet along x, wrapped across the x = 0 face.
        v(13.5, 3.0, 3.0),
        v(1.5, 3.0, 3.0),
        // Bent triplet.
        v(7.0, 7.0, 2.0),
        v(9.0, 7.0, 2.0),
        v(9.0, 9.0, 2.0),
        // Planar tetramer (a rhombus of touching spheres).
        v(4.0, 9.0, 8.0),
        v(6.0, 9.0, 8.0),
        v(5.0, 9.0 + 3f64.sqrt(), 8.0),
        v(7.0, 9.0 + 3f64.sqrt(), 8.0),
        // Single sphere.
        v(10.0, 3.0, 10.5),
    ];
    let labels = [0, 0, 1, 1, 1, 2, 2, 2, 2, 3];
    (Configuration::new(positions, &labels).unwrap(), cell)
}

/// The dense periodic engine with the comparison's Ewald tolerance.
fn dense_system(config: &Configuration, cell: PeriodicCell, model: Model) -> StokesianSystem {
    let sd = SdOptions {
        model,
        near_field: NearFieldOptions::default(),
        boundary: Boundary::Periodic {
            cell,
            tolerance: EWALD,
        },
    };
    StokesianSystem::new(config, &sd).unwrap()
}

fn dense_velocities(
    config: &Configuration,
    cell: PeriodicCell,
    model: Model,
    f: &[f64],
) -> Vec<f64> {
    dense_system(config, cell, model)
        .body_velocities(f)
        .unwrap()
}

/// The two preconditioners every answer is checked with: each must leave the answer of
/// the same system.
const PRECONDITIONERS: [Preconditioner; 2] =
    [Preconditioner::BlockTriangular, Preconditioner::TwoLevel];

/// The iterative solve with `preconditioner`.
fn preconditioned(
    config: &Configuration,
    cell: PeriodicCell,
    model: Model,
    preconditioner: Preconditioner,
) -> IterativeSd {
    IterativeSd::new(config, cell, &options(model, preconditioner)).unwrap()
}

/// Largest difference relative to the largest velocity.
fn relative_difference(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()))
        / scale
}

/// Tolerance of the comparison with the dense engine. The two far fields differ by at most
/// `2 EWALD` per entry (each is within `EWALD` of the exact sum), the GMRES residual
/// leaves `GMRES`; the velocity error is the body mobility (entries `O(1)`, it has the
/// `1/R` of every near-contact mode, here gaps >= 0.05 so `R <= ~20`) times these, summed
/// over the `O(N)` entries of a row: `~ 20 (2 N EWALD + GMRES) < 2e-5` at N = 40. A sign
/// or index error in any of the three operators gives O(1).
const AGREEMENT: f64 = 2e-5;

#[test]
fn random_suspensions_agree_with_the_dense_engine() {
    for (model, seed) in [(Model::RpyFt, 11), (Model::SdFt, 12)] {
        let (config, cell) = suspension(40, 0.1, seed);
        let f = loads(config.n_bodies(), seed);
        let dense = dense_velocities(&config, cell, model, &f);
        for preconditioner in PRECONDITIONERS {
            let sd = preconditioned(&config, cell, model, preconditioner);
            let (xi, info) = sd.body_velocities(&f).unwrap();
            assert!(info.residual <= GMRES);
            let diff = relative_difference(&xi, &dense);
            assert!(
                diff < AGREEMENT,
                "{model} {preconditioner:?}: {diff:e} ({info:?})"
            );
        }
    }
}

#[test]
fn sphere_loads_agree_with_the_dense_engine() {
    // The solved total sphere forces are the per-sphere answer of the mobility problem:
    // negated, the hydrodynamic force and torque on every sphere. Their sum over a body
    // balances its external load exactly (the second block row of the coupled system, to
    // the GMRES residual), and each equals the dense engine's resistance-problem loads at
    // the dense velocities (forces are `O(1)`, so the velocity tolerance applies).
    let (config, cell) = rigid_bodies();
    let f = loads(config.n_bodies(), 9);
    let dense = dense_system(&config, cell, Model::SdFt);
    let xi = dense.body_velocities(&f).unwrap();
    let expected = dense.sphere_loads(&xi, &[0.0; 5]).unwrap();
    for preconditioner in PRECONDITIONERS {
        let sd = preconditioned(&config, cell, Model::SdFt, preconditioner);
        check_sphere_loads(&config, &f, &sd.solve(&f).unwrap(), &expected);
    }
}

/// The solved sphere loads against the dense engine's `expected`, and their sums against
/// the external loads `f`.
fn check_sphere_loads(
    config: &Configuration,
    f: &[f64],
    solution: &IterativeSolution,
    expected: &SphereLoads,
) {
    let flat = |l: &SphereLoads| -> Vec<f64> {
        l.force
            .iter()
            .zip(&l.torque)
            .flat_map(|(f, t)| f.iter().chain(t.iter()).copied().collect::<Vec<_>>())
            .collect()
    };
    let diff = relative_difference(&flat(&solution.loads), &flat(expected));
    assert!(diff < AGREEMENT, "sphere loads differ by {diff:e}");
    let body_of = config.body_of();
    for body in 0..config.n_bodies() {
        let total: Vector3<f64> = (0..body_of.len())
            .filter(|&i| body_of[i] == body)
            .map(|i| solution.loads.force[i])
            .sum();
        let external = Vector3::from_column_slice(&f[6 * body..6 * body + 3]);
        assert!(
            (total + external).norm() < 1e-6,
            "body {body}: hydrodynamic {total:?} does not balance external {external:?}"
        );
    }
}

#[test]
fn rigid_bodies_agree_with_the_dense_engine() {
    let (config, cell) = rigid_bodies();
    let f = loads(config.n_bodies(), 5);
    for model in [Model::RpyFt, Model::SdFt] {
        let dense = dense_velocities(&config, cell, model, &f);
        for preconditioner in PRECONDITIONERS {
            let sd = preconditioned(&config, cell, model, preconditioner);
            let (xi, info) = sd.body_velocities(&f).unwrap();
            let diff = relative_difference(&xi, &dense);
            assert!(
                diff < AGREEMENT,
                "{model} {preconditioner:?}: {diff:e} ({info:?})"
            );
        }
    }
}

/// Tolerance between the two preconditioners' answers to the same system: both solve it
/// to the relative residual `GMRES`, so they differ by at most the body mobility (`<= ~20`
/// here, as in [`AGREEMENT`]) times twice that residual, `4e-9`; 1e-8 leaves room for
/// rounding. The far field is the same PME operator in both, so no Ewald error enters.
const SAME_SYSTEM: f64 = 1e-8;

#[test]
fn the_two_level_preconditioner_leaves_the_same_answer() {
    // A denser suspension (phi = 0.2, 100 spheres: many lubricated pairs and the case
    // where the block-triangular preconditioner needs the most iterations of these tests)
    // and the rigid bodies. Iteration counts are deterministic: measured 46 (block
    // triangular) against 30 (two level) on the suspension, 16 and 16 on the rigid bodies
    // (18 and 18 before the bodies' own far fields entered the local preconditioner;
    // docs/performance.md). A coarse step that does nothing would leave exactly the
    // block-triangular count, so on the suspension a strict drop is asserted as the guard
    // that the coarse step acts; the size of the drop is not asserted.
    for (suspended, (config, cell)) in [(true, suspension(100, 0.2, 71)), (false, rigid_bodies())] {
        let f = loads(config.n_bodies(), 71);
        let solve = |preconditioner| {
            preconditioned(&config, cell, Model::SdFt, preconditioner)
                .body_velocities(&f)
                .unwrap()
        };
        let (local, local_info) = solve(Preconditioner::BlockTriangular);
        let (two_level, two_level_info) = solve(Preconditioner::TwoLevel);
        let diff = relative_difference(&two_level, &local);
        assert!(
            diff < SAME_SYSTEM,
            "{diff:e} ({local_info:?} vs {two_level_info:?})"
        );
        if suspended {
            assert!(two_level_info.iterations < local_info.iterations);
        }
    }
}

#[test]
fn the_preconditioner_reduces_the_iterations() {
    // Measured on this seed: 72 plain, 27 preconditioned (sd-ft, 40 spheres, phi = 0.1, to
    // 1e-10). Asking for at least a halving leaves margin for rounding and still fails if
    // the preconditioner is wrong (an inconsistent P^-1 typically stalls GMRES).
    let (config, cell) = suspension(40, 0.1, 21);
    let f = loads(config.n_bodies(), 21);
    let iterations = |preconditioner| {
        let sd = IterativeSd::new(&config, cell, &options(Model::SdFt, preconditioner)).unwrap();
        sd.body_velocities(&f).unwrap().1.iterations
    };
    let (plain, preconditioned) = (
        iterations(Preconditioner::None),
        iterations(Preconditioner::BlockTriangular),
    );
    assert!(
        2 * preconditioned < plain,
        "preconditioned {preconditioned} vs plain {plain}"
    );
}

#[test]
fn lone_spheres_without_lubrication_take_two_iterations() {
    // For single-sphere bodies and rpy-ft, P^-1 = [[0, I], [-I, M_tilde]] and
    // A P^-1 = [[I, M - M_tilde], [0, I]], whose minimal polynomial is (z - 1)^2: GMRES
    // ends after exactly two steps (a third only if rounding left the residual above the
    // tolerance), whatever the spectrum of M.
    let (config, cell) = suspension(40, 0.1, 51);
    let sd = preconditioned(&config, cell, Model::RpyFt, Preconditioner::BlockTriangular);
    let info = sd.body_velocities(&loads(config.n_bodies(), 51)).unwrap().1;
    assert!(info.iterations <= 3, "{info:?}");
}

#[test]
fn an_iteration_cap_is_reported_as_an_error() {
    let (config, cell) = suspension(20, 0.1, 31);
    let mut opts = options(Model::SdFt, Preconditioner::BlockTriangular);
    opts.solver.max_iterations = 2;
    let sd = IterativeSd::new(&config, cell, &opts).unwrap();
    match sd.body_velocities(&loads(config.n_bodies(), 31)) {
        Err(IterativeSdError::Solve(SolveError::NotConverged {
            iterations,
            residual,
            ..
        })) => {
            assert_eq!(iterations, 2);
            assert!(residual > GMRES, "{residual:e}");
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
}

#[test]
fn f_ts_models_are_refused() {
    let (config, cell) = suspension(5, 0.05, 41);
    assert!(matches!(
        IterativeSd::new(&config, cell, &options(Model::SdFts, Preconditioner::None)),
        Err(IterativeSdError::NeedsFt(Model::SdFts))
    ));
}

#[test]
fn cell_list_lubrication_pairs_are_the_minimum_image_pairs() {
    // A cell of side 13.2 >= 3 x cut-off 4 takes the cell-list branch; every pair closer
    // than the cut-off by minimum image must be found exactly once, with its displacement.
    let (config, cell) = suspension(60, 0.1, 61);
    let x = config.positions();
    let cutoff = 4.0;
    assert!(cell.min_side() >= 3.0 * cutoff);
    let mut found: Vec<(usize, usize, Vector3<f64>)> =
        super::boundary::lubrication_pairs(&cell, x, config.body_of(), cutoff, |_| true)
            .into_iter()
            .map(|(i, j, d, own)| {
                assert!(!own, "single-sphere bodies have no own pairs");
                (i, j, d)
            })
            .collect();
    found.sort_by_key(|&(i, j, _)| (i, j));
    let mut expected = Vec::new();
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            let d = cell.minimum_image(&(x[j] - x[i]));
            if d.norm() < cutoff {
                expected.push((i, j, d));
            }
        }
    }
    assert!(!expected.is_empty());
    assert_eq!(found.len(), expected.len());
    for (a, b) in found.iter().zip(&expected) {
        assert_eq!((a.0, a.1), (b.0, b.1));
        assert!((a.2 - b.2).norm() < 1e-12);
    }
}

#[test]
fn a_warm_start_from_a_nearby_configuration_gives_the_same_answer_in_fewer_iterations() {
    // The time stepping's use (dynamics: each RK stage starts from the previous solve):
    // solve at x, move every sphere by its velocity times 0.05 (half an RK4 step of
    // dt = 0.1), solve again from zero and from the first solution. The stop test is the
    // same (|b - A x| <= 1e-10 |b|), so the two answers differ by the GMRES tolerance
    // amplified by the conditioning, as two solves of one system do (SAME_SYSTEM). A warm
    // start that were ignored (or wrongly laid out: sphere forces, then body velocities)
    // would take at least as many iterations as the cold one. Measured: 33 iterations cold,
    // 27 warm, answers 4e-10 apart.
    let (config, cell) = suspension(100, 0.1, 5);
    let f = loads(config.n_bodies(), 5);
    let first = preconditioned(&config, cell, Model::SdFt, Preconditioner::BlockTriangular)
        .solve(&f)
        .unwrap();
    let moved: Vec<Vector3<f64>> = config
        .positions()
        .iter()
        .zip(first.xi.chunks_exact(6))
        .map(|(x, xi)| x + 0.05 * Vector3::new(xi[0], xi[1], xi[2]))
        .collect();
    let labels: Vec<i64> = (0..moved.len() as i64).collect();
    let next = Configuration::new(moved, &labels).unwrap();
    let solver = preconditioned(&next, cell, Model::SdFt, Preconditioner::BlockTriangular);
    let cold = solver.solve(&f).unwrap();
    let warm = solver.solve_from(&f, Some(&first.unknowns)).unwrap();
    let diff = relative_difference(&warm.xi, &cold.xi);
    assert!(diff < SAME_SYSTEM, "{diff:e}");
    assert!(
        warm.info.iterations < cold.info.iterations,
        "warm {:?} against cold {:?}",
        warm.info,
        cold.info
    );
    // A guess of another length (another scene) is ignored: the cold solve exactly.
    let ignored = solver.solve_from(&f, Some(&[1.0; 3])).unwrap();
    assert_eq!(ignored.xi, cold.xi);
}

#[test]
fn a_bodys_own_far_field_in_the_preconditioner_cuts_the_iterations() {
    // One DLCA aggregate of 20 spheres alone in a cube of side 40: with its own far field in
    // `M_tilde` only the periodic part of its pairs and its images are left to GMRES,
    // measured 10 (rpy-ft) and 11 (sd-ft) iterations against 31 and 32 with the self
    // block of each sphere alone (the preconditioner before 2026-12-24, the same code with
    // `BODY_BLOCK_MAX_SPHERES = 0`). At most 15 leaves margin for rounding and fails if the
    // body blocks were lost or wrong (a wrong `M_tilde` leaves an answer, only slower). The
    // answer is the dense engine's.
    let body = crate::generate::dlca(20, 5, &crate::generate::DlcaOptions::default()).unwrap();
    let centre = Vector3::new(20.0, 20.0, 20.0);
    let config = Configuration::single_body(body.iter().map(|p| p + centre).collect()).unwrap();
    let cell = PeriodicCell::cubic(40.0).unwrap();
    let f = loads(1, 3);
    for model in [Model::RpyFt, Model::SdFt] {
        let sd = preconditioned(&config, cell, model, Preconditioner::BlockTriangular);
        let (xi, info) = sd.body_velocities(&f).unwrap();
        assert!(info.iterations <= 15, "{model}: {info:?}");
        let diff = relative_difference(&xi, &dense_velocities(&config, cell, model, &f));
        assert!(diff < AGREEMENT, "{model}: {diff:e}");
    }
}

#[test]
fn the_engines_residual_follows_the_ewald_tolerance() {
    // Where the engine chooses the matrix-free solve itself, GMRES stops at the residual
    // the far field's entry error leaves: a looser Ewald tolerance (1e-5) takes fewer
    // iterations than the default 1e-8, and its answer stays within the bound of
    // `AGREEMENT` at that tolerance, `20 (2 N tol + tol_GMRES)` (1.6e-2 here), of the dense
    // answer at 1e-8 (measured: 5.0e-5 in 16 iterations against 8.8e-8 in 23; with GMRES
    // two decades tighter, until 2026-12-25, 4.6e-5 in 21 against 8.6e-8 in 27).
    let (config, cell) = suspension(40, 0.1, 21);
    let f = loads(config.n_bodies(), 21);
    let dense = dense_velocities(&config, cell, Model::SdFt, &f);
    let solve = |ewald: f64| {
        let options =
            IterativeSdOptions::in_place_of_dense(Model::SdFt, NearFieldOptions::default(), ewald);
        let (xi, info) = IterativeSd::new(&config, cell, &options)
            .unwrap()
            .body_velocities(&f)
            .unwrap();
        assert!(
            info.residual <= RESIDUAL_PER_EWALD_TOLERANCE * ewald,
            "{info:?}"
        );
        (relative_difference(&xi, &dense), info.iterations)
    };
    let (loose, loose_iterations) = solve(1e-5);
    let (tight, tight_iterations) = solve(1e-8);
    assert!(tight < AGREEMENT, "{tight:e}");
    let loose_residual = RESIDUAL_PER_EWALD_TOLERANCE * 1e-5;
    assert!(
        loose < 20.0 * (2.0 * 40.0 * 1e-5 + loose_residual),
        "{loose:e}"
    );
    assert!(
        loose_iterations < tight_iterations,
        "{loose_iterations} against {tight_iterations}"
    );
}
