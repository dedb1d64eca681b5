//! SI on the wire, non-dimensional in the engine.
//!
//! The engine measures lengths in sphere radii `a` and takes `6 pi eta = 1`; this module
//! fixes its time unit at one second, so velocities are in `a/s` and
//!
//! ```text
//! x = x_SI / a,            U = U_SI / (a/s),        Omega = Omega_SI * s,
//! F = F_SI / (6 pi eta a^2 / s),                    T = T_SI / (6 pi eta a^3 / s),
//! t = t_SI / s.
//! ```
//!
//! An isolated sphere then obeys `F = -U` in engine units and Stokes' law
//! `F_SI = -6 pi eta a U_SI` in SI.

use std::f64::consts::PI;

/// The scene's physical scales, declared by the host in every request header.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scales {
    /// Sphere radius `a`, m.
    pub radius: f64,
    /// Dynamic viscosity `eta`, Pa s.
    pub viscosity: f64,
}

impl Scales {
    /// Force unit `6 pi eta a^2 / s`, N.
    pub fn force_unit(&self) -> f64 {
        6.0 * PI * self.viscosity * self.radius * self.radius
    }

    /// Torque unit `6 pi eta a^3 / s`, N m.
    pub fn torque_unit(&self) -> f64 {
        self.force_unit() * self.radius
    }

    /// Length in radii from metres.
    pub fn length_in(&self, metres: f64) -> f64 {
        metres / self.radius
    }

    /// Vector in engine units from SI, divided by `unit`.
    pub fn scaled_in(values: [f64; 3], unit: f64) -> [f64; 3] {
        values.map(|v| v / unit)
    }

    /// Vector in SI from engine units, multiplied by `unit`.
    pub fn scaled_out(values: [f64; 3], unit: f64) -> [f64; 3] {
        values.map(|v| v * unit)
    }
}
