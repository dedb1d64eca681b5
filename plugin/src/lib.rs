//! eASD: Stokesian Dynamics for rigid aggregates of equal spheres in Stokes flow.
//!
//! Units inside the engine: sphere radius `a = 1` and `6 pi eta = 1`, so an isolated sphere
//! has `F = -U`, `T = -(4/3) Omega`, `S = (10/9) E_inf` (see `docs/physics.md`).
//!
//! Layers (docs/ARCHITECTURE.md), imports pointing down only: [`geometry`], [`generate`],
//! [`characterize`] and [`correlations`] (bodies and their measures) -> [`mobility`] (far
//! field), [`lubrication`] (exact two-sphere near field), [`rigid`] (the rigid-body map)
//! and [`dense`] -> [`stokesian`] (the SD resistance and its problems) with [`multipole`]
//! (the converged rung that `auto` climbs) and [`periodic`] (Ewald sums and PME) ->
//! [`dynamics`] (time stepping, contacts, settling). Above the engine: [`render`]
//! (charts and pictures), [`studies`] (study code behind documented figures), [`cli`]
//! (the `easd` command line) and [`service`] (the co-simulation service). [`prelude`]
//! holds the types most programs start from; [`workers`] the thread pool a whole
//! computation runs on (the service's workers and the command line compute so);
//! [`quadrature`] the Gauss-Legendre rule a few of them integrate with.
//!
//! The drag of a doublet of touching spheres, free to rotate, against that of two
//! isolated spheres (`2` in engine units):
//!
//! ```
//! use easd::prelude::*;
//! use nalgebra::Vector3;
//!
//! let doublet = vec![Vector3::new(-1.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0)];
//! let config = Configuration::single_body(doublet)?;
//! let system = StokesianSystem::new(&config, &SdOptions::default())?;
//! let resistance = system.body_resistance();
//! let along = drag_along(&resistance, &Vector3::x())?.torque_free.abs();
//! let across = drag_along(&resistance, &Vector3::y())?.torque_free.abs();
//! // Stokes doublet: 0.645 and 0.716 of two isolated spheres (Stimson & Jeffery 1926).
//! assert!((along / 2.0 - 0.645).abs() < 0.01, "{along}");
//! assert!((across / 2.0 - 0.716).abs() < 0.01, "{across}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#[macro_use]
mod enum_names;

pub mod characterize;
pub mod cli;
pub mod conjugate_gradients;
pub mod correlations;
pub mod dense;
pub mod dynamics;
pub mod generate;
pub mod geometry;
pub mod lubrication;
pub mod mobility;
pub mod multipole;
pub mod periodic;
pub mod prelude;
pub mod quadrature;
pub mod random;
pub mod render;
pub mod rigid;
pub mod service;
pub mod stokesian;
pub mod studies;
pub mod tensor;
pub mod workers;
