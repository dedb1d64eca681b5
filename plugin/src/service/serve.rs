//! The iceoryx2 adapter: `easd serve`.
//!
//! One request-response service (`easd/NAME/rpc`) carries the requests; hosts notify the
//! `wake` event after sending and the service notifies `answered` after responding. The
//! serving thread owns every iceoryx2 port. It sleeps in a WaitSet on `wake` and wakes
//! for a host's request or a worker's answer (workers notify `wake` too). It receives
//! each request, copies its header and entries into a job for one of
//! [`ServeOptions::workers`] worker threads ([`super::pool`]), and writes each worker's
//! answer into a loaned response sample and sends it. A host's requests run one at a
//! time in arrival order (its second waits for its first), requests of different hosts
//! run side by side, so one long request holds up no other host while a worker is free.
//!
//! While any request is out, the serving thread looks for dead peers every
//! [`LIVENESS_PERIOD`] (every [`CLEANUP_PERIOD`] when idle): a running request whose
//! host died or left is cancelled and stops at its next step (dropped, not answered), a
//! queued one is dropped before it runs. SIGINT, SIGTERM and an honoured Shutdown (from
//! the process that started the service, its parent or this process, or with
//! [`ServeOptions::allow_remote_shutdown`] from any host) stop every running request at
//! its next step, answer them with the state reached, drop the queued ones and end the
//! service; every port is dropped cleanly on the way out.

use super::carried_solves::HostId;
use super::engine::{Engine, Reply};
use super::pool::{Done, Job, Pool};
use easd_protocol::limits::{DEFAULT_WALL_BUDGET_S, MAX_CLIENTS};
use easd_protocol::{
    ErrorCode, ProtocolError, RequestHeader, RequestKind, ResponseHeader, ServiceNames, Status,
    WireEntry,
};
use iceoryx2::active_request::ActiveRequest;
use iceoryx2::identifiers::UniqueClientId;
use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::event::PortFactory as EventFactory;
use iceoryx2::service::port_factory::request_response::PortFactory as RpcFactory;
use iceoryx2::service::port_factory::PortFactory;
use iceoryx2::waitset::WaitSetRunResult;
use std::collections::{BTreeMap, HashSet};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tracing::{info, warn};

/// How often dead peers are looked for while idle.
const CLEANUP_PERIOD: Duration = Duration::from_secs(1);

/// How often dead peers are looked for while a request is out.
const LIVENESS_PERIOD: Duration = Duration::from_millis(50);

/// How long a stopping service (SIGINT, SIGTERM, Shutdown) waits for its running requests
/// to stop at their next step and be answered.
const STOP_GRACE: Duration = Duration::from_secs(5);

/// Default number of workers: this many at least (more on a machine with more cores).
pub const DEFAULT_WORKERS: usize = 4;

/// The iceoryx2 flavour of the service's own ports: IPC, wire-compatible with hosts'
/// `ipc::Service`, with ports that may be shared between threads (the workers ring `wake`
/// through the serving thread's notifier).
type Flavour = ipc_threadsafe::Service;

/// How a service runs (`easd serve` options).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServeOptions {
    /// Honour a Shutdown request from any host (default: only from the process that
    /// started the service, or from this process).
    pub allow_remote_shutdown: bool,
    /// Wall-clock budget of one request ([`Engine::set_wall_budget`]).
    pub wall_budget: Duration,
    /// Requests answered at once, each on its own worker thread (at least 1; default
    /// [`default_workers`]). Each running request may use up to the engine's dense
    /// budget of memory.
    pub workers: usize,
    /// Start every matrix-free solve from zero, never from the previous request's
    /// solutions of the same scene ([`Engine::set_carry_solves`]): every answer the same
    /// bits whatever came before, at the cost of a cold solve per request.
    pub fresh_solves: bool,
}

impl Default for ServeOptions {
    fn default() -> Self {
        Self {
            allow_remote_shutdown: false,
            wall_budget: Duration::from_secs_f64(DEFAULT_WALL_BUDGET_S),
            workers: default_workers(),
            fresh_solves: false,
        }
    }
}

/// The default worker count: the machine's cores, at least [`DEFAULT_WORKERS`] and at
/// most [`MAX_CLIENTS`] (one per host).
pub fn default_workers() -> usize {
    std::thread::available_parallelism()
        .map_or(DEFAULT_WORKERS, usize::from)
        .clamp(DEFAULT_WORKERS, MAX_CLIENTS)
}

/// Why the service could not start or stopped abnormally.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The service name is not a valid iceoryx2 name.
    #[error("invalid service name {0:?}")]
    Name(String),
    /// A service of that name already runs.
    #[error("cannot create service {name:?} (is another `easd serve --service {name}` running?): {detail}")]
    Create {
        /// The eASD service name.
        name: String,
        /// iceoryx2's reason.
        detail: String,
    },
    /// iceoryx2 failed while serving.
    #[error("shared-memory transport failed: {0}")]
    Transport(String),
}

/// What a service run did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServeSummary {
    /// Requests answered.
    pub requests: u64,
    /// Requests answered with an error.
    pub errors: u64,
    /// The run ended by a shutdown request (otherwise by a signal).
    pub by_request: bool,
}

fn transport(error: impl std::fmt::Debug) -> ServeError {
    ServeError::Transport(format!("{error:?}"))
}

/// Removes the shared-memory resources of processes that died without cleaning up.
fn remove_dead_peers(config: &iceoryx2::config::Config) {
    let _ = Node::<Flavour>::list(config, |state| {
        if let NodeState::Dead(dead) = state {
            let id = format!("{:?}", dead.id());
            match dead.try_remove_stale_resources() {
                Ok(_) => info!(node = %id, "removed the resources of a dead peer"),
                Err(e) => warn!(node = %id, error = ?e, "could not remove a dead peer's resources"),
            }
        }
        CallbackProgression::Continue
    });
}

/// The request-response service of one eASD service.
type Rpc = RpcFactory<Flavour, [WireEntry], RequestHeader, [WireEntry], ResponseHeader>;

/// The server port of the request-response service.
type RpcServer = Server<Flavour, [WireEntry], RequestHeader, [WireEntry], ResponseHeader>;

/// A received request, held by the serving thread until it is answered or dropped.
type Request = ActiveRequest<Flavour, [WireEntry], RequestHeader, [WireEntry], ResponseHeader>;

/// Whether the client `origin` runs in the process that started the service (its
/// parent) or in the service's own process.
fn from_starter(rpc: &Rpc, origin: UniqueClientId) -> bool {
    let mut pid = None;
    rpc.dynamic_config().list_clients(|client| {
        if client.client_id != origin {
            return CallbackProgression::Continue;
        }
        pid = client.node_id.pid::<Flavour>().ok().map(|p| p.value());
        CallbackProgression::Stop
    });
    let own = [std::process::id(), std::os::unix::process::parent_id()];
    pid.is_some_and(|pid| own.iter().any(|&p| i64::from(p) == i64::from(pid)))
}

/// Whether the host that sent a request is still there: its client `origin` is still
/// connected, and the request too. (A client that left frees its connection slot, and
/// iceoryx2 would deliver a late response to a new client in that slot: the origin
/// check keeps a dropped request's answer from reaching another host.)
fn host_present(rpc: &Rpc, request: &Request) -> bool {
    let origin = request.origin();
    let mut present = false;
    rpc.dynamic_config().list_clients(|client| {
        present = client.client_id == origin;
        match present {
            true => CallbackProgression::Stop,
            false => CallbackProgression::Continue,
        }
    });
    present && request.is_connected()
}

/// Serves requests on the eASD service `name` with the default [`ServeOptions`].
pub fn serve(name: &str) -> Result<ServeSummary, ServeError> {
    serve_with(name, &ServeOptions::default())
}

/// A request the serving thread holds: queued for a worker, or running on one.
struct Held {
    request: Request,
    header: RequestHeader,
    client: UniqueClientId,
    received: Instant,
    /// Set when the host left: the running job stops at its next step.
    cancel: Arc<AtomicBool>,
    running: bool,
}

/// The serving thread's side of the transport: the ports and the held requests.
struct Serving<'a> {
    rpc: &'a Rpc,
    server: &'a RpcServer,
    answered: &'a Notifier<Flavour>,
    options: &'a ServeOptions,
    engine: &'a Engine,
    pool: Pool,
    /// Held requests by ticket (arrival order).
    held: BTreeMap<u64, Held>,
    /// Clients with a running request.
    busy: HashSet<UniqueClientId>,
    next_ticket: u64,
    /// Entry buffers of finished jobs, for the next ones.
    spare: Vec<Vec<WireEntry>>,
    summary: ServeSummary,
}

impl Serving<'_> {
    /// Receives every waiting request; answers Shutdown at once. `true` when an honoured
    /// Shutdown asks the service to stop.
    fn receive_all(&mut self) -> bool {
        loop {
            let request = match self.server.receive() {
                Ok(Some(request)) => request,
                Ok(None) => return false,
                Err(e) => {
                    warn!(error = ?e, "receiving a request failed");
                    return false;
                }
            };
            let header = *request.user_header();
            if RequestKind::from_wire(header.kind) == Some(RequestKind::Shutdown) {
                let reply = if self.options.allow_remote_shutdown
                    || from_starter(self.rpc, request.origin())
                {
                    self.engine.handle(&header, &[], &mut Vec::new())
                } else {
                    Reply::refusal(
                        &header,
                        &ProtocolError::new(
                            ErrorCode::NotPermitted,
                            "shutdown is honoured only from the process that started the service (or with easd serve --allow-remote-shutdown); stop it with SIGTERM",
                        ),
                    )
                };
                self.answer(&request, &header, &reply, &[], Instant::now());
                if reply.shutdown {
                    self.summary.by_request = true;
                    return true;
                }
                continue;
            }
            let ticket = self.next_ticket;
            self.next_ticket += 1;
            self.held.insert(
                ticket,
                Held {
                    client: request.origin(),
                    request,
                    header,
                    received: Instant::now(),
                    cancel: Arc::new(AtomicBool::new(false)),
                    running: false,
                },
            );
        }
    }

    /// Starts queued requests, oldest first, on idle workers; a host's request waits
    /// while another of its requests runs.
    fn dispatch(&mut self) {
        for (&ticket, held) in self.held.iter_mut() {
            if self.pool.idle() == 0 {
                return;
            }
            if held.running || self.busy.contains(&held.client) {
                continue;
            }
            let mut entries = self.spare.pop().unwrap_or_default();
            entries.clear();
            entries.extend_from_slice(held.request.payload());
            let out = self.spare.pop().unwrap_or_default();
            held.running = true;
            self.busy.insert(held.client);
            self.pool.submit(Job {
                ticket,
                host: HostId(held.client.value()),
                header: held.header,
                entries,
                out,
                cancel: Arc::clone(&held.cancel),
            });
        }
    }

    /// Sends the answer of a finished job (or drops it when its host left).
    fn finish(&mut self, done: Done) {
        let Done {
            ticket,
            reply,
            out,
            entries,
        } = done;
        if let Some(held) = self.held.remove(&ticket) {
            self.busy.remove(&held.client);
            if held.cancel.load(Ordering::Relaxed) {
                self.summary.requests += 1;
                warn!(
                    id = held.header.request_id,
                    wall_ms = held.received.elapsed().as_secs_f64() * 1e3,
                    "the host left; its request was dropped"
                );
            } else {
                self.answer(&held.request, &held.header, &reply, &out, held.received);
            }
        }
        self.spare.extend([entries, out]);
        self.spare.truncate(4 * MAX_CLIENTS);
    }

    /// Writes `reply` and `out` into a loaned response of `request` and sends it (or logs
    /// the request as dropped when its host left), then notifies `answered`.
    fn answer(
        &mut self,
        request: &Request,
        header: &RequestHeader,
        reply: &Reply,
        out: &[WireEntry],
        received: Instant,
    ) {
        self.summary.requests += 1;
        let kind = RequestKind::from_wire(header.kind);
        let wall_ms = received.elapsed().as_secs_f64() * 1e3;
        if !host_present(self.rpc, request) {
            warn!(
                id = header.request_id,
                ?kind,
                wall_ms,
                "the host left; its request was dropped"
            );
            return;
        }
        if reply.header.status >= Status::Error as u32 {
            self.summary.errors += 1;
            warn!(id = header.request_id, ?kind, code = reply.header.code, message = %reply.header.message_text(), "request refused");
        }
        let sent = request
            .loan_slice_uninit(out.len())
            .map(|mut response| {
                *response.user_header_mut() = reply.header;
                response.write_from_slice(out)
            })
            .map_err(|e| format!("{e:?}"))
            .and_then(|response| response.send().map_err(|e| format!("{e:?}")));
        match sent {
            Ok(()) => info!(
                id = header.request_id,
                ?kind,
                entries = out.len(),
                model = reply.header.model,
                status = reply.header.status,
                wall_ms,
                "answered"
            ),
            Err(e) => {
                warn!(id = header.request_id, error = %e, "the host left before its answer could be sent")
            }
        }
        if let Err(e) = self.answered.notify() {
            warn!(error = ?e, "notifying hosts failed");
        }
    }

    /// Cancels running requests whose host left and drops queued ones.
    fn look_for_leavers(&mut self) {
        let mut gone = Vec::new();
        for (&ticket, held) in &self.held {
            if host_present(self.rpc, &held.request) {
                continue;
            }
            if held.running {
                if !held.cancel.swap(true, Ordering::Relaxed) {
                    info!(
                        id = held.header.request_id,
                        "the host left; its running request stops at its next step"
                    );
                }
            } else {
                gone.push(ticket);
            }
        }
        for ticket in gone {
            if let Some(held) = self.held.remove(&ticket) {
                self.summary.requests += 1;
                warn!(
                    id = held.header.request_id,
                    "the host left before its request ran; it was dropped"
                );
            }
        }
    }

    /// Stops every running request at its next step and answers it, drops the queued ones,
    /// and leaves unanswered a request still running after [`STOP_GRACE`] (a dense solve
    /// has no step to stop at): its host sees the service gone.
    fn wind_down(&mut self) {
        self.pool.stop();
        let deadline = Instant::now() + STOP_GRACE;
        while let Some(done) = self.pool.wait_done_until(deadline) {
            self.finish(done);
        }
        let running = self.pool.running();
        if running > 0 {
            warn!(
                running,
                grace_s = STOP_GRACE.as_secs_f64(),
                "the service stops; requests still running were left unanswered"
            );
            self.summary.requests += running as u64;
            self.held.retain(|_, held| !held.running);
        }
        let queued = self.held.len();
        if queued > 0 {
            warn!(queued, "the service stops; queued requests were dropped");
            self.summary.requests += queued as u64;
            self.held.clear();
        }
    }
}

/// `n` as an iceoryx2 service name.
fn service_name(n: &str) -> Result<ServiceName, ServeError> {
    n.try_into().map_err(|_| ServeError::Name(n.to_owned()))
}

/// The error of a service of the eASD service `name` that iceoryx2 could not create.
fn create_error(name: &str, error: impl std::fmt::Debug) -> ServeError {
    ServeError::Create {
        name: name.to_owned(),
        detail: format!("{error:?}"),
    }
}

/// Creates the request-response service of the eASD service `name` and its one server.
fn open_rpc(
    node: &Node<Flavour>,
    name: &str,
    names: &ServiceNames,
) -> Result<(Rpc, RpcServer), ServeError> {
    let rpc = node
        .service_builder(&service_name(&names.rpc)?)
        .request_response::<[WireEntry], [WireEntry]>()
        .request_user_header::<RequestHeader>()
        .response_user_header::<ResponseHeader>()
        .max_servers(1)
        .max_clients(MAX_CLIENTS)
        .max_nodes(MAX_CLIENTS + 1)
        .max_active_requests_per_client(2)
        .max_response_buffer_size(2)
        .create()
        .map_err(|e| create_error(name, e))?;
    let server = rpc
        .server_builder()
        .initial_max_slice_len(64)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()
        .map_err(transport)?;
    Ok((rpc, server))
}

/// Creates the event service `n` of the eASD service `name`, sized for one notifier per
/// host plus the service's own (`answered`; `wake` for workers).
fn open_event(
    node: &Node<Flavour>,
    name: &str,
    n: &str,
) -> Result<EventFactory<Flavour>, ServeError> {
    node.service_builder(&service_name(n)?)
        .event()
        .max_notifiers(MAX_CLIENTS + 2)
        .max_listeners(MAX_CLIENTS + 1)
        .max_nodes(MAX_CLIENTS + 1)
        .create()
        .map_err(|e| create_error(name, e))
}

/// The service's event ports.
struct Events {
    /// The `wake` service, kept while its ports live.
    wake_service: EventFactory<Flavour>,
    /// Where the serving thread sleeps: hosts and workers notify it.
    wake: Listener<Flavour>,
    /// The workers' notifier of `wake`.
    worker_wake: Notifier<Flavour>,
    /// Notified after each response.
    answered: Notifier<Flavour>,
}

/// Creates the `wake` and `answered` events of the eASD service `name` and their ports.
fn open_events(
    node: &Node<Flavour>,
    name: &str,
    names: &ServiceNames,
) -> Result<Events, ServeError> {
    let wake_service = open_event(node, name, &names.wake)?;
    let wake = wake_service
        .listener_builder()
        .create()
        .map_err(transport)?;
    let worker_wake = wake_service
        .notifier_builder()
        .create()
        .map_err(transport)?;
    let answered = open_event(node, name, &names.answered)?
        .notifier_builder()
        .create()
        .map_err(transport)?;
    Ok(Events {
        wake_service,
        wake,
        worker_wake,
        answered,
    })
}

/// Starts the engine and its worker pool; each worker rings `worker_wake` when it is done.
fn start_workers(
    options: &ServeOptions,
    worker_wake: Notifier<Flavour>,
) -> Result<(Arc<Engine>, Pool), ServeError> {
    let mut engine = Engine::new();
    engine.set_wall_budget(options.wall_budget);
    engine.set_carry_solves(!options.fresh_solves);
    let engine = Arc::new(engine);
    let worker_wake = Arc::new(worker_wake);
    let ring = Arc::new(move || {
        if let Err(e) = worker_wake.notify() {
            warn!(error = ?e, "a worker could not wake the serving thread");
        }
    });
    let pool = Pool::new(options.workers, Arc::clone(&engine), ring)
        .map_err(|e| ServeError::Transport(format!("cannot start the workers: {e}")))?;
    Ok((engine, pool))
}

impl Serving<'_> {
    /// Sleeps on `wake` and serves until SIGINT, SIGTERM or an honoured Shutdown
    /// (`None`), or until the transport fails (its error). Looks for leavers every
    /// [`LIVENESS_PERIOD`] while requests are held, every [`CLEANUP_PERIOD`] otherwise.
    fn serve_until_stopped(
        &mut self,
        node: &Node<Flavour>,
        waitset: &WaitSet<Flavour>,
        wake: &Listener<Flavour>,
    ) -> Option<ServeError> {
        let mut last_look = Instant::now();
        loop {
            let period = if self.held.is_empty() {
                CLEANUP_PERIOD
            } else {
                LIVENESS_PERIOD
            };
            let timeout = period.saturating_sub(last_look.elapsed());
            let result = waitset
                .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, timeout);
            match result {
                Ok(WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt) => {
                    info!("SIGINT or SIGTERM: stopping");
                    return None;
                }
                Ok(_) => {}
                Err(e) => return Some(transport(e)),
            }
            if node.wait(Duration::ZERO).is_err() {
                info!("SIGINT or SIGTERM: stopping");
                return None;
            }
            let _ = wake.try_wait(|_| {});
            while let Some(done) = self.pool.try_done() {
                self.finish(done);
            }
            if last_look.elapsed() >= period {
                last_look = Instant::now();
                remove_dead_peers(node.config());
                self.look_for_leavers();
            }
            if self.receive_all() {
                return None;
            }
            self.dispatch();
        }
    }
}

/// Serves requests on the eASD service `name` until an honoured shutdown request, SIGINT
/// or SIGTERM.
pub fn serve_with(name: &str, options: &ServeOptions) -> Result<ServeSummary, ServeError> {
    let names = ServiceNames::new(name);
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
        .create::<Flavour>()
        .map_err(transport)?;
    remove_dead_peers(node.config());
    let (rpc, server) = open_rpc(&node, name, &names)?;
    let Events {
        wake_service: _wake_service,
        wake,
        worker_wake,
        answered,
    } = open_events(&node, name, &names)?;
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
        .create::<Flavour>()
        .map_err(transport)?;
    let _wake_guard = waitset.attach_notification(&wake).map_err(transport)?;

    let (engine, pool) = start_workers(options, worker_wake)?;
    info!(service = %name, rpc = %names.rpc, workers = options.workers.max(1), "eASD service ready");

    let mut serving = Serving {
        rpc: &rpc,
        server: &server,
        answered: &answered,
        options,
        engine: &engine,
        pool,
        held: BTreeMap::new(),
        busy: HashSet::new(),
        next_ticket: 0,
        spare: Vec::new(),
        summary: ServeSummary {
            requests: 0,
            errors: 0,
            by_request: false,
        },
    };
    let failure = serving.serve_until_stopped(&node, &waitset, &wake);
    serving.wind_down();
    info!(requests = serving.summary.requests, "eASD service stopping");
    match failure {
        Some(e) => Err(e),
        None => Ok(serving.summary),
    }
}
