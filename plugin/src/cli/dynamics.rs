//! `easd settle` and `easd collide`: time integration from the command line, with JSON
//! summaries, extended-XYZ trajectories (OVITO reads them) and CSV time series.

use super::commands::{parse_vector, read_geometry, scene_boundary, CliError};
use super::progress::Progress;
use super::{CollideArgs, SettleArgs};
use crate::dynamics::{
    advance_observed, inclination_deg, settle, settle_in_cell, AdvanceOptions, AdvanceReport,
    BodyCoupling, CellSettleSummary, ContactEvent, ContactOutcome, Integrator, Motion, OnContact,
    Scene, SettleOptions, SettleSummary, SteadyMotion, TerminalState, TrimerScene, Twist,
};
use crate::geometry::{write_xyz, Configuration};
use crate::stokesian::{choose_auto, Boundary, Model, SdOptions, DEFAULT_TOLERANCE};
use nalgebra::{UnitQuaternion, Vector3};
use serde_json::{json, Map, Value};
use std::ops::ControlFlow;
use std::path::Path;
use std::time::Instant;

/// The comment line of an extended-XYZ frame at time `t`.
fn frame_comment(t: f64) -> String {
    format!("Properties=species:S:1:pos:R:3:body:I:1 Time={t}")
}

fn write_file(path: &Path, text: &str) -> Result<(), CliError> {
    std::fs::write(path, text).map_err(|e| CliError::Write {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}

fn check_every(every: usize) -> Result<(), CliError> {
    match every {
        0 => Err(CliError::Usage("--every must be at least 1".into())),
        _ => Ok(()),
    }
}

pub(super) fn settle_command(args: &SettleArgs) -> Result<String, CliError> {
    let integrator: Integrator = args.integrator.parse()?;
    let gravity = parse_vector(&args.gravity, "--gravity")?;
    check_every(args.every)?;
    let xyz = read_geometry(&args.file)?;
    let config = Configuration::new(xyz.positions, &xyz.labels)?;
    let boundary = scene_boundary(&args.boundary)?;
    let n = config.len();
    let mut progress = Progress::from_args(&args.progress);
    // `auto` (the default): the cheapest rung within 1% for this body, chosen once; rung 1
    // then evaluates it once for the body's geometry.
    let (model, estimated_error) = if args.model == "auto" {
        let choice = progress.while_running(
            || choose_auto(&config, &boundary, DEFAULT_TOLERANCE),
            |t| {
                format!(
                    "settle: choosing the model for {n} spheres, {:.1} s",
                    t.as_secs_f64()
                )
            },
        )?;
        (choice.model, Some(choice.estimated_error))
    } else {
        (args.model.parse::<Model>()?, None)
    };
    let options = SettleOptions {
        dt: args.dt,
        t_end: args.t_end,
        integrator,
        gravity,
        window_time: args.window_time,
        tolerance: args.stationary_tolerance,
        integrate: !args.fixed_point_only,
        seeds: args.seeds,
        sd: SdOptions {
            model,
            boundary,
            ..SdOptions::default()
        },
        step_tolerance: args.tolerance,
    };
    if config.n_bodies() > 1 && boundary != Boundary::Free {
        progress.finish();
        return settle_cell_command(args, &config, &options, estimated_error);
    }
    let start = Instant::now();
    let summary = progress.while_running(
        || settle(&config, &options),
        move |t| {
            format!(
                "settle: {n} spheres, {model}, {integrator}, dt {}: {:.1} s",
                args.dt.map_or("auto".to_string(), |dt| dt.to_string()),
                t.as_secs_f64()
            )
        },
    );
    let wall_s = start.elapsed().as_secs_f64();
    progress.finish();
    let summary = summary?;
    if let Some(path) = &args.csv {
        write_file(path, &settle_csv(&summary))?;
    }
    if let Some(path) = &args.trajectory {
        write_file(path, &settle_trajectory(&summary, &config, args.every))?;
    }
    Ok(if args.json {
        let mut value = settle_json(&summary, &config, model, integrator, wall_s);
        value["estimated_error"] = json!(estimated_error);
        value.to_string()
    } else {
        settle_text(&summary, config.len(), model, integrator, wall_s)
    })
}

/// `easd settle` of a file with several bodies in a periodic cell: the bodies settle
/// together, merging on contact (`dynamics::settle_in_cell`).
fn settle_cell_command(
    args: &SettleArgs,
    config: &Configuration,
    options: &SettleOptions,
    estimated_error: Option<f64>,
) -> Result<String, CliError> {
    if args.csv.is_some() || args.trajectory.is_some() || args.fixed_point_only {
        return Err(CliError::Usage(
            "--csv, --trajectory and --fixed-point-only take one body; a file of several bodies in a periodic cell prints its summary only".into(),
        ));
    }
    let start = Instant::now();
    let summary: CellSettleSummary = settle_in_cell(config, options)?;
    let wall_s = start.elapsed().as_secs_f64();
    let u = summary.mean_velocity;
    let bodies: Vec<Value> = summary
        .bodies
        .iter()
        .map(|b| {
            let q = b.orientation.quaternion();
            json!({
                "label": b.label,
                "spheres": b.spheres,
                "centre": b.centre.as_slice(),
                "orientation": [q.w, q.i, q.j, q.k],
                "velocity": b.velocity.as_slice(),
                "angular_velocity": b.angular_velocity.as_slice(),
            })
        })
        .collect();
    let Boundary::Periodic { cell, tolerance } = options.sd.boundary else {
        unreachable!("called for periodic cells only")
    };
    let value = json!({
        "n": config.len(),
        "bodies": summary.bodies.len(),
        "model": options.sd.model.name(),
        "estimated_error": estimated_error,
        "integrator": options.integrator.name(),
        "boundary": "periodic",
        "box": cell.sides().as_slice(),
        "ewald_tolerance": tolerance,
        "converged": summary.converged,
        "reason": summary.reason,
        "state": Value::Null,
        "terminal_velocity": u.as_slice(),
        "terminal_speed": u.norm(),
        "body_states": bodies,
        "merges": summary.events.len(),
        "events": summary.events.iter().map(event_json).collect::<Vec<_>>(),
        "window": summary.window,
        "t_stationary": summary.t_stationary,
        "t_reached": summary.t_reached,
        "steps": summary.steps,
        "wall_s": wall_s,
    });
    Ok(if args.json {
        value.to_string()
    } else {
        format!(
            "{} spheres in {} bodies ({} merges), periodic cell {:?}, model {}, {} steps, {:.3} s\n{}\nmean velocity [{:.6}, {:.6}, {:.6}] u0 (speed {:.6})\n",
            config.len(),
            summary.bodies.len(),
            summary.events.len(),
            cell.sides().as_slice(),
            options.sd.model,
            summary.steps,
            wall_s,
            summary.t_stationary.map_or_else(
                || format!("NOT CONVERGED: {}", summary.reason.as_deref().unwrap_or("unknown")),
                |t| format!("stationary at t = {t:.1} a/u0")
            ),
            u.x,
            u.y,
            u.z,
            u.norm(),
        )
    })
}

/// The time series of a settling run as CSV, one row per step.
fn settle_csv(summary: &SettleSummary) -> String {
    let mut csv = String::from("t,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz\n");
    for s in &summary.samples {
        let q = s.orientation.quaternion();
        let row = [
            s.t,
            s.position.x,
            s.position.y,
            s.position.z,
            q.w,
            q.i,
            q.j,
            q.k,
        ]
        .into_iter()
        .chain(s.velocity.iter().copied())
        .chain(s.angular_velocity.iter().copied())
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(",");
        csv.push_str(&row);
        csv.push('\n');
    }
    csv
}

/// Every `every`-th step of a settling run as extended-XYZ frames of the body's spheres.
fn settle_trajectory(summary: &SettleSummary, config: &Configuration, every: usize) -> String {
    let c0 = config.body_centres()[0];
    let labels = config.body_labels().repeat(config.len());
    let mut text = String::new();
    for s in summary.samples.iter().step_by(every) {
        let world: Vec<Vector3<f64>> = config
            .positions()
            .iter()
            .map(|p| s.position + s.orientation * (p - c0))
            .collect();
        text.push_str(&write_xyz(&world, Some(&labels), &frame_comment(s.t)));
    }
    text
}

/// The text report of `easd settle`.
fn settle_text(
    summary: &SettleSummary,
    n: usize,
    model: Model,
    integrator: Integrator,
    wall_s: f64,
) -> String {
    let m = &summary.motion;
    let v = m.terminal_velocity;
    let q = summary.orientation.quaternion();
    let state = match (summary.converged, m.motion) {
        (true, Motion::Helical) => format!(
            "helical: rotation rate {:.6e} u0/a, helix radius {:.6e} a, pitch {:.6e} a",
            m.rotation_rate,
            m.helix_radius,
            m.helix_pitch.unwrap_or(f64::NAN)
        ),
        (true, Motion::Translating) => "translating".to_string(),
        (false, _) => format!(
            "NOT CONVERGED: {}",
            summary.reason.as_deref().unwrap_or("unknown")
        ),
    };
    format!(
        "{n} spheres, model {model}, integrator {integrator}, {} steps{}, {wall_s:.3} s\n{state}\nterminal velocity [{:.6}, {:.6}, {:.6}] u0 (speed {:.6}), stationary at t = {}\norientation [w,x,y,z] = [{:.6}, {:.6}, {:.6}, {:.6}]\n{} stable state(s)\n",
        summary.steps,
        summary.dt.map_or(String::new(), |dt| format!(" of {dt:.4} a/u0")),
        v.x,
        v.y,
        v.z,
        m.terminal_speed,
        summary
            .t_stationary
            .map_or("not reached".to_string(), |t| format!("{t:.1} a/u0")),
        q.w,
        q.i,
        q.j,
        q.k,
        summary.terminal.as_ref().map_or(0, |t| t.stable().count()),
    )
}

/// The fields of a steady motion (DESIGN section 6 names).
fn motion_fields(m: &SteadyMotion, orientation: &UnitQuaternion<f64>) -> Map<String, Value> {
    let v = m.terminal_velocity;
    let q = orientation.quaternion();
    let Value::Object(map) = json!({
        "state": m.motion.name(),
        "terminal_velocity": [v.x, v.y, v.z],
        "terminal_speed": m.terminal_speed,
        "orientation": [q.w, q.i, q.j, q.k],
        "rotation_rate": m.rotation_rate,
        "helix_radius": m.helix_radius,
        "helix_pitch": m.helix_pitch,
        "right_handed": m.right_handed,
    }) else {
        unreachable!("an object literal")
    };
    map
}

/// One steady state: its motion, stability, linearisation and basin.
fn state_json(s: &TerminalState) -> Value {
    let mut map = motion_fields(&s.motion, &s.orientation);
    let n = s.gravity_body;
    map.insert("stability".into(), json!(s.stability.name()));
    map.insert("basin_fraction".into(), json!(s.basin_fraction));
    map.insert(
        "eigenvalues".into(),
        json!(s
            .eigenvalues
            .iter()
            .map(|m| [m.re, m.im])
            .collect::<Vec<_>>()),
    );
    map.insert("relaxation_time".into(), json!(s.relaxation_time()));
    map.insert("gravity_body".into(), json!([n.x, n.y, n.z]));
    Value::Object(map)
}

/// The JSON report of `easd settle` (field names: DESIGN section 6).
fn settle_json(
    summary: &SettleSummary,
    config: &Configuration,
    model: Model,
    integrator: Integrator,
    wall_s: f64,
) -> Value {
    let mut map = motion_fields(&summary.motion, &summary.orientation);
    if !summary.converged {
        map.insert("state".into(), Value::Null);
    }
    let terminal = summary.terminal.as_ref();
    let stable: Vec<Value> = terminal.map_or(Vec::new(), |t| {
        t.stable_indices()
            .map(|k| {
                let mut value = state_json(&t.states[k]);
                let check = summary.confirmations.iter().find(|c| c.state == k);
                value["confirmed"] = json!(check.map(|c| c.confirmed));
                value["confirmation_deviation"] = json!(check.map(|c| c.deviation));
                value
            })
            .collect()
    });
    let steady: Vec<Value> =
        terminal.map_or(Vec::new(), |t| t.states.iter().map(state_json).collect());
    let last = summary.samples.last().map(|s| {
        let q = s.orientation.quaternion();
        [q.w, q.i, q.j, q.k]
    });
    for (key, value) in [
        ("n", json!(config.len())),
        ("model", json!(model.name())),
        ("integrator", json!(integrator.name())),
        ("converged", json!(summary.converged)),
        ("reason", json!(summary.reason)),
        ("stable_states", json!(stable)),
        ("steady_states", json!(steady)),
        (
            "every_orientation_steady",
            json!(terminal.map(|t| t.every_orientation_steady)),
        ),
        (
            "unresolved_basin_fraction",
            json!(terminal.map(|t| t.unresolved_fraction)),
        ),
        ("seeds", json!(terminal.map(|t| t.seeds))),
        ("dt", json!(summary.dt)),
        ("window", json!(summary.window)),
        (
            "fixed_point_deviation",
            json!(summary.fixed_point_deviation),
        ),
        ("final_orientation", json!(last)),
        ("t_stationary", json!(summary.t_stationary)),
        ("steps", json!(summary.steps)),
        ("wall_s", json!(wall_s)),
    ] {
        map.insert(key.into(), value);
    }
    Value::Object(map)
}

fn trimer_scene(args: &CollideArgs) -> Result<TrimerScene, CliError> {
    let d = args.d_min;
    Ok(match args.scene.as_str() {
        "collision" => TrimerScene::Collision {
            dx: args.dx,
            dz: args.dz,
            d_min: d.unwrap_or(4.0),
        },
        "t" => TrimerScene::T {
            d_min: d.unwrap_or(1.0),
        },
        "l" => TrimerScene::L {
            d_min: d.unwrap_or(1.0),
        },
        "inclined" => TrimerScene::Inclined {
            phi_deg: args.phi,
            d_min: d.unwrap_or(8.19),
        },
        other => {
            return Err(CliError::Usage(format!(
                "unknown scene {other:?}; known scenes: collision, t, l, inclined"
            )))
        }
    })
}

fn event_json(e: &ContactEvent) -> Value {
    json!({
        "t": e.t,
        "bodies": e.bodies,
        "spheres": e.spheres,
        "gap": e.gap,
        "outcome": match e.outcome {
            ContactOutcome::Stopped => "stopped",
            ContactOutcome::Merged => "merged",
            ContactOutcome::Bounced => "bounced",
        },
    })
}

/// The model of `easd collide`: `auto` is chosen once for the two trimers (their geometry
/// does not change).
fn collide_model(
    args: &CollideArgs,
    scene: &Scene,
    boundary: &Boundary,
) -> Result<Model, CliError> {
    Ok(if args.model == "auto" {
        choose_auto(&scene.configuration()?, boundary, DEFAULT_TOLERANCE)?.model
    } else {
        args.model.parse()?
    })
}

fn collide_options(
    args: &CollideArgs,
    integrator: Integrator,
    model: Model,
    boundary: Boundary,
) -> AdvanceOptions {
    AdvanceOptions {
        integrator,
        dt: args.dt,
        sd: SdOptions {
            model,
            boundary,
            ..SdOptions::default()
        },
        // The collision studies compare with the thesis: the full solve, as there.
        coupling: BodyCoupling::Dense,
        contact_distance: args.contact_distance,
        on_contact: if args.merge {
            OnContact::Merge {
                sticking_probability: args.sticking_probability,
                seed: args.seed,
            }
        } else {
            OnContact::Stop
        },
        tolerance: args.tolerance,
    }
}

/// The recorded steps of `easd collide`: extended-XYZ frames and CSV rows, each only when
/// its file was asked for.
struct Recording {
    trajectory: Option<String>,
    csv: Option<String>,
}

impl Recording {
    fn new(args: &CollideArgs) -> Self {
        Self {
            trajectory: args.trajectory.as_ref().map(|_| String::new()),
            csv: args.csv.as_ref().map(|_| {
                "t,body,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,inclination_deg,min_gap\n".into()
            }),
        }
    }

    fn record(&mut self, scene: &Scene, twists: &[Twist], boundary: &Boundary) {
        if let Some(trajectory) = &mut self.trajectory {
            let labels: Vec<i64> = scene
                .sphere_body()
                .iter()
                .map(|&b| scene.bodies[b].label)
                .collect();
            trajectory.push_str(&write_xyz(
                &scene.world_positions(),
                Some(&labels),
                &frame_comment(scene.time),
            ));
        }
        if let Some(csv) = &mut self.csv {
            let gap = scene.min_gap_in(boundary);
            for (body, twist) in scene.bodies.iter().zip(twists) {
                let q = body.orientation.quaternion();
                let values = [scene.time, body.label as f64]
                    .into_iter()
                    .chain(body.centre.iter().copied())
                    .chain([q.w, q.i, q.j, q.k])
                    .chain(twist.v.iter().copied())
                    .chain(twist.w.iter().copied())
                    .chain([inclination_deg(body), gap]);
                let row: Vec<String> = values.map(|v| v.to_string()).collect();
                csv.push_str(&row.join(","));
                csv.push('\n');
            }
        }
    }

    fn write(&self, args: &CollideArgs) -> Result<(), CliError> {
        for (path, text) in [(&args.trajectory, &self.trajectory), (&args.csv, &self.csv)] {
            if let (Some(path), Some(text)) = (path, text) {
                write_file(path, text)?;
            }
        }
        Ok(())
    }
}

pub(super) fn collide_command(args: &CollideArgs) -> Result<String, CliError> {
    let integrator: Integrator = args.integrator.parse()?;
    check_every(args.every)?;
    let boundary = scene_boundary(&args.boundary)?;
    let mut scene = trimer_scene(args)?.build()?;
    if args.hold_lower {
        scene.held = vec![scene.bodies[0].label];
    }
    let model = collide_model(args, &scene, &boundary)?;
    let options = collide_options(args, integrator, model, boundary);
    let mut recording = Recording::new(args);
    let initial = crate::dynamics::body_velocities(&mut scene, &options.sd, options.coupling)?;
    recording.record(&scene, &initial, &boundary);
    let mut progress = Progress::from_args(&args.progress);
    let mut passed = false;
    let mut step = 0usize;
    let start = Instant::now();
    let report = advance_observed(&mut scene, args.t_end, &options, |scene, twists| {
        step += 1;
        if step % args.every == 0 {
            recording.record(scene, twists, &boundary);
        }
        progress.update(|| {
            format!(
                "collide: t = {:.2} / {:.0} a/u0, min gap {:.4} a",
                scene.time,
                args.t_end,
                scene.min_gap_in(&boundary)
            )
        });
        // Passed: the upper body's centre 6 a below the lower one's (in a cell: of its
        // nearest image), no contact left.
        passed = scene.bodies.len() == 2 && {
            let d = scene.bodies[1].centre - scene.bodies[0].centre;
            let d = match &boundary {
                Boundary::Free => d,
                Boundary::Periodic { cell, .. } => cell.minimum_image(&d),
            };
            d.y < -6.0
        };
        if passed {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })?;
    let wall_s = start.elapsed().as_secs_f64();
    progress.finish();
    recording.write(args)?;
    let outcome = match (report.events.first(), passed) {
        (Some(_), _) => "contact",
        (None, true) => "pass",
        (None, false) => "undecided",
    };
    let encounter = Encounter {
        model,
        integrator,
        boundary,
        outcome,
        report,
        wall_s,
    };
    Ok(if args.json {
        encounter.json(args, &scene).to_string()
    } else {
        encounter.text(args, &scene)
    })
}

/// What `easd collide` found.
struct Encounter {
    model: Model,
    integrator: Integrator,
    boundary: Boundary,
    /// `contact`, `pass` or `undecided`.
    outcome: &'static str,
    report: AdvanceReport,
    wall_s: f64,
}

impl Encounter {
    /// The JSON report (field names: docs/dynamics.md, "`easd collide`").
    fn json(&self, args: &CollideArgs, scene: &Scene) -> Value {
        let report = &self.report;
        let inclination: Vec<f64> = scene.bodies.iter().map(inclination_deg).collect();
        json!({
            "scene": args.scene,
            "boundary": match &self.boundary {
                Boundary::Free => json!("free"),
                Boundary::Periodic { .. } => json!("periodic"),
            },
            "box": match &self.boundary {
                Boundary::Free => Value::Null,
                Boundary::Periodic { cell, .. } => json!(cell.sides().as_slice()),
            },
            "dx": args.dx,
            "dz": args.dz,
            "held": scene.held,
            "model": self.model.name(),
            "integrator": self.integrator.name(),
            "dt": args.dt,
            "contact_distance": args.contact_distance,
            "outcome": self.outcome,
            "t_contact": report.events.first().map(|e| e.t),
            "events": report.events.iter().map(event_json).collect::<Vec<_>>(),
            "merges": report.merges,
            "t_reached": report.t_reached,
            "steps": report.steps,
            "shortened_steps": report.shortened_steps,
            "rejected_steps": report.rejected_steps,
            "evaluations": report.evaluations,
            "linear_iterations": report.linear_iterations,
            "factorisations": report.factorisations,
            "min_gap": report.min_gap,
            "inclination_deg": inclination,
            "wall_s": self.wall_s,
        })
    }

    /// The one-line text report.
    fn text(&self, args: &CollideArgs, scene: &Scene) -> String {
        format!(
            "{} scene, dx {} dz {}: {}{} after {} steps (t = {:.4}), min gap {:.3e} a, {:.2} s\n",
            args.scene,
            args.dx,
            args.dz,
            self.outcome,
            self.report
                .events
                .first()
                .map_or(String::new(), |e| format!(
                    " at t = {:.6} between spheres {:?}",
                    e.t, e.spheres
                )),
            self.report.steps,
            scene.time,
            self.report.min_gap,
            self.wall_s
        )
    }
}
