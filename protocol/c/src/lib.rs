//! The C interface of the eASD protocol client: a host in C (or C++, or Fortran through
//! `bind(C)`) links `libeasd_c.a` and includes `docs/easd_protocol.h` (the wire layout) and
//! `docs/easd_client.h` (these four functions). Every call goes through
//! [`easd_protocol::Client`], so a C host keeps the protocol's transport rules without
//! writing them (docs/protocol.md, "Writing a host"): entries are written straight into
//! loaned shared memory with the user headers attached; a request the service never picked
//! up is sent again (iceoryx2 0.10 can drop a new client's first request); a service that
//! held the request and let it go, or has no server left, is reported as disconnected.
//!
//! Why a library of the project's own: iceoryx2's C binding of the version the service uses
//! (0.10) is not published on crates.io (only 0.4.1 is, which cannot talk to a 0.10
//! service), so no C host could be built from the registry alone; this crate is built by
//! cargo with the rest of the workspace.
//!
//! Contract of every function: no Rust panic crosses into C (each body runs under
//! `catch_unwind` and reports [`EASD_CLIENT_INTERNAL`]); pointer arguments are checked for
//! null; a message buffer receives a NUL-terminated, possibly truncated, UTF-8 explanation
//! of any failure.

use easd_protocol::limits::MAX_ENTRIES;
use easd_protocol::{Client, ClientError, RequestHeader, ResponseHeader, WireEntry};
use std::ffi::{c_char, c_int, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Duration;

/// The call succeeded: a response arrived (its own `status` may still be an error).
pub const EASD_CLIENT_OK: c_int = 0;
/// No service of that name appeared within the timeout.
pub const EASD_CLIENT_UNAVAILABLE: c_int = 1;
/// The service did not answer within the timeout.
pub const EASD_CLIENT_TIMEOUT: c_int = 2;
/// The service went away while the request was pending.
pub const EASD_CLIENT_DISCONNECTED: c_int = 3;
/// iceoryx2 refused an operation (shared memory exhausted, service incompatible).
pub const EASD_CLIENT_TRANSPORT: c_int = 4;
/// A null pointer, a service name that is not UTF-8, a timeout that is not a positive
/// number of seconds, or more entries than the protocol allows.
pub const EASD_CLIENT_BAD_ARGUMENT: c_int = 5;
/// The response has more entries than the caller's buffer holds: the response header and
/// the needed count were written, no entry was.
pub const EASD_CLIENT_TOO_SMALL: c_int = 6;
/// A defect of this library (a caught panic); please report it.
pub const EASD_CLIENT_INTERNAL: c_int = 7;

/// Longest timeout accepted, s (a year: beyond it `Duration` arithmetic gains nothing).
const MAX_TIMEOUT_S: f64 = 3.2e7;

/// An open connection to one eASD service (opaque to C: `easd_client`).
pub struct EasdClient {
    client: Client,
}

/// A failure: its return code and its message.
struct Failure(c_int, String);

impl From<ClientError> for Failure {
    fn from(error: ClientError) -> Self {
        let code = match error {
            ClientError::Unavailable { .. } => EASD_CLIENT_UNAVAILABLE,
            ClientError::Timeout { .. } => EASD_CLIENT_TIMEOUT,
            ClientError::Disconnected { .. } => EASD_CLIENT_DISCONNECTED,
            ClientError::Transport(_) => EASD_CLIENT_TRANSPORT,
        };
        Failure(code, error.to_string())
    }
}

fn bad_argument(message: impl Into<String>) -> Failure {
    Failure(EASD_CLIENT_BAD_ARGUMENT, message.into())
}

fn timeout_of(seconds: f64) -> Result<Duration, Failure> {
    if seconds.is_finite() && seconds > 0.0 && seconds <= MAX_TIMEOUT_S {
        Ok(Duration::from_secs_f64(seconds))
    } else {
        Err(bad_argument(format!(
            "timeout must be a number of seconds in (0, {MAX_TIMEOUT_S:e}], got {seconds}"
        )))
    }
}

/// Copies `message` into `buffer` (`len` bytes), truncated at a character boundary to at
/// most `len - 1` bytes and NUL-terminated; nothing when `buffer` is null or `len` is 0.
///
/// # Safety
/// `buffer` is null or valid for writes of `len` bytes.
unsafe fn write_message(buffer: *mut c_char, len: usize, message: &str) {
    if buffer.is_null() || len == 0 {
        return;
    }
    let mut n = message.len().min(len - 1);
    while !message.is_char_boundary(n) {
        n -= 1;
    }
    // SAFETY: `n < len` bytes and the terminator fit the caller's buffer; the source is a
    // live `&str` that cannot overlap a buffer the caller owns.
    unsafe {
        std::ptr::copy_nonoverlapping(message.as_ptr(), buffer.cast::<u8>(), n);
        *buffer.add(n) = 0;
    }
}

/// Runs `body` with panics caught; returns its code, writing the message of a failure.
///
/// # Safety
/// As [`write_message`] for `error` and `error_len`.
unsafe fn guarded(
    error: *mut c_char,
    error_len: usize,
    body: impl FnOnce() -> Result<c_int, Failure>,
) -> c_int {
    let outcome = catch_unwind(AssertUnwindSafe(body)).unwrap_or_else(|_| {
        Err(Failure(
            EASD_CLIENT_INTERNAL,
            "internal error in the eASD C client (a panic was caught); please report it".into(),
        ))
    });
    match outcome {
        Ok(code) => {
            // SAFETY: the caller's contract.
            unsafe { write_message(error, error_len, "") };
            code
        }
        Err(Failure(code, message)) => {
            // SAFETY: the caller's contract.
            unsafe { write_message(error, error_len, &message) };
            code
        }
    }
}

/// Connects to the eASD service `service` (the name given to `easd serve --service`),
/// waiting up to `timeout_s` seconds for it to appear; `timeout_s` is also the deadline of
/// each later call. Returns the connection, or null with the reason in `error`.
///
/// # Safety
/// `service` is null or a NUL-terminated string; `error` is null or valid for writes of
/// `error_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn easd_client_connect(
    service: *const c_char,
    timeout_s: f64,
    error: *mut c_char,
    error_len: usize,
) -> *mut EasdClient {
    let mut opened = None;
    let body = || {
        if service.is_null() {
            return Err(bad_argument("the service name is a null pointer"));
        }
        // SAFETY: not null, and NUL-terminated by the caller's contract.
        let name = unsafe { CStr::from_ptr(service) }
            .to_str()
            .map_err(|_| bad_argument("the service name is not UTF-8"))?;
        let client = Client::connect(name, timeout_of(timeout_s)?)?;
        opened = Some(Box::new(EasdClient { client }));
        Ok(EASD_CLIENT_OK)
    };
    // SAFETY: `error` and `error_len` as the caller promised.
    unsafe { guarded(error, error_len, body) };
    opened.map_or(std::ptr::null_mut(), Box::into_raw)
}

/// Sets the deadline of each later call on `client`, seconds.
///
/// # Safety
/// `client` is null or a connection from [`easd_client_connect`] not yet closed.
#[no_mangle]
pub unsafe extern "C" fn easd_client_set_timeout(client: *mut EasdClient, timeout_s: f64) -> c_int {
    let body = || {
        // SAFETY: null or a live connection by the caller's contract.
        let client = unsafe { client.as_mut() }
            .ok_or_else(|| bad_argument("the client is a null pointer"))?;
        client.client.set_timeout(timeout_of(timeout_s)?);
        Ok(EASD_CLIENT_OK)
    };
    // SAFETY: no message buffer.
    unsafe { guarded(std::ptr::null_mut(), 0, body) }
}

/// Sends one request (`header` and `n_entries` entries) and waits for its response: the
/// response header goes to `*response`, its entry count to `*n_out`, and its entries to
/// `out` when they fit in `capacity` (else [`EASD_CLIENT_TOO_SMALL`], no entry written).
/// `header.request_id` is replaced by the connection's own counter (1, 2, ...); the
/// response echoes it. Returns [`EASD_CLIENT_OK`] when a response arrived, whatever its
/// status; read `response->status` and `response->code` for the service's verdict.
///
/// # Safety
/// `client` is null or a live connection; `header` and `response` are null or valid; `entries`
/// is valid for `n_entries` reads (or null when `n_entries` is 0); `out` is valid for
/// `capacity` writes (or null when `capacity` is 0); `n_out` is null or valid; `error` is
/// null or valid for writes of `error_len` bytes. The call blocks until the response or
/// the deadline; one connection must not be used from two threads at once.
#[no_mangle]
pub unsafe extern "C" fn easd_client_call(
    client: *mut EasdClient,
    header: *const RequestHeader,
    entries: *const WireEntry,
    n_entries: usize,
    response: *mut ResponseHeader,
    out: *mut WireEntry,
    capacity: usize,
    n_out: *mut usize,
    error: *mut c_char,
    error_len: usize,
) -> c_int {
    let body = || {
        // SAFETY: every pointer is checked for null before it is used and is otherwise
        // valid for the use made of it by the caller's contract (above).
        unsafe {
            let client = client
                .as_mut()
                .ok_or_else(|| bad_argument("the client is a null pointer"))?;
            let header = *header
                .as_ref()
                .ok_or_else(|| bad_argument("the request header is a null pointer"))?;
            let (response, n_out) = match (response.as_mut(), n_out.as_mut()) {
                (Some(r), Some(n)) => (r, n),
                _ => return Err(bad_argument("response and n_out must not be null")),
            };
            if n_entries > MAX_ENTRIES {
                return Err(bad_argument(format!(
                    "{n_entries} entries exceed the protocol's limit of {MAX_ENTRIES}"
                )));
            }
            if (entries.is_null() && n_entries > 0) || (out.is_null() && capacity > 0) {
                return Err(bad_argument(
                    "entries (or out) is a null pointer with a non-zero count",
                ));
            }
            let answer = client.client.call(
                header,
                n_entries,
                |i| *entries.add(i),
                &mut || true,
                |h, payload| {
                    *response = *h;
                    *n_out = payload.len();
                    if payload.len() > capacity {
                        return EASD_CLIENT_TOO_SMALL;
                    }
                    std::ptr::copy_nonoverlapping(payload.as_ptr(), out, payload.len());
                    EASD_CLIENT_OK
                },
            )?;
            match answer {
                EASD_CLIENT_TOO_SMALL => Err(Failure(
                    EASD_CLIENT_TOO_SMALL,
                    format!(
                        "the response has {} entries, the buffer holds {capacity}",
                        *n_out
                    ),
                )),
                code => Ok(code),
            }
        }
    };
    // SAFETY: `error` and `error_len` as the caller promised.
    unsafe { guarded(error, error_len, body) }
}

/// Closes a connection (null is ignored); the pointer must not be used afterwards.
///
/// # Safety
/// `client` is null or a connection from [`easd_client_connect`] not yet closed.
#[no_mangle]
pub unsafe extern "C" fn easd_client_close(client: *mut EasdClient) {
    if !client.is_null() {
        // SAFETY: made by `Box::into_raw` in `easd_client_connect` and closed only once.
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(client) })));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn written(len: usize, message: &str) -> Vec<u8> {
        let mut buffer = vec![0x55 as c_char; len + 2];
        // SAFETY: the buffer holds `len + 2` bytes.
        unsafe { write_message(buffer.as_mut_ptr(), len, message) };
        buffer.iter().map(|&c| c as u8).collect()
    }

    #[test]
    fn messages_are_truncated_at_a_character_and_terminated_inside_the_buffer() {
        // "é" is two bytes: 4 bytes of room leave "ab" + NUL (not half of "é").
        assert_eq!(written(4, "abéd"), [b'a', b'b', 0, 0x55, 0x55, 0x55]);
        assert_eq!(written(8, "abéd"), b"ab\xc3\xa9d\0\x55\x55\x55\x55");
        assert_eq!(written(1, "abc"), [0, 0x55, 0x55]);
        assert_eq!(written(0, "abc"), [0x55, 0x55], "no room: nothing written");
    }

    #[test]
    fn a_panic_inside_becomes_the_internal_code_with_its_message() {
        let mut buffer = [0 as c_char; 128];
        // SAFETY: a buffer of the length passed.
        let code = unsafe { guarded(buffer.as_mut_ptr(), buffer.len(), || panic!("defect")) };
        assert_eq!(code, EASD_CLIENT_INTERNAL);
        // SAFETY: terminated inside the buffer (the test above).
        let text = unsafe { CStr::from_ptr(buffer.as_ptr()) }.to_string_lossy();
        assert!(text.contains("panic was caught"), "{text}");
    }
}
