//! The Rust host side of the transport: connect to an eASD service, send a request written
//! straight into loaned shared memory, wait for the answer without polling.
//!
//! Waiting blocks on the service's `answered` event with a short timeout, only to check
//! that the service is still there and the request's deadline has not passed; a service
//! that dies or stops answering gives an error within the deadline, never a hang.

use crate::names::ServiceNames;
use crate::wire::{RequestHeader, ResponseHeader, WireEntry};
use iceoryx2::node::NodeState;
use iceoryx2::port::client::Client as RpcClient;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use std::time::{Duration, Instant};

/// The iceoryx2 request-response client port of the eASD wire types (for hosts that talk
/// to the service without [`Client`], such as the conformance kit's raw checks).
pub type RawClient =
    RpcClient<ipc::Service, [WireEntry], RequestHeader, [WireEntry], ResponseHeader>;
type RpcService = iceoryx2::service::port_factory::request_response::PortFactory<
    ipc::Service,
    [WireEntry],
    RequestHeader,
    [WireEntry],
    ResponseHeader,
>;
/// A request of a [`RawClient`] awaiting its answer.
pub type RawPending = iceoryx2::pending_response::PendingResponse<
    ipc::Service,
    [WireEntry],
    RequestHeader,
    [WireEntry],
    ResponseHeader,
>;

/// How often a waiting host checks that the service is alive.
const LIVENESS_PERIOD: Duration = Duration::from_millis(100);

/// A request the service has not picked up this long after it was sent is sent again.
/// iceoryx2 0.10 can drop a request on arrival: a server whose connections to a newly
/// connected client are not yet in place when the request arrives skips it in `receive()`,
/// although the request reached its queue. Measured: under load, about one conformance run
/// in three lost a new host's first request this way (never held, one server connection)
/// until it timed out after 30 s. A live service picks a request up at its next look, at
/// most its idle period (1 s) after the request's wake-up, so a request sent and not held
/// for 2 s was dropped.
const RESEND_AFTER: Duration = Duration::from_secs(2);

/// Why a request did not get an answer.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    /// No service of that name appeared within the timeout.
    #[error("no eASD service {name:?} answered within {waited:?}: is `easd serve --service {name}` running?")]
    Unavailable {
        /// The eASD service name.
        name: String,
        /// How long the client tried.
        waited: Duration,
    },
    /// The service did not answer within the timeout.
    #[error("the eASD service did not answer request {request_id} within {waited:?}")]
    Timeout {
        /// The request's id.
        request_id: u64,
        /// How long the client waited.
        waited: Duration,
    },
    /// The service went away while the request was pending.
    #[error(
        "the eASD service disconnected (it stopped or died) while request {request_id} was pending"
    )]
    Disconnected {
        /// The request's id.
        request_id: u64,
    },
    /// iceoryx2 refused an operation.
    #[error("shared-memory transport error: {0}")]
    Transport(String),
}

fn transport(error: impl std::fmt::Debug) -> ClientError {
    ClientError::Transport(format!("{error:?}"))
}

/// A connection to one eASD service.
pub struct Client {
    node: Node<ipc::Service>,
    service: RpcService,
    rpc: RawClient,
    wake: Notifier<ipc::Service>,
    answered: Listener<ipc::Service>,
    timeout: Duration,
    next_id: u64,
}

impl Client {
    /// Connects to the service `name`, retrying until it exists or `timeout` has passed
    /// (a service that is just starting takes a moment). `timeout` is also the default
    /// deadline of each request.
    pub fn connect(name: &str, timeout: Duration) -> Result<Self, ClientError> {
        let names = ServiceNames::new(name);
        let node = NodeBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(transport)?;
        let start = Instant::now();
        loop {
            match Self::open(&node, &names) {
                Ok((service, rpc, wake, answered)) => {
                    return Ok(Self {
                        node,
                        service,
                        rpc,
                        wake,
                        answered,
                        timeout,
                        next_id: 1,
                    })
                }
                Err(_) if start.elapsed() < timeout => {
                    std::thread::sleep(Duration::from_millis(20))
                }
                Err(_) => {
                    return Err(ClientError::Unavailable {
                        name: name.to_owned(),
                        waited: start.elapsed(),
                    })
                }
            }
        }
    }

    fn open(
        node: &Node<ipc::Service>,
        names: &ServiceNames,
    ) -> Result<
        (
            RpcService,
            RawClient,
            Notifier<ipc::Service>,
            Listener<ipc::Service>,
        ),
        ClientError,
    > {
        let name =
            |n: &str| -> Result<ServiceName, ClientError> { n.try_into().map_err(transport) };
        let service = node
            .service_builder(&name(&names.rpc)?)
            .request_response::<[WireEntry], [WireEntry]>()
            .request_user_header::<RequestHeader>()
            .response_user_header::<ResponseHeader>()
            .open()
            .map_err(transport)?;
        let rpc = service
            .client_builder()
            .initial_max_slice_len(64)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(transport)?;
        let wake = node
            .service_builder(&name(&names.wake)?)
            .event()
            .open()
            .map_err(transport)?
            .notifier_builder()
            .create()
            .map_err(transport)?;
        let answered = node
            .service_builder(&name(&names.answered)?)
            .event()
            .open()
            .map_err(transport)?
            .listener_builder()
            .create()
            .map_err(transport)?;
        Ok((service, rpc, wake, answered))
    }

    /// The `request_id` the next request will carry.
    pub fn next_request_id(&self) -> u64 {
        self.next_id
    }

    /// Sets the deadline of each request.
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.timeout = timeout;
    }

    /// Sends a request of `n` entries written by `fill(i)` directly into shared memory,
    /// waits for the response and hands it to `read` in place (zero copy both ways).
    /// `header.request_id` is replaced by the client's own counter. `alive` is asked while
    /// waiting (e.g. whether a child service process still runs); `false` ends the wait
    /// with [`ClientError::Disconnected`].
    pub fn call<R>(
        &mut self,
        mut header: RequestHeader,
        n: usize,
        mut fill: impl FnMut(usize) -> WireEntry,
        alive: &mut dyn FnMut() -> bool,
        read: impl FnOnce(&ResponseHeader, &[WireEntry]) -> R,
    ) -> Result<R, ClientError> {
        let request_id = self.next_id;
        self.next_id += 1;
        header.request_id = request_id;
        let start = Instant::now();
        let mut pending = self.send(&header, n, &mut fill, alive, start)?;
        let mut sent = Instant::now();
        let mut last_check = start;
        // Whether the service has been seen holding the request (see `service_gone`).
        let mut held = false;
        loop {
            if let Some(response) = pending.receive().map_err(transport)? {
                return Ok(read(response.user_header(), response.payload()));
            }
            let waited = start.elapsed();
            if waited >= self.timeout {
                return Err(ClientError::Timeout { request_id, waited });
            }
            if last_check.elapsed() >= LIVENESS_PERIOD {
                last_check = Instant::now();
                if !alive() || self.service_gone(&pending, &mut held) {
                    // The service drops a request right after answering it: an answer
                    // that arrived since the last look is still there to take.
                    if let Some(response) = pending.receive().map_err(transport)? {
                        return Ok(read(response.user_header(), response.payload()));
                    }
                    return Err(ClientError::Disconnected { request_id });
                }
                if !held && sent.elapsed() >= RESEND_AFTER {
                    // Never picked up: dropped on arrival (see RESEND_AFTER). Dropping the
                    // old pending response makes the server skip that copy if it is
                    // still queued, so the request runs once.
                    drop(pending);
                    pending = self.send(&header, n, &mut fill, alive, start)?;
                    sent = Instant::now();
                }
            }
            let slice = (self.timeout - waited).min(LIVENESS_PERIOD);
            self.answered.timed_wait(|_| {}, slice).map_err(transport)?;
        }
    }

    /// Sends the request and wakes the service. A client that has just connected may send
    /// before its connection to the server's request queue exists; such a request reaches
    /// no server and would never be answered, so it is sent again until a server receives
    /// it.
    fn send(
        &self,
        header: &RequestHeader,
        n: usize,
        fill: &mut impl FnMut(usize) -> WireEntry,
        alive: &mut dyn FnMut() -> bool,
        start: Instant,
    ) -> Result<RawPending, ClientError> {
        let request_id = header.request_id;
        let pending = loop {
            let mut request = self.rpc.loan_slice_uninit(n).map_err(transport)?;
            *request.user_header_mut() = *header;
            let pending = request
                .write_from_fn(&mut *fill)
                .send()
                .map_err(transport)?;
            if pending.number_of_server_connections() > 0 {
                break pending;
            }
            if !alive() || self.no_server_left() {
                return Err(ClientError::Disconnected { request_id });
            }
            if start.elapsed() >= self.timeout {
                return Err(ClientError::Timeout {
                    request_id,
                    waited: start.elapsed(),
                });
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        self.wake.notify().map_err(transport)?;
        Ok(pending)
    }

    /// Sends `entries` and returns copies of the response header and entries.
    pub fn call_copied(
        &mut self,
        header: RequestHeader,
        entries: &[WireEntry],
        alive: &mut dyn FnMut() -> bool,
    ) -> Result<(ResponseHeader, Vec<WireEntry>), ClientError> {
        self.call(
            header,
            entries.len(),
            |i| entries[i],
            alive,
            |h, e| (*h, e.to_vec()),
        )
    }

    /// Whether the service will not answer: it has no server left, or it held the request
    /// (`held`, updated here) and let it go. Dead nodes are cleaned up first, so a killed
    /// service loses its server and disconnects its pending requests. A request that the
    /// service has not picked up yet is not connected either (the server makes the
    /// response channel to a new client only when it next looks for clients, which under
    /// load can take longer than one liveness period), so that alone is not a
    /// disconnection.
    fn service_gone(&self, pending: &RawPending, held: &mut bool) -> bool {
        let no_server = self.no_server_left();
        let holding = pending.is_connected();
        *held |= holding;
        no_server || (*held && !holding)
    }

    /// Whether the service has no server left, once dead nodes' resources are removed.
    fn no_server_left(&self) -> bool {
        let _ = Node::<ipc::Service>::list(self.node.config(), |state| {
            if let NodeState::Dead(dead) = state {
                let _ = dead.try_remove_stale_resources();
            }
            CallbackProgression::Continue
        });
        self.service.dynamic_config().number_of_servers() == 0
    }
}
