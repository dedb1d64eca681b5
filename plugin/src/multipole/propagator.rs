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

/// One non-zero coaxial entry of an order, with the rotation block of its column:
/// `M_coax[row][offset + mu] = c0 R^-p + c2 R^-(p+2)`, degree `l`.
#[derive(Debug, Clone, Copy)]
struct CoaxialEntry {
    row: usize,
    offset: usize,
    mu: usize,
    l: usize,
    p: i32,
    c0: f64,
    c2: f64,
}

/// Reusable buffers, the quadrature table and the coaxial entries for pair blocks of one
/// order.
pub struct PairBlocks {
    order: usize,
    table: HarmonicTable,
    entries: Vec<CoaxialEntry>,
    half: Vec<f64>,
}

impl PairBlocks {
    /// Buffers for multipole order `order`.
    pub fn new(order: usize) -> Self {
        let k = size(order);
        let block_of: Vec<(usize, usize)> = blocks(order)
            .flat_map(|(l, offset)| (0..2 * l + 1).map(move |_| (l, offset)))
            .collect();
        let entries = COAXIAL
            .iter()
            .filter(|e| usize::from(e.0) < k && usize::from(e.1) < k)
            .map(|&(row, col, p, c0, c2)| {
                let (l, offset) = block_of[usize::from(col)];
                CoaxialEntry {
                    row: usize::from(row),
                    offset,
                    mu: usize::from(col) - offset,
                    l,
                    p: i32::from(p),
                    c0,
                    c2,
                }
            })
            .collect();
        Self {
            order,
            table: HarmonicTable::new(order),
            entries,
            half: vec![0.0; k * k],
        }
    }

    /// The lab-frame block `M[receiver][source]` for `d = x_source - x_receiver`, written
    /// row-major to `out` (`K x K`).
    pub fn block(&mut self, d: &Vector3<f64>, out: &mut [f64]) {
        let order = self.order;
        let k = size(order);
        let r = d.norm();
        let rotation = HarmonicRotation::new(&rotation_to(&(d / r)), &self.table);
        // half = M_coax D^T from the sparse coaxial entries, then out = D half; D is
        // block-diagonal over (l, kind).
        self.half.fill(0.0);
        for e in &self.entries {
            let value = r.powi(-e.p) * (e.c0 + e.c2 / (r * r));
            let width = 2 * e.l + 1;
            let dl = rotation.block(e.l);
            let dst = &mut self.half[e.row * k + e.offset..e.row * k + e.offset + width];
            for (j, slot) in dst.iter_mut().enumerate() {
                *slot += value * dl[j * width + e.mu];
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
