//! Galerkin blocks of the multipole rung: `M[p a][q b] = int_Sp int_Sq psi_a . K psi_b`,
//! kernel `K = (3/4)(I/r + r r^T/r^3)` (Oseen times `6 pi eta`).
//!
//! A pair block is built in the coaxial frame, where the source sphere lies at `R z`:
//! every entry is exactly `c0 R^-p + c2 R^-(p+2)` (each surface average of the biharmonic
//! kernel contributes the kernel and its Laplacian; `p = l + l' - 1`, one more when one of
//! the two functions is toroidal), with the coefficients of [`super::tables::COAXIAL`]. It
//! is then rotated to the lab frame, `M_lab = D M_coax D^T` with the block-diagonal
//! real-harmonic rotation `D` of a rotation taking `z` to the pair direction.

use super::basis::{self_coefficients, size, Kind};
use super::rotation::{rotation_to, HarmonicRotation, HarmonicTable};
use super::tables::{COAXIAL, MAX_ORDER};
use nalgebra::Vector3;
use std::sync::OnceLock;

/// The coaxial block at centre distance `r` (source at `r z`, receiver at the origin),
/// row-major `K x K`, `K = size(order)`.
pub fn coaxial_block(order: usize, r: f64, out: &mut [f64]) {
    let k = size(order);
    out[..k * k].fill(0.0);
    for &(row, col, p, c0, c2) in COAXIAL.iter() {
        let (row, col) = (row as usize, col as usize);
        if row < k && col < k {
            let inverse = r.powi(-i32::from(p));
            out[row * k + col] = inverse * (c0 + c2 / (r * r));
        }
    }
}

/// The self block of one sphere, row-major `K x K`: per degree and `m`, the 2x2
/// radial/poloidal block and the toroidal eigenvalue of [`self_coefficients`]. Made once
/// per order (every pair correction needs it).
pub fn self_block(order: usize) -> &'static [f64] {
    static BLOCKS: [OnceLock<Vec<f64>>; MAX_ORDER + 1] = [const { OnceLock::new() }; MAX_ORDER + 1];
    BLOCKS[order].get_or_init(|| build_self_block(order))
}

fn build_self_block(order: usize) -> Vec<f64> {
    let k = size(order);
    let mut out = vec![0.0; k * k];
    for l in 1..=order {
        let [aa, ab, bb, cc] = self_coefficients(l);
        for m in -(l as i32)..=l as i32 {
            let a = super::basis::index(l, Kind::Radial, m);
            let b = super::basis::index(l, Kind::Poloidal, m);
            let c = super::basis::index(l, Kind::Toroidal, m);
            out[a * k + a] = aa;
            out[a * k + b] = ab;
            out[b * k + a] = ab;
            out[b * k + b] = bb;
            out[c * k + c] = cc;
        }
    }
    out
}

/// Reusable buffers and the quadrature table for pair blocks of one order.
pub struct PairBlocks {
    order: usize,
    table: HarmonicTable,
    coaxial: Vec<f64>,
    half: Vec<f64>,
}

impl PairBlocks {
    /// Buffers for multipole order `order`.
    pub fn new(order: usize) -> Self {
        let k = size(order);
        Self {
            order,
            table: HarmonicTable::new(order),
            coaxial: vec![0.0; k * k],
            half: vec![0.0; k * k],
        }
    }

    /// The lab-frame block `M[receiver][source]` for `d = x_source - x_receiver`, written
    /// row-major to `out` (`K x K`).
    pub fn block(&mut self, d: &Vector3<f64>, out: &mut [f64]) {
        let order = self.order;
        let k = size(order);
        let r = d.norm();
        coaxial_block(order, r, &mut self.coaxial);
        let rotation = HarmonicRotation::new(&rotation_to(&(d / r)), &self.table);
        // half = M_coax D^T, then out = D half; D is block-diagonal over (l, kind).
        for (l, offset) in blocks(order) {
            let width = 2 * l + 1;
            let dl = rotation.block(l);
            for row in 0..k {
                let src = &self.coaxial[row * k + offset..row * k + offset + width];
                let dst = &mut self.half[row * k + offset..row * k + offset + width];
                for (j, value) in dst.iter_mut().enumerate() {
                    *value = (0..width).map(|mu| src[mu] * dl[j * width + mu]).sum();
                }
            }
        }
        for (l, offset) in blocks(order) {
            let width = 2 * l + 1;
            let dl = rotation.block(l);
            for i in 0..width {
                let target = &mut out[(offset + i) * k..(offset + i + 1) * k];
                target.fill(0.0);
                for mu in 0..width {
                    let factor = dl[i * width + mu];
                    let source = &self.half[(offset + mu) * k..(offset + mu + 1) * k];
                    for (t, s) in target.iter_mut().zip(source) {
                        *t += factor * s;
                    }
                }
            }
        }
    }
}

/// The diagonal blocks of `D`: `(l, first index)` for every degree and kind.
fn blocks(order: usize) -> impl Iterator<Item = (usize, usize)> {
    (1..=order).flat_map(|l| (0..3).map(move |kind| (l, 3 * (l * l - 1) + kind * (2 * l + 1))))
}
