//! Wave-space part of the periodic mobility by spectral Ewald (Lindbo & Tornberg 2011,
//! J. Comput. Phys. 230:8744; J. Chem. Phys. 136:164111 for Stokes): the forces and
//! torques are spread to a uniform grid with a truncated Gaussian, transformed by FFT,
//! multiplied by the wave-space weights of [`super::kernels`] deconvolved by the Gaussians,
//! transformed back and gathered with the same Gaussian.
//!
//! # Why Gaussians (not SPME B-splines)
//!
//! With the window `g(x) = (2 xi^2/(pi eta))^(3/2) exp(-2 xi^2 |x|^2 / eta)`, whose Fourier
//! transform is `exp(-eta k^2/(8 xi^2))`, the Ewald factor splits exactly:
//! `exp(-k^2/(4 xi^2)) = g^(k) exp(-(1 - eta) k^2/(4 xi^2)) g^(k)`. The grid then only
//! has to resolve `k_c` (any grid with `pi M / L >= k_c` gives the wave sum to the Ewald
//! tolerance) and the error of the window decays *exponentially* in its support `P`
//! (`exp(-pi^2 P^2 / (4 ln(1/eps)))` from the trapezoid rule, `exp(-2 xi^2 w^2/eta)` from
//! truncation at half-width `w = P h / 2`), against the algebraic `h^p` of B-splines of
//! order `p` (Essmann et al. 1995, J. Chem. Phys. 103:8577). For the tolerances asked
//! here (1e-4 to 1e-10) this means one grid size fixed by `k_c` and `P = 2 ln(1/eps)/pi`
//! points per axis, with the errors separately controlled; SPME would need a finer grid or
//! a higher order with an error that is not separately controlled.
//!
//! # Parameters
//!
//! With `eps = tolerance/10`: `P = ceil(2 ln(1/eps)/pi)` makes the trapezoid error `eps`;
//! `eta = 2 xi^2 w^2 / ln(1/eps)` makes the truncation error `eps`; the grid is the
//! smallest FFT-friendly even `M >= k_c L / pi` per axis. A grid given explicitly below that
//! is refused ([`super::PeriodicError::GridTooCoarse`]).

use nalgebra::Vector3;
use rayon::prelude::*;
use rustfft::num_complex::Complex;
use std::f64::consts::PI;

use super::cell::PeriodicCell;
use super::fft3::Fft3;
use super::kernels::wave_weights;
use super::parameters::EwaldParameters;
use super::PeriodicError;
use crate::tensor::FT_DOF;

/// Grid parameters of the spectral Ewald sum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridParameters {
    /// Grid points per axis.
    pub grid: [usize; 3],
    /// Window support: grid points per axis per sphere.
    pub support: usize,
    /// Gaussian shape parameter `eta` (in `(0, 1)`).
    pub eta: f64,
}

/// Most points of a PME grid (2^27: one real grid per component is 1 GiB, the six of
/// the F/T spread 6 GiB); larger grids are refused before any allocation.
pub const MAX_GRID_POINTS: usize = 1 << 27;

/// The smallest grid that resolves `k_c` along each axis: `pi M / L >= k_c`.
pub fn needed_grid(cell: &PeriodicCell, wave_cutoff: f64) -> [usize; 3] {
    std::array::from_fn(|k| (wave_cutoff * cell.sides()[k] / PI).ceil().max(4.0) as usize)
}

/// Grid parameters for `ewald` (its `k_c` and tolerance `tolerance`), with the grid
/// `grid` per axis if given (refused when it under-resolves `k_c`).
pub fn choose_grid(
    cell: &PeriodicCell,
    ewald: &EwaldParameters,
    tolerance: f64,
    grid: Option<usize>,
) -> Result<GridParameters, PeriodicError> {
    let log = (10.0 / tolerance).ln();
    let support = ((2.0 * log / PI).ceil() as usize).max(4);
    let needed = needed_grid(cell, ewald.wave_cutoff);
    let grid: [usize; 3] = match grid {
        Some(m) => {
            if let Some(&worst) = needed.iter().filter(|&&n| m < n).max() {
                return Err(PeriodicError::GridTooCoarse {
                    grid: m,
                    needed: worst,
                });
            }
            [m; 3]
        }
        // A window must not wrap around the grid more than once.
        None => needed.map(|n| fft_friendly(n.max(support))),
    };
    let points = grid.iter().try_fold(1usize, |p, &m| p.checked_mul(m));
    if points.is_none_or(|p| p > MAX_GRID_POINTS) {
        return Err(PeriodicError::GridTooLarge {
            grid,
            limit: MAX_GRID_POINTS,
        });
    }
    let h = (0..3)
        .map(|k| cell.sides()[k] / grid[k] as f64)
        .fold(0.0, f64::max);
    let w = 0.5 * support as f64 * h;
    let eta = 2.0 * (ewald.xi * w).powi(2) / log;
    if eta >= 1.0 {
        // The window is wider than the Ewald Gaussian itself: refine the grid.
        return Err(PeriodicError::GridTooCoarse {
            grid: grid[0],
            needed: needed.iter().copied().max().unwrap_or(4),
        });
    }
    Ok(GridParameters { grid, support, eta })
}

/// The smallest even `2^a 3^b 5^c >= n`.
fn fft_friendly(n: usize) -> usize {
    (n.max(4)..)
        .find(|&m| {
            let mut r = m;
            for p in [2, 3, 5] {
                while r % p == 0 {
                    r /= p;
                }
            }
            r == 1 && m % 2 == 0
        })
        .expect("a 5-smooth number exists above any n")
}

/// The wave-space operator for one cell and parameter set.
pub struct SpectralEwald {
    cell: PeriodicCell,
    xi: f64,
    params: GridParameters,
    fft: Fft3,
}

/// Grid indices and 1-D window values of one sphere along one axis.
struct Stencil {
    /// Grid index of every window point along the axis, wrapped into the grid.
    indices: Vec<usize>,
    weights: Vec<f64>,
}

impl SpectralEwald {
    /// Plans the FFTs.
    pub fn new(cell: PeriodicCell, xi: f64, params: GridParameters) -> Self {
        Self {
            cell,
            xi,
            params,
            fft: Fft3::new(params.grid),
        }
    }

    /// The grid parameters.
    pub fn parameters(&self) -> GridParameters {
        self.params
    }

    fn stencil(&self, x: f64, axis: usize) -> Stencil {
        let m = self.params.grid[axis];
        let h = self.cell.sides()[axis] / m as f64;
        let p = self.params.support;
        let start = (x / h - 0.5 * p as f64).floor() as i64 + 1;
        let a = 2.0 * self.xi * self.xi / self.params.eta;
        let norm = (a / PI).sqrt();
        let weights = (0..p)
            .map(|q| {
                let d = (start + q as i64) as f64 * h - x;
                norm * (-a * d * d).exp()
            })
            .collect();
        let indices = (0..p)
            .map(|q| (start + q as i64).rem_euclid(m as i64) as usize)
            .collect();
        Stencil { indices, weights }
    }

    fn stencils(&self, x: &Vector3<f64>) -> [Stencil; 3] {
        let w = self.cell.wrap(x);
        std::array::from_fn(|k| self.stencil(w[k], k))
    }

    /// Visits the window of a sphere as contiguous runs along the last axis:
    /// `(grid index of the run's first point, the run's last-axis weights, the product of
    /// the other two axes' weights)`. A run breaks only where the window wraps around the
    /// grid, so there are one or two per row, and the caller's loop over a run is a plain
    /// slice loop.
    fn for_window_runs(&self, s: &[Stencil; 3], mut visit: impl FnMut(usize, &[f64], f64)) {
        let [_, m1, m2] = self.params.grid;
        let (k0, weights) = (s[2].indices[0], &s[2].weights);
        let split = weights.len().min(m2 - k0);
        let (head, tail) = weights.split_at(split);
        for (i, wa) in s[0].indices.iter().zip(&s[0].weights) {
            for (j, wb) in s[1].indices.iter().zip(&s[1].weights) {
                let row = (i * m1 + j) * m2;
                visit(row + k0, head, wa * wb);
                if !tail.is_empty() {
                    visit(row, tail, wa * wb);
                }
            }
        }
    }

    /// `out = M_wave f` for grand vectors of 6 entries per sphere at `positions`.
    ///
    /// Spheres are visited in the order of their window's first grid point, so that
    /// successive windows overlap in memory (on a 120^3 grid this is what keeps spreading
    /// and gathering in cache).
    pub fn apply(&self, positions: &[Vector3<f64>], f: &[f64], out: &mut [f64]) {
        let [m0, m1, m2] = self.params.grid;
        let cells = m0 * m1 * m2;
        let stencils: Vec<[Stencil; 3]> = positions.iter().map(|x| self.stencils(x)).collect();
        let mut order: Vec<usize> = (0..positions.len()).collect();
        order.sort_by_key(|&j| {
            let s = &stencils[j];
            (s[0].indices[0] * m1 + s[1].indices[0]) * m2 + s[2].indices[0]
        });
        // Spread: one grid per component, in parallel over components.
        let mut grids: Vec<Vec<f64>> = (0..FT_DOF)
            .into_par_iter()
            .map(|comp| {
                let mut grid = vec![0.0; cells];
                for &j in &order {
                    let q = f[j * FT_DOF + comp];
                    self.for_window_runs(&stencils[j], |at, weights, wab| {
                        let run = &mut grid[at..at + weights.len()];
                        for (g, wc) in run.iter_mut().zip(weights) {
                            *g += wab * wc * q;
                        }
                    });
                }
                grid
            })
            .collect();
        let mut spectra: Vec<Vec<Complex<f64>>> = grids
            .iter_mut()
            .map(|g| {
                let mut s = vec![Complex::new(0.0, 0.0); self.fft.complex_len()];
                self.fft.forward(g, &mut s);
                s
            })
            .collect();
        self.multiply(&mut spectra);
        for (g, s) in grids.iter_mut().zip(spectra.iter_mut()) {
            self.fft.inverse(s, g);
        }
        // Gather, in window order, then put back in sphere order.
        let gathered: Vec<[f64; FT_DOF]> = order
            .par_iter()
            .map(|&j| {
                let mut acc = [0.0; FT_DOF];
                self.for_window_runs(&stencils[j], |at, weights, wab| {
                    let runs: [&[f64]; FT_DOF] =
                        std::array::from_fn(|comp| &grids[comp][at..at + weights.len()]);
                    for (c, wc) in weights.iter().enumerate() {
                        let w = wab * wc;
                        for (a, run) in acc.iter_mut().zip(&runs) {
                            *a += w * run[c];
                        }
                    }
                });
                acc
            })
            .collect();
        for (&j, acc) in order.iter().zip(&gathered) {
            out[j * FT_DOF..(j + 1) * FT_DOF].copy_from_slice(acc);
        }
    }

    /// Applies the deconvolved wave-space weights to the six spectra in place (kernels
    /// module: `U = w_UF (I - k^k^) S_F + w_UO i k x S_T`,
    /// `Omega = w_UO i k x S_F + w_OT (I - k^k^) S_T`).
    fn multiply(&self, spectra: &mut [Vec<Complex<f64>>]) {
        let [m0, m1, m2] = self.params.grid;
        let h2 = self.fft.half();
        let sides = self.cell.sides();
        let volume = self.cell.volume();
        let cell_volume = volume / (m0 * m1 * m2) as f64;
        let scale = cell_volume * cell_volume;
        let deconvolve = self.params.eta / (4.0 * self.xi * self.xi);
        let freq = |i: usize, m: usize| -> Option<f64> {
            if m % 2 == 0 && i == m / 2 {
                None
            } else if i <= m / 2 {
                Some(i as f64)
            } else {
                Some(i as f64 - m as f64)
            }
        };
        let two_pi = 2.0 * PI;
        for i in 0..m0 {
            for j in 0..m1 {
                for k in 0..h2 {
                    let idx = (i * m1 + j) * h2 + k;
                    let (Some(fi), Some(fj), Some(fk)) = (freq(i, m0), freq(j, m1), freq(k, m2))
                    else {
                        spectra
                            .iter_mut()
                            .for_each(|s| s[idx] = Complex::new(0.0, 0.0));
                        continue;
                    };
                    let kv = [
                        two_pi * fi / sides[0],
                        two_pi * fj / sides[1],
                        two_pi * fk / sides[2],
                    ];
                    let k2 = kv.iter().map(|v| v * v).sum::<f64>();
                    if k2 == 0.0 {
                        spectra
                            .iter_mut()
                            .for_each(|s| s[idx] = Complex::new(0.0, 0.0));
                        continue;
                    }
                    let factor = scale * (deconvolve * k2).exp();
                    let [w_uf, w_uo, w_ot] = wave_weights(k2, self.xi, volume).map(|w| w * factor);
                    let sf: [Complex<f64>; 3] = std::array::from_fn(|c| spectra[c][idx]);
                    let st: [Complex<f64>; 3] = std::array::from_fn(|c| spectra[3 + c][idx]);
                    let project = |v: &[Complex<f64>; 3]| -> [Complex<f64>; 3] {
                        let dot = (v[0] * kv[0] + v[1] * kv[1] + v[2] * kv[2]) / k2;
                        std::array::from_fn(|c| v[c] - dot * kv[c])
                    };
                    // i (k x v)
                    let curl = |v: &[Complex<f64>; 3]| -> [Complex<f64>; 3] {
                        let c = [
                            v[2] * kv[1] - v[1] * kv[2],
                            v[0] * kv[2] - v[2] * kv[0],
                            v[1] * kv[0] - v[0] * kv[1],
                        ];
                        c.map(|z| Complex::new(-z.im, z.re))
                    };
                    let (pf, pt, cf, ct) = (project(&sf), project(&st), curl(&sf), curl(&st));
                    for c in 0..3 {
                        spectra[c][idx] = pf[c] * w_uf + ct[c] * w_uo;
                        spectra[3 + c][idx] = cf[c] * w_uo + pt[c] * w_ot;
                    }
                }
            }
        }
    }
}
