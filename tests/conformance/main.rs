//! Conformance suite of the eASD protocol (docs/protocol.md): every request kind, every
//! refused input, and agreement with an in-process engine call. Run against another
//! implementation with `EASD_SERVICE=NAME cargo test -p easd-tests --test conformance`.

mod harness;
mod refusals;
mod requests;
