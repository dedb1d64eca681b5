//! The multipole rung `mp-lK` (DESIGN section 3): converged free-space hydrodynamics of
//! rigid clusters by the induced-force multipole method of Cichocki, Felderhof, Hinsen,
//! Wajnryb & Blawzdziewicz, J. Chem. Phys. 100, 3780 (1994), with its two-sphere
//! lubrication correction.
//!
//! The force density on each sphere is expanded in the vector spherical harmonics of
//! degree `1 ..= L` (module `basis`), the no-slip condition is projected onto the same functions
//! (a Galerkin method, equivalent to truncating the multipole expansions of the induced
//! forces and the incident flows at order `L`), and the F/T friction of the spheres is
//! `Z_L = C^T M^-1 C` ([`MultipoleFarField`]). The near field that the truncation misses is
//! added pairwise: `Z = Z_L + sum_pairs (Z_exact - Z_L)(pair)` ([`crate::stokesian::pair_correction`]), so
//! two spheres are exact at every order.
//!
//! Names: `mp-lK` is HYDROLIB's `l_max = K` (Hinsen, Comput. Phys. Commun. 88, 327
//! (1995)), i.e. multipole order `L = K + 1`: `mp-l1` keeps the force, torque and the
//! degree-1 and degree-2 multipoles (24 unknowns per sphere), `mp-l4` degree 5 (105).
//! The pair tables come from `docs/derivations/multipole_propagators.py`; the method,
//! its checks and its measured errors are in `docs/derivations/multipole.md`.

mod basis;
mod far_field;
mod pair;
mod propagator;
mod rotation;
mod tables;
#[cfg(test)]
mod tests;

pub use basis::size as unknowns_per_sphere;
pub use far_field::{galerkin_bytes, MultipoleFarField, ITERATIVE_FROM, REFINED_FROM};
pub use pair::two_sphere_friction;
pub use tables::MAX_ORDER;

/// Centre-distance cutoff (units of `a`) of the rung's lubrication correction at order
/// `L`: beyond it `|Z_exact - Z_L|` of a pair is below `1e-6` (measured: at `L = 2`
/// 6.6e-6 at 10 a, 3.8e-7 at 16 a; `L = 3` 6.0e-7 at 8 a; `L = 4` 2.4e-7 at 6 a; `L = 5`
/// 8.5e-8 at 5 a), so two spheres are exact to 1e-6 at any distance.
pub fn lubrication_cutoff(order: usize) -> f64 {
    match order {
        0..=2 => 14.0,
        3 => 8.0,
        4 => 6.0,
        _ => 5.0,
    }
}
