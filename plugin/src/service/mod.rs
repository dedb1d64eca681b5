//! The co-simulation service: [`Engine`] answers protocol requests with the engine
//! (pure, no transport), [`serve`] carries them over iceoryx2 shared memory.

mod advance;
mod body_cache;
mod carried_solves;
mod engine;
mod pool;
mod scene_loads;
mod serve;

pub use carried_solves::HostId;
pub use engine::{Engine, Interruption, Reply, ITERATIVE_FROM_SPHERES};
pub use serve::{
    default_workers, serve, serve_with, ServeError, ServeOptions, ServeSummary, DEFAULT_WORKERS,
};
