#!/usr/bin/env python3
"""The PME window of plugin/src/periodic/pme.rs on a one-dimensional model of the sum.

Spectral Ewald computes the wave part u_i = (1/L) sum_k H(k) e^{ik x_i} sum_j q_j e^{-ik x_j},
H(k) = exp(-k^2 / (4 xi^2)), on a grid of M points that resolves k_c (pi M / L >= k_c,
H(k_c) = eps = tolerance / 10): spread q_j with a window phi, FFT, multiply by
H(k) / phi^(k)^2, inverse FFT, gather with phi. In three dimensions H and both windows
are products over the axes, so the one-dimensional error is a model of each axis's
share. This script compares, at the grid that resolves k_c and no more,

* the Gaussian of Lindbo & Tornberg (2011) the engine used before 2026-12-24:
  phi(x) = exp(-2 xi^2 x^2 / eta), eta = 2 xi^2 w^2 / ln(1/eps), w = P h / 2,
  P = ceil(2 ln(1/eps) / pi);
* the exponential of a semicircle (Barnett, Magland & af Klinteberg 2019):
  phi(x) = exp(beta (sqrt(1 - (x/w)^2) - 1)), beta = 2.3 P, P = ceil(log10(1/eps)) + 1,
  with phi^ by Gauss-Legendre quadrature,

against the direct sum over k. It prints, per tolerance and splitting parameter, the
largest error of u relative to the largest |u|, for each window at its own P and for the
semicircle at fewer points. Run: python3 docs/derivations/pme_window.py (numpy).
"""
import numpy as np
from numpy.polynomial.legendre import leggauss

L = 75.0  # box side (a): the 1 000-sphere cell of bench_periodic_steps
SPHERES = 60


def direct(x, q, xi):
    """The wave sum over every k with H(k) above 1e-30."""
    k_max = np.sqrt(4 * xi**2 * np.log(1e30))
    n = int(np.ceil(k_max * L / (2 * np.pi)))
    k = 2 * np.pi / L * np.arange(-n, n + 1)
    phases = np.exp(1j * np.outer(x, k))
    h = np.exp(-(k**2) / (4 * xi**2))
    return np.real(phases @ (h * (phases.conj().T @ q))) / L


def spectral(x, q, xi, m, support, window, transform):
    """Spread, FFT, deconvolve, inverse FFT, gather on m points with `support` points."""
    h = L / m
    starts = np.floor(x / h - 0.5 * support).astype(int) + 1
    grid = np.zeros(m)
    for start, xj, qj in zip(starts, x, q):
        idx = start + np.arange(support)
        np.add.at(grid, idx % m, qj * window(idx * h - xj))
    k = 2 * np.pi / L * np.fft.fftfreq(m, 1 / m)
    multiplier = np.exp(-(k**2) / (4 * xi**2)) / transform(k) ** 2 * h * h / L
    multiplier[m // 2] = 0.0  # the unpaired Nyquist index of an even grid
    u = np.fft.ifft(np.fft.fft(grid) * multiplier) * m
    out = np.empty(len(x))
    for i, (start, xi_) in enumerate(zip(starts, x)):
        idx = start + np.arange(support)
        out[i] = np.real(np.sum(u[idx % m] * window(idx * h - xi_)))
    return out


def gaussian(xi, eps, h, support):
    w = 0.5 * support * h
    eta = 2 * (xi * w) ** 2 / np.log(1 / eps)
    a = 2 * xi**2 / eta
    return (lambda d: np.exp(-a * d * d)), (
        lambda k: np.sqrt(np.pi / a) * np.exp(-eta * k**2 / (8 * xi**2))
    )


def semicircle(h, support, beta):
    w = 0.5 * support * h

    def window(d):
        z = d / w
        return np.where(np.abs(z) < 1, np.exp(beta * (np.sqrt(np.clip(1 - z * z, 0, 1)) - 1)), 0.0)

    nodes, weights = leggauss(4 * support + 40)
    values = window(nodes * w)

    def transform(k):
        return w * np.array([np.sum(weights * values * np.cos(kk * w * nodes)) for kk in k])

    return window, transform


def main():
    rng = np.random.default_rng(2026)
    x = rng.random(SPHERES) * L
    q = rng.standard_normal(SPHERES)
    print("tolerance  xi    grid  Gaussian P: error  |  semicircle P: error (and with fewer points)")
    for tolerance in [1e-4, 1e-6, 1e-8, 1e-10]:
        eps = tolerance / 10
        for xi in [0.15, 0.24, 0.4]:
            k_c = np.sqrt(4 * xi**2 * np.log(1 / eps))
            m = int(np.ceil(k_c * L / np.pi))
            m += m % 2
            h = L / m
            exact = direct(x, q, xi)
            scale = np.max(np.abs(exact))

            def error(window, transform, support):
                u = spectral(x, q, xi, m, support, window, transform)
                return np.max(np.abs(u - exact)) / scale

            p_gauss = int(np.ceil(2 * np.log(1 / eps) / np.pi))
            e_gauss = error(*gaussian(xi, eps, h, p_gauss), p_gauss)
            p_es = int(np.ceil(np.log10(1 / eps) - 1e-9)) + 1
            es = [
                (p, error(*semicircle(h, p, 2.3 * p), p)) for p in (p_es, p_es - 1, p_es - 2)
            ]
            cells = "  ".join(f"P={p}: {e:.1e}" for p, e in es)
            print(f"{tolerance:8.0e}  {xi:4.2f}  {m:4d}  P={p_gauss}: {e_gauss:.1e}  |  {cells}")


if __name__ == "__main__":
    main()
