//! The dense periodic F/T/S grand mobility by Ewald summation: [`EwaldSum::dense_fts`].
//! Blocks are the real-space sum over images within `r_c` of
//! [`super::kernels_fts::add_real_fts`] plus the wave sum over `0 < |k| < k_c` of
//! [`super::kernels_fts::wave_matrices_fts`]; self blocks lose the wave part at `r = 0`
//! (translation, rotation and strain; the couplings vanish there).

use faer::Mat;
use nalgebra::Vector3;

use super::dense::{symmetric_from_lower, EwaldSum};
use super::kernels::wave_self_ft;
use super::kernels_fts::{add_real_fts, wave_matrices_fts, wave_self_strain};
use super::PeriodicError;
use crate::mobility::{self_mobility_fts, BlockFts, Truncation};
use crate::tensor::{FTS_DOF, FT_DOF};

/// The per-wave-vector matrices `(W_cos, W_sin)` of every summed wave vector.
struct WaveMatrices(Vec<(BlockFts, BlockFts)>);

impl EwaldSum {
    fn check_fts(&self) -> Result<(), PeriodicError> {
        if self.parameters.truncation == Truncation::Fts {
            Ok(())
        } else {
            Err(PeriodicError::ParametersNotForStresslets)
        }
    }

    fn wave_matrices(&self) -> WaveMatrices {
        let (xi, volume) = (self.parameters.xi, self.cell.volume());
        WaveMatrices(
            self.wave_vectors()
                .map(|k| wave_matrices_fts(k, xi, volume))
                .collect(),
        )
    }

    /// `(cos k.x, sin k.x)` of every wave vector.
    fn phases_fts(&self, x: &Vector3<f64>) -> Vec<(f64, f64)> {
        self.wave_vectors()
            .map(|k| {
                let (s, c) = k.dot(x).sin_cos();
                (c, s)
            })
            .collect()
    }

    /// Block `(i, j)` from the minimum-image displacement `r = x_i - x_j` and the phases.
    fn block_fts_from(
        &self,
        waves: &WaveMatrices,
        r: &Vector3<f64>,
        phase_i: &[(f64, f64)],
        phase_j: &[(f64, f64)],
        same_sphere: bool,
    ) -> BlockFts {
        let xi = self.parameters.xi;
        let mut out = if same_sphere {
            self_block_base_fts(xi)
        } else {
            BlockFts::zeros()
        };
        let rc2 = self.parameters.real_cutoff.powi(2);
        for (index, n) in self.lattice.iter().enumerate() {
            if same_sphere && index == 0 {
                continue;
            }
            let d = r + n;
            if d.norm_squared() < rc2 {
                add_real_fts(&d, xi, &mut out);
            }
        }
        for ((wave, &(ci, si)), &(cj, sj)) in waves.0.iter().zip(phase_i).zip(phase_j) {
            let cos = ci * cj + si * sj;
            let sin = si * cj - ci * sj;
            let (wc, ws) = wave;
            for ((o, c), s) in out
                .as_mut_slice()
                .iter_mut()
                .zip(wc.as_slice())
                .zip(ws.as_slice())
            {
                *o += c * cos + s * sin;
            }
        }
        out
    }

    /// Block `M_ij` (generalised velocity `(U, Omega, E)` of `i` from the generalised force
    /// `(F, T, -S)` on `j`) of the periodic F/T/S mobility. Needs parameters chosen for
    /// [`Truncation::Fts`] ([`super::parameters::choose_parameters_for`]).
    pub fn block_fts(
        &self,
        xi: &Vector3<f64>,
        xj: &Vector3<f64>,
        same_sphere: bool,
    ) -> Result<BlockFts, PeriodicError> {
        self.check_fts()?;
        let r = self.cell.minimum_image(&(xi - xj));
        Ok(self.block_fts_from(
            &self.wave_matrices(),
            &r,
            &self.phases_fts(xi),
            &self.phases_fts(xj),
            same_sphere,
        ))
    }

    /// The dense `11N x 11N` periodic F/T/S grand mobility of spheres at `positions` (any
    /// images; the caller has checked overlaps with
    /// [`super::PeriodicCell::check_overlaps`]), symmetric to the last bit (the lower
    /// triangle is mirrored). Its F/T rows and columns are [`EwaldSum::dense_ft`] up to
    /// rounding. Needs parameters chosen for [`Truncation::Fts`].
    pub fn dense_fts(&self, positions: &[Vector3<f64>]) -> Result<Mat<f64>, PeriodicError> {
        self.check_fts()?;
        let n = positions.len();
        let waves = self.wave_matrices();
        let phases: Vec<Vec<(f64, f64)>> = positions.iter().map(|x| self.phases_fts(x)).collect();
        Ok(symmetric_from_lower(n, |i, j| {
            let r = self.cell.minimum_image(&(positions[i] - positions[j]));
            self.block_fts_from(&waves, &r, &phases[i], &phases[j], i == j)
        }))
    }
}

/// The isolated-sphere F/T/S block minus the wave part's self-interaction.
fn self_block_base_fts(xi: f64) -> BlockFts {
    let (uf, ot) = wave_self_ft(xi);
    let es = wave_self_strain(xi);
    let mut base = self_mobility_fts();
    for k in 0..3 {
        base[(k, k)] -= uf;
        base[(3 + k, 3 + k)] -= ot;
    }
    for k in FT_DOF..FTS_DOF {
        base[(k, k)] -= es;
    }
    base
}
