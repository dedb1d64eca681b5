//! How soon a killed host's large Advance stops costing the service (docs/performance.md,
//! "A killed host").
//!
//! `cargo run --release -p easd --example killed_host -- [SPHERES]` (default 500)
//!
//! A helper process (this example run with `--helper NAME`) sends an Advance of SPHERES
//! spheres (a cubic lattice of spacing 3 a, ten spheres a body, RK4, many steps) to a
//! service on a thread of this process and is killed (SIGKILL) half way through its third
//! step. The example reads the service's own log events (trace level): the step
//! boundaries of the request (the worker's between-step hook), when the service saw the
//! host gone and cancelled the request, and when the request stopped and was dropped. It
//! prints the kill-to-cancel time (the detection), the time from the first step boundary
//! after the kill to the drop (what the request still cost past that boundary) and how
//! long another host's request took meanwhile.

mod common;

use common::{lattice_scene as scene, RADIUS};
use easd_protocol::{Client, RequestHeader, RequestKind};
use std::io::{BufRead, BufReader, Write};
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The long request: 1 000 steps of 10 us (the spheres fall about 0.05 a a step).
fn request() -> RequestHeader {
    let mut h = RequestHeader::new(RequestKind::Advance, RADIUS, 1e-3);
    h.dt = 1e-5;
    h.duration = 1e-2;
    h
}

/// Log lines of the service with the instant each was written.
static LOG: Mutex<Vec<(Instant, String)>> = Mutex::new(Vec::new());

/// A `tracing` writer that keeps every line with its instant.
struct Recorder;

impl Write for Recorder {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let line = String::from_utf8_lossy(buf).into_owned();
        LOG.lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .push((Instant::now(), line));
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The first logged instant at or after `after` of a line containing `text`.
fn logged(text: &str, after: Instant) -> Option<Instant> {
    LOG.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .iter()
        .find(|(t, line)| *t >= after && line.contains(text))
        .map(|(t, _)| *t)
}

fn helper(name: &str, spheres: usize) {
    let mut client = Client::connect(name, Duration::from_secs(60)).expect("connects");
    client.set_timeout(Duration::from_secs(3600));
    let entries = scene(spheres);
    let mut said = false;
    let _ = client.call(
        request(),
        entries.len(),
        |i| entries[i],
        &mut || {
            if !said {
                said = true;
                println!("sent");
                let _ = std::io::stdout().flush();
            }
            true
        },
        |_, _| (),
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    if args.get(1).map(String::as_str) == Some("--helper") {
        let spheres = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(500);
        helper(&args[2], spheres);
        return;
    }
    let spheres: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(500);
    let _ = tracing_subscriber::fmt()
        .with_max_level(tracing::Level::TRACE)
        .with_writer(|| Recorder)
        .with_ansi(false)
        .try_init();
    let name = format!("killed-host-{}", std::process::id());
    let serve_name = name.clone();
    let service = std::thread::spawn(move || easd::service::serve(&serve_name).map(|_| ()));
    let mut other = Client::connect(&name, Duration::from_secs(60)).expect("service starts");
    let mut child = start_helper(&name, spheres);
    let sent = Instant::now() - Duration::from_millis(100);
    // Two step boundaries give the step time; the kill comes half a step after the second.
    let b1 = wait_for_boundary(sent);
    let b2 = wait_for_boundary(b1 + Duration::from_nanos(1));
    let step = b2 - b1;
    println!(
        "{spheres} spheres in {} bodies: first step boundary {:.3} s after sending, the second {:.3} s later",
        spheres.div_ceil(10),
        (b1 - sent).as_secs_f64(),
        step.as_secs_f64()
    );
    std::thread::sleep((b2 + step / 2).saturating_duration_since(Instant::now()));
    child.kill().expect("kill");
    let killed = Instant::now();
    let _ = child.wait();

    let hello = RequestHeader::new(RequestKind::Hello, RADIUS, 1e-3);
    let asked = Instant::now();
    let (reply, _) = other
        .call_copied(hello, &[], &mut || true)
        .expect("the other host is answered");
    let other_wait = asked.elapsed().as_secs_f64();
    assert_eq!(reply.status, 0);

    let (cancelled, dropped) = wait_for_drop(killed, killed + 10 * step + Duration::from_secs(10));
    let next = logged("step boundary", killed).expect("a boundary before the drop");
    let secs = |a: Instant, b: Instant| b.saturating_duration_since(a).as_secs_f64();
    println!(
        "killed {:.3} s after the second boundary; cancelled {:.3} s after the kill; next step boundary {:.3} s after the kill; dropped {:.4} s after that boundary; another host's hello meanwhile: {:.4} s",
        secs(b2, killed),
        secs(killed, cancelled),
        secs(killed, next),
        secs(next, dropped),
        other_wait
    );
    let header = RequestHeader::new(RequestKind::Shutdown, RADIUS, 1e-3);
    let _ = other.call_copied(header, &[], &mut || true);
    let _ = service.join();
}

/// Starts the helper process on the service `name` and waits until it says it sent its
/// request.
fn start_helper(name: &str, spheres: usize) -> Child {
    let mut child = Command::new(std::env::current_exe().expect("own path"))
        .args(["--helper", name, &spheres.to_string()])
        .stdout(Stdio::piped())
        .spawn()
        .expect("helper starts");
    let mut line = String::new();
    let out = child.stdout.take().expect("piped");
    BufReader::new(out)
        .read_line(&mut line)
        .expect("helper says sent");
    assert_eq!(line.trim(), "sent");
    child
}

/// The first step boundary logged at or after `after`, waiting for it.
fn wait_for_boundary(after: Instant) -> Instant {
    loop {
        if let Some(t) = logged("step boundary", after) {
            break t;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// When the service, after `killed`, logged the request cancelled and then dropped;
/// panics past `deadline`.
fn wait_for_drop(killed: Instant, deadline: Instant) -> (Instant, Instant) {
    loop {
        let cancelled = logged("stops at its next step", killed);
        let dropped = logged("its request was dropped", killed);
        if let (Some(c), Some(d)) = (cancelled, dropped) {
            break (c, d);
        }
        assert!(Instant::now() < deadline, "the request was not dropped");
        std::thread::sleep(Duration::from_millis(5));
    }
}
