//! The matrix-free solves' latest solutions, carried from one request to the next of the
//! same scene ([`SolveMemory`]): a host that steps a large periodic cell one Advance (or
//! one Mobility) at a time gets the later steps' cost, not a solve from zero per request.
//!
//! A request takes the memory only if its key matches the one the memory was left with:
//! the same request kind (Mobility and Advance order the unknowns differently: host order,
//! body order), model, cell, sphere ids in the same order and the same sphere-to-body
//! assignment (the host's next request after an answer without merges). Anything else
//! starts from zero, as before; the key names no host, so two hosts sending the same ids,
//! bodies and cell share the slot (each then starts from the other's solutions, no worse
//! than zero: GMRES drops a start whose residual exceeds `|b|`). Every solve stops on the
//! same residual test whatever it starts from, so a Mobility answer, and every velocity
//! evaluation of an Advance, differs from a fresh service's only within the GMRES tolerance
//! (the Ewald entry tolerance); an Advance's discrete choices can follow that difference (a
//! contact located `1e-8` later, a merge drawn from its time). Dense solves never read the
//! memory, and with [`CarriedSolves::new`]`(false)` (`easd serve --fresh-solves`) every
//! answer is the same bits whatever came before.

use crate::dynamics::SolveMemory;
use crate::stokesian::Model;
use easd_protocol::{RequestKind, ValidatedScene};
use std::sync::{Mutex, PoisonError};

/// What a memory belongs to.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct SceneKey {
    kind: RequestKind,
    model: Model,
    /// The cell side's bits (0 in free space).
    box_length: u64,
    sphere_ids: Vec<u64>,
    sphere_body: Vec<usize>,
}

impl SceneKey {
    /// The key of `scene` solved with `model`.
    pub(super) fn of(scene: &ValidatedScene, model: Model) -> Self {
        Self {
            kind: scene.kind,
            model,
            box_length: scene.box_length.to_bits(),
            sphere_ids: scene.sphere_ids.clone(),
            sphere_body: scene.sphere_body.clone(),
        }
    }
}

/// The latest matrix-free scene's memory, if any, behind a lock held only to take or leave
/// it (a host's own requests run one at a time; another scene finds no match and, once
/// solved matrix-free, takes the slot).
pub(super) struct CarriedSolves {
    enabled: bool,
    latest: Mutex<Option<(SceneKey, SolveMemory)>>,
}

impl CarriedSolves {
    /// An empty store; `enabled = false` never carries anything.
    pub(super) fn new(enabled: bool) -> Self {
        Self {
            enabled,
            latest: Mutex::new(None),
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

    /// The memory left for `key` (taken out: a second request of the same scene at once
    /// starts from zero), or an empty one.
    fn take(&self, key: &SceneKey) -> SolveMemory {
        if !self.enabled {
            return SolveMemory::default();
        }
        let mut latest = self.latest.lock().unwrap_or_else(PoisonError::into_inner);
        match latest.take() {
            Some((k, memory)) if k == *key => memory,
            other => {
                *latest = other;
                SolveMemory::default()
            }
        }
    }

    /// Leaves `memory` for the next request of `key` (an empty one leaves what is there).
    fn keep(&self, key: SceneKey, memory: SolveMemory) {
        if self.enabled && !memory.is_empty() {
            *self.latest.lock().unwrap_or_else(PoisonError::into_inner) = Some((key, memory));
        }
    }
}
