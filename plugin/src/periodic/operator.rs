//! The matrix-free periodic F/T mobility: real space by neighbour blocks
//! from a periodic cell list plus wave space by spectral Ewald ([`super::pme`]), `O(N log N)`
//! per product for fixed volume fraction.
//!
//! The splitting parameter is chosen so that the real-space cut-off is a fixed number of
//! mean sphere spacings `s = (V/N)^(1/3)` (at least `4 a`): a fixed number of neighbours
//! keeps the real space `O(N)`, and the grid then grows as `N`. The number follows from
//! the balance of the two costs: with `xi r_c ~ sqrt(ln(1/tol))` and `k_c ~ 2 xi
//! sqrt(ln(1/tol))` the grid holds `~ V k_c^3 ~ V ln(1/tol)^3 / r_c^3` points while the
//! real space holds `~ N (r_c/s)^3` pairs, so the cheapest cut-off is
//! `r_c ~ s sqrt(ln(1/tol))`: [`REAL_CUTOFF_SPACINGS`] spacings at [`REAL_CUTOFF_TOLERANCE`]
//! (about 65 neighbours), more at tighter tolerances (2.9 at 1e-8; docs/performance.md,
//! "Periodic cells at scale").

use nalgebra::Vector3;

use super::cell::PeriodicCell;
use super::parameters::{choose_parameters, real_error, EwaldParameters};
use super::pme::{choose_grid, GridParameters, SpectralEwald};
use super::real_space::RealSpace;
use super::PeriodicError;

/// Real-space cut-off in mean sphere spacings at the Ewald tolerance
/// [`REAL_CUTOFF_TOLERANCE`] (scaled by `sqrt(ln(1/tol) / ln(1/REAL_CUTOFF_TOLERANCE))` at
/// other tolerances; module documentation).
pub const REAL_CUTOFF_SPACINGS: f64 = 2.5;

/// The Ewald tolerance at which the cut-off is [`REAL_CUTOFF_SPACINGS`] spacings.
pub const REAL_CUTOFF_TOLERANCE: f64 = 1e-6;

/// Options of the matrix-free periodic mobility.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PmeOptions {
    /// Largest error of a mobility entry (Ewald truncation) the sum may leave; the grid
    /// adds at most a fifth of it.
    pub tolerance: f64,
    /// Splitting parameter (default: from the target real-space cut-off).
    pub xi: Option<f64>,
    /// Grid points per axis (default: the smallest that resolves `k_c`).
    pub grid: Option<usize>,
}

impl Default for PmeOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-6,
            xi: None,
            grid: None,
        }
    }
}

/// What the operator was built with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PmeInfo {
    /// Ewald parameters and truncation error estimate.
    pub ewald: EwaldParameters,
    /// Grid, window support and shape.
    pub grid: GridParameters,
    /// Stored real-space neighbour blocks.
    pub real_blocks: usize,
}

/// The periodic F/T mobility of one configuration as an operator.
pub struct PeriodicOperator {
    positions: Vec<Vector3<f64>>,
    real: RealSpace,
    wave: SpectralEwald,
    info: PmeInfo,
}

impl PeriodicOperator {
    /// Builds the operator for spheres at `positions` (checked by the caller for overlaps).
    pub fn new(
        cell: PeriodicCell,
        positions: &[Vector3<f64>],
        options: &PmeOptions,
    ) -> Result<Self, PeriodicError> {
        let tolerance = options.tolerance;
        let xi = match options.xi {
            Some(xi) => xi,
            None => {
                let spacing = (cell.volume() / positions.len().max(1) as f64).cbrt();
                let spacings =
                    REAL_CUTOFF_SPACINGS * (tolerance.ln() / REAL_CUTOFF_TOLERANCE.ln()).sqrt();
                let target = (spacings * spacing).max(4.0).min(0.5 * cell.min_side());
                xi_for_cutoff(&cell, target, 0.5 * tolerance)
            }
        };
        let ewald = choose_parameters(&cell, tolerance, Some(xi))?;
        let grid = choose_grid(&cell, &ewald, tolerance, options.grid)?;
        let real = RealSpace::new(&cell, positions, ewald.xi, ewald.real_cutoff);
        let info = PmeInfo {
            ewald,
            grid,
            real_blocks: real.blocks(),
        };
        Ok(Self {
            positions: positions.to_vec(),
            real,
            wave: SpectralEwald::new(cell, ewald.xi, grid, positions),
            info,
        })
    }

    /// Parameters and sizes.
    pub fn info(&self) -> PmeInfo {
        self.info
    }

    /// Number of unknowns, `6 N`.
    pub fn len(&self) -> usize {
        6 * self.positions.len()
    }

    /// Always false for a built operator.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// `out = M f` (grand vectors `[F, T]` -> `[U, Omega]`, 6 per sphere).
    pub fn apply(&self, f: &[f64], out: &mut [f64]) {
        self.wave.apply(f, out);
        self.real.apply_add(f, out);
    }
}

/// The splitting parameter whose real-space error at cut-off `r_c` is `target` (bisection
/// on the decreasing [`real_error`]).
fn xi_for_cutoff(cell: &PeriodicCell, r_c: f64, target: f64) -> f64 {
    let (mut lo, mut hi) = (1e-3f64, 20.0f64);
    for _ in 0..100 {
        let mid = (lo * hi).sqrt();
        if real_error(cell, mid, r_c) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}
