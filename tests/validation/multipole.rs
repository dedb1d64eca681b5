//! The multipole rung `mp-l1 .. mp-l4` against exact two-sphere theory and against the
//! independent converged multipole code of `shared/reference/multipole-anchors.json`
//! (HYDROLIB, Hinsen 1995, rigid clusters, `l_max = 2` and `3`).

use easd::lubrication::pair_resistance;
use easd::stokesian::Model;
use easd_tests::{body_resistance, free_labels, multipole_anchors, rel};
use nalgebra::Vector3;

const MULTIPOLE: [Model; 4] = [Model::MpL1, Model::MpL2, Model::MpL3, Model::MpL4];

#[test]
fn copy_of_the_multipole_anchors_is_current() {
    easd_tests::assert_copy_is_current("multipole-anchors.json", multipole_anchors());
}

#[test]
fn two_free_spheres_are_exact_at_every_order_and_separation() {
    // Z_L plus the pair correction Z_exact - Z_L is Z_exact for a pair alone inside the
    // cutoff, and beyond it the correction is below 1e-6 by the cutoff's definition: the
    // 12 x 12 friction equals the exact two-sphere functions to 1e-6 (absolute; the
    // entries are of order one) from near contact to 10 a.
    let separations = [2.0001, 2.001, 2.01, 2.1, 2.5, 3.0, 5.0, 10.0];
    let direction = Vector3::new(0.36, 0.48, -0.8);
    for model in MULTIPOLE {
        for s in separations {
            let d = direction * s;
            let r = body_resistance(&[Vector3::zeros(), d], &free_labels(2), model);
            let exact = pair_resistance(&d);
            let slot = |a: usize| 11 * (a / 6) + a % 6;
            for a in 0..12 {
                for b in 0..12 {
                    let error = (r[(a, b)] - exact[(slot(a), slot(b))]).abs();
                    assert!(
                        error < 1e-6,
                        "{model} at s = {s}: ({a}, {b}) off by {error:e}"
                    );
                }
            }
        }
    }
}

#[test]
fn rigid_doublets_are_exact_at_every_order() {
    // Touching (gap 0, evaluated at the intra-body gap 1e-6 like SD, whose rigid
    // projection is regular) and gap-0.1 rigid doublets: every order gives the exact
    // rigid two-sphere resistance of the same evaluation, to 1e-6.
    for gap in [0.0, 0.1] {
        let x = 1.0 + gap / 2.0;
        let spheres = [Vector3::new(-x, 0.0, 0.0), Vector3::new(x, 0.0, 0.0)];
        let sd = body_resistance(&spheres, &[0, 0], Model::SdFt);
        for model in MULTIPOLE {
            let r = body_resistance(&spheres, &[0, 0], model);
            let error = (&r - &sd).abs().max();
            assert!(error < 1e-6, "{model} gap {gap}: {error:e}");
        }
    }
}

#[test]
fn rigid_clusters_agree_with_the_independent_multipole_code() {
    // The target is 0.05 % on the anchors' own l_max. Measured: 5.7e-7 (doublet,
    // triangle: the 1e-6 intra-body gap of the exact two-sphere functions), 1.5e-4 at
    // l_max = 2 and 8e-6 at l_max = 3 on the 6-chain (HYDROLIB corrects pairs within 4 a;
    // mp-lK within the distance at which the correction falls below 1e-6).
    let anchors = multipole_anchors();
    for cluster in anchors["clusters"].as_array().unwrap() {
        let centres: Vec<Vector3<f64>> = cluster["centres"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| {
                Vector3::from_iterator(c.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()))
            })
            .collect();
        let labels = vec![0; centres.len()];
        for (level, model) in [("2", Model::MpL2), ("3", Model::MpL3)] {
            let reference = &cluster["lmax"][level]["matrix_6x6"];
            let r = body_resistance(&centres, &labels, model);
            for i in 0..6 {
                let want = reference[i][i].as_f64().unwrap();
                let error = rel(r[(i, i)], want);
                assert!(
                    error < 5e-4,
                    "{} l_max {level}, entry {i}: {} against {want} ({error:e})",
                    cluster["name"],
                    r[(i, i)]
                );
            }
        }
    }
}

#[test]
fn orders_converge_on_a_compact_cluster() {
    // The differences between successive orders shrink on a tetrahedron of touching
    // spheres, the most compact cluster: every step is smaller than the one before, and
    // the last (mp-l3 -> mp-l4) is below 3e-4 of the entry (measured: steps of 1.2e-2,
    // 3.6e-4 and 1.8e-4 relative on the axial force; the rate slows at touching
    // contacts, where the lubrication correction carries what the orders miss).
    let s = 2.0 / 8f64.sqrt();
    let tetrahedron = [
        Vector3::new(s, s, s),
        Vector3::new(s, -s, -s),
        Vector3::new(-s, s, -s),
        Vector3::new(-s, -s, s),
    ];
    let labels = [0; 4];
    let diagonals: Vec<Vec<f64>> = MULTIPOLE
        .iter()
        .map(|&m| {
            let r = body_resistance(&tetrahedron, &labels, m);
            (0..6).map(|i| r[(i, i)]).collect()
        })
        .collect();
    for i in 0..6 {
        let steps: Vec<f64> = diagonals
            .windows(2)
            .map(|w| (w[1][i] - w[0][i]).abs() / w[1][i])
            .collect();
        for pair in steps.windows(2) {
            assert!(pair[1] < pair[0], "entry {i}: steps {steps:?}");
        }
        assert!(steps[2] < 3e-4, "entry {i}: steps {steps:?}");
    }
}

#[test]
fn auto_keeps_its_promise_on_clusters_and_aggregates() {
    // The model auto chooses for one body is within the tolerance of the converged answer
    // (mp-l4) and its estimate is an upper bound of that error (the difference of two
    // successive orders bounds the higher one's error while they converge geometrically).
    use easd::generate::{dlca, DlcaOptions};
    use easd::geometry::Configuration;
    use easd::stokesian::{choose_auto, diagonal_error, Boundary};
    let s = 2.0 / 8f64.sqrt();
    let bodies = [
        vec![
            Vector3::new(s, s, s),
            Vector3::new(s, -s, -s),
            Vector3::new(-s, s, -s),
            Vector3::new(-s, -s, s),
        ],
        (0..6)
            .map(|i| Vector3::new(2.0 * i as f64, 0.0, 0.0))
            .collect(),
        dlca(16, 4, &DlcaOptions::default()).unwrap(),
    ];
    for tolerance in [1e-2, 3e-3] {
        for body in &bodies {
            let config = Configuration::single_body(body.clone()).unwrap();
            let choice = choose_auto(&config, &Boundary::Free, tolerance).unwrap();
            assert!(choice.estimated_error <= tolerance);
            let labels = vec![0; body.len()];
            let chosen = body_resistance(body, &labels, choice.model);
            let converged = body_resistance(body, &labels, Model::MpL4);
            let error = diagonal_error(&chosen, &converged);
            assert!(
                error <= choice.estimated_error + 1e-9,
                "{} spheres, tolerance {tolerance}: {} is {error:e} off, estimated {:e}",
                body.len(),
                choice.model,
                choice.estimated_error
            );
        }
    }
    // Lone spheres: every rung is exact, so the cheapest (sd-fts-inter) for several bodies.
    let config =
        Configuration::new(vec![Vector3::zeros(), Vector3::new(5.0, 0.0, 0.0)], &[0, 1]).unwrap();
    let choice = choose_auto(&config, &Boundary::Free, 1e-2).unwrap();
    assert_eq!(choice.model, Model::SdFtsInter);
    assert!(choice.estimated_error < 1e-12);
    // A tolerance outside (0, 1) is refused.
    for bad in [0.0, 1.0, -1e-3, f64::NAN] {
        assert!(choose_auto(&config, &Boundary::Free, bad).is_err());
    }
}
