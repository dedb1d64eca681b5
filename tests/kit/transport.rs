//! Checks of the transport: two requests in flight, a host that dies mid-request, many
//! hosts at length (the soak), and Shutdown.

use super::refusals::doublet;
use super::{body, header, sphere, timed, Host, KitOptions, RADIUS, VISCOSITY};
use easd_protocol::{
    ErrorCode, RawClient, RawPending, RequestHeader, RequestKind, ResponseHeader, ServiceNames,
    Status, WireEntry,
};
use iceoryx2::prelude::*;
use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A transport failure as a reason.
fn fail(what: &str, error: impl std::fmt::Debug) -> String {
    format!("{what}: {error:?}")
}

/// `n` as an iceoryx2 service name.
fn service_name(n: &str) -> Result<ServiceName, String> {
    n.try_into().map_err(|x| fail("service name", x))
}

/// Opens the service's request-response service and `wake` event as a host would,
/// without [`easd_protocol::Client`]: a client port and a notifier.
fn raw_ports(
    node: &Node<ipc::Service>,
    names: &ServiceNames,
) -> Result<(RawClient, iceoryx2::port::notifier::Notifier<ipc::Service>), String> {
    let client = node
        .service_builder(&service_name(&names.rpc)?)
        .request_response::<[WireEntry], [WireEntry]>()
        .request_user_header::<RequestHeader>()
        .response_user_header::<ResponseHeader>()
        .open()
        .map_err(|x| fail("open rpc", x))?
        .client_builder()
        .initial_max_slice_len(4)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()
        .map_err(|x| fail("client", x))?;
    let wake = node
        .service_builder(&service_name(&names.wake)?)
        .event()
        .open()
        .map_err(|x| fail("open wake", x))?
        .notifier_builder()
        .create()
        .map_err(|x| fail("notifier", x))?;
    Ok((client, wake))
}

/// Waits until `deadline` for the answer to the Mobility request `id` of one free sphere
/// under the force `force` along `-y`, and checks it: that request's id, status Ok, two
/// entries, the sphere's own id and the Stokes velocity `-F / (6 pi mu a)` to 1e-12.
fn check_stokes_answer(
    pending: &RawPending,
    id: u64,
    force: f64,
    deadline: Instant,
    timeout: Duration,
) -> Result<(), String> {
    let stokes = |f: f64| -f / (6.0 * std::f64::consts::PI * VISCOSITY * RADIUS);
    let response = loop {
        if let Some(r) = pending.receive().map_err(|x| fail("receive", x))? {
            break r;
        }
        if Instant::now() > deadline {
            return Err(format!("request {id} not answered within {timeout:?}"));
        }
        std::thread::sleep(Duration::from_millis(1));
    };
    let h = response.user_header();
    let out = response.payload();
    if h.request_id != id || h.status != Status::Ok as u32 || out.len() != 2 {
        return Err(format!(
            "request {id}: answered id {} status {} with {} entries",
            h.request_id,
            h.status,
            out.len()
        ));
    }
    let u = out[0].velocity[1];
    if (u / stokes(force) - 1.0).abs() > 1e-12 || out[0].id != id {
        return Err(format!(
            "request {id}: sphere {} velocity {u:e}, Stokes {:e}",
            out[0].id,
            stokes(force)
        ));
    }
    Ok(())
}

/// Two requests sent before either answer is read: each answered with its own id and
/// its own result; a third while two are pending is refused by the transport.
pub fn two_in_flight(options: &KitOptions) -> Result<String, String> {
    let names = ServiceNames::new(&options.service);
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|x| fail("node", x))?;
    let (client, wake) = raw_ports(&node, &names)?;
    let send = |id: u64, force: f64| {
        let mut request = client.loan_slice_uninit(2).map_err(|x| fail("loan", x))?;
        let mut h = header(RequestKind::Mobility);
        h.request_id = id;
        *request.user_header_mut() = h;
        let entries = [sphere(id, 1, [0.0; 3], [0.0, -force, 0.0]), body(1)];
        let pending = request
            .write_from_fn(|i| entries[i])
            .send()
            .map_err(|x| fail("send", x))?;
        wake.notify().map_err(|x| fail("notify", x))?;
        Ok::<_, String>(pending)
    };
    let first = send(101, 1e-12)?;
    let second = send(102, 2e-12)?;
    let third = send(103, 3e-12);
    let deadline = Instant::now() + options.timeout;
    for (pending, id, force) in [(&first, 101u64, 1e-12), (&second, 102, 2e-12)] {
        check_stokes_answer(pending, id, force, deadline, options.timeout)?;
    }
    match third {
        Ok(_) => Err("a third request while two were pending was accepted".into()),
        Err(reason) => Ok(format!(
            "both answered with their own ids; the third refused ({reason})"
        )),
    }
}

/// Two free spheres 4 a apart side by side, falling together for `MAX_STEPS` steps: a
/// request of tens of seconds that a conforming service drops once its host is gone.
fn long_advance() -> (RequestHeader, Vec<WireEntry>) {
    let mut h = header(RequestKind::Advance);
    h.model = easd_protocol::ModelCode::SdFt as u32;
    h.dt = 1e-3;
    h.duration = h.dt * easd_protocol::limits::MAX_STEPS as f64;
    let f = [0.0, -1e-12, 0.0];
    (
        h,
        vec![
            sphere(1, 1, [-2.0, 0.0, 0.0], f),
            sphere(2, 2, [2.0, 0.0, 0.0], f),
            body(1),
            body(2),
        ],
    )
}

/// Steps of the long request of the `concurrent hosts` check: about a second of work
/// (20 to 100 us a step on the development machine, idle to loaded); a conforming service
/// drops it after host B's answer, one that serves one request at a time computes it all.
const CONCURRENT_STEPS: u64 = 50_000;

/// How long host B waits after host A sent its long request before sending its own.
const CONCURRENT_DELAY: Duration = Duration::from_millis(200);

/// Host A sends a long advance ([`CONCURRENT_STEPS`] steps of two spheres); once it runs,
/// host B sends a doublet mobility. B's answer must arrive while A's request is still
/// pending, and B's wait must be under a quarter of A's time so far (a service that
/// answers one request at a time makes B wait for all of A: B's answer comes after A's).
/// Then A gives its request up (the service drops it at its next step) and a third
/// request is answered.
pub fn concurrent_hosts(options: &KitOptions) -> Result<String, String> {
    let mut b = Host::connect(&options.service, options.timeout)?;
    let b_done = std::sync::atomic::AtomicBool::new(false);
    let (a_result, b_result) = std::thread::scope(|scope| {
        let a = scope.spawn(|| -> Result<(Instant, Option<Instant>, u64), String> {
            let mut a = Host::connect(&options.service, options.timeout)?;
            let (mut h, entries) = long_advance();
            h.duration = h.dt * CONCURRENT_STEPS as f64;
            let sent = Instant::now();
            let mut keep = || !b_done.load(std::sync::atomic::Ordering::Relaxed);
            match a.call_while(h, &entries, &mut keep) {
                Ok((reply, _)) => Ok((sent, Some(Instant::now()), reply.steps)),
                Err(_) if b_done.load(std::sync::atomic::Ordering::Relaxed) => Ok((sent, None, 0)),
                Err(reason) => Err(format!("host A: {reason}")),
            }
        });
        std::thread::sleep(CONCURRENT_DELAY);
        let b_sent = Instant::now();
        let answer = b.call(header(RequestKind::Mobility), &doublet());
        let b_answered = Instant::now();
        b_done.store(true, std::sync::atomic::Ordering::Relaxed);
        let a = a
            .join()
            .unwrap_or_else(|_| Err("host A's thread panicked".into()));
        (a, answer.map(|answer| (answer, b_sent, b_answered)))
    });
    let (a_sent, a_answered, a_steps) = a_result?;
    let ((reply, out), b_sent, b_answered) = b_result.map_err(|e| format!("host B: {e}"))?;
    if reply.status != Status::Ok as u32 || out.len() != 3 || out[0].velocity[1] >= 0.0 {
        return Err(format!(
            "host B's mobility: status {} with {} entries",
            reply.status,
            out.len()
        ));
    }
    let b_wait = (b_answered - b_sent).as_secs_f64();
    if let Some(a_answered) = a_answered {
        return Err(match a_answered <= b_sent {
            true => format!(
                "inconclusive: host A's {a_steps} steps were answered in {:.3} s, before host B sent its request",
                (a_answered - a_sent).as_secs_f64()
            ),
            false => format!(
                "host B waited {b_wait:.3} s and was answered after host A's long request ({:.3} s): B waited behind A",
                (a_answered - a_sent).as_secs_f64()
            ),
        });
    }
    let a_so_far = (b_answered - a_sent).as_secs_f64();
    if b_wait > 0.25 * a_so_far {
        return Err(format!(
            "host B waited {b_wait:.3} s, more than a quarter of the {a_so_far:.3} s host A's request had been running"
        ));
    }
    let (next, _) = b.call(header(RequestKind::Hello), &[])?;
    if next.status != Status::Ok as u32 {
        return Err(format!("hello after host A left: status {}", next.status));
    }
    Ok(format!(
        "host B answered in {b_wait:.3} s while host A's long advance ran ({a_so_far:.3} s so far, then given up)"
    ))
}

/// The helper process of the dead-host check: sends a long advance (two spheres, 10^6
/// steps), prints `sent` and waits to be killed.
pub fn dead_host_helper(service: &str) -> Result<(), String> {
    let mut client = easd_protocol::Client::connect(service, Duration::from_secs(30))
        .map_err(|e| e.to_string())?;
    let (h, entries) = long_advance();
    client.set_timeout(Duration::from_secs(3600));
    let mut said = false;
    let _ = client.call(
        h,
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
    Ok(())
}

/// A host killed while its long request runs: the next request of another host is
/// answered well before the long one could have finished (within 10 s; a service that
/// computes the dead host's request in full takes tens of seconds), and the latency is
/// reported.
pub fn dead_host(
    options: &KitOptions,
    helper: &std::path::Path,
    host: &mut Host,
) -> Result<String, String> {
    let mut child = Command::new(helper)
        .args(["--dead-host-helper", &options.service])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| format!("cannot start {}: {e}", helper.display()))?;
    let mut line = String::new();
    let read = child
        .stdout
        .take()
        .map(|out| BufReader::new(out).read_line(&mut line));
    // The helper says `sent` after its first liveness look, 100 ms after sending: the
    // service is inside the long request by now.
    std::thread::sleep(Duration::from_millis(200));
    let _ = child.kill();
    let _ = child.wait();
    if !matches!(read, Some(Ok(_))) || line.trim() != "sent" {
        return Err(format!(
            "the helper did not send its request (said {line:?})"
        ));
    }
    let (answer, latency) = timed(|| host.call(header(RequestKind::Hello), &[]));
    let (reply, _) = answer?;
    if reply.status != Status::Ok as u32 {
        return Err(format!(
            "hello after the dead host: status {}",
            reply.status
        ));
    }
    if latency > Duration::from_secs(10) {
        return Err(format!(
            "the next request waited {:.1} s: the dead host's request was not dropped",
            latency.as_secs_f64()
        ));
    }
    Ok(format!(
        "the next request was answered {:.3} s after the host was killed",
        latency.as_secs_f64()
    ))
}

/// Resident memory of a process, KiB (`VmRSS` of `/proc/PID/status`).
fn rss_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// `options.soak` requests from 4 hosts at once, mixed kinds and refusals, every answer
/// checked; with the service's pid, its resident memory after the first tenth and at the
/// end (more than 5% growth fails a soak of 10 000 requests or more).
pub fn soak(options: &KitOptions) -> Result<String, String> {
    let per_host = options.soak.div_ceil(4);
    let pid = options.service_pid;
    let mark = std::sync::Mutex::new(None);
    let start = Instant::now();
    let results: Vec<Result<(), String>> = std::thread::scope(|scope| {
        let threads: Vec<_> = (0..4)
            .map(|k| {
                let mark = &mark;
                scope.spawn(move || {
                    let mut host = Host::connect(&options.service, options.timeout)?;
                    for i in 0..per_host {
                        if k == 0 && i == per_host / 10 {
                            *mark.lock().expect("not poisoned") = pid.and_then(rss_kib);
                        }
                        soak_request(&mut host, (k * per_host + i) % 4)
                            .map_err(|e| format!("host {k} request {i}: {e}"))?;
                    }
                    Ok(())
                })
            })
            .collect();
        threads
            .into_iter()
            .map(|t| {
                t.join()
                    .unwrap_or_else(|_| Err("a host thread panicked".into()))
            })
            .collect()
    });
    results.into_iter().collect::<Result<Vec<()>, String>>()?;
    let rate = options.soak as f64 / start.elapsed().as_secs_f64();
    let memory = match (*mark.lock().expect("not poisoned"), pid.and_then(rss_kib)) {
        (Some(before), Some(after)) => {
            let growth = after as f64 / before as f64 - 1.0;
            if options.soak >= 10_000 && growth > 0.05 {
                return Err(format!(
                    "service RSS grew {before} -> {after} KiB ({:+.1}%)",
                    100.0 * growth
                ));
            }
            format!(
                "; service RSS {before} -> {after} KiB ({:+.1}%)",
                100.0 * growth
            )
        }
        _ => String::new(),
    };
    Ok(format!(
        "all answered correctly, {rate:.0} requests/s{memory}"
    ))
}

/// One soak request of kind `k mod 4`: mobility, validate, a refusal, hello.
fn soak_request(host: &mut Host, k: usize) -> Result<(), String> {
    let good = doublet();
    let (reply, out) = match k {
        0 => host.call(header(RequestKind::Mobility), &good)?,
        1 => host.call(header(RequestKind::Validate), &good)?,
        2 => {
            let mut bad = good.clone();
            bad[0].position[0] = f64::NAN;
            let (reply, out) = host.call(header(RequestKind::Mobility), &bad)?;
            return match reply.code == ErrorCode::NonFinite as u32 && out.is_empty() {
                true => Ok(()),
                false => Err(format!(
                    "a NaN got status {} code {}",
                    reply.status, reply.code
                )),
            };
        }
        _ => host.call(header(RequestKind::Hello), &[])?,
    };
    let entries = if k == 3 { 0 } else { 3 };
    if reply.status != Status::Ok as u32 || out.len() != entries {
        return Err(format!(
            "status {} with {} entries",
            reply.status,
            out.len()
        ));
    }
    if k == 0 && out[0].velocity[1] >= 0.0 {
        return Err(format!("the doublet moves up: {:?}", out[0].velocity));
    }
    Ok(())
}

/// Shutdown from the kit: refused with `NotPermitted` (then the service still answers),
/// or honoured (then it is gone within the deadline).
pub fn shutdown(options: &KitOptions, host: &mut Host) -> Result<String, String> {
    let (reply, _) = host.call(header(RequestKind::Shutdown), &[])?;
    match (
        Status::from_wire(reply.status),
        ErrorCode::from_wire(reply.code),
    ) {
        (Some(Status::Error), Some(ErrorCode::NotPermitted)) => {
            let (next, _) = host.call(header(RequestKind::Hello), &[])?;
            match next.status == Status::Ok as u32 {
                true => Ok(format!(
                    "refused from this host ({}); the service goes on",
                    reply.message_text()
                )),
                false => Err(format!(
                    "hello after a refused shutdown: status {}",
                    next.status
                )),
            }
        }
        (Some(Status::Ok), _) => {
            let deadline = Instant::now() + options.timeout;
            while Instant::now() < deadline {
                if host.call(header(RequestKind::Hello), &[]).is_err() {
                    return Ok("honoured: the service stopped".into());
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            Err("answered OK but the service still answers".into())
        }
        _ => Err(format!(
            "status {} code {}: {}",
            reply.status,
            reply.code,
            reply.message_text()
        )),
    }
}
