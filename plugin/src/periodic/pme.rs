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
use std::sync::Mutex;

use super::cell::PeriodicCell;
use super::fft3::Fft3;
use super::kernels::screened_wave_weights;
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

/// The wave-space operator for one cell, parameter set and configuration: the spheres'
/// windows are evaluated once, the grids are allocated once and reused by every product.
pub struct SpectralEwald {
    cell: PeriodicCell,
    xi: f64,
    params: GridParameters,
    fft: Fft3,
    /// Per axis and grid index (`None` at an even grid's unpaired Nyquist index).
    axes: [Vec<Option<WaveAxis>>; 3],
    /// The spheres' windows, in spreading order ([`Self::new`]).
    windows: Windows,
    /// The sphere of each window.
    order: Vec<usize>,
    /// Grids and spectra of finished products, taken by the next (one set per product
    /// running at the same time).
    buffers: Mutex<Vec<Buffers>>,
}

/// One axis' share of a grid point's wave weights.
#[derive(Clone, Copy)]
struct WaveAxis {
    /// The wave number `k_a = 2 pi f / L_a`.
    wave_number: f64,
    /// `exp(-k_a^2 / (4 xi^2)) / phi^(k_a)^2`: the Ewald screen factors over the axes, as
    /// does the deconvolution.
    screened_deconvolution: f64,
}

/// A window along one axis: its first grid index (wrapped) and its `P` values.
type AxisWindow = (usize, Vec<f64>);

/// The spheres' windows in one contiguous store, read in order by every spread and gather:
/// window `w`'s first grid index along each axis (wrapped into the grid; the window's `P`
/// points follow it, wrapping at most once since the grid is at least `P` wide) and its
/// 1-D values, `P` per axis.
struct Windows {
    first: Vec<[usize; 3]>,
    /// `3 P` per window: axis 0, axis 1, axis 2.
    values: Vec<f64>,
}

/// The six real grids of one product and their spectra.
struct Buffers {
    grids: Vec<Vec<f64>>,
    spectra: Vec<Vec<Complex<f64>>>,
}

impl SpectralEwald {
    /// Plans the FFTs, tabulates the deconvolution and evaluates the windows of the spheres
    /// at `positions`.
    ///
    /// Spheres are spread and gathered in the order of their window's first grid point, so
    /// that successive windows overlap in memory (on a 120^3 grid this is what keeps
    /// spreading and gathering in cache).
    pub fn new(
        cell: PeriodicCell,
        xi: f64,
        params: GridParameters,
        positions: &[Vector3<f64>],
    ) -> Self {
        let axes = std::array::from_fn(|axis| {
            let m = params.grid[axis];
            let side = cell.sides()[axis];
            let frequencies: Vec<Option<f64>> = (0..m).map(|i| frequency(i, m)).collect();
            let wave_numbers: Vec<f64> = frequencies
                .iter()
                .map(|f| 2.0 * PI * f.unwrap_or(0.0) / side)
                .collect();
            let half_width = 0.5 * params.support as f64 * side / m as f64;
            let transform = window_transform(
                window_beta(params.support),
                params.support,
                half_width,
                &wave_numbers,
            );
            frequencies
                .iter()
                .zip(wave_numbers.iter().zip(transform))
                .map(|(f, (&k, t))| {
                    f.map(|_| WaveAxis {
                        wave_number: k,
                        screened_deconvolution: (-k * k / (4.0 * xi * xi)).exp() / (t * t),
                    })
                })
                .collect()
        });
        let mut wave = Self {
            cell,
            xi,
            params,
            fft: Fft3::new(params.grid),
            axes,
            windows: Windows {
                first: Vec::new(),
                values: Vec::new(),
            },
            order: Vec::new(),
            buffers: Mutex::new(Vec::new()),
        };
        let [_, m1, m2] = params.grid;
        let mut windows: Vec<(usize, [AxisWindow; 3])> = positions
            .iter()
            .map(|x| {
                let x = wave.cell.wrap(x);
                std::array::from_fn(|axis| wave.axis_window(x[axis], axis))
            })
            .enumerate()
            .collect();
        windows.sort_by_key(|(_, s)| (s[0].0 * m1 + s[1].0) * m2 + s[2].0);
        wave.order = windows.iter().map(|(sphere, _)| *sphere).collect();
        wave.windows = Windows {
            first: windows
                .iter()
                .map(|(_, s)| s.each_ref().map(|a| a.0))
                .collect(),
            values: windows
                .iter()
                .flat_map(|(_, s)| s.iter().flat_map(|a| a.1.iter().copied()))
                .collect(),
        };
        wave
    }

    /// The grid parameters.
    pub fn parameters(&self) -> GridParameters {
        self.params
    }

    /// The first grid index (wrapped) and the `P` window values along `axis` of a sphere
    /// at coordinate `x` (wrapped into the cell).
    fn axis_window(&self, x: f64, axis: usize) -> AxisWindow {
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
        (start.rem_euclid(m as i64) as usize, weights)
    }

    /// Visits window `window` (spreading order) as contiguous runs along the last axis:
    /// `(grid index of the run's first point, the run's last-axis weights, the product of
    /// the other two axes' weights)`. A run breaks only where the window wraps around the
    /// grid, so there are one or two per row, and the caller's loop over a run is a plain
    /// slice loop.
    fn for_window_runs(&self, window: usize, mut visit: impl FnMut(usize, &[f64], f64)) {
        let [m0, m1, m2] = self.params.grid;
        let p = self.params.support;
        let [i0, j0, k0] = self.windows.first[window];
        let values = &self.windows.values[3 * p * window..3 * p * (window + 1)];
        let (along0, rest) = values.split_at(p);
        let (along1, along2) = rest.split_at(p);
        let (head, tail) = along2.split_at(p.min(m2 - k0));
        let wrapped = |first: usize, q: usize, m: usize| match first + q {
            index if index >= m => index - m,
            index => index,
        };
        for (q, wa) in along0.iter().enumerate() {
            let i = wrapped(i0, q, m0);
            for (r, wb) in along1.iter().enumerate() {
                let row = (i * m1 + wrapped(j0, r, m1)) * m2;
                visit(row + k0, head, wa * wb);
                if !tail.is_empty() {
                    visit(row, tail, wa * wb);
                }
            }
        }
    }

    /// `out = M_wave f` for grand vectors of 6 entries per sphere (the configuration of
    /// [`Self::new`]).
    pub fn apply(&self, f: &[f64], out: &mut [f64]) {
        let mut buffers = self.take_buffers();
        let Buffers { grids, spectra } = &mut buffers;
        // Spread: one grid per component, in parallel over components.
        grids.par_iter_mut().enumerate().for_each(|(comp, grid)| {
            grid.fill(0.0);
            for (window, &j) in self.order.iter().enumerate() {
                let q = f[j * FT_DOF + comp];
                self.for_window_runs(window, |at, weights, wab| {
                    let run = &mut grid[at..at + weights.len()];
                    for (g, wc) in run.iter_mut().zip(weights) {
                        *g += wab * wc * q;
                    }
                });
            }
        });
        grids
            .par_iter_mut()
            .zip(spectra.par_iter_mut())
            .for_each(|(g, s)| self.fft.forward(g, s));
        self.multiply(spectra);
        grids
            .par_iter_mut()
            .zip(spectra.par_iter_mut())
            .for_each(|(g, s)| self.fft.inverse(s, g));
        // Gather, in window order, then put back in sphere order.
        let gathered: Vec<[f64; FT_DOF]> = (0..self.order.len())
            .into_par_iter()
            .map(|window| {
                let mut acc = [0.0; FT_DOF];
                self.for_window_runs(window, |at, weights, wab| {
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
        for (&j, acc) in self.order.iter().zip(&gathered) {
            out[j * FT_DOF..(j + 1) * FT_DOF].copy_from_slice(acc);
        }
        if let Ok(mut pool) = self.buffers.lock() {
            pool.push(buffers);
        }
    }

    /// The buffers of a finished product, or new ones when every set is in use.
    fn take_buffers(&self) -> Buffers {
        let reused = self.buffers.lock().ok().and_then(|mut pool| pool.pop());
        reused.unwrap_or_else(|| {
            let [m0, m1, m2] = self.params.grid;
            Buffers {
                grids: vec![vec![0.0; m0 * m1 * m2]; FT_DOF],
                spectra: vec![vec![Complex::new(0.0, 0.0); self.fft.complex_len()]; FT_DOF],
            }
        })
    }

    /// Applies the deconvolved wave-space weights to the six spectra in place (kernels
    /// module: `U = w_UF (I - k^k^) S_F + w_UO i k x S_T`,
    /// `Omega = w_UO i k x S_F + w_OT (I - k^k^) S_T`), in parallel over planes of the
    /// first axis.
    fn multiply(&self, spectra: &mut [Vec<Complex<f64>>]) {
        let [m0, m1, m2] = self.params.grid;
        let h2 = self.fft.half();
        let volume = self.cell.volume();
        let cell_volume = volume / (m0 * m1 * m2) as f64;
        let scale = cell_volume * cell_volume;
        let mut planes: Vec<_> = spectra.iter_mut().map(|s| s.chunks_mut(m1 * h2)).collect();
        let planes: Vec<[&mut [Complex<f64>]; FT_DOF]> = (0..m0)
            .map(|_| std::array::from_fn(|c| planes[c].next().expect("m0 planes")))
            .collect();
        let [a0, a1, a2] = &self.axes;
        planes.into_par_iter().zip(a0).for_each(|(mut plane, a)| {
            for (j, b) in a1.iter().enumerate() {
                for (k, c) in a2[..h2].iter().enumerate() {
                    let idx = j * h2 + k;
                    let (Some(a), Some(b), Some(c)) = (a, b, c) else {
                        plane
                            .iter_mut()
                            .for_each(|s| s[idx] = Complex::new(0.0, 0.0));
                        continue;
                    };
                    let kv = [a.wave_number, b.wave_number, c.wave_number];
                    let k2 = kv.iter().map(|v| v * v).sum::<f64>();
                    if k2 == 0.0 {
                        plane
                            .iter_mut()
                            .for_each(|s| s[idx] = Complex::new(0.0, 0.0));
                        continue;
                    }
                    let screened = scale
                        * a.screened_deconvolution
                        * b.screened_deconvolution
                        * c.screened_deconvolution;
                    let [w_uf, w_uo, w_ot] = screened_wave_weights(k2, self.xi, volume, screened);
                    let sf: [Complex<f64>; 3] = std::array::from_fn(|c| plane[c][idx]);
                    let st: [Complex<f64>; 3] = std::array::from_fn(|c| plane[3 + c][idx]);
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
                        plane[c][idx] = pf[c] * w_uf + ct[c] * w_uo;
                        plane[3 + c][idx] = cf[c] * w_uo + pt[c] * w_ot;
                    }
                }
            }
        });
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
