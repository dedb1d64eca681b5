//! eASD: Stokesian Dynamics for rigid aggregates of equal spheres in Stokes flow.
//!
//! Units inside the engine: sphere radius `a = 1` and `6 pi eta = 1`, so an isolated sphere
//! has `F = -U`, `T = -(4/3) Omega`, `S = (10/9) E_inf` (see `docs/physics.md`).
//!
//! Stages: [`geometry`] (spheres and bodies) -> [`mobility`] (far field) and
//! [`lubrication`] (exact two-sphere near field) -> [`stokesian`] (the SD resistance and
//! its problems) with [`rigid`] (the rigid-body map); [`multipole`] is the converged
//! rung (induced-force multipoles with the two-sphere correction) that `auto` climbs; [`characterize`] measures aggregates;
//! [`cli`] is the `easd` command line and [`service`] the
//! co-simulation service.

pub mod characterize;
pub mod cli;
pub mod correlations;
pub mod dense;
pub mod dynamics;
pub mod generate;
pub mod geometry;
pub mod lubrication;
pub mod mobility;
pub mod multipole;
pub mod periodic;
pub mod random;
pub mod render;
pub mod rigid;
pub mod service;
pub mod stokesian;
pub mod tensor;
