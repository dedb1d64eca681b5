//! Each request kind answered, and answers equal to the in-process engine.

use crate::harness::{header, Harness, RADIUS, VISCOSITY};
use easd_protocol::{EntryKind, RequestKind, Status, WireEntry};

fn sphere(id: u64, body: u64, x: [f64; 3], force: [f64; 3]) -> WireEntry {
    WireEntry {
        kind: EntryKind::Sphere as u32,
        id,
        body,
        position: x.map(|c| c * RADIUS),
        force,
        ..WireEntry::default()
    }
}

fn body(id: u64) -> WireEntry {
    WireEntry {
        kind: EntryKind::Body as u32,
        id,
        orientation: [1.0, 0.0, 0.0, 0.0],
        ..WireEntry::default()
    }
}

#[test]
fn hello_names_the_version_and_limits() {
    let mut h = Harness::start();
    let (reply, entries) = h.call(header(RequestKind::Hello), &[]);
    assert_eq!(reply.status, Status::Ok as u32, "{}", reply.message_text());
    assert_eq!(reply.version, easd_protocol::PROTOCOL_VERSION);
    assert!(reply.max_spheres >= 1000);
    assert!(entries.is_empty());
}

#[test]
fn one_sphere_obeys_stokes_law() {
    let mut h = Harness::start();
    let f = 1e-12;
    let (reply, out) = h.call(
        header(RequestKind::Mobility),
        &[sphere(7, 3, [0.0; 3], [0.0, -f, 0.0]), body(3)],
    );
    assert_eq!(reply.status, Status::Ok as u32, "{}", reply.message_text());
    let u = out[0].velocity[1];
    let stokes = -f / (6.0 * std::f64::consts::PI * VISCOSITY * RADIUS);
    assert!((u / stokes - 1.0).abs() < 1e-12, "{u} vs {stokes}");
}
