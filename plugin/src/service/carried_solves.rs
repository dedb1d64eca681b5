//! The matrix-free solves' latest solutions, carried from one request to the next of the
//! same scene from the same host ([`SolveMemory`]): a host that steps a large periodic cell
//! one Advance (or one Mobility) at a time gets the later steps' cost, not a solve from
//! zero per request.
//!
//! A request takes the memory only if its key matches the one the memory was left with:
//! the same host (the transport's client id, [`HostId`]), request kind (Mobility and
//! Advance order the unknowns differently: host order, body order), model, cell, sphere
//! ids in the same order and the same sphere-to-body assignment (the host's next request
//! after an answer without merges). Anything else starts from zero, as before. Each host
//! has one slot, its latest matrix-free scene, so what one host is answered never depends
//! on another host's requests; at most [`MAX_CLIENTS`] slots are kept (the hosts one
//! service serves at once), the least recently used dropped first. Every solve stops on
//! the same residual test whatever it starts from, so a Mobility answer, and every
//! velocity evaluation of an Advance, differs from a fresh service's only within the GMRES
//! tolerance (the Ewald entry tolerance); an Advance's discrete choices can follow that
//! difference (a contact located `1e-8` later, a merge drawn from its time). Dense solves
//! never read the memory, and with [`CarriedSolves::new`]`(false)` (`easd serve
//! --fresh-solves`) every answer is the same bits whatever came before.

use crate::dynamics::SolveMemory;
use crate::stokesian::Model;
use easd_protocol::limits::MAX_CLIENTS;
use easd_protocol::{RequestKind, ValidatedScene};
use std::sync::{Mutex, PoisonError};

/// Which host sent a request: the transport's client id (iceoryx2's `UniqueClientId`
/// value), or [`HostId::IN_PROCESS`] for a caller of [`super::Engine::handle`]. Only the
/// carried solves read it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct HostId(pub u128);

impl HostId {
    /// The host of in-process requests ([`super::Engine::handle`]).
    pub const IN_PROCESS: Self = Self(0);
}

/// What a memory belongs to.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct SceneKey {
    host: HostId,
    kind: RequestKind,
    model: Model,
    /// The cell side's bits (0 in free space).
    box_length: u64,
    sphere_ids: Vec<u64>,
    sphere_body: Vec<usize>,
}

impl SceneKey {
    /// The key of `scene` from `host` solved with `model`.
    pub(super) fn of(host: HostId, scene: &ValidatedScene, model: Model) -> Self {
        Self {
            host,
            kind: scene.kind,
            model,
            box_length: scene.box_length.to_bits(),
            sphere_ids: scene.sphere_ids.clone(),
            sphere_body: scene.sphere_body.clone(),
        }
    }
}

/// Each host's latest matrix-free scene's memory, least recently kept first, behind a lock
/// held only to take or leave one (a host's requests run one at a time, so its slot is
/// never wanted twice at once).
pub(super) struct CarriedSolves {
    enabled: bool,
    slots: Mutex<Vec<(SceneKey, SolveMemory)>>,
}

impl CarriedSolves {
    /// An empty store; `enabled = false` never carries anything.
    pub(super) fn new(enabled: bool) -> Self {
        Self {
            enabled,
            slots: Mutex::new(Vec::new()),
        }
    }

    /// `solve(memory)` with the memory left for `key`, or an empty one, then leaves the
    /// memory it returns for `key`'s next request (whether the solve succeeded or not).
    pub(super) fn around<T>(&self, key: SceneKey, solve: impl FnOnce(&mut SolveMemory) -> T) -> T {
        let mut memory = self.take(&key);
        let answer = solve(&mut memory);
        self.keep(key, memory);
        answer
    }

    /// The memory left for `key` (taken out of its host's slot), or an empty one; a slot
    /// of another scene stays until its host leaves a memory again.
    fn take(&self, key: &SceneKey) -> SolveMemory {
        if !self.enabled {
            return SolveMemory::default();
        }
        let mut slots = self.slots.lock().unwrap_or_else(PoisonError::into_inner);
        match slots.iter().position(|(k, _)| k == key) {
            Some(found) => slots.remove(found).1,
            None => SolveMemory::default(),
        }
    }

    /// Leaves `memory` as the only slot of `key`'s host, the most recent one, dropping the
    /// least recently kept beyond [`MAX_CLIENTS`] (an empty memory leaves what is there).
    fn keep(&self, key: SceneKey, memory: SolveMemory) {
        if !self.enabled || memory.is_empty() {
            return;
        }
        let mut slots = self.slots.lock().unwrap_or_else(PoisonError::into_inner);
        slots.retain(|(k, _)| k.host != key.host);
        slots.push((key, memory));
        let excess = slots.len().saturating_sub(MAX_CLIENTS);
        slots.drain(..excess);
    }
}
