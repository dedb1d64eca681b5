//! Free-space grand mobility `M_inf` of `N` equal spheres at the Rotne-Prager-Yamakawa level
//! with stresslets, in the F/T/S and F/T truncations (Durlofsky, Brady & Bossis 1987,
//! J. Fluid Mech. 180:21, section 2; Kim & Karrila 1991, *Microhydrodynamics*, ch. 7-8;
//! Binder 2012 thesis eqs. 3.24-3.28).
//!
//! # Conventions
//!
//! Units `a = 1`, `6 pi eta = 1`. The grand mobility relates the generalised velocity
//! `V = (U - U_inf, Omega - Omega_inf, -E_inf)` to the generalised force
//! `F = (-F_hydro, -T_hydro, -S)`, `V = M F`, where `-F_hydro`, `-T_hydro` are the force and
//! torque the sphere exerts on the fluid and `S` is the particle stresslet (the one entering
//! the bulk stress; an isolated sphere has `S = (10/9) E_inf`). With this choice `M` is
//! symmetric positive definite and approximates the inverse of the SPD grand resistance.
//!
//! Grand vectors are sphere-major: sphere `i` occupies entries `i*dof .. (i+1)*dof`, ordered
//! `[U(3), Omega(3), E(5)]` / `[F(3), T(3), S(5)]`; strain rates and stresslets are 5-vectors
//! in [`crate::tensor::STRESSLET_BASIS`]. The F/T truncation keeps the first six entries per
//! sphere, and its matrix is exactly the F/T rows and columns of the F/T/S matrix (no
//! stresslet elimination is done here).
//!
//! Self blocks: `U = F`, `Omega = (3/4) T`, `E = (9/10) S` (in the signed slots above).
//! Pair blocks `M_ij` (velocity of `i` from the force on `j`) are functions of
//! `r = x_i - x_j`, receiver minus source; `M_ji = M_ij^T`. See [`pair_tensors`] for the
//! derivation from the multipole field plus Faxén laws and the resulting formulas.

pub mod grand;
pub mod pair_tensors;

#[cfg(test)]
mod faxen_check;

pub use grand::{assemble_into, assemble_lower_into, grand_mobility, grand_mobility_lower};
pub use pair_tensors::{
    pair_mobility_ft, pair_mobility_fts, self_mobility_ft, self_mobility_fts, write_pair_fts,
    write_pair_fts_sized, BlockFt, BlockFts, PairFunctions,
};

use crate::tensor::{FTS_DOF, FT_DOF};

/// Which multipoles are kept per sphere.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Truncation {
    /// Force and torque: 6 unknowns per sphere, `(U, Omega)` from `(F, T)`.
    Ft,
    /// Force, torque and stresslet: 11 unknowns per sphere, `(U, Omega, E)` from `(F, T, S)`.
    Fts,
}

impl Truncation {
    /// Unknowns per sphere: 6 for [`Truncation::Ft`], 11 for [`Truncation::Fts`].
    pub fn dof(self) -> usize {
        match self {
            Truncation::Ft => FT_DOF,
            Truncation::Fts => FTS_DOF,
        }
    }
}
