//! Every bad input gets its own error code, and the service answers the next valid
//! request correctly.

use crate::harness::{header, Harness, RADIUS};
use crate::requests::{body, doublet, sphere};
use easd_protocol::{ErrorCode, ModelCode, RequestHeader, RequestKind, Status, WireEntry};

fn refused(h: &mut Harness, request: RequestHeader, entries: &[WireEntry], code: ErrorCode) {
    let (reply, out) = h.call(request, entries);
    assert_eq!(
        reply.status,
        Status::Error as u32,
        "expected {code:?}: {}",
        reply.message_text()
    );
    assert_eq!(
        reply.code,
        code as u32,
        "expected {code:?}, got code {}: {}",
        reply.code,
        reply.message_text()
    );
    assert!(!reply.message_text().is_empty(), "an error says why");
    assert!(out.is_empty(), "no answer with an error");
    // The service goes on: a valid request right after is answered exactly.
    let (ok, velocities) = h.call(header(RequestKind::Mobility), &doublet());
    assert_eq!(ok.status, Status::Ok as u32, "{}", ok.message_text());
    assert!(velocities[0].velocity[1] < 0.0);
}

#[test]
fn each_bad_input_has_its_own_code() {
    let mut h = Harness::start();
    let good = doublet();
    let mobility = header(RequestKind::Mobility);

    let mut wrong_version = mobility;
    wrong_version.version += 1;
    refused(&mut h, wrong_version, &good, ErrorCode::WrongVersion);

    let mut unknown_kind = mobility;
    unknown_kind.kind = 99;
    refused(&mut h, unknown_kind, &good, ErrorCode::UnknownKind);

    let mut bad_radius = mobility;
    bad_radius.radius = -1.0;
    refused(&mut h, bad_radius, &good, ErrorCode::BadHeader);

    let mut reserved = mobility;
    reserved.reserved[2] = 1;
    refused(&mut h, reserved, &good, ErrorCode::BadHeader);

    let mut flagged = good.clone();
    flagged[0].flags = 4;
    refused(&mut h, mobility, &flagged, ErrorCode::BadHeader);

    let mut bad_model = mobility;
    bad_model.model = 77;
    refused(&mut h, bad_model, &good, ErrorCode::BadHeader);

    refused(&mut h, mobility, &[body(0)], ErrorCode::NoSpheres);

    let mut nan = good.clone();
    nan[1].position[2] = f64::NAN;
    refused(&mut h, mobility, &nan, ErrorCode::NonFinite);

    let mut duplicate = good.clone();
    duplicate[1].id = duplicate[0].id;
    refused(&mut h, mobility, &duplicate, ErrorCode::DuplicateSphereId);

    let mut two_bodies = good.clone();
    two_bodies.push(body(0));
    refused(&mut h, mobility, &two_bodies, ErrorCode::DuplicateBodyId);

    let mut unknown_body = good.clone();
    unknown_body[1].body = 42;
    refused(&mut h, mobility, &unknown_body, ErrorCode::UnknownBody);

    let mut empty_body = good.clone();
    empty_body.push(body(5));
    refused(&mut h, mobility, &empty_body, ErrorCode::EmptyBody);

    let mut odd_kind = good.clone();
    odd_kind[0].kind = 9;
    refused(&mut h, mobility, &odd_kind, ErrorCode::UnknownEntryKind);

    let mut stretched = good.clone();
    stretched[2].orientation = [1.1, 0.0, 0.0, 0.0];
    refused(&mut h, mobility, &stretched, ErrorCode::NonUnitQuaternion);

    let overlap = vec![
        sphere(0, 0, [0.0; 3], [0.0, -1e-12, 0.0]),
        sphere(1, 1, [1.5, 0.0, 0.0], [0.0, -1e-12, 0.0]),
        body(0),
        body(1),
    ];
    refused(&mut h, mobility, &overlap, ErrorCode::Overlap);

    // A periodic cell smaller than a sphere is refused (every model has a periodic far
    // field, F/T and F/T/S alike).
    let mut periodic = mobility;
    periodic.boundary = 1;
    periodic.model = 0;
    periodic.box_length = 1.5 * RADIUS;
    refused(&mut h, periodic, &good, ErrorCode::BadHeader);

    // The multipole rung is free-space only: a periodic scene with mp-l2 is Unsupported.
    let mut periodic_multipole = periodic;
    periodic_multipole.model = ModelCode::MpL2 as u32;
    periodic_multipole.box_length = 20.0 * RADIUS;
    refused(&mut h, periodic_multipole, &good, ErrorCode::Unsupported);

    // `auto`'s tolerance: outside (0, 1), or given with a named model, is BadHeader; one
    // that no rung reaches is ModelFailure.
    for tolerance in [1.5, -0.1, f64::NAN] {
        let mut bad_tolerance = mobility;
        bad_tolerance.tolerance = tolerance;
        refused(&mut h, bad_tolerance, &good, ErrorCode::BadHeader);
    }
    let mut named_with_tolerance = mobility;
    named_with_tolerance.model = ModelCode::SdFts as u32;
    named_with_tolerance.tolerance = 0.01;
    refused(&mut h, named_with_tolerance, &good, ErrorCode::BadHeader);
    let triangle = vec![
        sphere(
            20,
            0,
            [-1.0, -0.577_350_269_189_625_8, 0.0],
            [0.0, -1e-12, 0.0],
        ),
        sphere(
            21,
            0,
            [1.0, -0.577_350_269_189_625_8, 0.0],
            [0.0, -1e-12, 0.0],
        ),
        sphere(
            22,
            0,
            [0.0, 1.154_700_538_379_251_5, 0.0],
            [0.0, -1e-12, 0.0],
        ),
        body(0),
    ];
    let mut unreachable = mobility;
    unreachable.tolerance = 1e-12;
    refused(&mut h, unreachable, &triangle, ErrorCode::ModelFailure);

    let too_many: Vec<WireEntry> = (0..easd_protocol::limits::MAX_SPHERES as u64 + 1)
        .map(|i| sphere(i, 0, [3.0 * i as f64, 0.0, 0.0], [0.0; 3]))
        .chain(std::iter::once(body(0)))
        .collect();
    refused(&mut h, mobility, &too_many, ErrorCode::TooManySpheres);
}
