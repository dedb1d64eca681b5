//! Choice of the Ewald parameters for a requested accuracy: the splitting parameter `xi`,
//! the real-space cut-off `r_c` and the wave-space cut-off `k_c`, from a priori estimates
//! of the truncation error.
//!
//! # Error estimate
//!
//! The neglected real-space images of one pair lie at `|r + n| > r_c`; replacing the sum
//! over them by an integral over a uniform image density `1/V` and every block entry by
//! its envelope `env_r` ([`super::kernels::real_envelope`], terms in absolute value, no
//! cancellation) bounds the real-space error of any matrix entry by
//!
//! ```text
//! e_real(r_c) = (4 pi / V) int_{r_c}^inf s^2 env_r(s) ds ,
//! ```
//!
//! and likewise the wave-space error by (the `1/V` of the weights cancels the density
//! `V/(2 pi)^3` of wave vectors)
//!
//! ```text
//! e_wave(k_c) = (4 pi / (2 pi)^3) int_{k_c}^inf k^2 env_w(k) dk .
//! ```
//!
//! These are the estimates of Kolafa & Perram (1992, Mol. Sim. 9:351) in their simplest
//! form (absolute values instead of random-phase sums), hence conservative: the tests
//! measure the achieved error against a converged sum and find it below the estimate.
//! In the F/T/S truncation ([`choose_parameters_for`] with [`Truncation::Fts`]) the
//! envelopes are the larger of the F/T ones and those of the stresslet/strain blocks
//! ([`super::kernels_fts::real_envelope_fts`], [`super::kernels_fts::wave_envelope_fts`]):
//! their higher derivatives decay like the F/T blocks times powers of `xi r` (real space)
//! and `k` (wave space), so the same cut-off search gives somewhat larger cut-offs.
//! Both integrals are evaluated by Simpson's rule over ten Gaussian widths. `r_c` and
//! `k_c` are the smallest cut-offs with `e_real, e_wave <= tolerance / 2`, found by
//! bisection. Entries are in units of the isolated-sphere mobility (`1`).
//!
//! # Splitting parameter
//!
//! For the dense sum the cost per pair is the number of real images within `r_c`,
//! `(4 pi/3) r_c^3 / V`, plus the number of wave vectors within `k_c`,
//! `(4 pi/3) k_c^3 V/(2 pi)^3`. With `r_c = s/xi`, `k_c = 2 s xi` the two balance at
//! `xi = sqrt(pi) / V^(1/3)` ([`default_xi`]).

use super::cell::PeriodicCell;
use super::kernels::{real_envelope, wave_envelope};
use super::kernels_fts::{real_envelope_fts, wave_envelope_fts};
use super::PeriodicError;
use crate::mobility::Truncation;
use std::f64::consts::PI;

/// The parameters of one Ewald sum and the estimated error they leave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EwaldParameters {
    /// Splitting parameter `xi` (inverse length, units of `1/a`).
    pub xi: f64,
    /// Real-space cut-off `r_c` (units of `a`).
    pub real_cutoff: f64,
    /// Wave-space cut-off `k_c` (units of `1/a`).
    pub wave_cutoff: f64,
    /// Estimated largest error of a mobility entry from the real-space truncation.
    pub real_error: f64,
    /// Estimated largest error of a mobility entry from the wave-space truncation.
    pub wave_error: f64,
    /// The truncation whose blocks the error estimate covers (an F/T/S sum needs
    /// parameters chosen for [`Truncation::Fts`]).
    pub truncation: Truncation,
}

impl EwaldParameters {
    /// The estimated largest error of any mobility entry, `real_error + wave_error`.
    pub fn error_estimate(&self) -> f64 {
        self.real_error + self.wave_error
    }
}

/// The splitting parameter that balances real and wave work of a dense sum,
/// `sqrt(pi) / V^(1/3)`.
pub fn default_xi(cell: &PeriodicCell) -> f64 {
    PI.sqrt() / cell.volume().cbrt()
}

/// Estimated real-space truncation error of the F/T blocks at cut-off `r_c` (module
/// documentation).
pub fn real_error(cell: &PeriodicCell, xi: f64, r_c: f64) -> f64 {
    real_error_for(cell, xi, r_c, Truncation::Ft)
}

/// Estimated wave-space truncation error of the F/T blocks at cut-off `k_c` (module
/// documentation).
pub fn wave_error(xi: f64, k_c: f64) -> f64 {
    wave_error_for(xi, k_c, Truncation::Ft)
}

/// Estimated real-space truncation error at cut-off `r_c` of every block of `truncation`.
pub fn real_error_for(cell: &PeriodicCell, xi: f64, r_c: f64, truncation: Truncation) -> f64 {
    let envelope = |s: f64| match truncation {
        Truncation::Ft => real_envelope(s, xi),
        Truncation::Fts => real_envelope(s, xi).max(real_envelope_fts(s, xi)),
    };
    4.0 * PI / cell.volume() * simpson(|s| s * s * envelope(s), r_c, r_c + 10.0 / xi)
}

/// Estimated wave-space truncation error at cut-off `k_c` of every block of `truncation`.
pub fn wave_error_for(xi: f64, k_c: f64, truncation: Truncation) -> f64 {
    let envelope = |k: f64| match truncation {
        Truncation::Ft => wave_envelope(k, xi),
        Truncation::Fts => wave_envelope(k, xi).max(wave_envelope_fts(k, xi)),
    };
    4.0 * PI / (8.0 * PI.powi(3)) * simpson(|k| k * k * envelope(k), k_c, k_c + 20.0 * xi)
}

/// Parameters for the F/T blocks meeting `tolerance` (largest error of a mobility entry,
/// relative to the isolated-sphere mobility) with splitting parameter `xi` (default
/// [`default_xi`]).
pub fn choose_parameters(
    cell: &PeriodicCell,
    tolerance: f64,
    xi: Option<f64>,
) -> Result<EwaldParameters, PeriodicError> {
    choose_parameters_for(cell, tolerance, xi, Truncation::Ft)
}

/// As [`choose_parameters`], for every block of `truncation` (F/T or F/T/S).
pub fn choose_parameters_for(
    cell: &PeriodicCell,
    tolerance: f64,
    xi: Option<f64>,
    truncation: Truncation,
) -> Result<EwaldParameters, PeriodicError> {
    if !(tolerance.is_finite() && (1e-14..=1e-1).contains(&tolerance)) {
        return Err(PeriodicError::BadTolerance { tolerance });
    }
    let xi = xi.unwrap_or_else(|| default_xi(cell));
    if !(xi.is_finite() && xi > 0.0) {
        return Err(PeriodicError::BadSplitting { xi });
    }
    let target = 0.5 * tolerance;
    let real = |r| real_error_for(cell, xi, r, truncation);
    let wave = |k| wave_error_for(xi, k, truncation);
    let real_cutoff = smallest_cutoff(real, 0.05 / xi, 12.0 / xi, target)
        .ok_or(PeriodicError::BadTolerance { tolerance })?;
    let wave_cutoff = smallest_cutoff(wave, 0.05 * xi, 24.0 * xi, target)
        .ok_or(PeriodicError::BadTolerance { tolerance })?;
    Ok(EwaldParameters {
        xi,
        real_cutoff,
        wave_cutoff,
        real_error: real(real_cutoff),
        wave_error: wave(wave_cutoff),
        truncation,
    })
}

/// The smallest `x` in `[lo, hi]` with `error(x) <= target` for a decreasing `error`, by
/// bisection to `1e-6` relative; `None` if even `hi` misses the target.
fn smallest_cutoff(error: impl Fn(f64) -> f64, lo: f64, hi: f64, target: f64) -> Option<f64> {
    if error(hi) > target {
        return None;
    }
    if error(lo) <= target {
        return Some(lo);
    }
    let (mut lo, mut hi) = (lo, hi);
    while hi - lo > 1e-6 * hi {
        let mid = 0.5 * (lo + hi);
        if error(mid) <= target {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// Composite Simpson rule with 400 intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    const N: usize = 400;
    let h = (b - a) / N as f64;
    let inner: f64 = (1..N)
        .map(|i| f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 })
        .sum();
    (f(a) + f(b) + inner) * h / 3.0
}
