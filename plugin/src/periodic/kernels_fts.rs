//! Ewald-split kernels of the periodic grand mobility with stresslets (F/T/S truncation):
//! the stresslet/strain couplings `U <- S`, `Omega <- S`, `E <- F`, `E <- T`, `E <- S` in
//! real and wave space, and their self-interaction. The F/T blocks are those of
//! [`super::kernels`], unchanged.
//!
//! # Derivation (units `a = 1`, `6 pi eta = 1`, `c = 1/(8 pi eta) = 3/4`)
//!
//! Every free-space block of [`crate::mobility::pair_tensors`] (Durlofsky, Brady & Bossis
//! 1987 section 2; Binder 2012 thesis eqs. 3.24-3.28) is a constant-coefficient derivative
//! operator applied to the biharmonic generator `r`, with the Oseen tensor
//! `J = (I lap - grad grad) r`: the stresslet slot `Sig = -S` of the source sphere makes the
//! field `u_p = -c (1 + lap/10) d_n J_pm Sig_mn`, the receiver reads it with the Faxén laws
//! `U = (1 + lap/6) u`, `Omega = (1/2) curl u`, `E_l = (1 + lap/10) B_l : grad u`. The
//! periodic sum applies the same operators to the split generator of Hasimoto (1959) /
//! Beenakker (1986, J. Chem. Phys. 85:1581, eqs. 4-8) used by [`super::kernels`]: a wave
//! part with Fourier transform `-8 pi phi(k)/k^4`,
//! `phi = (1 + k^2/(4 xi^2)) exp(-k^2/(4 xi^2))`, and a real part `rho` with
//! `d rho/dr = erfc(xi r)`. As for the F/T blocks, operator products are reduced by
//! dropping the terms whose unsplit Fourier form is a polynomial in `k`: those are
//! derivatives of `delta` at the lattice points, nil between non-overlapping spheres
//! (in free space, the terms `lap^2 J = 0`); dropping them in *both* parts keeps the total
//! independent of `xi`. The kept operators are
//!
//! ```text
//! U <- Sig  : -(1 + (4/15) lap) d_n J_pm            [(1 - k^2/6)(1 - k^2/10) -> 1 - 4k^2/15]
//! Om <- Sig : -(1/2) eps_pqm d_q d_n lap r           [the lap/10 acts on a harmonic: dropped]
//! E <- Sig  : -B_pq d_q d_n (1 + lap/5) J_pm          [(1 - k^2/10)^2 -> 1 - k^2/5]
//! E <- F = -(U <- Sig)^T,  E <- T = (Om <- Sig)^T    (M_ji(-r) = M_ij(r)^T)
//! ```
//!
//! # Real space
//!
//! With `L_0 = rho`, `L_1 = lap rho = 2 erfc(xi r)/r - 2 xi exp(-xi^2 r^2)/sqrt(pi)`,
//! `L_2 = lap L_1 = (20 xi^3 - 8 xi^5 r^2) exp(-xi^2 r^2)/sqrt(pi)` and `D = (1/r) d/dr`,
//! the derivatives of a radial `f` are
//!
//! ```text
//! d_i f    = x_i Df
//! d_ij f   = delta_ij Df + x_i x_j D^2 f
//! d_ijk f  = (delta_ij x_k + 2 perms) D^2 f + x_i x_j x_k D^3 f
//! d_ijkl f = (delta delta, 3 terms) D^2 f + (delta x x, 6 terms) D^3 f + x x x x D^4 f
//! ```
//!
//! Contracting with the symmetric traceless basis tensors `B_k`
//! ([`crate::tensor::STRESSLET_BASIS`]), with `e = r/|r|`, `be_k = B_k e`, `q_k = e.B_k.e`,
//! `w_k = e x be_k`, `P_n = L_n + (4/15) L_(n+1)`, `M_n = L_n + (1/5) L_(n+1)`:
//!
//! ```text
//! U <- Sig_k   : c [u_q q_k e + u_b be_k],      u_q = r^3 D^3 P_0,  u_b = r (2 D^2 P_0 - D P_1)
//! Om <- Sig_k  : c h w_k,                        h = -(1/2) r^2 D^2 L_1
//! E_l <- Sig_k : c [m_d delta_lk + m_b be_l.be_k + m_q q_l q_k],
//!                m_d = 2 D^2 M_0 - D M_1,  m_b = r^2 (4 D^3 M_0 - D^2 M_1),  m_q = r^4 D^4 M_0
//! ```
//!
//! which evaluate (symbolically, sympy: `docs/derivations/periodic_fts_kernels.py`;
//! `g = erfc(xi r)`, `E = exp(-xi^2 r^2)/sqrt(pi)`) to
//!
//! ```text
//! u_q = (3/r^2 - 8/r^4) g + (64 xi^7 r^3/15 - 64 xi^5 r/15 + 4 xi^3 r - 32 xi^3/(3r)
//!       + 6 xi/r - 16 xi/r^3) E
//! u_b = (16/(5 r^4)) g + (-64 xi^7 r^3/15 + 32 xi^5 r/3 - 4 xi^3 r + 64 xi^3/(15 r)
//!       + 32 xi/(5 r^3)) E
//! h   = -(3/r^3) g + (4 xi^5 r^2 - 4 xi^3 - 6 xi/r^2) E
//! m_d = (12/(5 r^5)) g + (-16 xi^7 r^2/5 + 8 xi^5 - 4 xi^3 + 16 xi^3/(5 r^2) + 24 xi/(5 r^4)) E
//! m_b = (6/r^3 - 24/r^5) g + (32 xi^9 r^4/5 - 16 xi^7 r^2 + 8 xi^5 r^2 - 64 xi^5/5 + 8 xi^3
//!       - 32 xi^3/r^2 + 12 xi/r^2 - 48 xi/r^4) E
//! m_q = (-15/r^3 + 42/r^5) g + (-32 xi^9 r^4/5 + 32 xi^7 r^2/5 - 8 xi^5 r^2 + 112 xi^5/5
//!       - 20 xi^3 + 56 xi^3/r^2 - 30 xi/r^2 + 84 xi/r^4) E
//! ```
//!
//! At `xi = 0` (`g = 1`, `E = 0`) these are exactly the free-space functions of
//! [`crate::mobility::pair_tensors`] (`3c(1/r^2 - 8/(3r^4))`, `3c (16/15)/r^4`, `-3c/r^3`,
//! `3c (4/5)/r^5`, `3c(2/r^3 - 8/r^5)`, `3c(-5/r^3 + 14/r^5)`). The same script reproduces
//! the F/T functions of [`super::kernels`] from `(1 + lap/3) J`.
//!
//! # Wave space
//!
//! With `d_n -> i k_n`, `J^(k) = 8 pi phi (I - k^ k^)/k^2`, `v_k = B_k k^`,
//! `s_k = k^.B_k.k^`, and `k` and `-k` taken together (`2 cos k.r` for even weights,
//! `+-2 sin k.r` for odd ones), the wave sums over `k != 0` are (`V` the cell volume)
//!
//! ```text
//! U <- Sig_k   :  (c/V) 8 pi (1 - 4k^2/15) phi / k  (v_k - k^ s_k)  sin(k.r)
//! E_l <- F     : -(c/V) 8 pi (1 - 4k^2/15) phi / k  (v_l - k^ s_l)^T sin(k.r)
//! Om <- Sig_k  :  (c/V) 4 pi phi  (k^ x v_k)  cos(k.r)        (E_l <- T: its transpose)
//! E_l <- Sig_k :  (c/V) 8 pi (1 - k^2/5) phi  (v_l.v_k - s_l s_k)  cos(k.r)
//! ```
//!
//! # Self-interaction
//!
//! The wave part at `r = 0` is removed from a sphere's own block (the lattice sum excludes
//! the sphere itself). The odd blocks (`U <- Sig`, `E <- F`) vanish there; so does
//! `Om <- Sig` (the direction average of `k^_q k^_n` is `delta_qn/3`, and `eps_pqm B_mq = 0`).
//! For `E <- Sig` the direction average of `v_l.v_k - s_l s_k` is
//! `(1/3 - 2/15) delta_lk = delta_lk/5`, so the self term is
//!
//! ```text
//! c (1/5) (4 pi/(2 pi)^3) int_0^inf k^2 8 pi (1 - k^2/5) phi dk
//!   = c (4 xi^3 - 168 xi^5/25)/sqrt(pi)  delta_lk          ([`wave_self_strain`])
//! ```
//!
//! The choice of the `k = 0` term (left out) sets the frame: the cell average of the
//! disturbance velocity and of its rate of strain vanish (the integral of `grad u` over a
//! periodic cell is zero), so `E_inf` is the mean rate of strain of the whole suspension,
//! spheres included.

use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

use super::kernels::{add_real_ft, cross_left, wave_weights};
use crate::mobility::{BlockFt, BlockFts};
use crate::tensor::{FT_DOF, STRESSLET_BASIS};
use libm::erfc;

/// `1/(8 pi eta)` with `6 pi eta = 1`.
const C: f64 = 0.75;

/// A radial function `erfc(xi r) sum c r^p + (exp(-xi^2 r^2)/sqrt(pi)) sum c xi^m r^p`:
/// `erfc` terms `(c, p)`, Gaussian terms `(c, m, p)`.
struct Radial {
    erfc: &'static [(f64, i32)],
    gauss: &'static [(f64, i32, i32)],
}

impl Radial {
    /// Value at `r` (`absolute`: every term in absolute value, for envelopes).
    fn eval(&self, r: f64, xi: f64, absolute: bool) -> f64 {
        let sign = |v: f64| if absolute { v.abs() } else { v };
        let g = erfc(xi * r);
        let e = (-(xi * r).powi(2)).exp() / PI.sqrt();
        let a: f64 = self.erfc.iter().map(|&(c, p)| sign(c * r.powi(p))).sum();
        let b: f64 = self
            .gauss
            .iter()
            .map(|&(c, m, p)| sign(c * xi.powi(m) * r.powi(p)))
            .sum();
        g * a + e * b
    }
}

/// The six real-space functions of the module documentation, in the order
/// `u_q, u_b, h, m_d, m_b, m_q`.
const REAL: [Radial; 6] = [
    Radial {
        erfc: &[(3.0, -2), (-8.0, -4)],
        gauss: &[
            (64.0 / 15.0, 7, 3),
            (-64.0 / 15.0, 5, 1),
            (4.0, 3, 1),
            (-32.0 / 3.0, 3, -1),
            (6.0, 1, -1),
            (-16.0, 1, -3),
        ],
    },
    Radial {
        erfc: &[(16.0 / 5.0, -4)],
        gauss: &[
            (-64.0 / 15.0, 7, 3),
            (32.0 / 3.0, 5, 1),
            (-4.0, 3, 1),
            (64.0 / 15.0, 3, -1),
            (32.0 / 5.0, 1, -3),
        ],
    },
    Radial {
        erfc: &[(-3.0, -3)],
        gauss: &[(4.0, 5, 2), (-4.0, 3, 0), (-6.0, 1, -2)],
    },
    Radial {
        erfc: &[(12.0 / 5.0, -5)],
        gauss: &[
            (-16.0 / 5.0, 7, 2),
            (8.0, 5, 0),
            (-4.0, 3, 0),
            (16.0 / 5.0, 3, -2),
            (24.0 / 5.0, 1, -4),
        ],
    },
    Radial {
        erfc: &[(6.0, -3), (-24.0, -5)],
        gauss: &[
            (32.0 / 5.0, 9, 4),
            (-16.0, 7, 2),
            (8.0, 5, 2),
            (-64.0 / 5.0, 5, 0),
            (8.0, 3, 0),
            (-32.0, 3, -2),
            (12.0, 1, -2),
            (-48.0, 1, -4),
        ],
    },
    Radial {
        erfc: &[(-15.0, -3), (42.0, -5)],
        gauss: &[
            (-32.0 / 5.0, 9, 4),
            (32.0 / 5.0, 7, 2),
            (-8.0, 5, 2),
            (112.0 / 5.0, 5, 0),
            (-20.0, 3, 0),
            (56.0, 3, -2),
            (-30.0, 1, -2),
            (84.0, 1, -4),
        ],
    },
];

/// The real-space functions `(u_q, u_b, h, m_d, m_b, m_q)` at distance `r > 0`.
pub fn real_radial_fts(r: f64, xi: f64) -> [f64; 6] {
    std::array::from_fn(|n| REAL[n].eval(r, xi, false))
}

/// Upper envelope of the stresslet/strain entries of a real-space block at distance `r`:
/// the largest of `c(|u_q| + |u_b|)`, `c|h|`, `c(|m_d| + |m_b| + |m_q|)`, every term in
/// absolute value (`|e_p|, |q_k|, |(be_k)_p|, |(w_k)_p|, |be_l.be_k| <= 1` because the
/// basis tensors have unit Frobenius norm).
pub fn real_envelope_fts(r: f64, xi: f64) -> f64 {
    let [uq, ub, h, md, mb, mq] = std::array::from_fn(|n| REAL[n].eval(r, xi, true));
    C * (uq + ub).max(h).max(md + mb + mq)
}

/// `B_k v` for the five basis tensors.
fn basis_times(v: &Vector3<f64>) -> [Vector3<f64>; 5] {
    std::array::from_fn(|k| {
        let b = &STRESSLET_BASIS[k];
        Vector3::from_fn(|p, _| b[p][0] * v.x + b[p][1] * v.y + b[p][2] * v.z)
    })
}

/// Adds the full real-space F/T/S block for the displacement `d = x_i - x_j + n`
/// (receiver minus source, one image) to `out`.
pub fn add_real_fts(d: &Vector3<f64>, xi: f64, out: &mut BlockFts) {
    let mut ft = BlockFt::zeros();
    add_real_ft(d, xi, &mut ft);
    let mut corner = out.fixed_view_mut::<FT_DOF, FT_DOF>(0, 0);
    corner += ft;
    let r = d.norm();
    let e = d / r;
    let [uq, ub, h, md, mb, mq] = real_radial_fts(r, xi);
    let be = basis_times(&e);
    let q: [f64; 5] = std::array::from_fn(|k| e.dot(&be[k]));
    for k in 0..5 {
        let w = e.cross(&be[k]);
        for p in 0..3 {
            let us = C * (uq * q[k] * e[p] + ub * be[k][p]);
            out[(p, FT_DOF + k)] += us;
            out[(FT_DOF + k, p)] -= us;
            out[(3 + p, FT_DOF + k)] += C * h * w[p];
            out[(FT_DOF + k, 3 + p)] += C * h * w[p];
        }
        for l in 0..5 {
            let id = if l == k { 1.0 } else { 0.0 };
            out[(FT_DOF + l, FT_DOF + k)] +=
                C * (md * id + mb * be[l].dot(&be[k]) + mq * q[l] * q[k]);
        }
    }
}

/// One wave vector's contribution to every block, `W_cos cos(k.r) + W_sin sin(k.r)`
/// (`r = x_i - x_j`), for `k` and `-k` together, `1/V` included: `(W_cos, W_sin)`.
/// `W_cos` is symmetric and `W_sin` antisymmetric, so `M_ji = M_ij^T`.
pub fn wave_matrices_fts(k: &Vector3<f64>, xi: f64, volume: f64) -> (BlockFts, BlockFts) {
    let k2 = k.norm_squared();
    let kn = k2.sqrt();
    let kh = k / kn;
    let [w_uf, w_uo, w_ot] = wave_weights(k2, xi, volume).map(|w| 2.0 * w);
    let phi = (1.0 + k2 / (4.0 * xi * xi)) * (-k2 / (4.0 * xi * xi)).exp();
    let w_us = 2.0 * C * 8.0 * PI * (1.0 - 4.0 * k2 / 15.0) * phi / (kn * volume);
    let w_os = 2.0 * C * 4.0 * PI * phi / volume;
    let w_es = 2.0 * C * 8.0 * PI * (1.0 - k2 / 5.0) * phi / volume;
    let mut wc = BlockFts::zeros();
    let mut ws = BlockFts::zeros();
    let transverse = Matrix3::identity() - kh * kh.transpose();
    let cross = cross_left(k) * (-w_uo);
    for p in 0..3 {
        for q in 0..3 {
            wc[(p, q)] = w_uf * transverse[(p, q)];
            wc[(3 + p, 3 + q)] = w_ot * transverse[(p, q)];
            ws[(p, 3 + q)] = cross[(p, q)];
            ws[(3 + p, q)] = cross[(p, q)];
        }
    }
    let v = basis_times(&kh);
    let s: [f64; 5] = std::array::from_fn(|k| kh.dot(&v[k]));
    for k in 0..5 {
        let t = v[k] - kh * s[k];
        let o = kh.cross(&v[k]);
        for p in 0..3 {
            ws[(p, FT_DOF + k)] = w_us * t[p];
            ws[(FT_DOF + k, p)] = -w_us * t[p];
            wc[(3 + p, FT_DOF + k)] = w_os * o[p];
            wc[(FT_DOF + k, 3 + p)] = w_os * o[p];
        }
        for l in 0..5 {
            wc[(FT_DOF + l, FT_DOF + k)] = w_es * (v[l].dot(&v[k]) - s[l] * s[k]);
        }
    }
    (wc, ws)
}

/// Upper envelope of the stresslet/strain entries contributed by one wave vector of length
/// `k`, times `V` (terms in absolute value; the direction factors are at most 1).
pub fn wave_envelope_fts(k: f64, xi: f64) -> f64 {
    let k2 = k * k;
    let phi = (1.0 + k2 / (4.0 * xi * xi)) * (-k2 / (4.0 * xi * xi)).exp();
    let us = 8.0 * PI * (1.0 + 4.0 * k2 / 15.0) * phi / k;
    let os = 4.0 * PI * phi;
    let es = 8.0 * PI * (1.0 + k2 / 5.0) * phi;
    C * us.max(os).max(es)
}

/// The wave part of `E <- Sig` at `r = 0`, the coefficient of `delta_lk`:
/// `c (4 xi^3 - 168 xi^5/25)/sqrt(pi)` (module documentation). The other stresslet/strain
/// blocks of the wave part vanish at `r = 0`.
pub fn wave_self_strain(xi: f64) -> f64 {
    C * (4.0 * xi.powi(3) - 168.0 * xi.powi(5) / 25.0) / PI.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mobility::pair_mobility_fts;
    use crate::tensor::FTS_DOF;

    #[test]
    fn real_blocks_tend_to_the_free_space_fts_blocks_as_xi_vanishes() {
        // At xi = 1e-12 the Gaussian terms are O(xi) ~ 1e-12 and erfc = 1 - O(xi): the real
        // block is the free-space block to rounding (entries are O(1)).
        for d in [
            Vector3::new(1.3, -2.2, 0.7),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(-0.4, 3.1, -5.5),
        ] {
            let mut block = BlockFts::zeros();
            add_real_fts(&d, 1e-12, &mut block);
            let free = pair_mobility_fts(&d);
            let diff = (block - free).abs().max();
            assert!(diff < 1e-11, "{d}: {diff:e}");
        }
    }

    #[test]
    fn the_real_envelope_bounds_every_stresslet_entry() {
        for (r, xi) in [(2.0, 0.3), (3.5, 0.5), (6.0, 0.8), (2.5, 1.2)] {
            let d = Vector3::new(0.3, -0.8, 0.52).normalize() * r;
            let mut block = BlockFts::zeros();
            add_real_fts(&d, xi, &mut block);
            let largest = block.view((0, FT_DOF), (FTS_DOF, 5)).abs().max();
            let envelope = real_envelope_fts(r, xi);
            assert!(largest <= envelope, "r {r} xi {xi}: {largest} > {envelope}");
        }
    }
}
