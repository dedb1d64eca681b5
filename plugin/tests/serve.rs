//! `easd serve` as a real process: a host in this test process is answered over shared
//! memory exactly as an in-process engine call, and SIGTERM stops the service cleanly.

use easd_protocol::{Client, EntryKind, RequestHeader, RequestKind, Status, WireEntry};
use std::process::{Command, Stdio};
use std::time::Duration;

/// The benchmarks' lattice scene (spheres 3 a apart, ten a body).
#[path = "../examples/common/mod.rs"]
mod common;

const RADIUS: f64 = 1e-6;

/// The tests of this file run one at a time: the dense solve of one would slow the others'
/// hosts, whose requests must reach the service before the signal.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// `easd serve --service NAME --workers 2` as a child process, its summary on stdout.
fn serve_with_two_workers(name: &str) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_easd"))
        .args(["serve", "--service", name, "--workers", "2"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("easd serve starts")
}

fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn entries() -> Vec<WireEntry> {
    let sphere = |id: u64, body: u64, x: [f64; 3]| WireEntry {
        kind: EntryKind::Sphere as u32,
        id,
        body,
        position: x.map(|c| c * RADIUS),
        force: [0.0, -1e-12, 0.0],
        ..WireEntry::default()
    };
    let body = |id: u64| WireEntry {
        kind: EntryKind::Body as u32,
        id,
        orientation: [1.0, 0.0, 0.0, 0.0],
        ..WireEntry::default()
    };
    vec![
        sphere(0, 1, [0.0, 0.0, 0.0]),
        sphere(1, 1, [2.0, 0.0, 0.0]),
        sphere(2, 2, [1.0, 2.5, 0.3]),
        body(1),
        body(2),
    ]
}

#[test]
fn a_served_answer_equals_the_in_process_engine_and_sigterm_stops_the_service() {
    let _serial = one_at_a_time();
    let name = format!("serve-test-{}", std::process::id());
    let child = Command::new(env!("CARGO_BIN_EXE_easd"))
        .args(["serve", "--service", &name])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("easd serve starts");
    let mut client = Client::connect(&name, Duration::from_secs(30)).expect("connects");
    let request = RequestHeader::new(RequestKind::Mobility, RADIUS, 1e-3);
    let scene = entries();
    let (reply, remote) = client.call_copied(request, &scene, &mut || true).unwrap();
    assert_eq!(reply.status, Status::Ok as u32, "{}", reply.message_text());
    let mut local = Vec::new();
    easd::service::Engine::new().handle(&request, &scene, &mut local);
    let scale = local
        .iter()
        .flat_map(|e| e.velocity)
        .fold(0.0f64, |m, v| m.max(v.abs()));
    for (r, l) in remote.iter().zip(&local) {
        for k in 0..3 {
            assert!((r.velocity[k] - l.velocity[k]).abs() <= 1e-12 * scale);
            assert!(
                (r.angular_velocity[k] - l.angular_velocity[k]).abs() <= 1e-12 * scale / RADIUS
            );
        }
    }
    drop(client);
    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success());
    let output = child.wait_with_output().expect("the service exits");
    assert!(output.status.success(), "clean exit on SIGTERM");
    let summary: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON summary");
    assert_eq!(summary["stopped_by"], "signal");
    assert_eq!(summary["requests"], 1);
}

#[test]
fn sigterm_during_a_long_advance_answers_the_state_reached_and_stops_the_service() {
    let _serial = one_at_a_time();
    // A 10^6-step advance of two spheres 30 a apart (two bodies coupled at every stage, far
    // more work per step than a lone sphere, whose cached mobility makes 10^6 steps take
    // under 2 s on an idle machine and once let the run end before the signal) is running on a worker when
    // SIGTERM comes: the host gets a Warning naming the stop, with fewer steps than planned
    // and the state reached, and the service exits cleanly with a summary. (The 2 s before
    // the signal only let the host connect and the request arrive.)
    let name = format!("serve-term-{}", std::process::id());
    let child = serve_with_two_workers(&name);
    let host_name = name.clone();
    let host = std::thread::spawn(move || {
        let mut client = Client::connect(&host_name, Duration::from_secs(30)).expect("connects");
        let mut request = RequestHeader::new(RequestKind::Advance, RADIUS, 1e-3);
        request.dt = 1e-3;
        request.duration = 1e3;
        let all = entries();
        let mut far = all[2];
        far.position = [30.0 * RADIUS, 0.0, 0.0];
        let scene = [all[0], far, all[3], all[4]];
        client.call_copied(request, &scene, &mut || true)
    });
    std::thread::sleep(Duration::from_secs(2));
    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success());
    let (reply, out) = host
        .join()
        .expect("the host thread ends")
        .expect("answered before the service stopped");
    assert_eq!(
        reply.status,
        Status::Warning as u32,
        "{}",
        reply.message_text()
    );
    assert!(
        reply.message_text().contains("the service is stopping"),
        "{}",
        reply.message_text()
    );
    assert!(
        reply.steps > 0 && reply.steps < 1_000_000,
        "{} steps",
        reply.steps
    );
    assert_eq!(out.len(), 4, "two spheres, then two bodies");
    assert!(
        out[0].position[1] < 0.0 && out[1].position[1] < 0.0,
        "the spheres fell"
    );
    let output = child.wait_with_output().expect("the service exits");
    assert!(output.status.success(), "clean exit on SIGTERM");
    let summary: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON summary");
    assert_eq!(summary["stopped_by"], "signal");
    assert_eq!(summary["requests"], 1);
}

#[test]
fn sigterm_during_a_long_dense_solve_stops_the_service_without_waiting_for_it() {
    let _serial = one_at_a_time();
    // A Mobility of 1 500 spheres in 150 bodies with sd-fts (a dense system of 16 500 unknowns,
    // 2.2 GB: about 50 s of factorisation on the 2-core development machine, and a solve
    // has no step to stop at) is running when SIGTERM comes. The service must not wait for
    // it: it exits within its 5 s grace plus a margin, and the host sees it gone
    // (Disconnected), not an answer.
    let name = format!("serve-term-solve-{}", std::process::id());
    let mut child = serve_with_two_workers(&name);
    let host_name = name.clone();
    let host = std::thread::spawn(move || {
        let mut client = Client::connect(&host_name, Duration::from_secs(60)).expect("connects");
        let mut request = RequestHeader::new(RequestKind::Mobility, RADIUS, 1e-3);
        request.model = easd_protocol::ModelCode::SdFts as u32;
        client.call_copied(request, &common::lattice_scene(1500), &mut || true)
    });
    std::thread::sleep(Duration::from_secs(3));
    let signalled = std::time::Instant::now();
    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success());
    let exited = loop {
        if let Some(status) = child.try_wait().expect("waits") {
            break status;
        }
        if signalled.elapsed() > Duration::from_secs(20) {
            let _ = child.kill();
            panic!("the service still runs 20 s after SIGTERM");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let waited = signalled.elapsed();
    assert!(exited.success(), "clean exit on SIGTERM");
    assert!(
        waited < Duration::from_secs(10),
        "exited {waited:?} after SIGTERM"
    );
    let answer = host.join().expect("the host thread ends");
    assert!(
        matches!(answer, Err(easd_protocol::ClientError::Disconnected { .. })),
        "{answer:?}"
    );
}
