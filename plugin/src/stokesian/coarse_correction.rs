//! A two-level preconditioner for the coupled system of [`super::coupled`]: the
//! block-triangular [`BlockTriangular`] (local: each body's own far field, each body's own
//! lubrication) followed by a coarse correction for the long-range part of the far field.
//!
//! # Why
//!
//! The local preconditioner replaces `M` by its body-diagonal blocks `M_self` (each body's
//! own far field; the self block of one sphere for a lone sphere); what it leaves is
//! `L = M - M_self`, whose long-wave part is large: in the mean field a transverse force
//! density of wave number `k` moves the suspension with mobility `n / (eta k^2)` per sphere
//! (Hasimoto 1959's `k != 0` Stokeslet sum), `4.5 phi / (k a)^2` times the self mobility.
//! Its largest value, at `k = 2 pi / L`, grows as `L^2`, and so do the GMRES iterations
//! (as `N^0.38` in docs/performance.md).
//!
//! # How
//!
//! `L` is split as in Ewald summation (Hasimoto 1959; Beenakker 1986 eqs. 4-8, the
//! generators of [`crate::periodic::kernels`]) at a small splitting parameter `xi_c`: the
//! wave part `M_wave(xi_c)` holds all of `L` at wave numbers below about `2 xi_c` and none
//! of the near field, and spectral Ewald ([`SpectralEwald`], Lindbo & Tornberg 2011)
//! applies it on a coarse grid (`xi_c` of [`COARSE_XI_PER_SPACING`] over the mean sphere
//! spacing, entry tolerance [`COARSE_TOLERANCE`]: a few grid points per sphere spacing,
//! window support 4), so one product costs a fraction of one PME product of `M`.
//!
//! With `P_1^-1` the local preconditioner, the correction is added to its answer (an
//! additive coarse correction, Smith, Bjorstad & Gropp, *Domain Decomposition*, 1996,
//! section 1.5, with a physical coarse operator in place of a Galerkin one):
//!
//! ```text
//! z    = P_1^-1 r
//! g    = z_1 - Delta S z_2 = M_self^-1 (r_1 + S z_2)     far-field part of the forces found
//! xi_c = (S^T M_self^-1 S)^-1 S^T M_self^-1 M_wave g      each body's rigid fit of their flow
//! z_2 += xi_c,   z_1 += Delta S xi_c
//! ```
//!
//! (`g` from `z_1 = M_self^-1 r_1 + (M_self^-1 + Delta) S z_2`.) The forces of the local
//! step drive the long-range flow `M_wave g`; in a long-wave flow neighbours move together,
//! so every body is carried along with it (the rigid motion that best fits the flow at its
//! spheres, weighted by their self resistance; the flow itself for a single sphere), and
//! the sphere forces change only by the lubrication of what relative motion the fits leave.
//! For single spheres without lubrication `g = r_2` and `z_2 = M_self r_2 - r_1 + M_wave r_2`,
//! which is the exact inverse when `M_wave = M - M_self`.
//!
//! Why not the multiplicative step `z += P_1^-1 [-M_wave g, 0]` (the local preconditioner
//! applied to the coarse part of the residual): it answers the flow with each body held by
//! its own lubrication as if its neighbours stood still, and took GMRES from 29 iterations
//! to 298 (1 000 spheres, `phi = 0.1`, 6 `a` cut-off, `xi_c` half the value used here, the
//! coarse tolerance 1e-3) where the step above takes it to 17 with the same coarse operator.
//!
//! It is a preconditioner only: GMRES solves the same system to the same residual,
//! whatever the coarse operator's accuracy.

use super::coupled::CoupledProblem;
use super::coupled_preconditioner::{inverted, BlockTriangular, SingularBody};
use crate::periodic::pme::{choose_grid, SpectralEwald};
use crate::periodic::{choose_parameters, PeriodicCell, PeriodicError};
use nalgebra::{Matrix6, Vector3, Vector6};

/// Splitting parameter of the coarse far field times the mean sphere spacing
/// `(V/N)^(1/3)`: the coarse part holds the interactions beyond about one spacing (0.5 left
/// 17 iterations where 1.0, 1.5 and 2.0 leave 14, 1 000 spheres at `phi = 0.1` with a 6 `a`
/// lubrication cut-off; larger values only make the grid finer).
pub const COARSE_XI_PER_SPACING: f64 = 1.0;

/// Entry tolerance of the coarse wave sum (a preconditioner needs no more: 1e-3 left 17
/// iterations, 1e-2 and 3e-2 18, 4 000 spheres at `phi = 0.1` with a 6 `a` lubrication
/// cut-off; 1e-2 needs a window of 5 grid points per axis against 6).
pub const COARSE_TOLERANCE: f64 = 1e-2;

/// The long-wave part `M_wave(xi_c)` of the periodic F/T mobility on a coarse grid.
pub(crate) struct CoarseMobility {
    wave: SpectralEwald,
}

impl CoarseMobility {
    /// The coarse far field of spheres at `positions` in `cell`.
    pub fn new(cell: PeriodicCell, positions: &[Vector3<f64>]) -> Result<Self, PeriodicError> {
        let spacing = (cell.volume() / positions.len().max(1) as f64).cbrt();
        let ewald = choose_parameters(
            &cell,
            COARSE_TOLERANCE,
            Some(COARSE_XI_PER_SPACING / spacing),
        )?;
        let grid = choose_grid(&cell, &ewald, COARSE_TOLERANCE, None)?;
        Ok(Self {
            wave: SpectralEwald::new(cell, ewald.xi, grid, positions),
        })
    }

    /// `M_wave f` (6 per sphere).
    pub fn apply(&self, f: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; f.len()];
        self.wave.apply(f, &mut out);
        out
    }
}

/// The local preconditioner followed by the coarse correction (module documentation).
pub(crate) struct TwoLevel {
    local: BlockTriangular,
    coarse: CoarseMobility,
    /// `(S_b^T M_tilde_b^-1 S_b)^-1` of every body: the rigid motion that best fits a flow
    /// at its spheres.
    fits: Vec<Matrix6<f64>>,
}

impl TwoLevel {
    /// The local preconditioner `local` followed by the coarse correction `coarse`.
    pub fn new(local: BlockTriangular, coarse: CoarseMobility) -> Result<Self, SingularBody> {
        let fits = inverted(local.far_body_resistances().to_vec())?;
        Ok(Self {
            local,
            coarse,
            fits,
        })
    }

    /// `out = P^-1 r` for `r = [r_1 (6 per sphere), r_2 (6 per body)]`.
    pub fn apply(&self, problem: &CoupledProblem, r: &[f64], out: &mut [f64]) {
        let spheres = problem.rigid.nrows();
        self.local.apply(problem, r, out);
        let (z1, z2) = out.split_at_mut(spheres);
        let mut g = problem.rigid.apply(z2);
        for (g, r1) in g.iter_mut().zip(&r[..spheres]) {
            *g += r1;
        }
        let flow = self.coarse.apply(&self.local.resist(&g));
        let projected = problem.rigid.apply_transpose(&self.local.resist(&flow));
        let fitted: Vec<f64> = projected
            .chunks_exact(6)
            .zip(&self.fits)
            .flat_map(|(p, fit)| (fit * Vector6::from_column_slice(p)).data.0[0])
            .collect();
        for (z, m) in z2.iter_mut().zip(&fitted) {
            *z += m;
        }
        let lubrication = problem.near_field.apply(&fitted);
        for (z, l) in z1.iter_mut().zip(&lubrication) {
            *z += l;
        }
    }
}
