//! The service a host talks to: a child process it starts itself (the default) or a
//! running `easd serve --service NAME`.
//!
//! The child is this executable's own `serve` subcommand, which runs the service code of
//! `easd serve` (the same library, built with this host), or `$EASD_BIN serve` when that
//! names an `easd` binary. It gets a unique name, is asked to shut down when the host ends, and is killed
//! if it does not stop within two seconds.

use easd_protocol::{
    Client, ClientError, RequestHeader, RequestKind, ResponseHeader, Status, WireEntry,
};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A connection, and the child process behind it if the host started one.
pub struct Service {
    client: Client,
    child: Option<Child>,
    /// The service's name and the deadline of each request.
    address: (String, Duration),
}

/// A failed request, for the host's error message.
#[derive(Debug)]
pub struct Refused {
    /// The response header.
    pub header: ResponseHeader,
}

impl std::fmt::Display for Refused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "status {} code {}: {}",
            self.header.status,
            self.header.code,
            self.header.message_text()
        )
    }
}

fn service_binary() -> Result<(PathBuf, Vec<String>), String> {
    if let Ok(path) = std::env::var("EASD_BIN") {
        return Ok((PathBuf::from(path), vec!["serve".into()]));
    }
    let me = std::env::current_exe().map_err(|e| format!("cannot find this executable: {e}"))?;
    Ok((me, vec!["serve".into()]))
}

impl Service {
    /// Starts a child service with a unique name and connects to it.
    pub fn start(timeout: Duration) -> Result<Self, String> {
        Self::start_named("host", timeout)
    }

    /// Starts a child service named `PREFIX-PID-NANOS` (unique per process; an MPI rank
    /// passes `host-rankR`) and connects to it.
    pub fn start_named(prefix: &str, timeout: Duration) -> Result<Self, String> {
        let name = format!(
            "{prefix}-{}-{}",
            std::process::id(),
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.subsec_nanos())
        );
        let (binary, mut args) = service_binary()?;
        args.extend(["--service".into(), name.clone()]);
        let child = Command::new(&binary)
            .args(&args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| format!("cannot start the service {}: {e}", binary.display()))?;
        let mut service = Self {
            client: Client::connect(&name, Duration::from_secs(20)).map_err(|e| e.to_string())?,
            child: Some(child),
            address: (name, timeout),
        };
        service.client.set_timeout(timeout);
        Ok(service)
    }

    /// Connects to a running service.
    pub fn connect(name: &str, timeout: Duration) -> Result<Self, String> {
        let client = Client::connect(name, timeout).map_err(|e| e.to_string())?;
        Ok(Self {
            client,
            child: None,
            address: (name.to_owned(), timeout),
        })
    }

    /// The service's name and the request deadline: what a further connection needs.
    pub fn address(&self) -> (String, Duration) {
        self.address.clone()
    }

    /// Sends a request; an answer with status Error or Fatal is `Err`.
    pub fn call(
        &mut self,
        header: RequestHeader,
        entries: &[WireEntry],
    ) -> Result<Result<(ResponseHeader, Vec<WireEntry>), Refused>, ClientError> {
        let child = &mut self.child;
        let mut alive = || match child {
            Some(c) => matches!(c.try_wait(), Ok(None)),
            None => true,
        };
        let (header, entries) = self.client.call_copied(header, entries, &mut alive)?;
        Ok(if header.status >= Status::Error as u32 {
            Err(Refused { header })
        } else {
            Ok((header, entries))
        })
    }
}

/// A service started (or connected to) at its first use: a run whose kernel comes from the
/// cache, or an MPI rank without work, starts none.
pub struct OnDemand<'a> {
    open: Box<dyn FnMut() -> Result<Service, String> + 'a>,
    service: Option<Service>,
}

impl<'a> OnDemand<'a> {
    /// A service that `open` starts or connects to when first needed.
    pub fn new(open: impl FnMut() -> Result<Service, String> + 'a) -> Self {
        Self {
            open: Box::new(open),
            service: None,
        }
    }

    /// The service, opened now if this is its first use.
    pub fn get(&mut self) -> Result<&mut Service, String> {
        if self.service.is_none() {
            self.service = Some((self.open)()?);
        }
        Ok(self.service.as_mut().expect("opened above"))
    }
}

impl Drop for Service {
    fn drop(&mut self) {
        let Some(mut child) = self.child.take() else {
            return;
        };
        let header = RequestHeader::new(RequestKind::Shutdown, 1.0, 1.0);
        self.client.set_timeout(Duration::from_secs(2));
        let _ = self.client.call_copied(header, &[], &mut || true);
        let deadline = Instant::now() + Duration::from_secs(2);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = child.kill();
        let _ = child.wait();
    }
}
