//! Ewald-split kernels of the periodic Rotne-Prager-Yamakawa mobility in the force/torque
//! truncation: the real-space blocks (short-ranged, Gaussian decay) and the wave-space
//! weights (Fourier coefficients), with the self-interaction of the wave part.
//!
//! # Splitting (units `a = 1`, `6 pi eta = 1`, `c = 1/(8 pi eta) = 3/4`)
//!
//! Every F/T block is a derivative of the biharmonic `r` (the Oseen tensor is
//! `J = (I lap - grad grad) r`) or of the harmonic `1/r` (rotlet, `Omega <- T`). Following
//! Hasimoto (1959, J. Fluid Mech. 5:317) and Beenakker (1986, J. Chem. Phys. 85:1581,
//! eqs. 4-8), each generator is split into a wave part with Fourier transform
//!
//! ```text
//! r   -> -8 pi (1 + k^2/(4 xi^2)) exp(-k^2/(4 xi^2)) / k^4
//! 1/r ->  4 pi exp(-k^2/(4 xi^2)) / k^2
//! ```
//!
//! and a real part: with this choice `d/dr rho_real = erfc(xi r)` and
//! `psi_real = erfc(xi r)/r`, both decaying as `exp(-xi^2 r^2)`. (Beenakker's eq. 5 uses
//! a different screening of the same sums; the totals agree, the split does not.) With
//! `e = r/|r|`, `E = exp(-xi^2 r^2)`, `g = erfc(xi r)`, `sp = sqrt(pi)`, the real-space
//! blocks (derived symbolically from the generators, and checked against free space as
//! `xi -> 0` and by `xi`-independence of the total in the tests) are
//!
//! ```text
//! U <- F : c [A_I I + A_ee e e]
//!   A_I  = (1/r + 2/(3r^3)) g + (-8 r^2 xi^5/3 + 16 xi^3/3 - 2 xi + 4 xi/(3 r^2)) E/sp
//!   A_ee = (1/r - 2/r^3) g   + ( 8 r^2 xi^5/3 - 8 xi^3/3 + 2 xi - 4 xi/r^2) E/sp
//! U <- T = Omega <- F : c B [e]x   ([e]x v = e x v)
//!   B = -g/r^2 + (4 r^3 xi^7/3 - 14 r xi^5/3 + 2 r xi^3 - 2 xi/r) E/sp
//! Omega <- T : (c/2) [C_ee e e + C_I I]
//!   C_ee = 3 g/r^3 + (4 xi^3 + 6 xi/r^2) E/sp,  C_I = -g/r^3 - (4 xi^3 + 2 xi/r^2) E/sp
//! ```
//!
//! At `xi = 0` these are the free-space blocks of [`crate::mobility::pair_tensors`]. The
//! RPY Faxén operators `(1 + lap/6)` on source and receiver give `(1 - k^2/6)^2` in
//! Fourier space; its `k^4/36` part is supported on the lattice points only (it vanishes
//! between non-overlapping spheres), so the wave weights keep `(1 - k^2/3)` (as Beenakker
//! 1986 eq. 8). With `Th = exp(-k^2/(4 xi^2))` and the `k = 0` term left out (zero mean
//! velocity in the cell, the frame of Hasimoto and of Zick & Homsy 1982) the wave sums over
//! `k != 0` are
//!
//! ```text
//! U <- F :  (c/V) 8 pi (1 - k^2/3)(1 + k^2/(4xi^2)) Th / k^2  (I - k^ k^) cos(k.r)
//! U <- T = Omega <- F : -(c/V) 4 pi (1 - k^2/6)(1 + k^2/(4xi^2)) Th / k^2  [k]x sin(k.r)
//! Omega <- T : (c/V) 2 pi Th (I - k^ k^) cos(k.r)
//! ```
//!
//! The wave part is smooth at `r = 0`; its value there (the self-interaction the lattice
//! sum must not contain) is `c (4 xi/sp - 40 xi^3/(9 sp)) I` for `U <- F` and
//! `c (4 xi^3/(3 sp)) I` for `Omega <- T` ([`wave_self_ft`]).

use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

use crate::mobility::BlockFt;
use libm::erfc;

/// `1/(8 pi eta)` with `6 pi eta = 1`.
const C: f64 = 0.75;

/// The real-space radial functions `(A_I, A_ee, B, C_ee, C_I)` of the module documentation
/// at distance `r > 0` for splitting parameter `xi`.
pub fn real_radial(r: f64, xi: f64) -> [f64; 5] {
    let g = erfc(xi * r);
    let e = (-(xi * r).powi(2)).exp() / PI.sqrt();
    let (r2, r3) = (r * r, r * r * r);
    let (x3, x5, x7) = (xi.powi(3), xi.powi(5), xi.powi(7));
    let a_i = (1.0 / r + 2.0 / (3.0 * r3)) * g
        + (-8.0 * r2 * x5 / 3.0 + 16.0 * x3 / 3.0 - 2.0 * xi + 4.0 * xi / (3.0 * r2)) * e;
    let a_ee = (1.0 / r - 2.0 / r3) * g
        + (8.0 * r2 * x5 / 3.0 - 8.0 * x3 / 3.0 + 2.0 * xi - 4.0 * xi / r2) * e;
    let b = -g / r2 + (4.0 * r3 * x7 / 3.0 - 14.0 * r * x5 / 3.0 + 2.0 * r * x3 - 2.0 * xi / r) * e;
    let c_ee = 3.0 * g / r3 + (4.0 * x3 + 6.0 * xi / r2) * e;
    let c_i = -g / r3 - (4.0 * x3 + 2.0 * xi / r2) * e;
    [a_i, a_ee, b, c_ee, c_i]
}

/// Upper envelope of the real-space blocks' entries at distance `r`: the largest of
/// `c(|A_I| + |A_ee|)`, `c|B|`, `(c/2)(|C_ee| + |C_I|)` with every term taken in absolute
/// value (no cancellation assumed). Used by the error estimate.
pub fn real_envelope(r: f64, xi: f64) -> f64 {
    let g = erfc(xi * r);
    let e = (-(xi * r).powi(2)).exp() / PI.sqrt();
    let (r2, r3) = (r * r, r * r * r);
    let (x3, x5, x7) = (xi.powi(3), xi.powi(5), xi.powi(7));
    let a = (2.0 / r + 8.0 / (3.0 * r3)) * g
        + (16.0 * r2 * x5 / 3.0 + 8.0 * x3 + 4.0 * xi + 16.0 * xi / (3.0 * r2)) * e;
    let b = g / r2 + (4.0 * r3 * x7 / 3.0 + 14.0 * r * x5 / 3.0 + 2.0 * r * x3 + 2.0 * xi / r) * e;
    let c = 4.0 * g / r3 + (8.0 * x3 + 8.0 * xi / r2) * e;
    C * a.max(b).max(0.5 * c)
}

/// Adds the real-space block for the displacement `d = x_i - x_j + n` (receiver minus
/// source, one image) to `out`.
pub fn add_real_ft(d: &Vector3<f64>, xi: f64, out: &mut BlockFt) {
    RealPairFt::new(d, xi).add_to(out);
}

/// The real-space block of one image `d = x_i - x_j + n` in the form the module
/// documentation gives it: the direction `e = d/|d|` and five coefficients,
/// `[[uf_i I + uf_ee e e, rot [e]x], [rot [e]x, ot_i I + ot_ee e e]]` (64 bytes where the
/// `6 x 6` block takes 288). `M_ji = M_ij^T` is the same with `-rot`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealPairFt {
    e: [f64; 3],
    /// `c A_I`, `c A_ee` (`U <- F`).
    uf_i: f64,
    uf_ee: f64,
    /// `c B` (`U <- T` and `Omega <- F`).
    rot: f64,
    /// `(c/2) C_I`, `(c/2) C_ee` (`Omega <- T`).
    ot_i: f64,
    ot_ee: f64,
}

impl RealPairFt {
    /// The block of displacement `d` (receiver minus source) for splitting `xi`.
    pub fn new(d: &Vector3<f64>, xi: f64) -> Self {
        let r = d.norm();
        let [a_i, a_ee, b, c_ee, c_i] = real_radial(r, xi);
        Self {
            e: [d.x / r, d.y / r, d.z / r],
            uf_i: C * a_i,
            uf_ee: C * a_ee,
            rot: C * b,
            ot_i: 0.5 * C * c_i,
            ot_ee: 0.5 * C * c_ee,
        }
    }

    /// `[e_x, e_y, e_z, uf_i, uf_ee, rot, ot_i, ot_ee]`: the direction and the five
    /// coefficients; with `e` reversed they are those of `M_ji = M_ij^T`.
    pub fn coefficients(&self) -> [f64; 8] {
        let [x, y, z] = self.e;
        [
            x, y, z, self.uf_i, self.uf_ee, self.rot, self.ot_i, self.ot_ee,
        ]
    }

    /// `out += M_ij` as a `6 x 6` block.
    pub fn add_to(&self, out: &mut BlockFt) {
        let e = Vector3::from(self.e);
        let cross = cross_left(&e) * self.rot;
        for p in 0..3 {
            for q in 0..3 {
                let ee = e[p] * e[q];
                let id = if p == q { 1.0 } else { 0.0 };
                out[(p, q)] += self.uf_i * id + self.uf_ee * ee;
                out[(3 + p, 3 + q)] += self.ot_i * id + self.ot_ee * ee;
                out[(p, 3 + q)] += cross[(p, q)];
                out[(3 + p, q)] += cross[(p, q)];
            }
        }
    }
}

/// The matrix of `v -> e x v`.
pub fn cross_left(e: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -e.z, e.y, e.z, 0.0, -e.x, -e.y, e.x, 0.0)
}

/// Wave-space weights `(w_UF, w_UO, w_OT)` of one wave vector with `|k|^2 = k2`, including
/// the `1/V`: the sums are `w_UF (I - k^k^) cos`, `-w_UO [k]x sin`, `w_OT (I - k^k^) cos`.
pub fn wave_weights(k2: f64, xi: f64, volume: f64) -> [f64; 3] {
    screened_wave_weights(k2, xi, volume, (-k2 / (4.0 * xi * xi)).exp())
}

/// [`wave_weights`] times `scale`, given `screen = scale exp(-k^2 / (4 xi^2))`: on a grid
/// the screen is a product of one factor per axis, tabulated once.
pub fn screened_wave_weights(k2: f64, xi: f64, volume: f64, screen: f64) -> [f64; 3] {
    let hasimoto = (1.0 + k2 / (4.0 * xi * xi)) * screen / k2;
    [
        C * 8.0 * PI * (1.0 - k2 / 3.0) * hasimoto / volume,
        C * 4.0 * PI * (1.0 - k2 / 6.0) * hasimoto / volume,
        C * 2.0 * PI * screen / volume,
    ]
}

/// Upper envelope of the wave-space contribution of one wave vector of length `k` to any
/// block entry, times `V` (terms in absolute value).
pub fn wave_envelope(k: f64, xi: f64) -> f64 {
    let k2 = k * k;
    let screen = (-k2 / (4.0 * xi * xi)).exp();
    let hasimoto = (1.0 + k2 / (4.0 * xi * xi)) * screen / k2;
    let uf = 8.0 * PI * (1.0 + k2 / 3.0) * hasimoto;
    let uo = 4.0 * PI * (1.0 + k2 / 6.0) * hasimoto * k;
    let ot = 2.0 * PI * screen;
    C * uf.max(uo).max(ot)
}

/// The wave part at `r = 0`, `(U <- F, Omega <- T)` coefficients of `I`: what the wave sum
/// adds to a sphere's own block and the lattice sum must exclude.
pub fn wave_self_ft(xi: f64) -> (f64, f64) {
    let sp = PI.sqrt();
    (
        C * (4.0 * xi / sp - 40.0 * xi.powi(3) / (9.0 * sp)),
        C * 4.0 * xi.powi(3) / (3.0 * sp),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mobility::pair_mobility_ft;

    #[test]
    fn real_blocks_tend_to_free_space_as_xi_vanishes() {
        // xi -> 0 removes the wave part: the real block is the free-space RPY block.
        let d = Vector3::new(1.3, -2.2, 0.7);
        let mut block = BlockFt::zeros();
        add_real_ft(&d, 1e-9, &mut block);
        let free = pair_mobility_ft(&d);
        assert!((block - free).abs().max() < 1e-8, "{block}\n{free}");
    }
}
