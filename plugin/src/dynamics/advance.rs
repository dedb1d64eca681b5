//! The engine's one time-stepping entry point, [`advance`]: rigid bodies in free space under
//! their external loads, body velocities from the mobility problem at every evaluation
//! (rung 1 when one body is left), contacts located in time and either reported or merged.
//!
//! # Contacts
//! Two bodies are in contact when the surface gap of some pair of their spheres is at most
//! the contact distance `delta` (thesis 8.2.1: 0.04% of a diameter, `delta = 0.0008 a`).
//! After every step the engine checks the gaps at the step's end and at three interior
//! points of a cubic Hermite interpolant of every sphere's path; if any falls below
//! `delta`, or a stage of the step overlapped, the step fraction `theta` at which the
//! closest gap first reaches `delta` is found by safeguarded regula falsi (Illinois) and
//! bisection, re-integrating the step from its start each time (RK4 for the Adams methods,
//! the method itself otherwise), until the gap is within [`CONTACT_PRECISION`] of `delta`
//! below it (or the bracket is [`LOCATE_TOLERANCE`] of the step wide); that state is the
//! contact state.
//! A contact is therefore never stepped over, and an accepted state never overlaps. A step
//! that overlaps without a contact (a stage of a too-large step in stiff lubrication, or a
//! bounced pair) is shortened to its last clear fraction.
//!
//! On a contact the caller's [`OnContact`] applies: `Stop` ends the call at the contact
//! (the event is reported; calling again reports it again at once, so the caller must
//! separate or merge the bodies), `Merge` draws whether the contact sticks (probability
//! `p`): if so, the two bodies become one rigid body ([`ContactOutcome::Merged`]); if not
//! ([`ContactOutcome::Bounced`]), the pair goes on as two bodies, touching like hard
//! spheres: while its gap is below `2 delta`, normal contact forces (the least that stop
//! it approaching) act at its closest spheres, so it may slide, roll and separate but not
//! close further; it is not reported again until its gap has reopened beyond `2 delta`.
//! Steps that would still make it overlap are shortened, and if none avoids it
//! [`DynamicsError::Overlap`] is returned.
//!
//! # Failures
//! No call leaves a non-finite or overlapping state: a failing step returns an error and
//! the scene stays at the last accepted state (see [`DynamicsError`]).

use super::cell::{cell_of, check_scene, merged_length, wrap_scene};
use super::contacts::{may_close_within, PairGap, Snapshot};
use super::history::History;
use super::integrators::Integrator;
use super::lie::{Pose, Twist};
use super::merge::{merge_bodies, sticks};
use super::options::{validate, AdvanceOptions, OnContact};
use super::report::{AdvanceReport, ContactEvent, ContactOutcome, DynamicsError};
use super::scene::Scene;
use super::steppers::{adams, bs32, cf4, euler, Eval, Step};
use super::velocities::{poses, prepare, twists_at, SolveMemory, WarmStart};
use crate::geometry::GeometryError;
use crate::periodic::{PeriodicCell, PeriodicError};
use crate::stokesian::SdError;
use std::ops::ControlFlow;

/// Narrowest bracket of the contact search, as a fraction of the step (30 bisections).
pub const LOCATE_TOLERANCE: f64 = 1e-9;

/// A located contact's gap lies within this fraction of the contact distance below it
/// (unless the bracket reached [`LOCATE_TOLERANCE`] first).
pub const CONTACT_PRECISION: f64 = 1e-7;

/// Smallest adaptive step, relative to `dt`.
const MIN_FRACTION: f64 = 1e-12;

/// Step fractions at which the Hermite interpolant is checked between a step's ends.
const INTERIOR: [f64; 3] = [0.25, 0.5, 0.75];

/// Advances `scene` by `duration` (see the module doc); returns what happened.
pub fn advance(
    scene: &mut Scene,
    duration: f64,
    options: &AdvanceOptions,
) -> Result<AdvanceReport, DynamicsError> {
    advance_observed(scene, duration, options, |_, _| ControlFlow::Continue(()))
}

/// [`advance`] that calls `observer(scene, twists)` after every accepted step with the
/// body velocities of the new state; `ControlFlow::Break` ends the call there.
pub fn advance_observed(
    scene: &mut Scene,
    duration: f64,
    options: &AdvanceOptions,
    observer: impl FnMut(&Scene, &[Twist]) -> ControlFlow<()>,
) -> Result<AdvanceReport, DynamicsError> {
    advance_observed_with(
        scene,
        duration,
        options,
        &mut SolveMemory::default(),
        observer,
    )
}

/// [`advance_observed`] whose matrix-free solves start from `memory` (the solutions a
/// previous call of the same scene left, [`SolveMemory`]) and leave the latest there, so
/// that a host advancing a periodic cell one call at a time pays what the later steps of
/// one call pay. Dense solves ignore it.
pub fn advance_observed_with(
    scene: &mut Scene,
    duration: f64,
    options: &AdvanceOptions,
    memory: &mut SolveMemory,
    observer: impl FnMut(&Scene, &[Twist]) -> ControlFlow<()>,
) -> Result<AdvanceReport, DynamicsError> {
    validate(duration, options)?;
    scene.validate()?;
    let cell = cell_of(&options.sd);
    if let Some(cell) = &cell {
        check_scene(scene, cell)?;
        wrap_scene(scene, cell);
    }
    let mut run = Run {
        o: options,
        cell,
        report: AdvanceReport {
            min_gap: f64::INFINITY,
            ..AdvanceReport::default()
        },
        warm: WarmStart::continuing(memory),
    };
    let outcome = run.drive(scene, duration, observer);
    run.warm.keep_in(memory);
    outcome
}

impl Run<'_> {
    /// The steps of [`advance_observed_with`] after its checks.
    fn drive(
        &mut self,
        scene: &mut Scene,
        duration: f64,
        mut observer: impl FnMut(&Scene, &[Twist]) -> ControlFlow<()>,
    ) -> Result<AdvanceReport, DynamicsError> {
        let options = self.o;
        let start = scene.time;
        let t_end = start + duration;
        if self.contacts_now(scene)?.is_break() {
            return Ok(self.finish(scene, start));
        }
        prepare(scene, &options.sd, options.coupling)?;
        let mut f0 = self.eval(scene, &poses(scene))?;
        while let Some((h, last)) = next_step(scene, options, t_end) {
            let Some((step, end, theta)) = self.attempt(scene, &f0, h)? else {
                continue;
            };
            let time = if theta == 1.0 && last {
                t_end
            } else {
                scene.time + h * theta
            };
            self.accept(scene, &step, (&f0, &end), h, theta, time);
            f0 = end;
            let events = self.report.events.len();
            if self.contacts_now(scene)?.is_break() {
                return Ok(self.finish(scene, start));
            }
            // A merge changes the bodies, a bounce adds contact forces: new velocities.
            if self.report.events.len() != events {
                prepare(scene, &options.sd, options.coupling)?;
                f0 = self.eval(scene, &poses(scene))?;
            }
            if observer(scene, &f0).is_break() {
                self.report.stopped = true;
                return Ok(self.finish(scene, start));
            }
        }
        Ok(self.finish(scene, start))
    }
}

/// The next step from `scene.time` towards `t_end`: its length (`dt`, or the adaptive
/// step of BS3(2) when shorter; the remainder when shorter still) and whether it is the
/// last. `None` when `t_end` is reached (within `1e-9` of a planned step).
fn next_step(scene: &Scene, options: &AdvanceOptions, t_end: f64) -> Option<(f64, bool)> {
    let planned = match options.integrator {
        Integrator::Bs32 => scene.adaptive_step.unwrap_or(options.dt).min(options.dt),
        _ => options.dt,
    };
    let remaining = t_end - scene.time;
    if remaining <= 1e-9 * planned {
        return None;
    }
    // A remainder within rounding of the planned step is the planned step, so that a
    // host advancing by `dt` per call keeps the Adams history.
    let last = remaining <= planned * (1.0 + 1e-9);
    let h = if last && remaining < planned * (1.0 - 1e-9) {
        remaining
    } else {
        planned
    };
    Some((h, last))
}

/// A step tried from the current state.
enum Trial {
    /// The adaptive control rejected it with this error estimate.
    Rejected(f64),
    /// Overlap in a stage or at the end.
    Crossed,
    /// An active gap at or below the contact distance, no overlap: its end state and
    /// velocities.
    Contact(Step, Vec<Twist>),
    /// No overlap, every active gap above the contact distance.
    Clear(Step, Vec<Twist>),
}

/// An accepted step, its end velocities and the accepted fraction of the tried step.
type Accepted = (Step, Vec<Twist>, f64);

struct Run<'a> {
    o: &'a AdvanceOptions,
    /// The periodic cell, if any.
    cell: Option<PeriodicCell>,
    report: AdvanceReport,
    /// The last matrix-free solution, the next one's starting point.
    warm: WarmStart,
}

/// An overlap found while evaluating velocities (in free space or through the periodic
/// boundary): the step crossed a contact.
fn is_overlap(e: &DynamicsError) -> bool {
    matches!(
        e,
        DynamicsError::Geometry(GeometryError::Overlap { .. })
            | DynamicsError::Sd(SdError::Geometry(GeometryError::Overlap { .. }))
            | DynamicsError::Sd(SdError::Periodic(PeriodicError::ImageOverlap { .. }))
    )
}

fn radii(scene: &Scene) -> Vec<f64> {
    scene.bodies.iter().map(|b| b.bounding_radius()).collect()
}

/// False for a pair that bounced and has not separated since.
fn active(scene: &Scene, g: &PairGap) -> bool {
    let pair = (
        scene.bodies[g.bodies.0].label,
        scene.bodies[g.bodies.1].label,
    );
    !scene
        .non_sticking
        .iter()
        .any(|&(a, b)| (a, b) == pair || (b, a) == pair)
}

impl Run<'_> {
    /// Sphere centres of the scene's bodies at poses `p`.
    fn snapshot(&self, scene: &Scene, p: &[Pose]) -> Snapshot {
        let offsets: Vec<&[_]> = scene.bodies.iter().map(|b| b.offsets.as_slice()).collect();
        Snapshot::at(&offsets, p, self.cell)
    }

    fn finish(&mut self, scene: &Scene, start: f64) -> AdvanceReport {
        self.report.t_reached = scene.time - start;
        self.report.linear_iterations = self.warm.iterations;
        self.report.factorisations = self.warm.factorisations;
        std::mem::take(&mut self.report)
    }

    fn eval(&mut self, scene: &Scene, p: &[Pose]) -> Result<Vec<Twist>, DynamicsError> {
        self.report.evaluations += 1;
        twists_at(
            scene,
            p,
            &self.o.sd,
            self.o.contact_distance,
            &mut self.warm,
        )
    }

    /// `None`: some pair overlaps; `Some(true)`: an active gap at or below the contact
    /// distance; `Some(false)`: clear.
    fn classify(&self, scene: &Scene, gaps: &[PairGap]) -> Option<bool> {
        if gaps.iter().any(|g| g.gap <= 0.0) {
            return None;
        }
        Some(
            gaps.iter()
                .any(|g| active(scene, g) && g.gap <= self.o.contact_distance),
        )
    }

    /// The integrator's step of `h` from the scene's state; `fraction`: a shortened
    /// re-integration, for which the Adams methods take an RK4 step.
    fn propose(
        &mut self,
        scene: &Scene,
        f0: &[Twist],
        h: f64,
        fraction: bool,
    ) -> Result<Step, DynamicsError> {
        let p0 = poses(scene);
        let radii = radii(scene);
        let mut count = 0;
        let o = self.o;
        let warm = &mut self.warm;
        let mut eval = |p: &[Pose]| {
            count += 1;
            twists_at(scene, p, &o.sd, o.contact_distance, warm)
        };
        let eval: &mut Eval = &mut eval;
        let step = match o.integrator {
            Integrator::Euler => Ok(euler(&p0, f0, h)),
            Integrator::Bs32 => bs32(&p0, f0, h, &radii, eval),
            Integrator::Ab2 | Integrator::Ab4 => match &scene.history {
                Some(hist)
                    if !fraction && hist.is_full() && hist.continues(o.integrator, h, &p0) =>
                {
                    Ok(adams(o.integrator, hist.past(), h))
                }
                _ => cf4(&p0, f0, h, eval),
            },
            Integrator::Rk4 => cf4(&p0, f0, h, eval),
        };
        self.report.evaluations += count;
        step
    }

    /// Tries a step of `theta h`.
    fn trial(
        &mut self,
        scene: &Scene,
        f0: &[Twist],
        h: f64,
        theta: f64,
    ) -> Result<Trial, DynamicsError> {
        let fraction = theta != 1.0;
        let step = match self.propose(scene, f0, h * theta, fraction) {
            Err(e) if is_overlap(&e) => return Ok(Trial::Crossed),
            other => other?,
        };
        if let (Integrator::Bs32, Some(error), false) = (self.o.integrator, step.error, fraction) {
            if error > self.o.tolerance {
                return Ok(Trial::Rejected(error));
            }
        }
        let gaps = self
            .snapshot(scene, &step.poses)
            .pair_gaps(&radii(scene), self.o.contact_distance);
        let Some(contact) = self.classify(scene, &gaps) else {
            return Ok(Trial::Crossed);
        };
        let end = match step.end.clone() {
            Some(end) => end,
            None => match self.eval(scene, &step.poses) {
                Err(e) if is_overlap(&e) => return Ok(Trial::Crossed),
                other => other?,
            },
        };
        Ok(match contact {
            true => Trial::Contact(step, end),
            false => Trial::Clear(step, end),
        })
    }

    /// One step from the scene's state: `None` when the adaptive control rejected it (the
    /// scene's next step is reduced), else the accepted step.
    fn attempt(
        &mut self,
        scene: &mut Scene,
        f0: &[Twist],
        h: f64,
    ) -> Result<Option<Accepted>, DynamicsError> {
        let crossed_at = match self.trial(scene, f0, h, 1.0)? {
            Trial::Rejected(error) => {
                let next = h * (0.9 * (self.o.tolerance / error).cbrt()).clamp(0.2, 0.9);
                if next < MIN_FRACTION * self.o.dt {
                    return Err(DynamicsError::StepUnderflow {
                        t: scene.time,
                        h: next,
                    });
                }
                scene.adaptive_step = Some(next);
                self.report.rejected_steps += 1;
                return Ok(None);
            }
            Trial::Contact(..) | Trial::Crossed => 1.0,
            Trial::Clear(step, end) => {
                // Between the ends: the Hermite interpolant of every sphere's path, where
                // some bodies may come that close on it.
                let radii = radii(scene);
                let p0 = poses(scene);
                let centres = |p: &[Pose]| p.iter().map(|p| p.x).collect::<Vec<_>>();
                if !may_close_within(
                    &centres(&p0),
                    &centres(&step.poses),
                    (f0, &end),
                    h,
                    &radii,
                    self.o.contact_distance,
                    self.cell.as_ref(),
                ) {
                    return Ok(Some((step, end, 1.0)));
                }
                let s0 = self.snapshot(scene, &p0);
                let s1 = self.snapshot(scene, &step.poses);
                let dip = INTERIOR.iter().copied().find(|&theta| {
                    let mid = Snapshot::hermite(&s0, &s1, (f0, &end), h, theta);
                    let gaps = mid.pair_gaps(&radii, self.o.contact_distance);
                    self.classify(scene, &gaps) != Some(false)
                });
                let Some(theta) = dip else {
                    return Ok(Some((step, end, 1.0)));
                };
                match self.trial(scene, f0, h, theta)? {
                    Trial::Contact(..) | Trial::Crossed => theta,
                    _ => return Ok(Some((step, end, 1.0))),
                }
            }
        };
        self.locate(scene, f0, h, crossed_at).map(Some)
    }

    /// Smallest gap of an active pair at poses `p`, minus the contact distance.
    fn active_excess(&self, scene: &Scene, p: &[Pose]) -> f64 {
        self.snapshot(scene, p)
            .closest_where(&radii(scene), |g| active(scene, g))
            .map_or(f64::INFINITY, |g| g.gap)
            - self.o.contact_distance
    }

    /// Root search on the step fraction between the clear start (`theta = 0`) and `hi`,
    /// where the step is not clear: the Illinois variant of regula falsi on
    /// `f(theta) = min active gap - delta` while both ends have a value (Dowell & Jarratt
    /// 1971, BIT 11:168), bisection while the upper end overlaps (no gap to interpolate).
    /// Ends at the first state with an active gap at or below the contact distance and
    /// within [`CONTACT_PRECISION`] of it (a contact), or when the bracket is narrower than
    /// [`LOCATE_TOLERANCE`]: at the contact state if one was found, else, when the state
    /// just past the boundary overlaps (a bounced pair closing, or a stage of a too-large
    /// step overlapping), at the last clear state (a shortened step).
    fn locate(
        &mut self,
        scene: &Scene,
        f0: &[Twist],
        h: f64,
        mut hi: f64,
    ) -> Result<Accepted, DynamicsError> {
        let (mut lo, mut clear, mut contact) = (0.0, None, None);
        let mut f_lo = self.active_excess(scene, &poses(scene));
        let mut f_hi: Option<f64> = None;
        let mut last_side = 0;
        let precision = CONTACT_PRECISION * self.o.contact_distance;
        while hi - lo > LOCATE_TOLERANCE {
            let mid = match f_hi {
                Some(fh) if f_lo.is_finite() && f_lo > fh => {
                    let w = hi - lo;
                    (lo + w * f_lo / (f_lo - fh)).clamp(lo + 0.01 * w, hi - 0.01 * w)
                }
                _ => 0.5 * (lo + hi),
            };
            match self.trial(scene, f0, h, mid)? {
                Trial::Clear(s, e) => {
                    f_lo = self.active_excess(scene, &s.poses);
                    if last_side == -1 {
                        f_hi = f_hi.map(|f| 0.5 * f);
                    }
                    last_side = -1;
                    (lo, clear) = (mid, Some((s, e, mid)));
                }
                Trial::Contact(s, e) => {
                    let f = self.active_excess(scene, &s.poses);
                    if last_side == 1 {
                        f_lo *= 0.5;
                    }
                    last_side = 1;
                    (hi, f_hi, contact) = (mid, Some(f), Some((s, e, mid)));
                    if f >= -precision {
                        break;
                    }
                }
                _ => (hi, f_hi, contact, last_side) = (mid, None, None, 0),
            }
        }
        if let Some(found) = contact.or(clear) {
            self.report.shortened_steps += 1;
            return Ok(found);
        }
        let closest = self
            .snapshot(scene, &poses(scene))
            .closest_where(&radii(scene), |_| true);
        Err(DynamicsError::Overlap {
            t: scene.time,
            bodies: closest.map_or([0, 0], |g| {
                [
                    scene.bodies[g.bodies.0].label,
                    scene.bodies[g.bodies.1].label,
                ]
            }),
            gap: closest.map_or(f64::NAN, |g| g.gap),
        })
    }

    /// Moves `scene` to the accepted `step`, the fraction `theta` of a step `h`, ending at
    /// `time` with `velocities` (at its start and its end): counts it, keeps or drops the
    /// Adams history, wraps the bodies into the cell, and sizes the next BS3(2) step from
    /// the step's error estimate (Hairer, Norsett & Wanner I, II.4: safety 0.9, factor in
    /// `[0.2, 5]`, at most `dt`).
    fn accept(
        &mut self,
        scene: &mut Scene,
        step: &Step,
        velocities: (&[Twist], &[Twist]),
        h: f64,
        theta: f64,
        time: f64,
    ) {
        let p0 = poses(scene);
        for (body, pose) in scene.bodies.iter_mut().zip(&step.poses) {
            body.centre = pose.x;
            body.orientation = pose.q;
        }
        scene.time = time;
        self.report.steps += 1;
        self.track_history(
            scene,
            (&p0, velocities.0),
            (&step.poses, velocities.1),
            h,
            theta,
        );
        if let Some(cell) = &self.cell {
            wrap_scene(scene, cell);
        }
        if let (Integrator::Bs32, Some(error)) = (self.o.integrator, step.error) {
            let grow = (0.9 * (self.o.tolerance / error.max(1e-300)).cbrt()).clamp(0.2, 5.0);
            scene.adaptive_step = Some((h * theta * grow).min(self.o.dt));
        }
    }

    /// Keeps the Adams history: a full step at the planned spacing extends it, anything
    /// else restarts it.
    fn track_history(
        &self,
        scene: &mut Scene,
        start: (&[Pose], &[Twist]),
        end: (&[Pose], &[Twist]),
        h: f64,
        theta: f64,
    ) {
        let i = self.o.integrator;
        if !matches!(i, Integrator::Ab2 | Integrator::Ab4) || theta != 1.0 {
            scene.history = None;
            return;
        }
        let mut history = match scene.history.take() {
            Some(hist) if hist.continues(i, h, start.0) => hist,
            _ => {
                let mut fresh = History::new(i, h);
                fresh.push(start.0.to_vec(), start.1.to_vec());
                fresh
            }
        };
        history.push(end.0.to_vec(), end.1.to_vec());
        scene.history = Some(history);
    }

    /// Handles every active pair at or within the contact distance now: reports it and
    /// stops, or merges / bounces it (repeatedly, until none is left). Also forgets
    /// bounced pairs whose gap has reopened beyond `2 delta`, and tracks the smallest gap.
    fn contacts_now(&mut self, scene: &mut Scene) -> Result<ControlFlow<()>, DynamicsError> {
        let delta = self.o.contact_distance;
        loop {
            let snapshot = self.snapshot(scene, &poses(scene));
            let radii = radii(scene);
            if let Some(g) = snapshot.closest_where(&radii, |_| true) {
                self.report.min_gap = self.report.min_gap.min(g.gap);
            }
            // Every pair within twice the contact distance: the contacts, and the bounced
            // pairs still in their zone (a pair not listed is farther apart).
            let gaps = snapshot.pair_gaps(&radii, 2.0 * delta);
            let labelled: Vec<(i64, i64, f64)> = gaps
                .iter()
                .map(|g| {
                    (
                        scene.bodies[g.bodies.0].label,
                        scene.bodies[g.bodies.1].label,
                        g.gap,
                    )
                })
                .collect();
            scene.non_sticking.retain(|&(a, b)| {
                labelled.iter().any(|&(x, y, gap)| {
                    ((x, y) == (a, b) || (y, x) == (a, b)) && gap <= 2.0 * delta
                })
            });
            let Some(g) = gaps
                .iter()
                .filter(|g| g.gap <= delta && active(scene, g))
                .min_by(|a, b| a.gap.total_cmp(&b.gap))
                .copied()
            else {
                return Ok(ControlFlow::Continue(()));
            };
            let (a, b) = g.bodies;
            let (ba, bb) = (&scene.bodies[a], &scene.bodies[b]);
            let mut event = ContactEvent {
                t: scene.time,
                bodies: [ba.label, bb.label],
                spheres: [ba.sphere_ids[g.spheres.0], bb.sphere_ids[g.spheres.1]],
                gap: g.gap,
                outcome: ContactOutcome::Stopped,
            };
            let OnContact::Merge {
                sticking_probability,
                seed,
            } = self.o.on_contact
            else {
                self.report.events.push(event);
                self.report.stopped = true;
                return Ok(ControlFlow::Break(()));
            };
            if sticks(sticking_probability, seed, event.t, event.spheres) {
                if let Some(cell) = &self.cell {
                    merged_length(scene, (a, b), &g.shift, cell)?;
                }
                event.outcome = ContactOutcome::Merged;
                merge_bodies(scene, (a, b), g.shift, self.cell.as_ref());
                self.report.merges += 1;
            } else {
                event.outcome = ContactOutcome::Bounced;
                scene.non_sticking.push((event.bodies[0], event.bodies[1]));
                scene.history = None;
            }
            self.report.events.push(event);
        }
    }
}
