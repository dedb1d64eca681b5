//! Far field of SD: the grand mobility `M_inf`, factored once in place, `M = L L^T`
//! (dense Cholesky, faer), and applied as `M^-1` by two triangular solves. The explicit
//! inverse is never formed; only the lower triangle of `M` is assembled.

use crate::dense::DenseCholesky;
use crate::mobility::{grand_mobility_lower, Truncation};
use faer::{Mat, MatMut};
use nalgebra::Vector3;

/// The Cholesky factor of the grand mobility.
pub struct FarField {
    factor: DenseCholesky,
}

impl FarField {
    /// Assembles and factors `M_inf` for spheres at `positions`. Fails with the index of the
    /// first non-positive pivot if the truncated mobility is not positive definite.
    pub fn new(positions: &[Vector3<f64>], truncation: Truncation) -> Result<Self, usize> {
        Self::factor(grand_mobility_lower(positions, truncation))
    }

    /// Factors a grand mobility given as a matrix (its lower triangle is read), e.g. the
    /// periodic one of [`crate::periodic::EwaldSum::dense_ft`].
    pub fn factor(lower: Mat<f64>) -> Result<Self, usize> {
        Ok(Self {
            factor: DenseCholesky::factor(lower)?,
        })
    }

    /// Overwrites `rhs` with `L^-1 rhs` (`M = L L^T`): `B^T M^-1 B = Y^T Y` for
    /// `Y = L^-1 B` ([`DenseCholesky::solve_lower_in_place`]).
    pub fn half_solve_in_place(&self, rhs: MatMut<'_, f64>) {
        self.factor.solve_lower_in_place(rhs);
    }

    /// Overwrites `rhs` (columns of grand velocities) with `M^-1 rhs`.
    pub fn solve_in_place(&self, rhs: MatMut<'_, f64>) {
        self.factor.solve_in_place(rhs);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlapping_spheres_make_the_far_field_indefinite_and_it_is_reported() {
        // The RPY-level mobility is a Gram matrix only for non-overlapping spheres; two
        // spheres almost on top of each other give a non-positive pivot, which must be an
        // error (the geometry layer rejects such scenes before they get here).
        let positions = [Vector3::zeros(), Vector3::new(0.2, 0.0, 0.0)];
        for truncation in [Truncation::Ft, Truncation::Fts] {
            assert!(
                FarField::new(&positions, truncation).is_err(),
                "{truncation:?}"
            );
        }
        let apart = [Vector3::zeros(), Vector3::new(2.0, 0.0, 0.0)];
        assert!(FarField::new(&apart, Truncation::Fts).is_ok());
    }
}
