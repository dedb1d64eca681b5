//! The per-sphere basis of the multipole rung: orthonormal real vector spherical harmonics
//! on the unit sphere, for degrees `l = 1 ..= L` (Cichocki et al., J. Chem. Phys. 100, 3780
//! (1994): the induced force multipoles of order `l <= L`, three kinds each):
//!
//! ```text
//! A_lm = Y_lm n                                  radial
//! B_lm = grad_s Y_lm / sqrt(l (l + 1))           poloidal
//! C_lm = n x grad_s Y_lm / sqrt(l (l + 1))       toroidal
//! ```
//!
//! `Y_lm` are the real harmonics `N_lm Q_l^|m|(z) {sqrt2 Re (x + i y)^m, 1, sqrt2 Im (x + i y)^|m|}`
//! for `m > 0, m = 0, m < 0`, with `Q_l^m = P_l^m / (1 - z^2)^(m/2)` (no Condon-Shortley
//! phase) and `N_lm^2 = (2l + 1)/(4 pi) (l - |m|)!/(l + |m|)!`: the convention of
//! `docs/derivations/multipole_propagators.py`, which generated the pair tables.
//! Each kind transforms under rotations like `Y_lm` itself, so one real-harmonic rotation
//! matrix per degree rotates all three ([`super::rotation`]).

use std::f64::consts::PI;

/// The three kinds of vector harmonic, in their order inside a degree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `A_lm = Y_lm n`.
    Radial = 0,
    /// `B_lm`, the normalised surface gradient.
    Poloidal = 1,
    /// `C_lm`, the normalised surface curl.
    Toroidal = 2,
}

/// Unknowns per sphere at multipole order `order`: `3 L (L + 2)`.
pub const fn size(order: usize) -> usize {
    3 * order * (order + 2)
}

/// Position of `(l, kind, m)` in a sphere's vector: degree-major, then kind, then `m`.
pub const fn index(l: usize, kind: Kind, m: i32) -> usize {
    3 * (l * l - 1) + kind as usize * (2 * l + 1) + (m + l as i32) as usize
}

/// Position of `Y_lm` in the output of [`real_harmonics`]: `l^2 + l + m`.
#[cfg(test)]
pub const fn harmonic_index(l: usize, m: i32) -> usize {
    ((l * l + l) as i32 + m) as usize
}

/// The real spherical harmonics `Y_lm(n)` for `l = 0 ..= l_max` at the unit vector `n`,
/// written to `out[l^2 + l + m]` (`out.len() >= (l_max + 1)^2`).
pub fn real_harmonics(l_max: usize, n: [f64; 3], out: &mut [f64]) {
    let [x, y, z] = n;
    // (x + i y)^m = c + i s.
    let (mut c, mut s) = (1.0, 0.0);
    let mut double_factorial = 1.0; // (2m - 1)!!
    for m in 0..=l_max {
        if m > 0 {
            (c, s) = (c * x - s * y, c * y + s * x);
            double_factorial *= (2 * m - 1) as f64;
        }
        let mut q_prev = 0.0;
        let mut q = double_factorial; // Q_m^m
        for l in m..=l_max {
            if l > m {
                let next =
                    ((2 * l - 1) as f64 * z * q - (l + m - 1) as f64 * q_prev) / (l - m) as f64;
                (q_prev, q) = (q, next);
            }
            let norm = normalisation(l, m);
            let base = l * l + l;
            if m == 0 {
                out[base] = norm * q;
            } else {
                let scaled = std::f64::consts::SQRT_2 * norm * q;
                out[base + m] = scaled * c;
                out[base - m] = scaled * s;
            }
        }
    }
}

/// `N_lm = sqrt((2l + 1)/(4 pi) (l - m)!/(l + m)!)`.
fn normalisation(l: usize, m: usize) -> f64 {
    let ratio: f64 = ((l - m + 1)..=(l + m)).map(|k| k as f64).product();
    ((2 * l + 1) as f64 / (4.0 * PI) / ratio).sqrt()
}

/// The single-layer operator of one sphere (kernel `(3/4)(I/r + r r^T/r^3)`) in this basis:
/// for degree `l`, `(s_AA, s_AB, s_BB, s_CC)` with `q = (2l - 1)(2l + 1)(2l + 3)`:
///
/// ```text
/// s_AA = 12 pi l(l+1)/q,  s_AB = 18 pi sqrt(l(l+1))/q,  s_BB = 6 pi (2 l(l+1) + 3)/q,
/// s_CC = 6 pi/(2l + 1)
/// ```
///
/// (checked against quadrature of the weakly singular integral in the derivation script).
/// For `l = 1` the uniform density `e/(4 pi)` gives the uniform velocity `e` (Stokes' law,
/// `6 pi eta a = 1`) and `3/(8 pi) T x n` the rotation `(3/4) T x n`.
pub fn self_coefficients(l: usize) -> [f64; 4] {
    let q = ((2 * l - 1) * (2 * l + 1) * (2 * l + 3)) as f64;
    let ll = (l * (l + 1)) as f64;
    [
        12.0 * PI * ll / q,
        18.0 * PI * ll.sqrt() / q,
        6.0 * PI * (2.0 * ll + 3.0) / q,
        6.0 * PI / (2 * l + 1) as f64,
    ]
}

/// The rigid motion `U + Omega x n` of a sphere in the basis: `(basis index, F/T slot,
/// value)` with `<psi, U + Omega x n> = sum value * [U, Omega][slot]`. By the same
/// numbers the force and torque of a density are `[F, T][slot] = sum value * f[index]`
/// (`F . U + T . Omega = int f . (U + Omega x n) dS`). `e_x = sqrt(4 pi/3) (A_11 + sqrt2 B_11)`
/// and `e_x x n = -sqrt(8 pi/3) C_11`, likewise `y <-> m = -1`, `z <-> m = 0`.
pub fn rigid_coupling() -> [(usize, usize, f64); 9] {
    let radial = (4.0 * PI / 3.0).sqrt();
    let tangential = (8.0 * PI / 3.0).sqrt();
    let m_of_axis = [1, -1, 0];
    let mut out = [(0, 0, 0.0); 9];
    for (axis, &m) in m_of_axis.iter().enumerate() {
        out[3 * axis] = (index(1, Kind::Radial, m), axis, radial);
        out[3 * axis + 1] = (index(1, Kind::Poloidal, m), axis, tangential);
        out[3 * axis + 2] = (index(1, Kind::Toroidal, m), 3 + axis, -tangential);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::multipole::rotation::SphereRule;

    #[test]
    fn real_harmonics_are_orthonormal_under_an_exact_rule() {
        // A product rule exact for degree 2 l_max integrates Y_lm Y_l'm' exactly.
        let l_max = 5;
        let rule = SphereRule::new(2 * l_max);
        let count = (l_max + 1) * (l_max + 1);
        let mut gram = vec![0.0; count * count];
        let mut y = vec![0.0; count];
        for (n, w) in rule.points.iter().zip(&rule.weights) {
            real_harmonics(l_max, *n, &mut y);
            for a in 0..count {
                for b in 0..count {
                    gram[a * count + b] += w * y[a] * y[b];
                }
            }
        }
        for a in 0..count {
            for b in 0..count {
                let expected = if a == b { 1.0 } else { 0.0 };
                assert!((gram[a * count + b] - expected).abs() < 1e-13, "{a} {b}");
            }
        }
    }

    #[test]
    fn degree_one_harmonics_are_the_coordinates() {
        let n = [0.48, -0.6, 0.64];
        let mut y = [0.0; 4];
        real_harmonics(1, n, &mut y);
        let c = (3.0 / (4.0 * PI)).sqrt();
        assert!((y[harmonic_index(1, 1)] - c * n[0]).abs() < 1e-15);
        assert!((y[harmonic_index(1, -1)] - c * n[1]).abs() < 1e-15);
        assert!((y[harmonic_index(1, 0)] - c * n[2]).abs() < 1e-15);
    }

    #[test]
    fn the_self_operator_gives_stokes_law_and_rotation() {
        // S e = 4 pi e for a constant e: in the (A_1m, B_1m) block the vector (1, sqrt2)
        // is an eigenvector with eigenvalue 4 pi; rotation: s_CC = 2 pi at l = 1.
        let [aa, ab, bb, cc] = self_coefficients(1);
        let r2 = std::f64::consts::SQRT_2;
        assert!((aa + r2 * ab - 4.0 * PI).abs() < 1e-13);
        assert!((ab + r2 * bb - 4.0 * PI * r2).abs() < 1e-13);
        assert!((cc - 2.0 * PI).abs() < 1e-13);
    }
}
