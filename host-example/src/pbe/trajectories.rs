//! Collision efficiencies from trajectories, as the thesis' collision maps (8.2.2): two
//! aggregates settle freely, the faster one above the slower one with a horizontal offset,
//! and `Advance` with `Stop` tells whether they touch (contact distance 0.04% of a
//! diameter, thesis 8.2.1).
//!
//! Sample `s` of `S` for classes `(i, j)` takes a random member of each ensemble in its
//! settled orientation, turned by a random heading about the vertical, puts the faster of
//! the two above at a centroid height `H = 2 R_s` (`R_s = R_a + R_b`, collision radii,
//! thesis eq. 5.4) and a horizontal offset `d_s` drawn from the density `f` of
//! [`super::offsets`]. It advances in chunks of `R_s / dv_s` (the time to close one sum of
//! radii at the pair's own relative speed `dv_s`) until contact (a hit) or until the upper
//! aggregate has passed wholly below the lower one (a miss), at most [`MAX_CHUNKS`] chunks
//! (then a miss; the count is reported). A round of `S` samples
//! with no hit is followed by another, up to [`MAX_ROUNDS`].
//!
//! The collision rate of the pair is `dv_s` times the area of the offsets that hit;
//! relative to the class means of the kernel (`beta = E pi (R_i + R_j)^2 |v_i - v_j|`) the
//! importance-sampling estimate is
//!
//! `E = (1/S) sum_s c_s`, `c_s = hit_s dv_s / (f(d_s) pi (R_i + R_j)^2 |v_i - v_j|)`,
//!
//! with standard error `sd(c) / sqrt(S)`. Beside it, from the same draws, the straight-path
//! efficiency `E_G = (1/S) sum_s dv_s A_G,s / (pi (R_i + R_j)^2 |v_i - v_j|)`: the share of
//! the geometric flux whose straight vertical paths would touch (the shapes' own
//! cross-section, no hydrodynamic interaction), so that `E / E_G` is what the flow between
//! the two leaves of it.

use super::ensemble::Member;
use super::kernel::{ClassSpeed, PairEfficiency};
use super::offsets::Offsets;
use crate::scene::{HostScene, Sphere};
use crate::service::Service;
use easd::random::Rng;
use easd_protocol::{EntryKind, OnContactCode, RequestHeader, RequestKind, Status};
use nalgebra::{UnitQuaternion, Vector2, Vector3};
use std::f64::consts::{PI, TAU};

/// Rounds of samples drawn at most while no trajectory has hit (a pair whose efficiency
/// is small still gets a measured value; the stopping rule biases it upward by at most the
/// probability of a hit-free round).
pub const MAX_ROUNDS: usize = 8;

/// Chunks of `R_s / dv_s` after which an unfinished trajectory counts as a miss (a pass
/// takes 3 chunks at the free relative speed).
pub const MAX_CHUNKS: usize = 16;

/// How a pair of classes is sampled.
#[derive(Debug, Clone, Copy)]
pub struct Sampling {
    /// Trajectories per pair.
    pub samples: usize,
    /// Seed of members, headings and phase.
    pub seed: u64,
    /// Wire code of the model.
    pub model: u32,
    /// Engine step as a fraction of a chunk.
    pub step: f64,
}

/// What one trajectory did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    Hit,
    Passed,
    Unfinished,
}

/// `E(i, j)` of classes `i < j` from `sampling.samples` trajectories (module doc), or
/// further rounds of as many, up to [`MAX_ROUNDS`], while none has hit.
pub fn efficiency(
    classes: (usize, usize),
    members: (&[Member], &[Member]),
    means: (&ClassSpeed, &ClassSpeed),
    sampling: &Sampling,
    service: &mut Service,
) -> Result<PairEfficiency, String> {
    let mut rng = Rng::new(sampling.seed ^ ((classes.0 as u64) << 32) ^ classes.1 as u64);
    let reference =
        PI * (means.0.radius + means.1.radius).powi(2) * (means.0.speed - means.1.speed).abs();
    let n = sampling.samples;
    let (mut hits, mut unfinished, mut c, mut straight) = (0, 0, Vec::with_capacity(n), 0.0);
    let mut s = 0;
    while s < n || s % n != 0 || (hits == 0 && s < MAX_ROUNDS * n) {
        let pair = PlacedPair::draw(members, &mut rng);
        let offsets = Offsets::new(&pair.lower, &pair.upper, pair.reach());
        let d = offsets.draw(s, &mut rng);
        let outcome = if pair.dv > 0.0 {
            trajectory(&pair, d, sampling, service)?
        } else {
            Outcome::Passed
        };
        hits += usize::from(outcome == Outcome::Hit);
        unfinished += usize::from(outcome == Outcome::Unfinished);
        c.push(if outcome == Outcome::Hit {
            pair.dv / (offsets.density(&d) * reference)
        } else {
            0.0
        });
        straight += pair.dv * offsets.straight_path_area() / reference;
        s += 1;
    }
    let n = c.len();
    let mean = c.iter().sum::<f64>() / n as f64;
    let var = c.iter().map(|c| (c - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0).max(1.0);
    Ok(PairEfficiency {
        classes,
        value: mean,
        error: (var / n as f64).sqrt(),
        straight_path: straight / n as f64,
        hits,
        samples: n,
        unfinished,
        from: None,
    })
}

/// Two members in their settled orientations, each turned by a random heading about the
/// vertical, the faster to go above: sphere centres about the centroids, in `a`.
struct PlacedPair {
    lower: Vec<Vector3<f64>>,
    upper: Vec<Vector3<f64>>,
    /// Collision radii of the lower and upper member, `a`.
    radii: (f64, f64),
    /// Speed of the upper member less that of the lower, `u0` (not negative).
    dv: f64,
}

impl PlacedPair {
    /// A random member of each ensemble and two random headings.
    fn draw(members: (&[Member], &[Member]), rng: &mut Rng) -> Self {
        let a = &members.0[rng.below(members.0.len())];
        let b = &members.1[rng.below(members.1.len())];
        let (slow, fast) = if a.speed <= b.speed { (a, b) } else { (b, a) };
        let mut turned = |m: &Member| -> Vec<Vector3<f64>> {
            let q = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), TAU * rng.uniform());
            m.shape.iter().map(|p| q * p).collect()
        };
        Self {
            lower: turned(slow),
            upper: turned(fast),
            radii: (slow.radius, fast.radius),
            dv: fast.speed - slow.speed,
        }
    }

    /// `R_s`, the sum of the collision radii.
    fn reach(&self) -> f64 {
        self.radii.0 + self.radii.1
    }
}

/// One trajectory: the lower member's sphere centres about the origin, the upper one's
/// about `(d_x, 2 R_s, d_z)`.
fn trajectory(
    pair: &PlacedPair,
    d: Vector2<f64>,
    sampling: &Sampling,
    service: &mut Service,
) -> Result<Outcome, String> {
    let (reach, radii) = (pair.reach(), pair.radii);
    let above = Vector3::new(d.x, 2.0 * reach, d.y);
    let spheres = pair
        .lower
        .iter()
        .map(|p| (0, *p))
        .chain(pair.upper.iter().map(|p| (1, p + above)));
    let mut scene = HostScene {
        spheres: spheres
            .enumerate()
            .map(|(id, (body, p))| Sphere {
                id: id as u64,
                body,
                position: (p * crate::RADIUS).into(),
            })
            .collect(),
        bodies: vec![(0, [1.0, 0.0, 0.0, 0.0]), (1, [1.0, 0.0, 0.0, 0.0])],
        force: [0.0, -crate::unit_force(), 0.0],
    };
    let chunk = reach / pair.dv;
    let mut dt = sampling.step * chunk;
    for _ in 0..MAX_CHUNKS {
        let mut header = RequestHeader::new(RequestKind::Advance, crate::RADIUS, crate::VISCOSITY);
        header.model = sampling.model;
        header.duration = chunk;
        header.dt = dt;
        header.on_contact = OnContactCode::Stop as u32;
        let (reply, entries) = service
            .call(header, &scene.entries())
            .map_err(|e| format!("the service failed: {e}"))?
            .map_err(|r| format!("advance refused: {r}"))?;
        scene.update(&entries);
        if !reply.contacts().is_empty() {
            return Ok(Outcome::Hit);
        }
        if reply.status == Status::Discard as u32 {
            // A refused step: the entries hold the last accepted state; go on with half the step.
            dt /= 2.0;
            continue;
        }
        let height = |body: u64| {
            entries
                .iter()
                .find(|e| e.kind == EntryKind::Body as u32 && e.id == body)
                .map_or(0.0, |e| e.position[1] / crate::RADIUS)
        };
        if height(1) + radii.1 < height(0) - radii.0 {
            return Ok(Outcome::Passed);
        }
    }
    Ok(Outcome::Unfinished)
}
