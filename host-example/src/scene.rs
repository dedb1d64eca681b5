//! The host's own state: spheres with stable ids and body labels, body orientations, in SI.
//! Hosts renumber and merge freely; each request carries this whole state.

use easd_protocol::{EntryKind, WireEntry};

/// One sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Stable id.
    pub id: u64,
    /// Body label.
    pub body: u64,
    /// Centre, m.
    pub position: [f64; 3],
}

/// The host's scene.
#[derive(Debug, Clone, PartialEq)]
pub struct HostScene {
    /// Spheres.
    pub spheres: Vec<Sphere>,
    /// `(label, orientation [w, x, y, z])` per body.
    pub bodies: Vec<(u64, [f64; 4])>,
    /// External force on every sphere, N.
    pub force: [f64; 3],
}

impl HostScene {
    /// The request entries: spheres, then bodies.
    pub fn entries(&self) -> Vec<WireEntry> {
        let spheres = self.spheres.iter().map(|s| WireEntry {
            kind: EntryKind::Sphere as u32,
            id: s.id,
            body: s.body,
            position: s.position,
            force: self.force,
            ..WireEntry::default()
        });
        let bodies = self.bodies.iter().map(|&(id, orientation)| WireEntry {
            kind: EntryKind::Body as u32,
            id,
            orientation,
            ..WireEntry::default()
        });
        spheres.chain(bodies).collect()
    }

    /// Takes the state of a response (spheres with new positions and body labels, then
    /// the surviving bodies).
    pub fn update(&mut self, entries: &[WireEntry]) {
        self.spheres = entries
            .iter()
            .filter(|e| e.kind == EntryKind::Sphere as u32)
            .map(|e| Sphere {
                id: e.id,
                body: e.body,
                position: e.position,
            })
            .collect();
        self.bodies = entries
            .iter()
            .filter(|e| e.kind == EntryKind::Body as u32)
            .map(|e| (e.id, e.orientation))
            .collect();
    }

    /// Number of spheres of each body, in body order.
    pub fn sizes(&self) -> Vec<usize> {
        self.bodies
            .iter()
            .map(|(id, _)| self.spheres.iter().filter(|s| s.body == *id).count())
            .collect()
    }
}
