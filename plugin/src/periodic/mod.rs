//! Periodic boundaries: the Rotne-Prager-Yamakawa grand mobility of spheres in an
//! orthorhombic periodic cell by Ewald summation (Hasimoto 1959; Beenakker 1986, J. Chem.
//! Phys. 85:1581), in the force/torque and force/torque/stresslet truncations, with
//! error-controlled parameters.
//!
//! - [`PeriodicCell`]: the cell, minimum images, overlap and body-unwrapping checks.
//! - [`kernels`]: the split real- and wave-space blocks (derivation in its documentation).
//! - [`kernels_fts`]: the same for the stresslet/strain blocks (F/T/S).
//! - [`parameters`]: `xi`, `r_c`, `k_c` for a tolerance, with the error estimate.
//! - [`EwaldSum`]: the dense periodic mobility, F/T ([`EwaldSum::dense_ft`]) and F/T/S
//!   ([`EwaldSum::dense_fts`]).
//! - [`PeriodicOperator`]: the F/T mobility matrix-free, real space by cell lists and wave space by
//!   spectral Ewald ([`pme`], FFT), `O(N log N)`; [`conjugate_gradients`] solves with it.
//! - [`gmres`]: restarted, right-preconditioned GMRES for nonsymmetric operators (the
//!   coupled SD problem of [`crate::stokesian::IterativeSd`]).
//!
//! Conventions are those of [`crate::mobility`] (units `a = 1`, `6 pi eta = 1`, `V = M F`
//! with `V = (U, Omega[, -E_inf])` relative to the ambient flow and
//! `F = (-F_hydro, -T_hydro[, -S])`, strains and stresslets as basis-5 vectors). The
//! `k = 0` Fourier mode is left out: velocities are relative to the cell-averaged velocity
//! of the suspension, which is zero (the frame of Hasimoto 1959 and Zick & Homsy 1982;
//! a net force on the cell is balanced by a uniform pressure gradient). See
//! `docs/periodic.md`.

mod cell;
mod dense;
mod dense_fts;
mod fft3;
mod finite_size;
mod gmres;
pub mod kernels;
pub mod kernels_fts;
mod operator;
pub mod parameters;
pub mod pme;
mod random_suspension;
mod real_space;
mod solve;

#[cfg(test)]
mod pme_tests;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_fts;

pub use cell::PeriodicCell;
pub use dense::{EwaldInfo, EwaldSum};
pub use finite_size::{
    carnahan_starling_structure_factor, hasimoto_speed, sangani_mo_corrected_speed, HASIMOTO_CUBIC,
};
pub use gmres::{gmres, GmresOptions};
pub use operator::{PeriodicOperator, PmeInfo, PmeOptions};
pub use parameters::{choose_parameters, choose_parameters_for, default_xi, EwaldParameters};
pub use random_suspension::random_suspension;
pub(crate) use real_space::later_neighbours;
pub use solve::{conjugate_gradients, SolveError, SolveInfo};

/// Why a periodic computation was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PeriodicError {
    /// A cell side is not finite or is below one diameter (a sphere would overlap its own
    /// image).
    #[error(
        "periodic cell side {side} is invalid: it must be finite and at least 2 a (one diameter)"
    )]
    CellTooSmall {
        /// The offending side, units of `a`.
        side: f64,
    },
    /// Two spheres overlap through the periodic boundary (minimum-image gap `<= 0`).
    #[error("spheres {i} and {j} overlap across the periodic boundary: minimum-image surface gap {gap:.6e} a")]
    ImageOverlap {
        /// First sphere (0-based).
        i: usize,
        /// Second sphere (0-based).
        j: usize,
        /// Minimum-image surface gap, units of `a`.
        gap: f64,
    },
    /// The requested tolerance is outside `[1e-14, 1e-1]` or cannot be met.
    #[error("Ewald tolerance {tolerance:e} is outside [1e-14, 1e-1] or cannot be reached")]
    BadTolerance {
        /// The requested tolerance.
        tolerance: f64,
    },
    /// The splitting parameter is not a finite positive number.
    #[error("Ewald splitting parameter xi = {xi} must be finite and positive")]
    BadSplitting {
        /// The given `xi`.
        xi: f64,
    },
    /// A body is at least as long as the cell in some direction: it would touch its own
    /// images and its minimum-image unwrapping is ambiguous.
    #[error("body {body} spans {extent:.3} a, not less than the cell side {side:.3} a; use a larger --box")]
    BodyLargerThanCell {
        /// Body index.
        body: usize,
        /// The body's largest axis-aligned extent (sphere surfaces included), units of `a`.
        extent: f64,
        /// The cell side along that axis.
        side: f64,
    },
    /// An F/T/S sum was asked of parameters chosen for the F/T blocks only (their error
    /// estimate does not cover the stresslet blocks).
    #[error("the Ewald parameters were chosen for the F/T blocks only; an F/T/S sum needs parameters chosen for the F/T/S truncation")]
    ParametersNotForStresslets,
    /// Random sequential addition could not place all spheres.
    #[error("placed only {placed} of {wanted} spheres: the volume fraction is too high for random addition")]
    Crowded {
        /// Spheres placed.
        placed: usize,
        /// Spheres requested.
        wanted: usize,
    },
    /// The PME grid does not resolve the wave-space cut-off (`pi M / L < k_c`), or the
    /// window would be wider than the Ewald Gaussian.
    #[error("PME grid of {grid} points per axis under-resolves the wave-space cut-off: at least {needed} needed")]
    GridTooCoarse {
        /// Grid points per axis given.
        grid: usize,
        /// Grid points per axis needed.
        needed: usize,
    },
    /// The PME grid would hold more than [`pme::MAX_GRID_POINTS`] points (checked before
    /// it is allocated).
    #[error("a PME grid of {grid:?} points would exceed the budget of {limit} points; use a smaller cell or fewer spheres per volume")]
    GridTooLarge {
        /// Grid points per axis.
        grid: [usize; 3],
        /// The budget, points.
        limit: usize,
    },
}
