//! Two spheres at multipole order `L`: `Z_L(pair)`, which the rung's lubrication correction
//! `Z_exact(pair) - Z_L(pair)` (Cichocki et al. 1994, section IV;
//! [`crate::stokesian::pair_correction`] with `PairFarField::Multipole`) subtracts, so that
//! every pair alone is exact at every order and the correction shrinks as `L` grows.
//!
//! In the coaxial frame (sphere 2 at `R z`) the two-sphere Galerkin matrix splits into
//! classes that do not couple: `|m|` and the mirror parity in the `x z` plane (`A`, `B`
//! with `m >= 0` and `C` with `m < 0` are even). The force and torque live in four of
//! them: `m = 0` even (`F_z`, the `X^A` functions), `m = 0` odd (`T_z`, `X^C`), and the
//! two `|m| = 1` classes (`F_x, T_y` and `F_y, T_x`: `Y^A, Y^B, Y^C`). Each is a system of
//! at most `6 L` unknowns, so the pair friction costs microseconds.

use super::basis::{index, rigid_coupling, size, Kind};
use super::propagator::{coaxial_block, self_block};
use super::rotation::rotation_to;
use nalgebra::{DMatrix, SMatrix, Vector3};

/// F/T friction of two spheres at `[0, d]` (12 x 12, `[F1, T1, F2, T2]` from
/// `[U1, Omega1, U2, Omega2]`, engine units) from the order-`L` Galerkin problem alone.
pub fn two_sphere_friction(order: usize, d: &Vector3<f64>) -> SMatrix<f64, 12, 12> {
    let k = size(order);
    let r = d.norm();
    let mut coaxial = vec![0.0; k * k];
    coaxial_block(order, r, &mut coaxial);
    let own = self_block(order);
    let coupling = rigid_coupling();
    let mut z = SMatrix::<f64, 12, 12>::zeros();
    for (abs_m, even) in [(0, true), (0, false), (1, true), (1, false)] {
        let members: Vec<usize> = (1..=order)
            .flat_map(|l| {
                [Kind::Radial, Kind::Poloidal, Kind::Toroidal]
                    .into_iter()
                    .flat_map(move |kind| {
                        let ms: &[i32] = if abs_m == 0 { &[0] } else { &[1, -1] };
                        ms.iter()
                            .copied()
                            .filter(move |&m| ((m >= 0) != (kind == Kind::Toroidal)) == even)
                            .map(move |m| index(l, kind, m))
                    })
            })
            .collect();
        let n = members.len();
        let matrix = DMatrix::from_fn(2 * n, 2 * n, |a, b| {
            let (sa, ia) = (a / n, members[a % n]);
            let (sb, ib) = (b / n, members[b % n]);
            match (sa, sb) {
                (0, 0) | (1, 1) => own[ia * k + ib],
                (0, 1) => coaxial[ia * k + ib],
                _ => coaxial[ib * k + ia],
            }
        });
        // Rigid columns of the class: (row in the class system, F/T column of the pair).
        let rigid: Vec<(usize, usize, f64)> = (0..2)
            .flat_map(|sphere| {
                let members = &members;
                coupling.iter().filter_map(move |&(basis, slot, value)| {
                    members
                        .iter()
                        .position(|&m| m == basis)
                        .map(|row| (sphere * n + row, 6 * sphere + slot, value))
                })
            })
            .collect();
        if rigid.is_empty() {
            continue;
        }
        let cholesky = matrix
            .cholesky()
            .expect("the two-sphere Galerkin matrix is positive definite for r >= 2");
        let mut columns: Vec<usize> = rigid.iter().map(|entry| entry.1).collect();
        columns.sort_unstable();
        columns.dedup();
        for col in columns {
            let mut rhs = nalgebra::DVector::zeros(2 * n);
            for &(row, c, value) in &rigid {
                if c == col {
                    rhs[row] += value;
                }
            }
            let density = cholesky.solve(&rhs);
            for &(row, c, value) in &rigid {
                z[(c, col)] += value * density[row];
            }
        }
    }
    let q = rotation_to(&(d / r));
    let q12 = SMatrix::<f64, 12, 12>::from_fn(|a, b| {
        if a / 3 == b / 3 {
            q[(a % 3, b % 3)]
        } else {
            0.0
        }
    });
    q12 * z * q12.transpose()
}
