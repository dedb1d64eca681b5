//! The C interface called as a C host calls it (through its `extern "C"` functions),
//! against a service on a thread of this process: answers equal exact theory, every
//! misuse a C caller can make gets its code and a message, and nothing is written where
//! the contract says it is not.

use easd_c::*;
use easd_protocol::limits::MAX_ENTRIES;
use easd_protocol::{
    EntryKind, ErrorCode, RequestHeader, RequestKind, ResponseHeader, Status, WireEntry,
};
use std::ffi::{c_char, CStr, CString};
use std::ptr::{null, null_mut};

const A: f64 = 1e-6;
const ETA: f64 = 1e-3;
const F: f64 = 1e-12;

fn one_sphere() -> [WireEntry; 2] {
    let sphere = WireEntry {
        kind: EntryKind::Sphere as u32,
        id: 1,
        body: 1,
        force: [0.0, -F, 0.0],
        ..WireEntry::default()
    };
    let body = WireEntry {
        kind: EntryKind::Body as u32,
        id: 1,
        orientation: [1.0, 0.0, 0.0, 0.0],
        ..WireEntry::default()
    };
    [sphere, body]
}

fn message(buffer: &[c_char]) -> String {
    // SAFETY: the library NUL-terminates within the buffer (checked by the caller's
    // buffer being larger than any message it expects).
    unsafe { CStr::from_ptr(buffer.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}

/// One call; returns the code, the response header, the entries written and `n_out`.
fn call(
    client: *mut EasdClient,
    header: &RequestHeader,
    entries: &[WireEntry],
    capacity: usize,
) -> (i32, ResponseHeader, Vec<WireEntry>, usize, String) {
    let sentinel = WireEntry {
        id: 999,
        ..WireEntry::default()
    };
    let mut out = vec![sentinel; capacity];
    // SAFETY: all-zero bytes are a valid ResponseHeader (plain numbers and byte arrays).
    let mut response: ResponseHeader = unsafe { std::mem::zeroed() };
    let mut n_out = usize::MAX;
    let mut error = [0 as c_char; 512];
    // SAFETY: every pointer is valid for the lengths passed.
    let code = unsafe {
        easd_client_call(
            client,
            header,
            entries.as_ptr(),
            entries.len(),
            &mut response,
            out.as_mut_ptr(),
            capacity,
            &mut n_out,
            error.as_mut_ptr(),
            error.len(),
        )
    };
    (code, response, out, n_out, message(&error))
}

fn connect(name: &str, timeout_s: f64) -> (*mut EasdClient, String) {
    let name = CString::new(name).unwrap();
    let mut error = [0 as c_char; 512];
    // SAFETY: a NUL-terminated name and a buffer of the length passed.
    let client =
        unsafe { easd_client_connect(name.as_ptr(), timeout_s, error.as_mut_ptr(), error.len()) };
    (client, message(&error))
}

#[test]
fn a_c_host_gets_exact_answers_and_a_code_for_every_misuse() {
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    let name = format!("c-interface-{}", std::process::id());
    let serve_name = name.clone();
    let service = std::thread::spawn(move || easd::service::serve(&serve_name).map(|_| ()));

    // Connecting: to nothing, with a bad timeout, with no name.
    let (none, why) = connect(&format!("{name}-absent"), 0.2);
    assert!(none.is_null() && why.contains("no eASD service"), "{why}");
    for bad in [f64::NAN, 0.0, -1.0, f64::INFINITY] {
        let (none, why) = connect(&name, bad);
        assert!(
            none.is_null() && why.contains("timeout must be"),
            "{bad}: {why}"
        );
    }
    let mut error = [0 as c_char; 64];
    // SAFETY: a null name is what is being tested; the buffer has the length passed.
    let none = unsafe { easd_client_connect(null(), 1.0, error.as_mut_ptr(), error.len()) };
    assert!(none.is_null() && message(&error).contains("null pointer"));

    let (client, why) = connect(&name, 60.0);
    assert!(!client.is_null(), "{why}");
    assert!(
        why.is_empty(),
        "success leaves an empty message, got {why:?}"
    );

    // One sphere settles at the Stokes speed; the counter replaces the host's request id.
    let mut header = RequestHeader::new(RequestKind::Mobility, A, ETA);
    header.request_id = 77;
    let (code, reply, out, n, why) = call(client, &header, &one_sphere(), 4);
    assert_eq!(
        (code, n, reply.status),
        (EASD_CLIENT_OK, 2, Status::Ok as u32),
        "{why}"
    );
    assert_eq!(
        reply.request_id, 1,
        "the connection's counter, not the host's 77"
    );
    let stokes = -F / (6.0 * std::f64::consts::PI * ETA * A);
    assert!(
        (out[0].velocity[1] / stokes - 1.0).abs() < 1e-12,
        "Stokes to rounding"
    );
    assert_eq!(
        out[2].id, 999,
        "nothing written past the response's entries"
    );

    // A buffer too small: header and count written, no entry.
    let (code, reply, out, n, why) = call(client, &header, &one_sphere(), 1);
    assert_eq!((code, n, reply.request_id), (EASD_CLIENT_TOO_SMALL, 2, 2));
    assert!(why.contains("2 entries") && out[0].id == 999, "{why}");

    // A refusal is a response: code OK, status Error, the service's code, no entries.
    let refused = RequestHeader::new(RequestKind::Mobility, -A, ETA);
    let (code, reply, _, n, _) = call(client, &refused, &one_sphere(), 4);
    assert_eq!((code, n), (EASD_CLIENT_OK, 0));
    assert_eq!(
        (reply.status, reply.code),
        (Status::Error as u32, ErrorCode::BadHeader as u32)
    );

    // Misuse: null pointers, a count beyond the protocol's limit; nothing is sent.
    let mut response = reply;
    let mut n_out = 0usize;
    let mut error = [0 as c_char; 128];
    let mut misuse = |client, header: *const RequestHeader, entries, n, error: &mut [c_char]| {
        let mut count = 0usize;
        // SAFETY: the pointers are null or valid; `entries` is read only for `n` entries
        // when not null and `n` is within the entries given.
        unsafe {
            easd_client_call(
                client,
                header,
                entries,
                n,
                &mut response,
                null_mut(),
                0,
                &mut count,
                error.as_mut_ptr(),
                error.len(),
            )
        }
    };
    let scene = one_sphere();
    let cases: [(
        *mut EasdClient,
        *const RequestHeader,
        *const WireEntry,
        usize,
        &str,
    ); 4] = [
        (null_mut(), &header, scene.as_ptr(), 2, "client"),
        (client, null(), scene.as_ptr(), 2, "header"),
        (client, &header, null(), 2, "entries"),
        (client, &header, scene.as_ptr(), MAX_ENTRIES + 1, "limit"),
    ];
    for (c, h, e, n, what) in cases {
        let code = misuse(c, h, e, n, &mut error);
        assert_eq!(
            code,
            EASD_CLIENT_BAD_ARGUMENT,
            "{what}: {}",
            message(&error)
        );
        assert!(!message(&error).is_empty(), "{what}: a reason is given");
    }
    // SAFETY: a null response pointer is what is being tested.
    let no_response = unsafe {
        easd_client_call(
            client,
            &header,
            scene.as_ptr(),
            2,
            null_mut(),
            null_mut(),
            0,
            &mut n_out,
            null_mut(),
            0,
        )
    };
    assert_eq!(no_response, EASD_CLIENT_BAD_ARGUMENT);

    // The next request is answered and numbered after the ones that were sent (3 so far).
    let (code, reply, _, n, _) = call(client, &header, &one_sphere(), 2);
    assert_eq!((code, n, reply.request_id), (EASD_CLIENT_OK, 2, 4));

    // SAFETY: a live connection; then a null one, which is ignored.
    unsafe {
        assert_eq!(easd_client_set_timeout(client, 10.0), EASD_CLIENT_OK);
        assert_eq!(
            easd_client_set_timeout(client, -1.0),
            EASD_CLIENT_BAD_ARGUMENT
        );
        assert_eq!(
            easd_client_set_timeout(null_mut(), 1.0),
            EASD_CLIENT_BAD_ARGUMENT
        );
    }

    let shutdown = RequestHeader::new(RequestKind::Shutdown, A, ETA);
    let (code, reply, _, _, _) = call(client, &shutdown, &[], 0);
    assert_eq!((code, reply.status), (EASD_CLIENT_OK, Status::Ok as u32));
    // SAFETY: closed once; null is ignored.
    unsafe {
        easd_client_close(client);
        easd_client_close(null_mut());
    }
    service
        .join()
        .expect("service thread")
        .expect("service ran");
}
