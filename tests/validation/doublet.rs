//! Touching doublets: which rotational constraint the thesis' 1.290 and 1.432 belong to,
//! and the treatment of touching spheres inside one rigid body.
//!
//! A rigid doublet translating along its axis has no rotation by symmetry; its drag is
//! twice the Stimson-Jeffery touching limit, `2 * 0.6452 = 1.2904` (validation data). That
//! is the thesis' 1.290. Broadside, the rigid doublet's body torque vanishes by symmetry,
//! so the rigid body does not rotate and each sphere translates without rotating: the
//! rigid doublet *is* the pair of non-rotating spheres, and its drag is
//! `2 (Y^A_11 + Y^A_12)` at contact. Spheres free to rotate (zero torque each) dissipate
//! less, so their drag is lower (minimum dissipation theorem). The thesis' 1.432 is
//! compared with both below.

use easd::geometry::Configuration;
use easd::lubrication::resistance_scalars;
use easd::stokesian::{drag_along, Model, NearFieldOptions, SdOptions, StokesianSystem};
use easd_tests::{free_labels, reference_value, rel};
use nalgebra::{DMatrix, Vector3};

fn resistance(positions: &[Vector3<f64>], labels: &[i64], min_gap: f64) -> DMatrix<f64> {
    let config = Configuration::new(positions.to_vec(), labels).unwrap();
    let options = SdOptions {
        model: Model::SdFts,
        near_field: NearFieldOptions {
            intra_body_min_gap: min_gap,
            ..NearFieldOptions::default()
        },
        ..SdOptions::default()
    };
    StokesianSystem::new(&config, &options)
        .unwrap()
        .body_resistance()
}

fn doublet(gap: f64) -> Vec<Vector3<f64>> {
    let h = 1.0 + gap / 2.0;
    vec![Vector3::new(-h, 0.0, 0.0), Vector3::new(h, 0.0, 0.0)]
}

#[test]
fn axial_drag_of_a_touching_rigid_doublet_is_twice_the_stimson_jeffery_limit() {
    let limit = reference_value("/exact_two_sphere_parallel/touching_limit");
    let r = resistance(&doublet(0.0), &[0, 0], 1e-6);
    let drag = drag_along(&r, &Vector3::x()).unwrap();
    // The published limit has four digits (+-5e-5 per sphere); the O(xi ln xi) residue of
    // the 1e-6 gap is ~1e-5.
    assert!(
        (drag.fixed - 2.0 * limit).abs() < 2e-4,
        "axial drag {} vs {}",
        drag.fixed,
        2.0 * limit
    );
    assert!(
        (drag.torque_free - drag.fixed).abs() < 1e-9,
        "no rotation by symmetry"
    );
}

#[test]
fn broadside_rigid_doublet_equals_non_rotating_spheres() {
    let gap = 1e-4;
    let rigid = resistance(&doublet(gap), &[0, 0], 0.0);
    let rigid = drag_along(&rigid, &Vector3::y()).unwrap();
    let free = resistance(&doublet(gap), &free_labels(2), 0.0);
    let free = drag_along(&free, &Vector3::y()).unwrap();
    assert!(
        rel(rigid.fixed, free.fixed) < 1e-9,
        "rigid {} vs non-rotating spheres {}",
        rigid.fixed,
        free.fixed
    );
    assert!(
        rel(rigid.torque_free, rigid.fixed) < 1e-9,
        "the rigid doublet does not rotate"
    );
    // Exact two-sphere theory for non-rotating spheres: 2 (Y^A_11 + Y^A_12).
    let s = resistance_scalars(2.0 + gap);
    let theory = 2.0 * (s.ya11 + s.ya12);
    assert!(
        rel(rigid.fixed, theory) < 1e-9,
        "{} vs 2(Y11+Y12) = {theory}",
        rigid.fixed
    );
    // Spheres free to rotate: lower drag (minimum dissipation).
    assert!(free.torque_free < free.fixed);
}

#[test]
fn thesis_1432_belongs_to_spheres_free_to_rotate_near_contact() {
    // The thesis (section 6.1, after Happel & Brenner) calls 1.432 the broadside drag of two
    // touching *non-rotating* spheres. Exact theory disagrees: non-rotating touching
    // spheres give 2 (Y^A_11 + Y^A_12) -> 1.4493 (Jeffrey & Onishi's constants
    // 2 (0.9983 - 0.2737), thesis eqs. A.48-A.49), 1.2% above 1.432. Spheres free to
    // rotate counter-rotate like meshed gears; that motion is resisted only
    // logarithmically, so their drag creeps up to the same limit as ln(1/xi) grows, and is
    // 1.428-1.432 for gaps of 1e-4 to 8e-4 a. So 1.432 belongs to torque-free spheres at
    // a small but finite gap, not to non-rotating ones. Exact theory wins: the engine is
    // tested against the exact values, and the thesis figure is recorded here.
    let s = |gap: f64| resistance_scalars(2.0 + gap);
    let torque_free_theory = |gap: f64| {
        let c = s(gap);
        2.0 * (c.ya11 + c.ya12 - (c.yb11 + c.yb12).powi(2) / (c.yc11 - c.yc12))
    };
    let mut previous = f64::INFINITY;
    for gap in [1e-1, 1e-2, 1e-4, 1e-6, 1e-8] {
        let pair = resistance(&doublet(gap), &free_labels(2), 0.0);
        let drag = drag_along(&pair, &Vector3::y()).unwrap();
        // SD of two spheres against the closed form from the scalar functions.
        assert!(
            rel(drag.torque_free, torque_free_theory(gap)) < 1e-9,
            "gap {gap}"
        );
        assert!(
            drag.torque_free < drag.fixed,
            "freeing rotation lowers the drag"
        );
        if gap < 1e-2 {
            assert!(
                drag.torque_free > previous,
                "torque-free drag grows towards contact"
            );
        }
        previous = drag.torque_free;
    }
    let rigid = resistance(&doublet(0.0), &[0, 0], 1e-8);
    let non_rotating = drag_along(&rigid, &Vector3::y()).unwrap().fixed;
    assert!(
        (non_rotating - 2.0 * (0.9983 - 0.2737)).abs() < 3e-4,
        "contact limit {non_rotating}"
    );
    assert!(
        rel(non_rotating, 1.432) > 0.01,
        "the thesis figure is not the non-rotating value"
    );
    assert!(
        (torque_free_theory(1e-4) - 1.432).abs() < 1e-3,
        "{}",
        torque_free_theory(1e-4)
    );
}

/// Regular tetrahedron of four touching spheres (edge 2).
fn tetrahedron() -> Vec<Vector3<f64>> {
    let c = 2.0 / 8f64.sqrt();
    [
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ]
    .iter()
    .map(|p| Vector3::new(p[0], p[1], p[2]) * c)
    .collect()
}

#[test]
fn intra_body_treatment_converges_as_the_gap_goes_to_zero() {
    // Touching spheres of one body are evaluated at the minimum gap; the rigid projection is
    // regular at contact (the singular parts cancel for rigid motion), so the body
    // resistance converges as the gap -> 0 (error O(gap ln gap)).
    for shape in [doublet(0.0), tetrahedron(), aggregate()] {
        let labels = vec![0; shape.len()];
        let gaps = [1e-2, 1e-3, 8e-4, 1e-4, 1e-5, 1e-6, 1e-7];
        let r: Vec<DMatrix<f64>> = gaps
            .iter()
            .map(|&g| resistance(&shape, &labels, g))
            .collect();
        let scale = r.last().unwrap().norm();
        let diffs: Vec<f64> = r
            .windows(2)
            .map(|w| (&w[1] - &w[0]).norm() / scale)
            .collect();
        eprintln!(
            "{} spheres: successive relative changes {diffs:?}",
            shape.len()
        );
        let last = (&r[5] - &r[6]).norm() / scale;
        assert!(last < 1e-4, "1e-6 -> 1e-7 changes R by {last:.2e}");
        let coarse = (&r[0] - &r[6]).norm() / scale;
        assert!(last < coarse / 100.0, "no convergence: {diffs:?}");
    }
}

fn aggregate() -> Vec<Vector3<f64>> {
    let text = include_str!("../../examples/aggregate32.xyz");
    easd::geometry::parse_xyz(text).unwrap().positions
}

#[test]
fn model_errors_on_the_touching_doublet_are_as_documented() {
    // docs/physics.md, model table: relative error of the far-field-only models on the
    // touching rigid doublet (gap 1e-6) against exact two-sphere theory, which sd-fts
    // reproduces. Stated values +- 0.05 percentage points.
    let exact_axial = drag_along(&resistance(&doublet(0.0), &[0, 0], 1e-6), &Vector3::x())
        .unwrap()
        .fixed;
    let exact_broadside = drag_along(&resistance(&doublet(0.0), &[0, 0], 1e-6), &Vector3::y())
        .unwrap()
        .fixed;
    let positions = doublet(1e-6);
    for (model, axial, broadside) in [(Model::RpyFt, -4.6, -1.0), (Model::RpyFts, -0.48, -0.65)] {
        let config = Configuration::single_body(positions.clone()).unwrap();
        let options = SdOptions {
            model,
            ..SdOptions::default()
        };
        let r = StokesianSystem::new(&config, &options)
            .unwrap()
            .body_resistance();
        let a = 100.0 * (drag_along(&r, &Vector3::x()).unwrap().fixed / exact_axial - 1.0);
        let b = 100.0 * (drag_along(&r, &Vector3::y()).unwrap().fixed / exact_broadside - 1.0);
        assert!(
            (a - axial).abs() < 0.05,
            "{model} axial error {a:.3}% (docs: {axial}%)"
        );
        assert!(
            (b - broadside).abs() < 0.05,
            "{model} broadside error {b:.3}% (docs: {broadside}%)"
        );
    }
}
