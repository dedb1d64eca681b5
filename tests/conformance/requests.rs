//! Each request kind answered, and answers equal to the in-process engine.

use crate::harness::{header, Harness, RADIUS, VISCOSITY};
use easd_protocol::{EntryKind, RequestKind, Status, WireEntry};
use easd_tests::kit::{body, doublet, sphere};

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

fn relative(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

/// The largest velocity component of `entries`, the scale of [`relative`] errors.
fn largest_speed(entries: &[WireEntry]) -> f64 {
    entries
        .iter()
        .flat_map(|e| e.velocity)
        .fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Two separated doublets as two bodies (4 spheres), with some torque-inducing offsets.
fn two_bodies() -> Vec<WireEntry> {
    let f = [0.0, -1e-12, 0.0];
    vec![
        sphere(1, 5, [0.0, 0.0, 0.0], f),
        sphere(2, 5, [2.0, 0.0, 0.0], f),
        sphere(3, 8, [0.5, 3.0, 0.4], f),
        sphere(4, 8, [0.5, 3.0, 2.4], f),
        body(5),
        body(8),
    ]
}

#[test]
fn mobility_equals_the_in_process_engine() {
    // Through shared memory and in process the arithmetic is the same: equal to 1e-12
    // relative (the bound); and the body velocities equal a direct engine solve in
    // engine units (lengths / a, forces / (6 pi eta a^2 / s)) to 1e-12.
    let mut h = Harness::start();
    let entries = two_bodies();
    let request = header(RequestKind::Mobility);
    let (reply, remote) = h.call(request, &entries);
    assert_eq!(reply.status, Status::Ok as u32, "{}", reply.message_text());
    let mut local = Vec::new();
    let local_reply = easd::service::Engine::new().handle(&request, &entries, &mut local);
    assert_eq!(local_reply.header.status, Status::Ok as u32);
    let scale = largest_speed(&remote);
    for (r, l) in remote.iter().zip(&local) {
        for k in 0..3 {
            assert!(relative(r.velocity[k], l.velocity[k], scale) < 1e-12);
        }
    }
    let positions: Vec<_> = entries[..4]
        .iter()
        .map(|e| nalgebra::Vector3::from(e.position) / RADIUS)
        .collect();
    let config = easd::geometry::Configuration::new(positions, &[0, 0, 1, 1]).unwrap();
    // The model the service reports (the request asks for `auto`: mp-l2 here, since
    // sd-fts-inter is 1.4 % off on a rigid doublet's rotation).
    let model: easd::stokesian::Model = easd_protocol::ModelCode::from_wire(reply.model)
        .map(|code| format!("{code:?}"))
        .and_then(|name| {
            easd::stokesian::Model::ALL
                .into_iter()
                .find(|m| m.name().replace('-', "") == name.to_lowercase())
        })
        .expect("a known model code");
    let options = easd::stokesian::SdOptions {
        model,
        ..Default::default()
    };
    let system = easd::stokesian::StokesianSystem::new(&config, &options).unwrap();
    let unit = 6.0 * std::f64::consts::PI * VISCOSITY * RADIUS * RADIUS;
    let fu = -1e-12 / unit;
    // Each body's two forces are equal and their arms opposite: no torque about the centroid.
    let external = [
        0.0,
        2.0 * fu,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        2.0 * fu,
        0.0,
        0.0,
        0.0,
        0.0,
    ];
    let xi = system.body_velocities(&external).unwrap();
    let bodies: Vec<_> = remote
        .iter()
        .filter(|e| e.kind == EntryKind::Body as u32)
        .collect();
    for (b, entry) in bodies.iter().enumerate() {
        for k in 0..3 {
            assert!(relative(entry.velocity[k] / RADIUS, xi[6 * b + k], scale / RADIUS) < 1e-12);
            assert!((entry.angular_velocity[k] - xi[6 * b + 3 + k]).abs() < 1e-12 * scale / RADIUS);
        }
    }
}

#[test]
fn resistance_inverts_mobility() {
    // The forces of the mobility answer's body velocities balance the external loads:
    // hydrodynamic force = -external force per body, to 1e-9 relative (two dense solves).
    let mut h = Harness::start();
    let entries = two_bodies();
    let (_, moving) = h.call(header(RequestKind::Mobility), &entries);
    let mut request = entries.clone();
    for (r, m) in request.iter_mut().zip(&moving) {
        if r.kind == EntryKind::Body as u32 {
            r.velocity = m.velocity;
            r.angular_velocity = m.angular_velocity;
        }
        r.force = [0.0; 3];
    }
    let (reply, loads) = h.call(header(RequestKind::Resistance), &request);
    assert_eq!(reply.status, Status::Ok as u32, "{}", reply.message_text());
    for body in loads.iter().filter(|e| e.kind == EntryKind::Body as u32) {
        assert!(
            (body.force[1] - 2e-12).abs() < 1e-9 * 2e-12,
            "{:?}",
            body.force
        );
        assert!(body.force[0].abs() < 1e-9 * 2e-12 && body.force[2].abs() < 1e-9 * 2e-12);
    }
}

#[test]
fn validate_echoes_the_scene_and_characterise_settles_one_sphere_at_stokes_speed() {
    let mut h = Harness::start();
    let entries = doublet();
    let (reply, echo) = h.call(header(RequestKind::Validate), &entries);
    assert_eq!(reply.status, Status::Ok as u32, "{}", reply.message_text());
    for (e, r) in echo.iter().zip(&entries).take(2) {
        assert_eq!(e.position, r.position);
        assert_eq!(e.id, r.id);
    }
    let f = 1e-12;
    let one = [sphere(1, 1, [0.0; 3], [0.0, -f, 0.0]), body(1)];
    let (reply, settled) = h.call(header(RequestKind::Characterise), &one);
    assert_eq!(reply.status, Status::Ok as u32, "{}", reply.message_text());
    let stokes = f / (6.0 * std::f64::consts::PI * VISCOSITY * RADIUS);
    assert!(
        (settled[1].velocity[1] / -stokes - 1.0).abs() < 1e-12,
        "{:?}",
        settled[1].velocity
    );
}

/// Six touching spheres on a right-handed helix about z (radius 1.5 a, 1.2 rad a
/// sphere), force `f` per sphere along -y: a body chiral by construction.
fn sphere_helix(f: f64) -> Vec<WireEntry> {
    let (r, phi) = (1.5f64, 1.2f64);
    let chord = 2.0 * r * (phi / 2.0).sin();
    let rise = (4.0 - chord * chord).sqrt();
    let mut entries: Vec<WireEntry> = (0..6)
        .map(|k| {
            let t = phi * k as f64;
            let x = [r * t.cos(), r * t.sin(), rise * k as f64];
            sphere(k, 4, x, [0.0, -f, 0.0])
        })
        .collect();
    entries.push(body(4));
    entries
}

#[test]
fn characterise_finds_a_chiral_bodys_helix_and_warns_when_not_settled() {
    // Settled: status OK, the body turns about gravity (angular velocity along y), the
    // velocity is the mean over a turn (along gravity), the message names the helix and
    // time_reached is the stationary time. Given too little time: Warning, the reason in
    // the message, and no end time reported as a stationary time (time_reached 0).
    let mut h = Harness::start();
    let f = 1e-12;
    let (reply, out) = h.call(header(RequestKind::Characterise), &sphere_helix(f));
    let text = reply.message_text();
    assert_eq!(reply.status, Status::Ok as u32, "{text}");
    assert!(text.contains("helical") && text.contains("pitch"), "{text}");
    assert!(reply.time_reached > 0.0);
    let settled = out
        .iter()
        .find(|e| e.kind == EntryKind::Body as u32)
        .unwrap();
    let w = settled.angular_velocity;
    assert!(
        w[1].abs() > 0.0 && w[0].hypot(w[2]) < 1e-6 * w[1].abs(),
        "{w:?}"
    );
    let v = settled.velocity;
    assert!(v[1] < 0.0 && v[0].hypot(v[2]) < 1e-6 * v[1].abs(), "{v:?}");
    let mut short = header(RequestKind::Characterise);
    short.duration = 0.01;
    let (reply, _) = h.call(short, &sphere_helix(f));
    let text = reply.message_text();
    assert_eq!(reply.status, Status::Warning as u32, "{text}");
    assert!(text.contains("not converged"), "{text}");
    assert_eq!(reply.time_reached, 0.0);
}

#[test]
fn advance_moves_a_lone_sphere_by_stokes_law_and_merges_on_contact() {
    let mut h = Harness::start();
    let f = 1e-12;
    let stokes = f / (6.0 * std::f64::consts::PI * VISCOSITY * RADIUS);
    let mut request = header(RequestKind::Advance);
    request.duration = 2.0;
    let (reply, out) = h.call(request, &[sphere(1, 1, [0.0; 3], [0.0, -f, 0.0]), body(1)]);
    assert_eq!(reply.status, Status::Ok as u32, "{}", reply.message_text());
    assert!(
        (out[0].position[1] / (-stokes * 2.0) - 1.0).abs() < 1e-10,
        "{:?}",
        out[0].position
    );

    // A doublet above a single sphere falls faster and lands on it: one contact, merged,
    // three spheres in one body, and the merged body keeps the id of the earlier body entry.
    let g = [0.0, -f, 0.0];
    let scene = [
        sphere(1, 3, [0.0, 0.0, 0.0], g),
        sphere(2, 7, [0.0, 4.0, 0.0], g),
        sphere(3, 7, [0.0, 6.0, 0.0], g),
        body(3),
        body(7),
    ];
    let mut request = header(RequestKind::Advance);
    request.duration = 200.0 * RADIUS / stokes;
    request.on_contact = easd_protocol::OnContactCode::Merge as u32;
    let (reply, out) = h.call(request, &scene);
    assert_eq!(reply.status, Status::Ok as u32, "{}", reply.message_text());
    assert_eq!(reply.n_events, 1);
    assert_eq!(reply.contacts()[0].merged, 1);
    let (spheres, bodies) = spheres_and_bodies(&out);
    assert_eq!((spheres.len(), bodies.len()), (3, 1));
    assert!(spheres.iter().all(|s| s.body == 3) && bodies[0].id == 3);
}

#[test]
fn several_hosts_are_served_at_once() {
    // Four hosts on their own threads send interleaved requests; each gets its own answer
    // (request ids and results match its request).
    let h = Harness::start();
    let threads: Vec<_> = (0..4u64)
        .map(|k| {
            let name = h.name.clone();
            std::thread::spawn(move || {
                let mut client =
                    easd_protocol::Client::connect(&name, std::time::Duration::from_secs(30))
                        .unwrap();
                for round in 0..10u64 {
                    let f = 1e-12 * (k + 1) as f64;
                    let entries = [sphere(round, 1, [0.0; 3], [0.0, -f, 0.0]), body(1)];
                    let (reply, out) = client
                        .call_copied(header(RequestKind::Mobility), &entries, &mut || true)
                        .unwrap();
                    assert_eq!(reply.status, Status::Ok as u32);
                    let stokes = f / (6.0 * std::f64::consts::PI * VISCOSITY * RADIUS);
                    assert!((out[0].velocity[1] / -stokes - 1.0).abs() < 1e-12);
                    assert_eq!(out[0].id, round);
                }
            })
        })
        .collect();
    for t in threads {
        t.join().expect("host thread");
    }
}

#[test]
fn one_sphere_in_a_periodic_cell_follows_hasimoto() {
    // Hasimoto (1959): U / U_Stokes = 1 - 2.83729748 a/L + (4 pi / 3) (a/L)^3, exact for
    // the RPY (rpy-ft) periodic mobility; the service's Ewald tolerance is 1e-8, so 1e-6.
    // The same holds for rpy-fts (one sphere per cell: the lattice's inversion symmetry
    // decouples the force from the stresslets, docs/periodic.md) and for the default
    // (auto = sd-fts) at L >= 10, where no image is within the lubrication cut-off 8 a.
    let mut h = Harness::start();
    let f = 1e-12;
    let stokes = f / (6.0 * std::f64::consts::PI * VISCOSITY * RADIUS);
    let models = [
        easd_protocol::ModelCode::RpyFt as u32,
        easd_protocol::ModelCode::RpyFts as u32,
        easd_protocol::ModelCode::Auto as u32,
    ];
    for (side, model) in [5.0, 10.0, 40.0]
        .into_iter()
        .flat_map(|s| models.map(|m| (s, m)))
        .filter(|&(s, m)| s >= 10.0 || m != easd_protocol::ModelCode::Auto as u32)
    {
        let mut request = header(RequestKind::Mobility);
        request.boundary = 1;
        request.box_length = side * RADIUS;
        request.model = model;
        let (reply, out) = h.call(
            request,
            &[sphere(1, 1, [0.3, 0.2, 0.1], [0.0, -f, 0.0]), body(1)],
        );
        assert!(
            reply.status <= Status::Warning as u32,
            "{}",
            reply.message_text()
        );
        let x = 1.0 / side;
        let hasimoto = easd::periodic::hasimoto_speed(1.0 / x);
        let ratio = -out[0].velocity[1] / stokes;
        assert!(
            (ratio - hasimoto).abs() < 1e-6,
            "L = {side} a, model {model}: {ratio} vs {hasimoto}"
        );
    }
}

/// Eight doublets on a 2 x 2 x 2 lattice of sites in a 14 a cell (randomly shifted and
/// oriented), each moved by a further random `jitter` (units of a) along every axis: an
/// `sd-ft` periodic Mobility request under a force along -z.
fn doublet_cell(jitter: f64) -> (easd_protocol::RequestHeader, Vec<WireEntry>) {
    let side = 14.0;
    let mut entries = Vec::new();
    let mut rng = easd::random::Rng::new(6);
    let mut moves = easd::random::Rng::new(7);
    for b in 0..8u64 {
        // Doublets on a 2 x 2 x 2 lattice of sites, randomly shifted and oriented.
        let site = [(b & 1) as f64, ((b >> 1) & 1) as f64, ((b >> 2) & 1) as f64];
        let centre = site.map(|s| 3.5 + 7.0 * s + (rng.uniform() - 0.5));
        let axis = nalgebra::Vector3::from_fn(|_, _| rng.uniform() - 0.5).normalize();
        let moved: [f64; 3] = std::array::from_fn(|_| jitter * (2.0 * moves.uniform() - 1.0));
        for (k, sign) in [-1.0, 1.0].into_iter().enumerate() {
            let x = std::array::from_fn(|i| centre[i] + moved[i] + sign * axis[i]);
            entries.push(sphere(2 * b + k as u64, b, x, [0.0, 0.0, -1e-12]));
        }
    }
    entries.extend((0..8).map(body));
    let mut request = header(RequestKind::Mobility);
    request.boundary = 1;
    request.box_length = side * RADIUS;
    request.model = easd_protocol::ModelCode::SdFt as u32;
    (request, entries)
}

#[test]
fn large_periodic_mobility_is_solved_matrix_free_with_the_dense_answer() {
    // Periodic F/T mobility requests of `ITERATIVE_FROM_SPHERES` spheres or more are solved
    // matrix-free (PME + GMRES). Lowering the threshold runs a small scene both ways: the
    // answers agree to 1e-6 of the largest velocity (both Ewald sums within 1e-8 per
    // entry, GMRES to 1e-10, amplified by at most ~20 at gaps >= 0.05, and the gaps here
    // are >= 2 a; see stokesian/iterative_tests.rs), and the reply names the iterations.
    let (request, entries) = doublet_cell(0.0);
    let (mut iterative, mut dense) = (Vec::new(), Vec::new());
    let reply =
        easd::service::Engine::with_iterative_from(1).handle(&request, &entries, &mut iterative);
    assert_eq!(
        reply.header.status,
        Status::Ok as u32,
        "{}",
        reply.header.message_text()
    );
    assert!(
        reply.header.message_text().contains("GMRES"),
        "{}",
        reply.header.message_text()
    );
    let reply = easd::service::Engine::with_iterative_from(usize::MAX)
        .handle(&request, &entries, &mut dense);
    assert_eq!(
        reply.header.status,
        Status::Ok as u32,
        "{}",
        reply.header.message_text()
    );
    let scale = largest_speed(&dense);
    for (i, d) in iterative.iter().zip(&dense) {
        for k in 0..3 {
            assert!(
                relative(i.velocity[k], d.velocity[k], scale) < 1e-6,
                "entry {}: {:?} vs {:?}",
                d.id,
                i.velocity,
                d.velocity
            );
            let force_scale = 1e-12;
            assert!(
                (i.force[k] - d.force[k]).abs() < 1e-6 * force_scale,
                "entry {}: force {:?} vs {:?}",
                d.id,
                i.force,
                d.force
            );
        }
    }
}

/// The GMRES iterations a matrix-free reply's message names (`... N GMRES iterations`: the
/// Mobility solve's, or the whole Advance's).
fn gmres_iterations(reply: &easd::service::Reply) -> usize {
    let message = reply.header.message_text();
    let count = message
        .split(" GMRES iterations")
        .next()
        .and_then(|before| before.rsplit(' ').next()?.parse().ok());
    count.unwrap_or_else(|| panic!("no GMRES iterations in {message:?}"))
}

/// The GMRES iterations of an OK matrix-free reply and its entries `out` (a refusal fails
/// the test with its message).
fn ok_with_iterations(
    reply: &easd::service::Reply,
    out: Vec<WireEntry>,
) -> (usize, Vec<WireEntry>) {
    assert_eq!(
        reply.header.status,
        Status::Ok as u32,
        "{}",
        reply.header.message_text()
    );
    (gmres_iterations(reply), out)
}

#[test]
fn a_large_cell_stepped_one_advance_at_a_time_starts_from_its_last_solutions() {
    // 1 000 single spheres (ITERATIVE_FROM_SPHERES: every evaluation is the matrix-free
    // solve) at volume fraction 0.02, rpy-ft, settling under one force. Two Advance
    // requests of one RK4 step, the second from the first's answer: on the default engine
    // the second starts from the first's solutions and takes fewer GMRES iterations than
    // the first and than on an engine that carries none, and both reach the same positions
    // to 1e-6 of the step's displacement (velocities within the GMRES tolerance, 1e-8).
    let n = easd::service::ITERATIVE_FROM_SPHERES;
    let side = (n as f64 * 4.0 * std::f64::consts::PI / 3.0 / 0.02).cbrt();
    let cell = easd::periodic::PeriodicCell::cubic(side).unwrap();
    let centres = easd::periodic::random_suspension(n, &cell, 0.5, 11).unwrap();
    let f = 1e-12;
    let mut entries: Vec<WireEntry> = centres
        .iter()
        .enumerate()
        .map(|(k, x)| sphere(k as u64, k as u64, (*x).into(), [0.0, -f, 0.0]))
        .collect();
    entries.extend((0..n as u64).map(body));
    let stokes = f / (6.0 * std::f64::consts::PI * VISCOSITY * RADIUS);
    let mut request = header(RequestKind::Advance);
    request.model = easd_protocol::ModelCode::RpyFt as u32;
    request.boundary = 1;
    request.box_length = side * RADIUS;
    request.dt = 0.5 * RADIUS / stokes;
    request.duration = request.dt;
    let two_steps = |engine: &easd::service::Engine| {
        let (mut first, mut second) = (Vec::new(), Vec::new());
        let reply = engine.handle(&request, &entries, &mut first);
        assert_eq!(
            reply.header.status,
            Status::Ok as u32,
            "{}",
            reply.header.message_text()
        );
        let next: Vec<WireEntry> = first
            .iter()
            .map(|e| match e.kind == EntryKind::Sphere as u32 {
                true => WireEntry {
                    force: [0.0, -f, 0.0],
                    ..*e
                },
                false => *e,
            })
            .collect();
        let again = engine.handle(&request, &next, &mut second);
        assert_eq!(
            again.header.status,
            Status::Ok as u32,
            "{}",
            again.header.message_text()
        );
        (gmres_iterations(&reply), gmres_iterations(&again), second)
    };
    let (first, carried, answer) = two_steps(&easd::service::Engine::new());
    let mut fresh = easd::service::Engine::new();
    fresh.set_carry_solves(false);
    let (first_fresh, from_zero, fresh_answer) = two_steps(&fresh);
    assert_eq!(first, first_fresh);
    assert!(
        carried < from_zero && carried < first,
        "{first}, {carried} against {from_zero}"
    );
    let step = stokes * request.dt;
    for (c, z) in answer.iter().zip(&fresh_answer) {
        for k in 0..3 {
            assert!(
                (c.position[k] - z.position[k]).abs() < 1e-6 * step,
                "entry {}",
                c.id
            );
        }
    }
}

#[test]
fn a_scenes_next_matrix_free_request_starts_from_its_last_solution() {
    // The engine keeps a scene's latest matrix-free solutions for its next request
    // (service/carried_solves.rs): the same request again needs no GMRES iteration and
    // gives the same bits; the scene moved by up to 0.02 a needs fewer iterations than
    // from zero, with the cold answer to 1e-6 of the largest velocity (both within the
    // GMRES tolerance 1e-8 of the same system, amplified as in the test above). Other
    // sphere ids, or an engine that carries nothing, start from zero.
    let run = |engine: &easd::service::Engine, (request, entries): &(_, Vec<WireEntry>)| {
        let mut out = Vec::new();
        let reply = engine.handle(request, entries, &mut out);
        ok_with_iterations(&reply, out)
    };
    let (start, moved) = (doublet_cell(0.0), doublet_cell(0.02));
    let engine = easd::service::Engine::with_iterative_from(1);
    let (cold, first) = run(&engine, &start);
    assert!(cold > 3, "{cold} iterations from zero");
    let (again, repeated) = run(&engine, &start);
    assert_eq!(again, 0);
    assert_eq!(repeated, first);
    let (warm, warm_answer) = run(&engine, &moved);
    let (cold_moved, cold_answer) = run(&easd::service::Engine::with_iterative_from(1), &moved);
    assert!(
        warm < cold_moved,
        "{warm} warm against {cold_moved} from zero"
    );
    let scale = largest_speed(&cold_answer);
    for (w, c) in warm_answer.iter().zip(&cold_answer) {
        for k in 0..3 {
            let off = relative(w.velocity[k], c.velocity[k], scale);
            assert!(off < 1e-6, "entry {}: {off:e}", c.id);
        }
    }
    // The same geometry under other sphere ids is another scene.
    let (request, mut renamed) = moved.clone();
    for e in renamed
        .iter_mut()
        .filter(|e| e.kind == EntryKind::Sphere as u32)
    {
        e.id += 100;
    }
    assert_eq!(run(&engine, &(request, renamed)).0, cold_moved);
    let mut fresh = easd::service::Engine::with_iterative_from(1);
    fresh.set_carry_solves(false);
    assert_eq!(run(&fresh, &start), (cold, first.clone()));
    assert_eq!(run(&fresh, &start), (cold, first));
}

#[test]
fn each_host_starts_from_its_own_last_solutions() {
    // Hosts sending the same scene (ids, bodies, cell) keep one slot each
    // (service/carried_solves.rs): a second host's first request solves from zero, exactly
    // as on a fresh engine, although the first host's solutions of that scene are kept,
    // and each host's repeat then needs no iteration and gives its own first answer's bits.
    // One host more than MAX_CLIENTS drops the least recently used host's slot, whose
    // repeat solves from zero again.
    use easd::service::{Engine, HostId};
    let (request, entries) = doublet_cell(0.0);
    let engine = Engine::with_iterative_from(1);
    let run = |host: u128| {
        let mut out = Vec::new();
        let reply = engine.handle_watched(HostId(host), &request, &entries, &mut out, &|| None);
        ok_with_iterations(&reply, out)
    };
    let (cold, answer) = run(1);
    assert!(cold > 3, "{cold} iterations from zero");
    // A host's request must take `iterations` and answer host 1's first answer's bits.
    let expect = |host: u128, iterations: usize| {
        let (n, out) = run(host);
        assert_eq!(n, iterations, "host {host}");
        assert!(out == answer, "host {host}: another answer");
    };
    expect(2, cold);
    expect(1, 0);
    expect(2, 0);
    let hosts = easd_protocol::limits::MAX_CLIENTS as u128;
    for host in 3..=hosts + 1 {
        assert_eq!(run(host).0, cold, "host {host}");
    }
    // Hosts 1 and 2 were used last before the others; host 1's slot was the first dropped.
    expect(1, cold);
    expect(hosts + 1, 0);
}

#[test]
fn auto_reports_its_choice_and_estimate_and_named_multipoles_are_honoured() {
    // `auto` on a rigid doublet: the multipole ladder agrees at once (two spheres are exact
    // at every order), so mp-l2 with an estimate at the intra-body gap's rounding (< 1e-5),
    // in the header and the message. A named mp-l3 is used and reported as such, with no
    // estimate, and gives the same velocities (both exact for a doublet, to 1e-6).
    let mut h = Harness::start();
    let (auto, auto_out) = h.call(header(RequestKind::Mobility), &doublet());
    assert_eq!(auto.status, Status::Ok as u32, "{}", auto.message_text());
    assert_eq!(auto.model, easd_protocol::ModelCode::MpL2 as u32);
    assert!(auto.estimated_error < 1e-5, "{}", auto.estimated_error);
    assert!(
        auto.message_text().contains("auto chose mp-l2"),
        "{}",
        auto.message_text()
    );
    let mut named = header(RequestKind::Mobility);
    named.model = easd_protocol::ModelCode::MpL3 as u32;
    let (reply, out) = h.call(named, &doublet());
    assert_eq!(reply.status, Status::Ok as u32, "{}", reply.message_text());
    assert_eq!(reply.model, easd_protocol::ModelCode::MpL3 as u32);
    assert_eq!(reply.estimated_error, 0.0);
    assert_eq!(out.len(), auto_out.len());
    for (a, b) in auto_out.iter().zip(&out) {
        assert_eq!(a.id, b.id);
        for k in 0..3 {
            let scale = a.velocity.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!((a.velocity[k] - b.velocity[k]).abs() <= 1e-6 * scale);
        }
    }
}

#[test]
fn an_advance_past_its_wall_budget_answers_the_state_reached_with_a_warning() {
    // A zero wall budget stops the advance after its first step: status Warning, one step,
    // the time reached that step's (dt), the sphere moved by Stokes' law over it, and the
    // reason in the message. The same path ends a request whose host left.
    let f = 1e-12;
    let stokes = f / (6.0 * std::f64::consts::PI * VISCOSITY * RADIUS);
    let mut request = header(RequestKind::Advance);
    request.duration = 1.0;
    request.dt = 1e-3;
    let entries = [sphere(1, 1, [0.0; 3], [0.0, -f, 0.0]), body(1)];
    let mut engine = easd::service::Engine::new();
    engine.set_wall_budget(std::time::Duration::ZERO);
    let mut out = Vec::new();
    let reply = engine.handle(&request, &entries, &mut out).header;
    let text = reply.message_text();
    assert_eq!(reply.status, Status::Warning as u32, "{text}");
    assert!(text.contains("wall budget"), "{text}");
    assert_eq!((reply.steps, out.len()), (1, 2));
    assert!((reply.time_reached / 1e-3 - 1.0).abs() < 1e-12);
    assert!((out[0].position[1] / (-stokes * 1e-3) - 1.0).abs() < 1e-10);
}

#[test]
fn advance_in_a_periodic_cell_merges_through_the_boundary_and_keeps_bodies_whole() {
    // A doublet at the bottom of a cell of side 16 a, a lone sphere at its top: the
    // doublet settles faster (rpy-ft: no lubrication, contact in finite time) and lands on
    // the sphere's image through the y boundary. One contact, merged; the merged body is
    // whole (its three spheres in a column 2 a and 2 a + delta apart, no minimum image
    // needed) with its reference point in the cell.
    let mut h = Harness::start();
    let f = 1e-12;
    let stokes = f / (6.0 * std::f64::consts::PI * VISCOSITY * RADIUS);
    let side = 16.0;
    let g = [0.0, -f, 0.0];
    let scene = [
        sphere(1, 3, [8.0, 1.5, 8.0], g),
        sphere(2, 3, [8.0, 3.5, 8.0], g),
        sphere(3, 7, [8.0, side - 1.0, 8.0], g),
        body(3),
        body(7),
    ];
    let mut request = header(RequestKind::Advance);
    request.boundary = 1;
    request.box_length = side * RADIUS;
    request.model = easd_protocol::ModelCode::RpyFt as u32;
    request.duration = 20.0 * RADIUS / stokes;
    request.on_contact = easd_protocol::OnContactCode::Merge as u32;
    let (reply, out) = h.call(request, &scene);
    assert_eq!(reply.status, Status::Ok as u32, "{}", reply.message_text());
    assert_eq!(reply.n_events, 1);
    assert_eq!(reply.contacts()[0].merged, 1);
    let (spheres, bodies) = spheres_and_bodies(&out);
    assert_eq!((spheres.len(), bodies.len()), (3, 1));
    assert!(bodies[0]
        .position
        .iter()
        .all(|c| (0.0..side * RADIUS).contains(c)));
    let mut ys: Vec<f64> = spheres.iter().map(|s| s.position[1] / RADIUS).collect();
    ys.sort_by(f64::total_cmp);
    // Contact distance 8e-4 a; positions to rounding of the SI scaling (1e-9 a).
    for d in [ys[1] - ys[0], ys[2] - ys[1]] {
        assert!((2.0 - 1e-9..2.0 + 8e-4 * 1.01).contains(&d), "{ys:?}");
    }
}

/// The sphere entries and the body entries of a response, each in response order.
fn spheres_and_bodies(out: &[WireEntry]) -> (Vec<&WireEntry>, Vec<&WireEntry>) {
    let of = |kind: EntryKind| out.iter().filter(|e| e.kind == kind as u32).collect();
    (of(EntryKind::Sphere), of(EntryKind::Body))
}
