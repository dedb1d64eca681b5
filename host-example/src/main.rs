//! `host-example`: a small aggregation host that drives the eASD service over iceoryx2
//! shared memory. It starts the service itself as a child process with a unique name, or
//! connects to `--service NAME`. If the service dies the host says so and exits non-zero.
//!
//! - `aggregate` (the main job): aggregation by differential settling, see
//!   [`aggregate`]; writes CSV, an extended XYZ trajectory and a PNG chart.
//! - `settle FILE`: terminal velocity and settled orientation of an aggregate (XYZ file).
//! - `collide`: two linear trimers (thesis 8.2.2) advanced until contact or `--t-end`.
//! - `pbe`: a population balance (sectional, fixed pivot) of aggregation by differential
//!   sedimentation with its kernel from the service, see [`pbe`]. Built with the `mpi`
//!   feature, `mpirun -np K host-example pbe ...` shares the kernel's work among K ranks,
//!   each with its own service ([`pbe::distribution`]).
//!
//! Exit codes: 0 success, 1 a failure while running, 2 bad input (`pbe`: nothing computed,
//! the kernel cache untouched).

mod aggregate;
mod pbe;
mod scene;
mod service;

use clap::{Parser, Subcommand};
use easd_protocol::{EntryKind, OnContactCode, RequestHeader, RequestKind, Status, WireEntry};
use pbe::distribution::Group;
use scene::{HostScene, Sphere};
use serde_json::json;
use service::{OnDemand, Service};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Example host of the eASD co-simulation service.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    /// Connect to this running service instead of starting one.
    #[arg(long, global = true)]
    service: Option<String>,
    /// Deadline of each request, s.
    #[arg(long, global = true, default_value_t = 120.0)]
    timeout: f64,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Aggregation by differential settling (the main job).
    Aggregate(aggregate::AggregateArgs),
    /// Population balance with the differential-sedimentation kernel from the engine.
    Pbe(pbe::PbeArgs),
    /// Terminal velocity and settled orientation of one aggregate.
    Settle {
        /// XYZ file in units of the sphere radius.
        file: PathBuf,
    },
    /// A vertical trimer above a horizontal one, offset by --dx, --dz (radii).
    Collide {
        /// Offset across the lower trimer, radii.
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
        dx: f64,
        /// Offset along the lower trimer, radii.
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
        dz: f64,
        /// Largest simulated time, a/u0.
        #[arg(long, default_value_t = 100.0)]
        t_end: f64,
    },
    /// Run the service in this process (what the host starts as its child).
    #[command(hide = true)]
    Serve {
        /// Service name.
        #[arg(long)]
        service: String,
    },
}

/// Scales of the settle and collide scenes: 1 micron spheres in water, unit force per
/// sphere of `6 pi eta a^2 / s` so that one sphere settles at one radius per second.
const RADIUS: f64 = 1e-6;
const VISCOSITY: f64 = 1e-3;

fn unit_force() -> f64 {
    6.0 * std::f64::consts::PI * VISCOSITY * RADIUS * RADIUS
}

fn settle(file: &PathBuf, service: &mut Service) -> Result<serde_json::Value, String> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| format!("cannot read {}: {e}", file.display()))?;
    let xyz = easd::geometry::parse_xyz(&text).map_err(|e| format!("{}: {e}", file.display()))?;
    let scene = HostScene {
        spheres: xyz
            .positions
            .iter()
            .enumerate()
            .map(|(i, p)| Sphere {
                id: i as u64,
                body: 0,
                position: (p * RADIUS).into(),
            })
            .collect(),
        bodies: vec![(0, [1.0, 0.0, 0.0, 0.0])],
        force: [0.0, -unit_force(), 0.0],
    };
    let header = RequestHeader::new(RequestKind::Characterise, RADIUS, VISCOSITY);
    let (reply, entries) = service
        .call(header, &scene.entries())
        .map_err(|e| e.to_string())?
        .map_err(|r| r.to_string())?;
    let body = entries
        .iter()
        .find(|e| e.kind == EntryKind::Body as u32)
        .ok_or("no body in the answer")?;
    let v = body.velocity.map(|c| c / RADIUS);
    let w = body.angular_velocity;
    // Status OK: the body converged onto a stable terminal state and `time_reached` is
    // its stationary time; Warning: not converged (the message says why), no such time.
    let converged = reply.status == Status::Ok as u32;
    Ok(json!({
        "converged": converged,
        "terminal_velocity": v,
        "terminal_speed": (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt(),
        "orientation": body.orientation,
        "rotation_rate": (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt(),
        "message": reply.message_text(),
        "t_stationary": converged.then_some(reply.time_reached),
        "steps": reply.steps,
    }))
}

fn collide(
    dx: f64,
    dz: f64,
    t_end: f64,
    service: &mut Service,
) -> Result<serde_json::Value, String> {
    let dynamic = easd::dynamics::TrimerScene::Collision { dx, dz, d_min: 4.0 }
        .build()
        .map_err(|e| e.to_string())?;
    let mut scene = HostScene {
        spheres: Vec::new(),
        bodies: Vec::new(),
        force: [0.0, -unit_force(), 0.0],
    };
    for (b, body) in dynamic.bodies.iter().enumerate() {
        let q = body.orientation;
        scene.bodies.push((b as u64, [q.w, q.i, q.j, q.k]));
        for p in body.world_positions() {
            scene.spheres.push(Sphere {
                id: scene.spheres.len() as u64,
                body: b as u64,
                position: (p * RADIUS).into(),
            });
        }
    }
    let mut header = RequestHeader::new(RequestKind::Advance, RADIUS, VISCOSITY);
    header.duration = t_end;
    header.dt = 0.05;
    header.on_contact = OnContactCode::Stop as u32;
    let (reply, entries) = service
        .call(header, &scene.entries())
        .map_err(|e| e.to_string())?
        .map_err(|r| r.to_string())?;
    let contact = reply.contacts().first().copied();
    let lower: Vec<&WireEntry> = entries
        .iter()
        .filter(|e| e.kind == EntryKind::Body as u32)
        .collect();
    Ok(json!({
        "dx": dx,
        "dz": dz,
        "contact": contact.is_some(),
        "t_contact": contact.map(|c| c.time),
        "t_reached": reply.time_reached,
        "steps": reply.steps,
        "body_centres": lower.iter().map(|e| e.position.map(|c| c / RADIUS)).collect::<Vec<_>>(),
    }))
}

/// Why the host stopped: the message and the exit code.
struct Failure {
    message: String,
    code: u8,
}

impl From<String> for Failure {
    fn from(message: String) -> Self {
        Failure { message, code: 1 }
    }
}

impl From<&str> for Failure {
    fn from(message: &str) -> Self {
        message.to_owned().into()
    }
}

impl From<pbe::PbeError> for Failure {
    fn from(error: pbe::PbeError) -> Self {
        match error {
            pbe::PbeError::Input(message) => Failure { message, code: 2 },
            pbe::PbeError::Run(message) => message.into(),
        }
    }
}

fn run(cli: &Cli) -> Result<String, Failure> {
    if let Command::Serve { service } = &cli.command {
        iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
        easd::service::serve(service).map_err(|e| e.to_string())?;
        return Ok(String::new());
    }
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    if !(cli.timeout.is_finite() && cli.timeout > 0.0) {
        return Err("--timeout must be a positive number of seconds".into());
    }
    let timeout = Duration::from_secs_f64(cli.timeout);
    if let Command::Pbe(args) = &cli.command {
        return run_pbe(cli, args, timeout);
    }
    let mut service = match &cli.service {
        Some(name) => Service::connect(name, timeout)?,
        None => Service::start(timeout)?,
    };
    let start = Instant::now();
    let value = match &cli.command {
        Command::Aggregate(args) => {
            let s = aggregate::run(args, &mut service)?;
            let outputs = [
                "aggregation.csv",
                "sizes.csv",
                "trajectory.xyz",
                "aggregation.png",
                "checkpoint.bin",
            ]
            .map(|f| args.out.join(f).display().to_string());
            json!({
                "aggregates_initial": s.initial,
                "aggregates_final": s.fin,
                "spheres_initial": s.spheres.0,
                "spheres_final": s.spheres.1,
                "merges": s.merges,
                "time_s": s.time,
                "steps": s.steps,
                "wall_s": start.elapsed().as_secs_f64(),
                "outputs": outputs,
            })
        }
        Command::Settle { file } => settle(file, &mut service)?,
        Command::Collide { dx, dz, t_end } => collide(*dx, *dz, *t_end, &mut service)?,
        Command::Serve { .. } | Command::Pbe(_) => unreachable!("handled above"),
    };
    Ok(serde_json::to_string_pretty(&value).unwrap_or_default())
}

/// `pbe` on the ranks of this process's group (an MPI job with the `mpi` feature, else
/// this process alone): rank 0 prints the summary or the error; the other ranks print
/// nothing and exit with the same code. The failure returned has been reported already.
fn run_pbe(cli: &Cli, args: &pbe::PbeArgs, timeout: Duration) -> Result<String, Failure> {
    let group = pbe_group()?;
    match pbe_on(group.as_ref(), cli, args, timeout) {
        Ok(summary) => Ok(summary
            .map(|s| serde_json::to_string_pretty(&s).unwrap_or_default())
            .unwrap_or_default()),
        Err(error) => {
            // Said before MPI is finalised: once a rank has exited non-zero, mpirun may
            // end the others at any moment.
            let Failure { message, code } = Failure::from(error);
            if group.rank() == 0 {
                report(&message);
            }
            Err(Failure {
                message: String::new(),
                code,
            })
        }
    }
}

/// Checks the options, then runs `pbe` with a service of this rank's own, started at its
/// first request.
fn pbe_on(
    group: &dyn Group,
    cli: &Cli,
    args: &pbe::PbeArgs,
    timeout: Duration,
) -> Result<Option<serde_json::Value>, pbe::PbeError> {
    args.validate()?;
    if group.size() > 1 && cli.service.is_some() {
        return Err(pbe::PbeError::Input(
            "--service cannot be used under mpirun: every rank starts its own service".into(),
        ));
    }
    let prefix = match group.size() {
        1 => "host".to_owned(),
        _ => format!("host-rank{}", group.rank()),
    };
    let mut service = OnDemand::new(|| match &cli.service {
        Some(name) => Service::connect(name, timeout),
        None => Service::start_named(&prefix, timeout),
    });
    pbe::run(args, group, &mut service)
}

/// The ranks of the MPI job this process belongs to.
#[cfg(feature = "mpi")]
fn pbe_group() -> Result<Box<dyn Group>, String> {
    Ok(Box::new(pbe::mpi_world::World::initialize()?))
}

/// This process alone (built without the `mpi` feature).
#[cfg(not(feature = "mpi"))]
fn pbe_group() -> Result<Box<dyn Group>, String> {
    Ok(Box::new(pbe::distribution::Alone))
}

/// The one line of a failure, on stderr.
fn report(message: &str) {
    eprintln!("host-example: error: {message}");
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(&cli) {
        Ok(text) => {
            if !text.is_empty() {
                println!("{text}");
            }
            ExitCode::SUCCESS
        }
        Err(Failure { message, code }) => {
            // Empty when reported already (`pbe`, by rank 0 for all ranks).
            if !message.is_empty() {
                report(&message);
            }
            ExitCode::from(code)
        }
    }
}
