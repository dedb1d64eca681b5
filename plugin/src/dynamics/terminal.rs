//! Terminal settling states of one rigid body, found from its own mobility instead of
//! guessed from a trajectory that looks steady.
//!
//! # The orientation dynamics
//! A body alone in free space under a constant world force `F = |F| g` (`|g| = 1`) through
//! its centroid and no torque moves with the body-frame velocities (rung 1,
//! [`BodyFrameMobility`], about the centroid)
//!
//! ```text
//! [V_b; W_b] = M_b [F_b; 0],  F_b = |F| n,  n = Q^T g   =>   V_b = |F| A n,  W_b = |F| C n
//! ```
//!
//! with the blocks `A = M_b[UF]` and `C = M_b[WF]` of the body-frame mobility (the
//! translation-rotation coupling of a body of arbitrary shape: Happel & Brenner 1965, Low
//! Reynolds Number Hydrodynamics, ch. 5; Kim & Karrila 1991, Microhydrodynamics, ch. 5).
//! The orientation (body to world) obeys `dQ/dt = Q [W_b]x` (thesis A.4 in body-frame
//! form), so gravity seen from the body obeys (equations (1) and (2) are derived here)
//!
//! ```text
//! dn/dt = (dQ/dt)^T g = -[W_b]x Q^T g = n x W_b = |F| n x (C n)                       (1)
//! ```
//!
//! a flow on the unit sphere of `n` alone: turning about `n` itself (the heading about the
//! vertical) never feeds back, so the terminal states are a two-dimensional problem.
//!
//! # Steady states
//! `dn/dt = 0` exactly when `C n` is parallel to `n`: the steady states are the real unit
//! eigenvectors of the 3x3 coupling, `C n = lambda n`, in pairs `+-n`. With `lambda = 0` the
//! body translates at `V_b = |F| A n`; with `lambda != 0` it turns at the constant world
//! angular velocity `Q W_b = |F| lambda g` about the vertical while `V_b` stays constant in
//! its own frame: a screw motion. A real 3x3 matrix has one or three real eigenvalues, so a
//! body with simple eigenvalues has 2 or 6 isolated steady states; when `C = mu I` (`C = 0`
//! for bodies with three mirror planes: spheres, doublets, straight chains) every
//! orientation is steady. Each eigenvalue estimate (Schur form) is refined by Newton's
//! method on the eigenpair `F(n, lambda) = [(C - lambda I) n; (1 - n.n)/2] = 0`; a refinement
//! that does not converge is an error, not a state.
//!
//! # Linear stability
//! With `n = n* + e`, `e` tangent at `n*`, (1) gives
//! `de/dt = |F| (e x C n* + n* x C e) + O(e^2) = |F| n* x ((C - lambda I) e) + O(e^2)`, so in an
//! orthonormal tangent basis `(e1, e2)` the Jacobian is
//!
//! ```text
//! J_ab = |F| e_a . (n* x (C - lambda I) e_b)                                          (2)
//! ```
//!
//! A state is stable when both eigenvalues `mu` of `J` have `Re mu < 0`; its relaxation time
//! is `1 / min(-Re mu)`. The antipode `-n*` has the Jacobian `-J`: of each pair at most one is
//! stable. By Poincare-Hopf (index sum 2 on the sphere) the pairs of nodes outnumber the pairs
//! of saddles by one: one real eigenvalue gives one stable state (a sink and its antipodal
//! source), three give two node pairs and a saddle pair.
//!
//! # The screw motion in the lab
//! With `W = omega g`, `omega = |F| lambda`, the world velocity `V(t) = R_g(omega t) V(0)` turns
//! about `g`: its mean over one period is the part along the axis, `(V_b . n) g` (as
//! `Q V_b . g = V_b . Q^T g`), the perpendicular part `V_perp = V_b - (V_b . n) n` carries the
//! centroid around a circle of radius `|V_perp| / |omega|`, and one turn advances it by the
//! pitch `2 pi |V_b . n| / |omega|`. The screw is right-handed when `lambda (V_b . n) > 0`.
//!
//! # Basins
//! Which stable state a start reaches is decided by integrating (1) itself, which costs a
//! 3x3 product an evaluation: from a Fibonacci lattice of starts on the sphere (classical
//! RK4 with step [`TerminalStates::step`], renormalised), each start is attributed to the
//! stable state it comes within [`CAPTURE_RADIUS`] of; starts that reach none within the
//! horizon (a limit cycle, a slow saddle passage) are counted as unresolved.

use super::body_frame::BodyFrameMobility;
use nalgebra::{Complex, Matrix2, Matrix3, Matrix4, UnitQuaternion, Vector3, Vector4};

/// Distance (on the unit sphere of `n`) within which a start is attributed to a stable
/// state: well inside the region where (1) is linear (its nonlinearity is quadratic).
pub const CAPTURE_RADIUS: f64 = 1e-3;

/// `C` within this of `mu I` (relative, `||C - mu I||_F l <= this ||A||_F` with the body's
/// radius `l`: a rotation rate that moves the body's surface by this fraction of its speed)
/// counts as `mu I`: every orientation steady (symmetric bodies sit at rounding level;
/// the doublet and straight-chain tests hold it).
pub const ISOTROPIC_COUPLING: f64 = 1e-9;

/// A steady state with `|W_b| l` below this fraction of `|V_b|` is translating.
pub const TRANSLATING_BELOW: f64 = 1e-8;

/// The rotation of one step of the orientation dynamics at the body's fastest turning,
/// rad: [`TerminalStates::step`].
pub const TURN_PER_STEP: f64 = 0.1;

/// What a steady state does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// No rotation: the body translates at constant velocity.
    Translating,
    /// Steady rotation about gravity: the centroid moves on a helix.
    Helical,
}

enum_names!(Motion {
    Translating => "translating",
    Helical => "helical",
});

/// The linear stability of a steady state, from the eigenvalues of (2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stability {
    /// Both eigenvalues have negative real part.
    Stable,
    /// Both have positive real part.
    Unstable,
    /// One of each sign.
    Saddle,
    /// An eigenvalue on the imaginary axis (a centre, a continuum of steady states).
    Neutral,
}

enum_names!(Stability {
    Stable => "stable",
    Unstable => "unstable",
    Saddle => "saddle",
    Neutral => "neutral",
});

/// The lab-frame motion of a body whose body-frame velocities are steady (module doc,
/// "The screw motion in the lab").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyMotion {
    /// Translating or helical.
    pub motion: Motion,
    /// World velocity: constant when translating, its mean over one period when helical.
    pub terminal_velocity: Vector3<f64>,
    /// Its magnitude, `u0`.
    pub terminal_speed: f64,
    /// `|W|`, `u0/a`.
    pub rotation_rate: f64,
    /// Radius of the centroid's helix, `a` (0 when translating).
    pub helix_radius: f64,
    /// Advance along gravity per turn, `a` (`None` when translating).
    pub helix_pitch: Option<f64>,
    /// `Some(true)` for a right-handed helix.
    pub right_handed: Option<bool>,
}

impl SteadyMotion {
    /// The motion of a body in orientation `q` with steady body-frame velocity `v_b`,
    /// angular velocity `w_b` and gravity `g` (world, unit) seen from the body as
    /// `n = q^T g`; `size` is the body's radius (`|w_b| size < TRANSLATING_BELOW |v_b|`:
    /// translating).
    pub fn new(
        q: &UnitQuaternion<f64>,
        v_b: &Vector3<f64>,
        w_b: &Vector3<f64>,
        g: &Vector3<f64>,
        size: f64,
    ) -> Self {
        let n = q.inverse() * g;
        let along = v_b.dot(&n);
        let omega = w_b.dot(&n);
        if w_b.norm() * size <= TRANSLATING_BELOW * v_b.norm() {
            let v = q * v_b;
            return Self {
                motion: Motion::Translating,
                terminal_velocity: v,
                terminal_speed: v.norm(),
                rotation_rate: 0.0,
                helix_radius: 0.0,
                helix_pitch: None,
                right_handed: None,
            };
        }
        Self {
            motion: Motion::Helical,
            terminal_velocity: g * along,
            terminal_speed: along.abs(),
            rotation_rate: w_b.norm(),
            helix_radius: (v_b - n * along).norm() / omega.abs(),
            helix_pitch: Some(2.0 * std::f64::consts::PI * along.abs() / omega.abs()),
            right_handed: Some(omega * along > 0.0),
        }
    }
}

/// One steady state of the orientation dynamics (1).
#[derive(Debug, Clone, PartialEq)]
pub struct TerminalState {
    /// Gravity seen from the body, `n = Q^T g` (unit).
    pub gravity_body: Vector3<f64>,
    /// The eigenvalue `lambda` of `C` (`W_b = |F| lambda n`).
    pub coupling_eigenvalue: f64,
    /// Linear stability.
    pub stability: Stability,
    /// Eigenvalues of the Jacobian (2), `a/u0`^-1 (both zero when every orientation is
    /// steady).
    pub eigenvalues: [Complex<f64>; 2],
    /// Body-frame velocity `V_b`.
    pub velocity_body: Vector3<f64>,
    /// Body-frame angular velocity `W_b`.
    pub angular_velocity_body: Vector3<f64>,
    /// The smallest rotation from the input frame that turns `n` onto `g` (the heading
    /// about `g` is not fixed by the state: a translating body keeps its start's heading, a
    /// helical one keeps turning).
    pub orientation: UnitQuaternion<f64>,
    /// The lab-frame motion in [`Self::orientation`].
    pub motion: SteadyMotion,
    /// Fraction of the seeded starts that reach this state (0 unless stable).
    pub basin_fraction: f64,
}

impl TerminalState {
    /// `1 / min(-Re mu)` of a stable state, `a/u0`.
    pub fn relaxation_time(&self) -> Option<f64> {
        (self.stability == Stability::Stable).then(|| {
            1.0 / self
                .eigenvalues
                .iter()
                .map(|m| -m.re)
                .fold(f64::MAX, f64::min)
        })
    }
}

/// Every steady state of one body, with basins.
#[derive(Debug, Clone, PartialEq)]
pub struct TerminalStates {
    /// The steady states, stable ones first (largest basin first).
    pub states: Vec<TerminalState>,
    /// `C = mu I`: every orientation is steady; `states` holds the start (`n = g`).
    pub every_orientation_steady: bool,
    /// Fraction of the starts that reached no stable state within the horizon.
    pub unresolved_fraction: f64,
    /// Number of seeded starts.
    pub seeds: usize,
    /// `|F| ||C||_F`, u0/a: a bound on the body's angular speed `|W_b| = |F| |C n|` in any
    /// orientation.
    pub turning_rate: f64,
}

impl TerminalStates {
    /// The step (`a/u0`) that turns the body by at most [`TURN_PER_STEP`] in any
    /// orientation, `TURN_PER_STEP / (|F| ||C||_F)`: the basins' RK4 step, and the
    /// settling trajectory's default ([`super::settle`]); infinite when `C = 0`.
    pub fn step(&self) -> f64 {
        TURN_PER_STEP / self.turning_rate
    }

    /// The stable states (largest basin first); with every orientation steady, the start.
    pub fn stable(&self) -> impl Iterator<Item = &TerminalState> {
        self.stable_indices().map(|k| &self.states[k])
    }

    /// The indices of the stable states in [`Self::states`].
    pub fn stable_indices(&self) -> impl Iterator<Item = usize> + '_ {
        let all = self.every_orientation_steady;
        (0..self.states.len())
            .filter(move |&k| all || self.states[k].stability == Stability::Stable)
    }

    /// The longest relaxation time of the stable states, `a/u0`.
    pub fn slowest_relaxation_time(&self) -> Option<f64> {
        self.states
            .iter()
            .filter_map(TerminalState::relaxation_time)
            .reduce(f64::max)
    }

    /// The body's slowest time scale near any steady state, `1 / min |Re mu|` over the
    /// eigenvalues of (2) off the imaginary axis at every state (approach to a stable
    /// state, escape from a saddle or source), `a/u0`; `None` when every orientation is
    /// steady or every eigenvalue is neutral.
    pub fn slowest_time_scale(&self) -> Option<f64> {
        let mu = || self.states.iter().flat_map(|s| s.eigenvalues.iter());
        let fastest = mu().map(|m| m.norm()).fold(0.0, f64::max);
        let rate = mu()
            .map(|m| m.re.abs())
            .filter(|&r| r > 1e-9 * fastest)
            .fold(f64::INFINITY, f64::min);
        (rate.is_finite() && !self.every_orientation_steady).then(|| 1.0 / rate)
    }

    /// The index of the steady state closest to the body-frame gravity `n`.
    pub fn nearest(&self, n: &Vector3<f64>) -> Option<usize> {
        let distance = |k: &usize| (self.states[*k].gravity_body - n).norm();
        (0..self.states.len()).min_by(|a, b| distance(a).total_cmp(&distance(b)))
    }
}

/// Why the terminal states could not be found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TerminalError {
    /// The force is zero or not finite.
    #[error("the force must be finite and non-zero, got {0:?}")]
    BadForce([f64; 3]),
    /// The option is out of range.
    #[error("{0}")]
    Options(String),
    /// The mobility has non-finite entries.
    #[error("the body's mobility is not finite")]
    NotFinite,
    /// Newton's method on an eigenpair did not converge.
    #[error("Newton's method on the steady state near lambda = {lambda:e} did not converge in {iterations} iterations (residual {residual:e})")]
    NonConvergence {
        /// The eigenvalue estimate it started from.
        lambda: f64,
        /// Iterations taken.
        iterations: usize,
        /// The last residual, relative to `||C||_F`.
        residual: f64,
    },
    /// No real eigenvalue was found (impossible for a real 3x3 matrix: a failed Schur form).
    #[error("no steady state found (no real eigenvalue of the coupling)")]
    NoSteadyState,
}

/// What the search needs besides the body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TerminalOptions {
    /// Seeded starts on the sphere for the basins (default 256).
    pub seeds: usize,
}

impl Default for TerminalOptions {
    fn default() -> Self {
        Self { seeds: 256 }
    }
}

const NEWTON_ITERATIONS: usize = 50;
const NEWTON_TOLERANCE: f64 = 1e-14;
/// Horizon of a basin start, in slowest relaxation (or escape) times.
const HORIZON: f64 = 100.0;
/// Most RK4 steps of one basin start.
const MAX_BASIN_STEPS: usize = 50_000;

/// Finds every steady state of the body with body-frame mobility `mobility` (about the
/// centroid; the input frame is the body frame) under the world force `force` through the
/// centroid; `size` is the body's radius in `a` (see [`ISOTROPIC_COUPLING`]).
pub fn terminal_states(
    mobility: &BodyFrameMobility,
    force: &Vector3<f64>,
    size: f64,
    options: &TerminalOptions,
) -> Result<TerminalStates, TerminalError> {
    let strength = check_inputs(mobility, force, size, options)?;
    let m = mobility.matrix();
    let body = SteadyKinematics {
        a: m.fixed_view::<3, 3>(0, 0).into_owned(),
        c: m.fixed_view::<3, 3>(3, 0).into_owned(),
        g: force / strength,
        strength,
        size,
    };
    let (c, g) = (body.c, body.g);
    let turning_rate = strength * c.norm();
    let mu = c.trace() / 3.0;
    if (c - Matrix3::identity() * mu).norm() * size <= ISOTROPIC_COUPLING * body.a.norm() {
        let zero = Complex::new(0.0, 0.0);
        let mut start = body.state(g, mu, Stability::Neutral, [zero; 2]);
        start.basin_fraction = 1.0;
        return Ok(TerminalStates {
            states: vec![start],
            every_orientation_steady: true,
            unresolved_fraction: 0.0,
            seeds: options.seeds,
            turning_rate,
        });
    }
    let mut states = body.steady_states()?;
    let unresolved = basins(&c, strength, &mut states, options.seeds);
    states.sort_by(|x, y| {
        let key = |s: &TerminalState| (s.stability != Stability::Stable, -s.basin_fraction);
        key(x).partial_cmp(&key(y)).expect("finite fractions")
    });
    Ok(TerminalStates {
        states,
        every_orientation_steady: false,
        unresolved_fraction: unresolved,
        seeds: options.seeds,
        turning_rate,
    })
}

/// Refuses a zero or non-finite force, no seeds, a size that is not positive or a
/// mobility with a non-finite entry; returns the force's strength `|F|`.
fn check_inputs(
    mobility: &BodyFrameMobility,
    force: &Vector3<f64>,
    size: f64,
    options: &TerminalOptions,
) -> Result<f64, TerminalError> {
    let strength = force.norm();
    if !(strength.is_finite() && strength > 0.0) {
        return Err(TerminalError::BadForce([force.x, force.y, force.z]));
    }
    if options.seeds == 0 {
        return Err(TerminalError::Options("seeds must be at least 1".into()));
    }
    if !(size.is_finite() && size > 0.0) {
        return Err(TerminalError::Options(format!(
            "the body size must be positive, got {size}"
        )));
    }
    if mobility.matrix().iter().any(|x| !x.is_finite()) {
        return Err(TerminalError::NotFinite);
    }
    Ok(strength)
}

/// What the steady motions of one body depend on: the blocks `A` (force to velocity) and
/// `C` (force to angular velocity) of its body-frame mobility, the unit force direction
/// `g` (world frame), the force's strength `|F|` and the body's size.
struct SteadyKinematics {
    a: Matrix3<f64>,
    c: Matrix3<f64>,
    g: Vector3<f64>,
    strength: f64,
    size: f64,
}

impl SteadyKinematics {
    /// The steady state with gravity along the body-frame unit vector `n` (`C n = lambda n`):
    /// the body turned so that `n` points along `g`, moving with `V_b = A n |F|`,
    /// `W_b = C n |F|`; its basin is not yet known (fraction 0).
    fn state(
        &self,
        n: Vector3<f64>,
        lambda: f64,
        stability: Stability,
        eigenvalues: [Complex<f64>; 2],
    ) -> TerminalState {
        let orientation = turn_onto(&n, &self.g);
        let v_b = self.a * n * self.strength;
        let w_b = self.c * n * self.strength;
        TerminalState {
            gravity_body: n,
            coupling_eigenvalue: lambda,
            stability,
            eigenvalues,
            velocity_body: v_b,
            angular_velocity_body: w_b,
            orientation,
            motion: SteadyMotion::new(&orientation, &v_b, &w_b, &self.g, self.size),
            basin_fraction: 0.0,
        }
    }

    /// The steady states: both unit eigenvectors `+-n` of each real eigenvalue of `C`
    /// (refined by Newton), each classified by the eigenvalues of the linearised
    /// orientation dynamics about it; [`TerminalError::NoSteadyState`] when `C` has none.
    fn steady_states(&self) -> Result<Vec<TerminalState>, TerminalError> {
        let c = &self.c;
        let mut states: Vec<TerminalState> = Vec::new();
        let scale = c.norm();
        for estimate in eigenvalue_estimates(c) {
            if estimate.im.abs() > 1e-9 * scale {
                continue;
            }
            let (n, lambda) = refine_eigenpair(c, estimate.re)?;
            for n in [n, -n] {
                if states.iter().any(|s| (s.gravity_body - n).norm() < 1e-8) {
                    continue;
                }
                let eigenvalues = jacobian_eigenvalues(c, &n, lambda, self.strength);
                let stability = classify(&eigenvalues, self.strength * scale);
                states.push(self.state(n, lambda, stability, eigenvalues));
            }
        }
        if states.is_empty() {
            return Err(TerminalError::NoSteadyState);
        }
        Ok(states)
    }
}

/// The smallest rotation `Q` with `Q n = g` (a half turn about an axis normal to `n` when
/// `n = -g`).
fn turn_onto(n: &Vector3<f64>, g: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(n, g).unwrap_or_else(|| {
        let axis = n
            .cross(&Vector3::x())
            .try_normalize(1e-6)
            .unwrap_or_else(|| {
                n.cross(&Vector3::y())
                    .try_normalize(1e-6)
                    .expect("a unit vector is not parallel to both x and y")
            });
        UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_unchecked(axis), std::f64::consts::PI)
    })
}

/// A unit null vector of the rank-deficient `b` (the largest cross product of two rows).
fn null_vector(b: &Matrix3<f64>) -> Vector3<f64> {
    let rows = [
        b.row(0).transpose(),
        b.row(1).transpose(),
        b.row(2).transpose(),
    ];
    let candidates = [
        rows[0].cross(&rows[1]),
        rows[1].cross(&rows[2]),
        rows[2].cross(&rows[0]),
    ];
    let best = candidates
        .iter()
        .max_by(|x, y| x.norm().total_cmp(&y.norm()))
        .expect("three candidates");
    best.try_normalize(0.0).unwrap_or_else(Vector3::x)
}

/// Iterations allowed to nalgebra's Schur form of a `3 x 3` matrix (its unbounded form
/// can cycle forever on nearly defective matrices; a few dozen suffice otherwise).
const SCHUR_ITERATIONS: usize = 1000;

/// The eigenvalues of `C`: from its Schur form, or, where that does not converge, the
/// roots of the characteristic polynomial `l^3 - tr(C) l^2 + m l - det(C)`
/// (`m = (tr(C)^2 - tr(C^2))/2`), shifted to the depressed cubic `t^3 + p t + q`,
/// `l = t + tr(C)/3`, and solved by Viete's trigonometric form for three real roots and
/// Cardano's for one (Press et al., *Numerical Recipes*, 3rd ed., 5.6). Estimates only:
/// each real one is refined by Newton's method ([`refine_eigenpair`]).
fn eigenvalue_estimates(c: &Matrix3<f64>) -> Vec<Complex<f64>> {
    if let Some(schur) = nalgebra::linalg::Schur::try_new(*c, f64::EPSILON, SCHUR_ITERATIONS) {
        return schur.complex_eigenvalues().iter().copied().collect();
    }
    characteristic_roots(c)
}

/// The roots of the characteristic polynomial of `C` ([`eigenvalue_estimates`]).
fn characteristic_roots(c: &Matrix3<f64>) -> Vec<Complex<f64>> {
    let trace = c.trace();
    let m = 0.5 * (trace * trace - (c * c).trace());
    let shift = trace / 3.0;
    let p = m - trace * trace / 3.0;
    let q = -2.0 * shift.powi(3) + shift * m - c.determinant();
    let real = |t: f64| Complex::new(t + shift, 0.0);
    if p < 0.0 && 4.0 * p.powi(3) + 27.0 * q * q <= 0.0 {
        let r = 2.0 * (-p / 3.0).sqrt();
        let phi = (3.0 * q / (p * r)).clamp(-1.0, 1.0).acos() / 3.0;
        return (0..3)
            .map(|k| real(r * (phi - 2.0 * std::f64::consts::PI * k as f64 / 3.0).cos()))
            .collect();
    }
    let root = (q * q / 4.0 + p.powi(3) / 27.0).max(0.0).sqrt();
    let (u, v) = ((-q / 2.0 + root).cbrt(), (-q / 2.0 - root).cbrt());
    let (re, im) = (-(u + v) / 2.0 + shift, 3f64.sqrt() / 2.0 * (u - v));
    vec![real(u + v), Complex::new(re, im), Complex::new(re, -im)]
}

/// Newton's method on `F(n, lambda) = [(C - lambda I) n; (1 - n.n)/2]`, Jacobian
/// `[[C - lambda I, -n]; [-n^T, 0]]`, from `lambda0` and the null vector of `C - lambda0 I`.
fn refine_eigenpair(c: &Matrix3<f64>, lambda0: f64) -> Result<(Vector3<f64>, f64), TerminalError> {
    let scale = c.norm();
    let mut lambda = lambda0;
    let mut n = null_vector(&(c - Matrix3::identity() * lambda));
    let mut residual = f64::INFINITY;
    for _ in 0..NEWTON_ITERATIONS {
        let b = c - Matrix3::identity() * lambda;
        let r = b * n;
        let unit = (1.0 - n.dot(&n)) / 2.0;
        residual = r.norm().max(unit.abs() * scale) / scale;
        if residual <= NEWTON_TOLERANCE {
            return Ok((n.normalize(), lambda));
        }
        let mut j = Matrix4::zeros();
        j.fixed_view_mut::<3, 3>(0, 0).copy_from(&b);
        j.fixed_view_mut::<3, 1>(0, 3).copy_from(&-n);
        j.fixed_view_mut::<1, 3>(3, 0).copy_from(&-n.transpose());
        let rhs = -Vector4::new(r.x, r.y, r.z, unit);
        let Some(step) = j.lu().solve(&rhs) else {
            break;
        };
        n += step.fixed_rows::<3>(0);
        lambda += step[3];
    }
    // The last Newton step can leave the residual a few ulps above the bound; one more
    // evaluation decides.
    let r = (c - Matrix3::identity() * lambda) * n.normalize();
    if r.norm() / scale <= 1e3 * NEWTON_TOLERANCE {
        return Ok((n.normalize(), lambda));
    }
    Err(TerminalError::NonConvergence {
        lambda: lambda0,
        iterations: NEWTON_ITERATIONS,
        residual,
    })
}

/// Eigenvalues of the Jacobian (2) at the steady state `n` with eigenvalue `lambda`.
fn jacobian_eigenvalues(
    c: &Matrix3<f64>,
    n: &Vector3<f64>,
    lambda: f64,
    strength: f64,
) -> [Complex<f64>; 2] {
    let e1 = n
        .cross(&Vector3::x())
        .try_normalize(0.5)
        .unwrap_or_else(|| n.cross(&Vector3::y()).normalize());
    let e2 = n.cross(&e1);
    let b = c - Matrix3::identity() * lambda;
    let basis = [e1, e2];
    let j = Matrix2::from_fn(|i, k| strength * basis[i].dot(&n.cross(&(b * basis[k]))));
    let (tr, det) = (j.trace(), j.determinant());
    let disc = Complex::new(tr * tr / 4.0 - det, 0.0).sqrt();
    let half = Complex::new(tr / 2.0, 0.0);
    [half - disc, half + disc]
}

/// Stability from the Jacobian's eigenvalues; real parts within `1e-9 rate` of zero are
/// neutral (`rate = |F| ||C||_F`, the scale of (1)).
fn classify(mu: &[Complex<f64>; 2], rate: f64) -> Stability {
    let eps = 1e-9 * rate;
    let neg = mu.iter().filter(|m| m.re < -eps).count();
    let pos = mu.iter().filter(|m| m.re > eps).count();
    match (neg, pos) {
        (2, _) => Stability::Stable,
        (_, 2) => Stability::Unstable,
        (1, 1) => Stability::Saddle,
        _ => Stability::Neutral,
    }
}

/// Equation (1).
fn flow(c: &Matrix3<f64>, strength: f64, n: &Vector3<f64>) -> Vector3<f64> {
    n.cross(&(c * n)) * strength
}

/// Integrates (1) from `n` with classical RK4 (step `h`, renormalised) until it comes
/// within [`CAPTURE_RADIUS`] of one of `targets` (its index) or `steps` run out.
fn reach(
    c: &Matrix3<f64>,
    strength: f64,
    mut n: Vector3<f64>,
    targets: &[Vector3<f64>],
    h: f64,
    steps: usize,
) -> Option<usize> {
    for _ in 0..=steps {
        if let Some(k) = targets.iter().position(|t| (t - n).norm() < CAPTURE_RADIUS) {
            return Some(k);
        }
        let k1 = flow(c, strength, &n);
        let k2 = flow(c, strength, &(n + k1 * (h / 2.0)));
        let k3 = flow(c, strength, &(n + k2 * (h / 2.0)));
        let k4 = flow(c, strength, &(n + k3 * h));
        n = (n + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)).normalize();
    }
    None
}

/// The RK4 step and step budget for integrating (1) towards the states: the step
/// [`TerminalStates::step`], for [`HORIZON`] slowest time scales (or `1 / (|F| ||C||_F)` if
/// longer), at most [`MAX_BASIN_STEPS`].
fn basin_steps(c: &Matrix3<f64>, strength: f64, states: &[TerminalState]) -> (f64, usize) {
    let rate = strength * c.norm();
    let h = TURN_PER_STEP / rate;
    let slowest = states
        .iter()
        .flat_map(|s| s.eigenvalues.iter())
        .map(|m| m.re.abs())
        .filter(|&r| r > 1e-9 * rate)
        .fold(rate, f64::min);
    let horizon = HORIZON / slowest;
    (h, ((horizon / h).ceil() as usize).min(MAX_BASIN_STEPS))
}

/// The indices of the stable states and their `n`.
fn stable_targets(states: &[TerminalState]) -> (Vec<usize>, Vec<Vector3<f64>>) {
    let stable: Vec<usize> = (0..states.len())
        .filter(|&k| states[k].stability == Stability::Stable)
        .collect();
    let targets = stable.iter().map(|&k| states[k].gravity_body).collect();
    (stable, targets)
}

/// Attributes `seeds` Fibonacci-lattice starts to the stable states (their basin
/// fractions); returns the fraction that reached none.
fn basins(c: &Matrix3<f64>, strength: f64, states: &mut [TerminalState], seeds: usize) -> f64 {
    let (stable, targets) = stable_targets(states);
    let (h, steps) = basin_steps(c, strength, states);
    let mut counts = vec![0usize; stable.len()];
    let mut unresolved = 0usize;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    for k in 0..seeds {
        let z = 1.0 - (2 * k + 1) as f64 / seeds as f64;
        let r = (1.0 - z * z).sqrt();
        let phi = golden * k as f64;
        let start = Vector3::new(r * phi.cos(), r * phi.sin(), z);
        match reach(c, strength, start, &targets, h, steps) {
            Some(i) => counts[i] += 1,
            None => unresolved += 1,
        }
    }
    for (i, &k) in stable.iter().enumerate() {
        states[k].basin_fraction = counts[i] as f64 / seeds as f64;
    }
    unresolved as f64 / seeds as f64
}

/// Which stable state the start `n0` (gravity seen from the body) reaches under (1):
/// its index in `analysis.states`, `None` if none within the horizon.
pub fn reached_from(
    mobility: &BodyFrameMobility,
    force: &Vector3<f64>,
    analysis: &TerminalStates,
    n0: &Vector3<f64>,
) -> Option<usize> {
    if analysis.every_orientation_steady {
        return Some(0);
    }
    let c: Matrix3<f64> = mobility.matrix().fixed_view::<3, 3>(3, 0).into_owned();
    let strength = force.norm();
    let (stable, targets) = stable_targets(&analysis.states);
    let (h, steps) = basin_steps(&c, strength, &analysis.states);
    reach(&c, strength, n0.normalize(), &targets, h, steps).map(|i| stable[i])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{random_cluster, Configuration};
    use crate::stokesian::SdOptions;

    fn analyse(body: Vec<Vector3<f64>>) -> (BodyFrameMobility, TerminalStates, Vector3<f64>) {
        let n = body.len() as f64;
        let config = Configuration::single_body(body).unwrap();
        let mobility = BodyFrameMobility::new(&config, &SdOptions::default()).unwrap();
        let force = Vector3::new(0.0, -n, 0.0);
        let states = terminal_states(&mobility, &force, 6.0, &TerminalOptions::default()).unwrap();
        (mobility, states, force)
    }

    #[test]
    fn the_characteristic_roots_are_the_eigenvalues() {
        // Similar to diag(1, 2, 3) (three real roots, Viete) and to a block with the
        // eigenvalues 2 and 1 +- 3i (one real root, Cardano): exact up to rounding.
        let t = Matrix3::new(1.0, 2.0, 0.5, -1.0, 3.0, 1.0, 0.3, 0.0, 2.0);
        let inverse = t.try_inverse().unwrap();
        let cases = [
            (
                Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0)),
                vec![(1.0, 0.0), (2.0, 0.0), (3.0, 0.0)],
            ),
            (
                Matrix3::new(2.0, 0.0, 0.0, 0.0, 1.0, -3.0, 0.0, 3.0, 1.0),
                vec![(2.0, 0.0), (1.0, 3.0), (1.0, -3.0)],
            ),
        ];
        for (d, expected) in cases {
            let roots = characteristic_roots(&(t * d * inverse));
            for (re, im) in expected {
                let closest = roots
                    .iter()
                    .map(|z| (z - Complex::new(re, im)).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(closest < 1e-10, "{re} + {im}i not among {roots:?}");
            }
        }
    }

    #[test]
    fn steady_states_are_zeros_of_the_flow_with_the_jacobians_eigenvalues() {
        // Random clusters without symmetry: every state is a zero of (1) (to 1e-12 of the
        // flow's scale), its eigenvalues are those of a central-difference Jacobian of (1)
        // on the tangent plane (1e-6 relative: O(h^2) with h = 1e-5), antipodes have
        // opposite stability, node pairs outnumber saddle pairs by one (Poincare-Hopf), and
        // the basins with the unresolved starts account for every start.
        for seed in [1, 2, 3, 4] {
            let (mobility, analysis, force) = analyse(random_cluster(8, seed, 0.05, 0.5));
            assert!(!analysis.every_orientation_steady);
            let c: Matrix3<f64> = mobility.matrix().fixed_view::<3, 3>(3, 0).into_owned();
            let strength = force.norm();
            let rate = strength * c.norm();
            let (mut nodes, mut saddles) = (0, 0);
            for s in &analysis.states {
                let n = s.gravity_body;
                assert!(flow(&c, strength, &n).norm() < 1e-12 * rate);
                let e1 = n.cross(&Vector3::z()).normalize();
                let e2 = n.cross(&e1);
                let h = 1e-5;
                let fd = Matrix2::from_fn(|i, k| {
                    let e = [e1, e2][k];
                    let plus = flow(&c, strength, &(n + e * h).normalize());
                    let minus = flow(&c, strength, &(n - e * h).normalize());
                    [e1, e2][i].dot(&(plus - minus)) / (2.0 * h)
                });
                let (tr, det) = (fd.trace(), fd.determinant());
                let disc = Complex::new(tr * tr / 4.0 - det, 0.0).sqrt();
                let half = Complex::new(tr / 2.0, 0.0);
                for (a, b) in [half - disc, half + disc].iter().zip(&s.eigenvalues) {
                    assert!((a - b).norm() < 1e-6 * rate, "{a} vs {b}");
                }
                let antipode = &analysis.states[analysis.nearest(&-n).unwrap()];
                let opposite = match s.stability {
                    Stability::Stable => Stability::Unstable,
                    Stability::Unstable => Stability::Stable,
                    other => other,
                };
                assert_eq!(antipode.stability, opposite);
                match s.stability {
                    Stability::Stable | Stability::Unstable => nodes += 1,
                    Stability::Saddle => saddles += 1,
                    Stability::Neutral => {}
                }
            }
            assert_eq!(nodes / 2, saddles / 2 + 1, "seed {seed}: {analysis:?}");
            let basins: f64 = analysis.stable().map(|s| s.basin_fraction).sum();
            assert!((basins + analysis.unresolved_fraction - 1.0).abs() < 1e-12);
            assert!(analysis.stable().count() >= 1);
        }
    }

    #[test]
    fn the_helix_radius_and_pitch_are_those_of_the_integrated_screw() {
        // The lab motion V(t) = R_g(omega t) Q V_b integrated by the trapezoidal rule
        // (1e5 intervals: error ~1e-10): after half a turn the centroid is a diameter
        // across the axis, after a full turn one pitch down it. Relative 1e-8.
        let g = -Vector3::y();
        let q = UnitQuaternion::from_euler_angles(0.4, -0.3, 1.1);
        let n = q.inverse() * g;
        let v_b = Vector3::new(0.3, -1.2, 0.5);
        let w_b = n * 0.07;
        let m = SteadyMotion::new(&q, &v_b, &w_b, &g, 3.0);
        assert_eq!(m.motion, Motion::Helical);
        let omega = w_b.dot(&n);
        let period = 2.0 * std::f64::consts::PI / omega.abs();
        let displacement = |t_end: f64| {
            let steps = 100_000;
            let h = t_end / steps as f64;
            let v = |t: f64| UnitQuaternion::from_scaled_axis(g * omega * t) * (q * v_b);
            (0..steps).fold(Vector3::zeros(), |x, k| {
                x + (v(k as f64 * h) + v((k + 1) as f64 * h)) * (h / 2.0)
            })
        };
        let half = displacement(period / 2.0);
        let across = (half - g * half.dot(&g)).norm();
        assert!((across / (2.0 * m.helix_radius) - 1.0).abs() < 1e-8);
        let full = displacement(period);
        assert!((full.dot(&g) / m.helix_pitch.unwrap() - 1.0).abs() < 1e-8);
        assert!((full - g * full.dot(&g)).norm() < 1e-8 * m.helix_radius);
        assert!((m.terminal_velocity - full / period).norm() < 1e-8 * m.terminal_speed);
    }

    #[test]
    fn bad_force_and_options_are_errors() {
        let config = Configuration::single_body(random_cluster(4, 1, 0.1, 0.5)).unwrap();
        let mobility = BodyFrameMobility::new(&config, &SdOptions::default()).unwrap();
        let o = TerminalOptions::default();
        for force in [Vector3::zeros(), Vector3::new(f64::INFINITY, 0.0, 0.0)] {
            assert!(matches!(
                terminal_states(&mobility, &force, 3.0, &o),
                Err(TerminalError::BadForce(_))
            ));
        }
        let no_seeds = TerminalOptions { seeds: 0 };
        assert!(matches!(
            terminal_states(&mobility, &-Vector3::y(), 3.0, &no_seeds),
            Err(TerminalError::Options(_))
        ));
    }
}
