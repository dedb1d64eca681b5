//! The eASD co-simulation protocol: wire types, codes, validation, units, checkpoints and a
//! Rust client over iceoryx2 (see `docs/protocol.md`).
//!
//! A host sends a [`RequestHeader`] and a slice of [`WireEntry`] (spheres and bodies) in
//! shared memory it loaned from iceoryx2; the service answers with a [`ResponseHeader`] and
//! the entries with their outputs filled. Waiting is event-driven on both sides: the host
//! notifies the service's `wake` event after sending and waits on the `answered` event
//! ([`ServiceNames`]).

mod client;
mod codec;
mod codes;
pub mod limits;
mod names;
pub mod units;
mod validate;
mod wire;

pub use client::{Client, ClientError, RawClient, RawPending};
pub use codec::{
    Checkpoint, CheckpointBody, CheckpointSphere, CodecError, CHECKPOINT_MAGIC,
    MAX_CHECKPOINT_BYTES,
};
pub use codes::{
    BoundaryCode, ErrorCode, IntegratorCode, ModelCode, OnContactCode, RequestKind, Status,
};
pub use names::ServiceNames;
pub use validate::{
    validate_header, validate_scene, ProtocolError, StepOptions, ValidatedScene,
    DEFAULT_CONTACT_DISTANCE, QUATERNION_TOLERANCE,
};
pub use wire::{
    EntryKind, RequestHeader, ResponseHeader, WireContact, WireEntry, MAX_EVENTS, MESSAGE_LEN,
};

/// Protocol version; bumped on every incompatible change of a wire type (the type names
/// carry it too, so iceoryx2 refuses mismatched peers before any request).
pub const PROTOCOL_VERSION: u32 = 1;

/// Default tolerance of model `auto`: 1% on every diagonal entry of each body's
/// resistance (the engine's `easd::stokesian::DEFAULT_TOLERANCE`).
pub const DEFAULT_TOLERANCE: f64 = 1e-2;
