//! The thesis' drag correlations (rung 0) against its own worked examples.

use easd::correlations::settled_drag;
use easd_tests::validation_data;

#[test]
fn settled_drag_reproduces_the_thesis_worked_examples() {
    // Thesis section 7.6 (validation data, posdrag_examples): eq. 7.4 applied to the
    // predicted R_gyr and A_proj/A_p,prim, given to two decimals (+-0.005, plus rounding
    // of the inputs: tolerance 6e-3).
    let data = validation_data();
    let examples = data["thesis_correlations"]["posdrag_examples"]
        .as_array()
        .unwrap();
    assert_eq!(examples.len(), 2);
    for e in examples {
        let rgyr = e["pred_rgyr"].as_f64().unwrap();
        let area = e["pred_aproj"].as_f64().unwrap();
        let want = e["pred_drag"].as_f64().unwrap();
        let got = settled_drag(rgyr, area);
        assert!(
            (got - want).abs() < 6e-3,
            "{}: {got} vs {want}",
            e["aggregate"]
        );
    }
}

#[test]
fn a_settled_dlca_aggregate_shows_posdrags_largest_projected_area() {
    // Thesis ch. 7: posdrag predicts that an aggregate settles in the orientation of its
    // largest projected area perpendicular to gravity, with drag from eq. 7.4. Settle a
    // DLCA-32 aggregate with SD (rung 1, RK4, the default stop rule) and compare:
    // the settled orientation's projected area along gravity must be within 1% of
    // posdrag's maximum (measured: 0.08%), and posdrag's drag within its documented +15%
    // band of the SD drag N / U (measured: +7.6%; docs/aggregates.md: +6% to +13%).
    use easd::characterize::projected_area;
    use easd::correlations::posdrag;
    use easd::dynamics::{settle, SettleOptions};
    use nalgebra::Vector3;
    let body = easd::generate::dlca(32, 9, &easd::generate::DlcaOptions::default()).unwrap();
    let config = easd::geometry::Configuration::single_body(body.clone()).unwrap();
    let settled = settle(&config, &SettleOptions::default()).unwrap();
    assert!(settled.converged, "{:?}", settled.reason);
    let gravity = -Vector3::y();
    let in_input_frame = settled.orientation.inverse() * gravity;
    let area = projected_area(&body, &in_input_frame);
    let predicted = posdrag(&body, &gravity).unwrap();
    assert!(
        (area / predicted.projected_area - 1.0).abs() < 0.01,
        "settled area {area} vs posdrag {}",
        predicted.projected_area
    );
    let sd_drag = 32.0 / settled.motion.terminal_speed;
    let excess = predicted.drag / sd_drag - 1.0;
    assert!(
        (0.0..0.15).contains(&excess),
        "posdrag {} vs SD {sd_drag}",
        predicted.drag
    );
}
