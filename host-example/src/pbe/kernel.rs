//! The differential-sedimentation kernel on the size classes, in engine units: lengths in
//! the monomer radius `a`, speeds in the Stokes speed of one monomer `u0`, so `beta` is in
//! `a^2 u0` (multiply by `a^2 u0` for m^3/s).
//!
//! `beta(i, j) = E(i, j) pi (R_i + R_j)^2 |v_i - v_j|`: the volume swept per unit time by
//! the cross-section of two aggregates settling at different speeds, times the fraction of
//! that flux that collides (the gravitational collision kernel of differential
//! sedimentation, Friedlander, *Smoke, Dust and Haze*, 2nd ed. 2000, ch. 7; collision
//! efficiency as in thesis eq. 8.1). `R` is the collision radius of thesis eq. 5.4, the radius of the
//! smallest sphere about the centre of mass that holds every monomer. `beta(i, i) = 0`: two
//! aggregates of one class settle at the same mean speed.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Settling of one class: the ensemble's mean and standard deviation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassSpeed {
    /// Monomers per aggregate (the pivot).
    pub size: usize,
    /// Mean terminal settling speed, `u0`.
    pub speed: f64,
    /// Standard deviation of the speed over the ensemble, `u0`.
    pub speed_std: f64,
    /// Mean collision radius (thesis eq. 5.4), `a`.
    pub radius: f64,
    /// Standard deviation of the collision radius, `a`.
    pub radius_std: f64,
    /// Members whose terminal state the service confirmed (status OK).
    pub converged: usize,
    /// Members characterised.
    pub members: usize,
}

/// The collision efficiency of one pair of classes from its trajectory sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairEfficiency {
    /// Class indices, `i < j`.
    pub classes: (usize, usize),
    /// `E(i, j)`.
    pub value: f64,
    /// Standard error of the Monte Carlo estimate.
    pub error: f64,
    /// `E_G`, the efficiency of straight vertical paths (no hydrodynamic interaction): the
    /// offsets at which the two shapes would touch, as a share of `pi (R_i + R_j)^2`,
    /// weighted by the members' speed differences, over the same draws
    /// ([`super::trajectories`]).
    pub straight_path: f64,
    /// Trajectories that ended in contact.
    pub hits: usize,
    /// Trajectories run.
    pub samples: usize,
    /// Trajectories that had neither touched nor passed after the longest allowed time
    /// (counted as misses).
    pub unfinished: usize,
    /// `None` when computed for this pair; else the computed pair it was copied from.
    pub from: Option<(usize, usize)>,
}

/// `beta(i, j) = E(i, j) pi (R_i + R_j)^2 |v_i - v_j|` for radii `r`, speeds `v` and an
/// efficiency function (module doc).
pub fn differential_settling(
    r: &[f64],
    v: &[f64],
    e: impl Fn(usize, usize) -> f64,
) -> Vec<Vec<f64>> {
    (0..r.len())
        .map(|i| {
            (0..r.len())
                .map(|j| e(i, j) * PI * (r[i] + r[j]).powi(2) * (v[i] - v[j]).abs())
                .collect()
        })
        .collect()
}

/// The engine's kernel: class speeds and radii from Characterise, efficiencies from
/// trajectories (`E(j, i) = E(i, j)`).
pub fn engine(classes: &[ClassSpeed], efficiencies: &[PairEfficiency]) -> Vec<Vec<f64>> {
    let e = |i: usize, j: usize| {
        efficiencies
            .iter()
            .find(|p| p.classes == (i.min(j), i.max(j)))
            .map_or(0.0, |p| p.value)
    };
    let (r, v) = radii_speeds(classes);
    differential_settling(&r, &v, e)
}

/// The geometric kernels beside it, `E = 1` and the aggregates' collision radii `R`, with
/// Stokes-law speeds (thesis eq. 5.3, `u = F / (6 pi eta R_hyd)`) of a sphere carrying the
/// aggregate's weight `x` (in monomer weights): `[solid, radius R]`, where "solid" is the
/// solid sphere of equal mass, `R_hyd = x^(1/3)`, `v = x^(2/3)`, and "radius R" the sphere
/// of the collision radius, `R_hyd = R`, `v = x / R`.
pub fn geometric(classes: &[ClassSpeed]) -> [Vec<Vec<f64>>; 2] {
    let (r, _) = radii_speeds(classes);
    let x: Vec<f64> = classes.iter().map(|c| c.size as f64).collect();
    let solid: Vec<f64> = x.iter().map(|x| x.powf(2.0 / 3.0)).collect();
    let sphere_r: Vec<f64> = x.iter().zip(&r).map(|(x, r)| x / r).collect();
    [
        differential_settling(&r, &solid, |_, _| 1.0),
        differential_settling(&r, &sphere_r, |_, _| 1.0),
    ]
}

fn radii_speeds(classes: &[ClassSpeed]) -> (Vec<f64>, Vec<f64>) {
    classes.iter().map(|c| (c.radius, c.speed)).unzip()
}

/// The kernel table: one row per pair `i <= j` with sizes, speeds, radii, efficiency and its
/// error, and the three kernels (engine, geometric solid, geometric radius R), `a^2 u0`.
pub fn table_csv(classes: &[ClassSpeed], efficiencies: &[PairEfficiency]) -> String {
    let engine = engine(classes, efficiencies);
    let [solid, sphere_r] = geometric(classes);
    let mut csv = String::from(
        "size_i,size_j,speed_i_u0,speed_j_u0,speed_std_i_u0,speed_std_j_u0,radius_i_a,radius_j_a,efficiency,efficiency_error,straight_path_efficiency,efficiency_from,hits,samples,unfinished,beta_engine_a2u0,beta_geometric_solid_a2u0,beta_geometric_radius_a2u0\n",
    );
    for j in 0..classes.len() {
        for i in 0..=j {
            let (ci, cj) = (&classes[i], &classes[j]);
            let pair = efficiencies.iter().find(|p| p.classes == (i, j));
            let (e, de, eg, hits, samples, unfinished) =
                pair.map_or((0.0, 0.0, 0.0, 0, 0, 0), |p| {
                    (
                        p.value,
                        p.error,
                        p.straight_path,
                        p.hits,
                        p.samples,
                        p.unfinished,
                    )
                });
            let from = match pair.and_then(|p| p.from) {
                Some((a, b)) => format!("{}-{}", classes[a].size, classes[b].size),
                None if pair.is_some() => "computed".into(),
                None => String::new(),
            };
            csv.push_str(&format!(
                "{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{e:.6},{de:.6},{eg:.6},{from},{hits},{samples},{unfinished},{:.6e},{:.6e},{:.6e}\n",
                ci.size,
                cj.size,
                ci.speed,
                cj.speed,
                ci.speed_std,
                cj.speed_std,
                ci.radius,
                cj.radius,
                engine[i][j],
                solid[i][j],
                sphere_r[i][j],
            ));
        }
    }
    csv
}

/// Solid spheres of equal mass with `E = 1` on pivots `x`: radii `x^(1/3)`, speeds
/// `x^(2/3)` (the textbook gravitational kernel), for tests.
#[cfg(test)]
pub fn stokes_solid(x: &[f64]) -> Vec<Vec<f64>> {
    let r: Vec<f64> = x.iter().map(|x| x.cbrt()).collect();
    let v: Vec<f64> = x.iter().map(|x| x.powf(2.0 / 3.0)).collect();
    differential_settling(&r, &v, |_, _| 1.0)
}
