//! Wave-space part of the periodic mobility by spectral Ewald (Lindbo & Tornberg 2011,
//! J. Comput. Phys. 230:8744; J. Chem. Phys. 136:164111 for Stokes): the forces and
//! torques are spread to a uniform grid with a compact window, transformed by FFT,
//! multiplied by the wave-space weights of [`super::kernels`] divided by the window's
//! Fourier transform squared (deconvolution), transformed back and gathered with the same
//! window.
//!
//! # Window: the exponential of a semicircle
//!
//! Per axis `phi(x) = exp(beta (sqrt(1 - z^2) - 1))`, `z = x / w`, on `|x| < w = P h / 2`
//! (`P` grid points of spacing `h`), zero outside (Barnett, Magland & af Klinteberg 2019,
//! SIAM J. Sci. Comput. 41:C479, eq. 1.8), with their choice `P = ceil(log10(1/eps)) + 1`,
//! `beta = 2.3 P` (`eps = tolerance / 10`, the window's share). Its transform
//! `phi^(k) = w int_-1^1 phi(z) cos(k w z) dz` has no closed form and is tabulated once per
//! grid by Gauss-Legendre quadrature (`window_transform`). The grid resolves `k_c` and no
//! more (`pi M / L >= k_c`), as with the Gaussian window `exp(-2 xi^2 x^2 / eta)` of
//! Lindbo & Tornberg that this one replaced: a resolved wave number's aliased images
//! `k + 2 pi m / h` are damped by the window's transform and, near the grid's edge, by the
//! Ewald factor `exp(-k^2/(4 xi^2)) <= eps` itself. The window error then falls by about a
//! decade per point. Measured per mobility entry against a window eight points wider on
//! the same grid (1 000 spheres, `pme_tests.rs`): 0.17, 0.24, 0.01 and 0.02 of the
//! tolerance at 1e-4, 1e-6, 1e-8 and 1e-10 with 6, 8, 10 and 12 points, where the
//! Gaussian needed 8, 11, 14 and 17 points for 0.56, 1.6, 0.34 and 2.3 of it. Spreading
//! and gathering cost `P^3` per sphere and component: `(10/14)^3 = 0.36` of the Gaussian's
//! at the engine's tolerance 1e-8. A one-dimensional model of the sum that compares the
//! two windows is `docs/derivations/pme_window.py`. A grid given explicitly below `k_c` or
//! narrower than the window is refused ([`super::PeriodicError::GridTooCoarse`]).

use nalgebra::Vector3;
use rayon::prelude::*;
use rustfft::num_complex::Complex;
use std::f64::consts::PI;

use super::cell::PeriodicCell;
use super::fft3::Fft3;
use super::kernels::wave_weights;
use super::parameters::EwaldParameters;
use super::PeriodicError;
use crate::quadrature::gauss_legendre;
use crate::tensor::FT_DOF;

/// Grid parameters of the spectral Ewald sum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridParameters {
    /// Grid points per axis.
    pub grid: [usize; 3],
    /// Window support: grid points per axis per sphere (the window's shape is
    /// `beta = 2.3 P`, module doc).
    pub support: usize,
}

/// Most points of a PME grid (2^27: one real grid per component is 1 GiB, the six of
/// the F/T spread 6 GiB); larger grids are refused before any allocation.
pub const MAX_GRID_POINTS: usize = 1 << 27;

/// The window's shape parameter per window point, `beta / P` (module doc).
const BETA_PER_POINT: f64 = 2.3;

/// The smallest grid that resolves `k_c` along each axis: `pi M / L >= k_c`.
pub fn needed_grid(cell: &PeriodicCell, wave_cutoff: f64) -> [usize; 3] {
    std::array::from_fn(|k| (wave_cutoff * cell.sides()[k] / PI).ceil().max(4.0) as usize)
}

/// Grid parameters for `ewald` (its `k_c` and tolerance `tolerance`), with the grid
/// `grid` per axis if given (refused when it under-resolves `k_c` or is narrower than the
/// window).
pub fn choose_grid(
    cell: &PeriodicCell,
    ewald: &EwaldParameters,
    tolerance: f64,
    grid: Option<usize>,
) -> Result<GridParameters, PeriodicError> {
    let support = window_support(tolerance);
    let needed = needed_grid(cell, ewald.wave_cutoff).map(|n| n.max(support));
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
        None => needed.map(fft_friendly),
    };
    let points = grid.iter().try_fold(1usize, |p, &m| p.checked_mul(m));
    if points.is_none_or(|p| p > MAX_GRID_POINTS) {
        return Err(PeriodicError::GridTooLarge {
            grid,
            limit: MAX_GRID_POINTS,
        });
    }
    Ok(GridParameters { grid, support })
}

/// Window points per axis for the Ewald tolerance `tolerance`: `ceil(log10(1/eps)) + 1`
/// with `eps = tolerance / 10`, at least 4 (module doc). The `1e-9` keeps a tolerance that
/// is a power of ten from rounding up a point.
fn window_support(tolerance: f64) -> usize {
    (((10.0 / tolerance).log10() - 1e-9).ceil() as usize + 1).max(4)
}

/// The shape parameter `beta` of the window of `support` points.
fn window_beta(support: usize) -> f64 {
    BETA_PER_POINT * support as f64
}

/// The window of shape `beta` at `z = x / w` (module doc).
fn window(beta: f64, z: f64) -> f64 {
    match z.abs() < 1.0 {
        true => (beta * ((1.0 - z * z).sqrt() - 1.0)).exp(),
        false => 0.0,
    }
}

/// `phi^(k) = w int_-1^1 phi(z) cos(k w z) dz` of the window of half-width `w` at each
/// wave number of `wave_numbers`, by Gauss-Legendre quadrature with `4 P + 40` nodes (for
/// a wave number the grid resolves, `|k| <= pi / h`, the cosine has at most `P / 2`
/// periods over `[-1, 1]`).
fn window_transform(beta: f64, support: usize, w: f64, wave_numbers: &[f64]) -> Vec<f64> {
    let (z, weights) = gauss_legendre(4 * support + 40);
    let values: Vec<f64> = z.iter().map(|&z| window(beta, z)).collect();
    wave_numbers
        .iter()
        .map(|&k| {
            w * z
                .iter()
                .zip(&weights)
                .zip(&values)
                .map(|((z, q), v)| q * v * (k * w * z).cos())
                .sum::<f64>()
        })
        .collect()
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
    /// Per axis and grid index, `1 / phi^(k)^2` at that index's wave number.
    deconvolution: [Vec<f64>; 3],
}

/// Grid indices and 1-D window values of one sphere along one axis.
struct Stencil {
    /// Grid index of every window point along the axis, wrapped into the grid.
    indices: Vec<usize>,
    weights: Vec<f64>,
}

impl SpectralEwald {
    /// Plans the FFTs and tabulates the deconvolution.
    pub fn new(cell: PeriodicCell, xi: f64, params: GridParameters) -> Self {
        let deconvolution = std::array::from_fn(|axis| {
            let m = params.grid[axis];
            let side = cell.sides()[axis];
            let wave_numbers: Vec<f64> = (0..m)
                .map(|i| 2.0 * PI * frequency(i, m).unwrap_or(0.0) / side)
                .collect();
            let half_width = 0.5 * params.support as f64 * side / m as f64;
            window_transform(
                window_beta(params.support),
                params.support,
                half_width,
                &wave_numbers,
            )
            .into_iter()
            .map(|t| 1.0 / (t * t))
            .collect()
        });
        Self {
            cell,
            xi,
            params,
            fft: Fft3::new(params.grid),
            deconvolution,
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
        let (half_width, beta) = (0.5 * p as f64 * h, window_beta(p));
        let weights = (0..p)
            .map(|q| {
                let d = (start + q as i64) as f64 * h - x;
                window(beta, d / half_width)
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
        let [d0, d1, d2] = &self.deconvolution;
        let two_pi = 2.0 * PI;
        for i in 0..m0 {
            for j in 0..m1 {
                for k in 0..h2 {
                    let idx = (i * m1 + j) * h2 + k;
                    let (Some(fi), Some(fj), Some(fk)) =
                        (frequency(i, m0), frequency(j, m1), frequency(k, m2))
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
                    let factor = scale * d0[i] * d1[j] * d2[k];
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

/// The signed frequency of grid index `i` of `m` (`None` for the unpaired Nyquist index
/// of an even grid, which is dropped).
fn frequency(i: usize, m: usize) -> Option<f64> {
    if m % 2 == 0 && i == m / 2 {
        None
    } else if i <= m / 2 {
        Some(i as f64)
    } else {
        Some(i as f64 - m as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_window_support_follows_the_decades_of_the_tolerance() {
        // eps = tolerance / 10; P = log10(1/eps) + 1 for powers of ten, at least 4.
        for (tolerance, support) in [(1e-2, 4), (1e-4, 6), (1e-6, 8), (1e-8, 10), (3e-9, 11)] {
            assert_eq!(window_support(tolerance), support, "{tolerance:e}");
        }
    }

    #[test]
    fn the_window_transform_is_its_fourier_integral() {
        // beta = 0 is the box of half-width w: 2 sin(k w) / k exactly.
        let w = 1.7;
        let k = [0.3, 1.0, 2.5, 4.0];
        for (t, k) in window_transform(0.0, 10, w, &k).iter().zip(k) {
            let exact = 2.0 * (k * w).sin() / k;
            assert!(
                (t - exact).abs() < 1e-10 * exact.abs().max(1.0),
                "{k}: {t} {exact}"
            );
        }
        // The window of 10 points against a rule of 400 nodes, up to the grid's edge
        // (`k = pi / h`, `k w = 5 pi`), relative to `phi^(0)`.
        let (z, q) = gauss_legendre(400);
        let beta = 23.0;
        let edges = [0.0, 0.5, 1.5, 3.0, 5.0 * PI / w];
        let tabulated = window_transform(beta, 10, w, &edges);
        for (t, k) in tabulated.iter().zip(edges) {
            let fine: f64 = w * z
                .iter()
                .zip(&q)
                .map(|(z, q)| q * window(beta, *z) * (k * w * z).cos())
                .sum::<f64>();
            assert!((t - fine).abs() < 1e-12 * tabulated[0], "{k}: {t} {fine}");
            assert!(
                *t > 0.0,
                "the transform stays positive over the grid: {k}: {t}"
            );
        }
    }
}
