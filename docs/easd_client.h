/*
 * easd_client.h: the C interface of the eASD protocol client (libeasd_c.a, crate
 * protocol/c). Include easd_protocol.h for the wire types, which this header uses.
 *
 * Build the library with `cargo build --release -p easd-c` (target/release/libeasd_c.a)
 * and link a host with
 *     cc -std=c11 host.c -Idocs target/release/libeasd_c.a \
 *        -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc
 * (the system libraries Rust's standard library needs on Linux; `cargo rustc -p easd-c
 * --crate-type staticlib -- --print native-static-libs` prints them for another system).
 *
 * The library keeps the protocol's transport rules for the host (docs/protocol.md,
 * "Writing a host"): the user headers, the loan of enough entries, zeroed memory, the
 * wake-up and the shared `answered` event, the resend of a request never picked up, and
 * the liveness check. A host only fills the request header and its entries.
 *
 * Every function returns one of the EASD_CLIENT_* codes (connect: a connection or NULL),
 * writes a NUL-terminated UTF-8 reason into `error` (when not NULL; truncated to
 * `error_len - 1` bytes; empty on success) and never lets a Rust panic reach C.
 */
#ifndef EASD_CLIENT_H
#define EASD_CLIENT_H

#include <stddef.h>

#include "easd_protocol.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Return codes. */
enum {
    EASD_CLIENT_OK = 0,           /* a response arrived (read its status and code) */
    EASD_CLIENT_UNAVAILABLE = 1,  /* no service of that name appeared within the timeout */
    EASD_CLIENT_TIMEOUT = 2,      /* the service did not answer within the timeout */
    EASD_CLIENT_DISCONNECTED = 3, /* the service went away while the request was pending */
    EASD_CLIENT_TRANSPORT = 4,    /* iceoryx2 refused an operation */
    EASD_CLIENT_BAD_ARGUMENT = 5, /* a NULL pointer, a non-UTF-8 name, a timeout not in
                                     (0, 3.2e7] s, or more than EASD_MAX_ENTRIES entries */
    EASD_CLIENT_TOO_SMALL = 6,    /* more response entries than `capacity`: the header and
                                     *n_out were written, no entry was */
    EASD_CLIENT_INTERNAL = 7      /* a defect of the library (a caught panic) */
};

/** An open connection to one eASD service. */
typedef struct easd_client easd_client;

/**
 * Connects to the service started as `easd serve --service SERVICE`, waiting up to
 * `timeout_s` seconds for it to appear; `timeout_s` is also the deadline of every call.
 * Returns NULL on failure, with the reason in `error`.
 */
easd_client *easd_client_connect(const char *service, double timeout_s, char *error,
                                 size_t error_len);

/** Sets the deadline of each later call, seconds. */
int easd_client_set_timeout(easd_client *client, double timeout_s);

/**
 * Sends `header` with `n_entries` entries and waits for the response: its header goes to
 * `*response`, its entry count to `*n_out`, its entries to `out` (room for `capacity`).
 * `header->request_id` is replaced by the connection's counter (1, 2, ...), which the
 * response echoes. EASD_CLIENT_OK means a response arrived, whatever its status. One
 * connection must not be used from two threads at once.
 */
int easd_client_call(easd_client *client, const easd_request_header *header,
                     const easd_wire_entry *entries, size_t n_entries,
                     easd_response_header *response, easd_wire_entry *out, size_t capacity,
                     size_t *n_out, char *error, size_t error_len);

/** Closes a connection (NULL is ignored). */
void easd_client_close(easd_client *client);

#ifdef __cplusplus
}
#endif

#endif /* EASD_CLIENT_H */
