//! Limits a request must respect; larger requests get `TooManySpheres`.

/// Most spheres in one request.
pub const MAX_SPHERES: usize = 100_000;

/// Most entries (spheres and bodies) in one request.
pub const MAX_ENTRIES: usize = 2 * MAX_SPHERES;

/// Most hosts connected to one service at once.
pub const MAX_CLIENTS: usize = 16;
