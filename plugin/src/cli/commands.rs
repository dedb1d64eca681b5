//! What each `easd` subcommand computes and prints.

use super::{
    BoundaryArg, BoundaryArgs, CharacterizeArgs, Cli, Command, DragArgs, GenerateArgs, Generator,
    RenderArgs, ResistanceArgs, SceneArgs, ServeArgs,
};
use crate::characterize::{
    collision_radius, contact_components, longest_distance, mass_radius_dimension, projected_area,
    radius_of_gyration, CONTACT_TOLERANCE,
};
use crate::correlations::{posdrag, PosdragError};
use crate::dynamics::{DynamicsError, SettleError, UnknownIntegrator};
use crate::generate::{dlca, tunable, DlcaOptions, GenerateError};
use crate::geometry::{
    parse_xyz, write_xyz, Configuration, GeometryError, XyzError, XyzGeometry,
    INTRA_BODY_OVERLAP_TOLERANCE,
};
use crate::periodic::{EwaldInfo, PeriodicCell};
use crate::stokesian::{
    choose_with_resistance, drag_along, AutoError, Boundary, ChosenResistance, DragError, Model,
    NearFieldOptions, SdError, SdOptions, StokesianSystem, UnknownModel, DEFAULT_TOLERANCE,
};
use nalgebra::{DMatrix, Vector3};
use serde_json::json;
use std::time::Instant;

/// Why a command failed; printed as one line.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The geometry file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The geometry file is malformed.
    #[error("{path}: {source}")]
    Xyz {
        /// The file.
        path: String,
        /// What is wrong.
        source: XyzError,
    },
    /// The geometry is invalid.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// The hydrodynamics failed.
    #[error(transparent)]
    Sd(#[from] SdError),
    /// The drag could not be computed.
    #[error(transparent)]
    Drag(#[from] DragError),
    /// A generator refused its parameters or failed.
    #[error(transparent)]
    Generate(#[from] GenerateError),
    /// The settling run failed.
    #[error(transparent)]
    Settle(#[from] SettleError),
    /// The time integration failed.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// Unknown integrator name.
    #[error(transparent)]
    Integrator(#[from] UnknownIntegrator),
    /// Unknown model name.
    #[error(transparent)]
    Model(#[from] UnknownModel),
    /// `auto` could not choose a model (tolerance out of range or unreachable).
    #[error(transparent)]
    Auto(#[from] AutoError),
    /// The output file could not be written.
    #[error("cannot write {path}: {reason}")]
    Write {
        /// The file.
        path: String,
        /// What failed.
        reason: String,
    },
    /// An option has an invalid value.
    #[error("{0}")]
    Usage(String),
    /// The service could not start or failed.
    #[error(transparent)]
    Serve(#[from] crate::service::ServeError),
}

impl CliError {
    /// The process exit status: 2 for bad input (a usage error, an unreadable or invalid
    /// geometry, an option out of range), as for command-line syntax errors; 1 when a
    /// method failed on valid input.
    pub fn exit_code(&self) -> u8 {
        use crate::dynamics::TerminalError;
        match self {
            CliError::Usage(_)
            | CliError::Read { .. }
            | CliError::Xyz { .. }
            | CliError::Geometry(_)
            | CliError::Integrator(_)
            | CliError::Model(_)
            | CliError::Auto(AutoError::Tolerance(_))
            | CliError::Dynamics(
                DynamicsError::Options(_)
                | DynamicsError::Geometry(_)
                | DynamicsError::BodyTooLong { .. },
            )
            | CliError::Settle(
                SettleError::Options(_)
                | SettleError::SeveralBodies(_)
                | SettleError::Terminal(TerminalError::BadForce(_) | TerminalError::Options(_))
                | SettleError::Dynamics(
                    DynamicsError::Options(_)
                    | DynamicsError::Geometry(_)
                    | DynamicsError::BodyTooLong { .. },
                ),
            ) => 2,
            _ => 1,
        }
    }
}

/// Runs a parsed command line and returns what to print.
pub fn run(cli: &Cli) -> Result<String, CliError> {
    match &cli.command {
        Command::Resistance(args) => resistance(args),
        Command::Drag(args) => drag(args),
        Command::Characterize(args) => characterize(args),
        Command::Render(args) => render(args),
        Command::Generate(args) => generate(args),
        Command::Settle(args) => super::dynamics::settle_command(args),
        Command::Collide(args) => super::dynamics::collide_command(args),
        Command::Serve(args) => serve_command(args),
    }
}

/// A geometry file with its model and boundary, as the hydrodynamic commands load it (the
/// engine's time-stepping state is [`crate::dynamics::Scene`]).
struct LoadedScene {
    config: Configuration,
    options: SdOptions,
    /// `auto`'s estimate of the chosen model's error (`None` for a model given by name).
    estimated_error: Option<f64>,
    /// The resistance `auto` computed while choosing, and the seconds the choice took
    /// (one body in free space with the default near field).
    chosen: Option<(ChosenResistance, f64)>,
}

pub(super) fn read_geometry(file: &std::path::Path) -> Result<XyzGeometry, CliError> {
    let path = file.display().to_string();
    let text = std::fs::read_to_string(file).map_err(|source| CliError::Read {
        path: path.clone(),
        source,
    })?;
    parse_xyz(&text).map_err(|source| CliError::Xyz { path, source })
}

fn load_scene(args: &SceneArgs) -> Result<LoadedScene, CliError> {
    let boundary = scene_boundary(&args.boundary)?;
    let auto = args.model == "auto";
    let named: Option<Model> = if auto {
        None
    } else {
        Some(args.model.parse()?)
    };
    if args.tolerance.is_some() && !auto {
        return Err(CliError::Usage(format!(
            "--tolerance applies to --model auto, not to the named model {}",
            args.model
        )));
    }
    if let Some(cutoff) = args
        .lubrication_cutoff
        .filter(|c| !(c.is_finite() && *c >= 2.0))
    {
        return Err(CliError::Usage(format!(
            "--lubrication-cutoff must be a finite centre distance >= 2, got {cutoff}"
        )));
    }
    let xyz = read_geometry(&args.file)?;
    let mut config = Configuration::new(xyz.positions, &xyz.labels)?;
    if let Boundary::Periodic { cell, .. } = &boundary {
        // Bodies given across the boundary are made whole (minimum image), so that the
        // reported centres and the rigid-body arms are those of whole bodies.
        let whole = cell.unwrap_bodies(config.positions(), config.body_of());
        cell.check_overlaps(&whole, config.body_of(), INTRA_BODY_OVERLAP_TOLERANCE)
            .map_err(SdError::from)?;
        config = Configuration::new(whole, &xyz.labels)?;
    }
    let (model, estimated_error, chosen) = match named {
        Some(model) => (model, None, None),
        None => {
            let tolerance = args.tolerance.unwrap_or(DEFAULT_TOLERANCE);
            let start = Instant::now();
            let (choice, resistance) = choose_with_resistance(&config, &boundary, tolerance)?;
            let chosen = resistance
                .filter(|_| args.lubrication_cutoff.is_none())
                .map(|r| (r, start.elapsed().as_secs_f64()));
            (choice.model, Some(choice.estimated_error), chosen)
        }
    };
    let options = SdOptions {
        model,
        near_field: NearFieldOptions {
            cutoff: args.lubrication_cutoff,
            ..NearFieldOptions::default()
        },
        boundary,
    };
    Ok(LoadedScene {
        config,
        options,
        estimated_error,
        chosen,
    })
}

/// The boundary of `--boundary`, `--box` and `--ewald-tolerance`.
pub(super) fn scene_boundary(args: &BoundaryArgs) -> Result<Boundary, CliError> {
    if args.boundary == BoundaryArg::Free && args.ewald_tolerance.is_some() {
        return Err(CliError::Usage(
            "--ewald-tolerance needs --boundary periodic (free space has no Ewald sum)".into(),
        ));
    }
    match (args.boundary, &args.box_side) {
        (BoundaryArg::Free, None) => Ok(Boundary::Free),
        (BoundaryArg::Free, Some(_)) => {
            Err(CliError::Usage("--box needs --boundary periodic".into()))
        }
        (BoundaryArg::Periodic, None) => Err(CliError::Usage(
            "--boundary periodic needs --box L (or Lx,Ly,Lz) in units of a".into(),
        )),
        (BoundaryArg::Periodic, Some(text)) => {
            let sides: Vec<f64> = text
                .split(',')
                .map(|p| p.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| {
                    CliError::Usage(format!("--box expects L or Lx,Ly,Lz, got {text:?}"))
                })?;
            let cell = match sides[..] {
                [l] => PeriodicCell::cubic(l),
                [x, y, z] => PeriodicCell::orthorhombic(Vector3::new(x, y, z)),
                _ => {
                    return Err(CliError::Usage(format!(
                        "--box expects L or Lx,Ly,Lz, got {text:?}"
                    )))
                }
            }
            .map_err(SdError::from)?;
            Ok(Boundary::Periodic {
                cell,
                tolerance: args
                    .ewald_tolerance
                    .unwrap_or(crate::stokesian::DEFAULT_EWALD_TOLERANCE),
            })
        }
    }
}

/// The boundary fields of the JSON output.
fn boundary_json(options: &SdOptions, ewald: Option<EwaldInfo>) -> serde_json::Value {
    match options.boundary {
        Boundary::Free => json!({"boundary": "free"}),
        Boundary::Periodic { cell, tolerance } => {
            let p = ewald.map(|e| {
                json!({
                    "xi": e.parameters.xi,
                    "real_cutoff": e.parameters.real_cutoff,
                    "wave_cutoff": e.parameters.wave_cutoff,
                    "tolerance": tolerance,
                    "error_estimate": e.parameters.error_estimate(),
                    "lattice_vectors": e.lattice_vectors,
                    "wave_vectors": e.wave_vectors,
                })
            });
            json!({"boundary": "periodic", "box": cell.sides().as_slice(), "ewald": p})
        }
    }
}

/// What a hydrodynamic command computed besides its answer.
struct Solved {
    matrix: DMatrix<f64>,
    lubricated_pairs: usize,
    wall_s: f64,
    /// Boundary fields for the JSON output.
    boundary: serde_json::Value,
    warnings: Vec<String>,
}

/// The body resistance, with the number of lubricated pairs, wall time, boundary and
/// warnings: the one `auto` computed while choosing (its wall time that of the choice), or
/// a new evaluation.
fn body_resistance(scene: &LoadedScene) -> Result<Solved, CliError> {
    if let Some((chosen, wall_s)) = &scene.chosen {
        return Ok(Solved {
            matrix: chosen.matrix.clone(),
            lubricated_pairs: chosen.lubricated_pairs,
            wall_s: *wall_s,
            boundary: boundary_json(&scene.options, None),
            warnings: Vec::new(),
        });
    }
    let start = Instant::now();
    let system = StokesianSystem::new(&scene.config, &scene.options)?;
    let matrix = system.body_resistance();
    Ok(Solved {
        matrix,
        lubricated_pairs: system.lubricated_pairs(),
        wall_s: start.elapsed().as_secs_f64(),
        boundary: boundary_json(&scene.options, system.ewald_info()),
        warnings: system.warnings().to_vec(),
    })
}

/// Adds the boundary fields and warnings to `value`.
fn with_boundary(mut value: serde_json::Value, solved: &Solved) -> serde_json::Value {
    if let (Some(map), Some(extra)) = (value.as_object_mut(), solved.boundary.as_object()) {
        map.extend(extra.clone());
        map.insert("warnings".into(), json!(solved.warnings));
    }
    value
}

/// Warnings as text lines.
fn warning_lines(solved: &Solved) -> String {
    solved
        .warnings
        .iter()
        .map(|w| format!("warning: {w}\n"))
        .collect()
}

fn resistance(args: &ResistanceArgs) -> Result<String, CliError> {
    let scene = load_scene(&args.scene)?;
    let solved = body_resistance(&scene)?;
    let (lubricated_pairs, wall_s) = (solved.lubricated_pairs, solved.wall_s);
    let rows: Vec<Vec<f64>> = solved
        .matrix
        .row_iter()
        .map(|r| r.iter().copied().collect())
        .collect();
    let value = json!({
        "model": scene.options.model.name(),
        "estimated_error": scene.estimated_error,
        "n": scene.config.len(),
        "bodies": scene.config.body_labels(),
        "centres": centres(&scene.config),
        "matrix": rows,
        "lubricated_pairs": lubricated_pairs,
        "wall_s": wall_s,
    });
    let value = with_boundary(value, &solved);
    Ok(if args.scene.json {
        value.to_string()
    } else {
        let mut text = warning_lines(&solved);
        text += &format!(
            "{} spheres, {} bodies, model {}, {:.3} s\nbody resistance (F_hydro = -R [V, W]; units 6*pi*eta*a^k):\n",
            scene.config.len(),
            scene.config.n_bodies(),
            scene.options.model,
            wall_s
        );
        for row in &rows {
            let cells: Vec<String> = row.iter().map(|v| format!("{v:>12.6}")).collect();
            text.push_str(&cells.join(" "));
            text.push('\n');
        }
        text
    })
}

fn drag(args: &DragArgs) -> Result<String, CliError> {
    let direction = parse_vector(&args.direction, "--direction")?;
    let scene = load_scene(&args.scene)?;
    let solved = body_resistance(&scene)?;
    let (lubricated_pairs, wall_s) = (solved.lubricated_pairs, solved.wall_s);
    let drag = drag_along(&solved.matrix, &direction)?;
    let n = scene.config.len() as f64;
    let value = json!({
        "model": scene.options.model.name(),
        "estimated_error": scene.estimated_error,
        "n": scene.config.len(),
        "bodies": scene.config.body_labels(),
        "direction": direction.normalize().as_slice(),
        "drag": drag.fixed,
        "drag_per_body": drag.fixed_per_body,
        "drag_torque_free": drag.torque_free,
        "drag_per_sphere": drag.fixed / n,
        "lubricated_pairs": lubricated_pairs,
        "wall_s": wall_s,
    });
    let value = with_boundary(value, &solved);
    Ok(if args.scene.json {
        value.to_string()
    } else {
        warning_lines(&solved) + &format!(
            "{} spheres, {} bodies, model {}, {:.3} s\ndrag (no rotation): {:.6} (6*pi*eta*a*U), {:.6} per sphere\ndrag (torque-free): {:.6}\n",
            scene.config.len(),
            scene.config.n_bodies(),
            scene.options.model,
            wall_s,
            drag.fixed,
            drag.fixed / n,
            drag.torque_free
        )
    })
}

fn characterize(args: &CharacterizeArgs) -> Result<String, CliError> {
    let direction = parse_vector(&args.direction, "--direction")?;
    if direction.norm() == 0.0 {
        return Err(CliError::Usage(
            "--direction must be a non-zero vector".into(),
        ));
    }
    let xyz = read_geometry(&args.file)?;
    let config = Configuration::single_body(xyz.positions)?;
    let p = config.positions();
    let (rgyr, rc, lmax) = (
        radius_of_gyration(p),
        collision_radius(p),
        longest_distance(p),
    );
    let (components, contacts) = contact_components(&config, CONTACT_TOLERANCE);
    let area = projected_area(p, &direction);
    // Mass-radius fit (eq. 5.10) between 2a and R_gyr: meaningful for large aggregates
    // (null when that range is empty).
    let mass_radius = mass_radius_dimension(p, 2.0, rgyr, 12);
    let prediction = match posdrag(p, &direction) {
        Ok(prediction) => Some(prediction),
        Err(PosdragError::TooFewSpheres) => None,
        Err(e) => return Err(CliError::Usage(e.to_string())),
    };
    let posdrag_json = prediction.as_ref().map(|pd| {
        let q = pd.orientation.quaternion();
        json!({
            "orientation": [q.w, q.i, q.j, q.k],
            "drag": pd.drag,
            "projected_area": pd.projected_area,
            "rgyr": pd.rgyr,
            "mass_ratio": pd.mass_ratio,
            "inclination_deg": pd.inclination_deg,
            "warnings": pd.warnings,
        })
    });
    let value = json!({
        "n": p.len(),
        "rgyr": rgyr,
        "rc": rc,
        "lmax": lmax.length,
        "lmax_ends": [lmax.ends.0, lmax.ends.1],
        "projected_area": area,
        "direction": direction.normalize().as_slice(),
        "df_mass_radius": mass_radius.map(|f| f.exponent),
        "kf_mass_radius": mass_radius.map(|f| f.prefactor),
        "contacts": contacts,
        "connected": components.len() == 1,
        "components": components.len(),
        "posdrag": posdrag_json,
    });
    Ok(if args.json {
        value.to_string()
    } else {
        let mut text = format!(
            "{} spheres, {} contacts, {} component(s)\nR_gyr = {rgyr:.6} a, R_c = {rc:.6} a, l_max = {:.6} a (spheres {} and {})\nprojected area along the direction: {area:.6} a^2\n",
            p.len(),
            contacts,
            components.len(),
            lmax.length,
            lmax.ends.0,
            lmax.ends.1
        );
        if let Some(pd) = prediction {
            let q = pd.orientation.quaternion();
            text.push_str(&format!(
                "posdrag: drag {:.4} (6*pi*eta*a*U), projected area {:.4} a^2, inclination {:.1} deg, orientation [w,x,y,z] = [{:.6}, {:.6}, {:.6}, {:.6}]\n",
                pd.drag, pd.projected_area, pd.inclination_deg, q.w, q.i, q.j, q.k
            ));
            for w in &pd.warnings {
                text.push_str(&format!("warning: {w}\n"));
            }
        }
        text
    })
}

fn render(args: &RenderArgs) -> Result<String, CliError> {
    let view = parse_vector(&args.view, "--view")?;
    if view.norm() == 0.0 {
        return Err(CliError::Usage("--view must be a non-zero vector".into()));
    }
    if !(16..=4096).contains(&args.size) {
        return Err(CliError::Usage(format!(
            "--size must be 16 to 4096, got {}",
            args.size
        )));
    }
    let xyz = read_geometry(&args.file)?;
    let config = Configuration::new(xyz.positions, &xyz.labels)?;
    let image = crate::render::depth_view(config.positions(), &view, args.size);
    let path = args.out.display().to_string();
    let failed = |reason: String| CliError::Write {
        path: path.clone(),
        reason,
    };
    let file = std::fs::File::create(&args.out).map_err(|e| failed(e.to_string()))?;
    image
        .write_png(std::io::BufWriter::new(file))
        .map_err(|e| failed(e.to_string()))?;
    Ok(format!(
        "wrote {path} ({} x {} px, {} spheres)",
        image.width,
        image.height,
        config.len()
    ))
}

fn generate(args: &GenerateArgs) -> Result<String, CliError> {
    let (positions, comment) = match args.generator {
        Generator::Dlca { n, seed } => (
            dlca(n, seed, &DlcaOptions::default())?,
            format!("DLCA aggregate, N = {n}, seed {seed} (easd generate dlca); one rigid body"),
        ),
        Generator::Tunable { n, df, kf, seed } => (
            tunable(n, df, kf, seed)?,
            format!("tunable aggregate, N = {n}, Df = {df}, kf = {kf}, seed {seed} (easd generate tunable); one rigid body"),
        ),
    };
    let text = write_xyz(&positions, None, &comment);
    match &args.out {
        None => Ok(text),
        Some(path) => {
            std::fs::write(path, text).map_err(|e| CliError::Write {
                path: path.display().to_string(),
                reason: e.to_string(),
            })?;
            Ok(format!(
                "wrote {} ({} spheres)",
                path.display(),
                positions.len()
            ))
        }
    }
}

fn centres(config: &Configuration) -> Vec<[f64; 3]> {
    config
        .body_centres()
        .iter()
        .map(|c| [c.x, c.y, c.z])
        .collect()
}

pub(super) fn parse_vector(text: &str, option: &str) -> Result<Vector3<f64>, CliError> {
    let parts: Vec<f64> = text
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| CliError::Usage(format!("{option} expects x,y,z, got {text:?}")))?;
    match parts[..] {
        [x, y, z] if parts.iter().all(|v| v.is_finite()) => Ok(Vector3::new(x, y, z)),
        _ => Err(CliError::Usage(format!(
            "{option} expects three finite numbers x,y,z, got {text:?}"
        ))),
    }
}

/// Runs the service; logs go to stderr (`RUST_LOG`, default `info`), the summary to stdout.
fn serve_command(args: &ServeArgs) -> Result<String, CliError> {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    if !(args.max_request_seconds.is_finite() && args.max_request_seconds > 0.0) {
        return Err(CliError::Usage(format!(
            "--max-request-seconds must be a positive number, got {}",
            args.max_request_seconds
        )));
    }
    let workers = args.workers.unwrap_or_else(crate::service::default_workers);
    if !(1..=easd_protocol::limits::MAX_CLIENTS).contains(&workers) {
        return Err(CliError::Usage(format!(
            "--workers must be 1 to {}, got {workers}",
            easd_protocol::limits::MAX_CLIENTS
        )));
    }
    let options = crate::service::ServeOptions {
        allow_remote_shutdown: args.allow_remote_shutdown,
        wall_budget: std::time::Duration::from_secs_f64(args.max_request_seconds),
        workers,
        fresh_solves: args.fresh_solves,
    };
    let summary = crate::service::serve_with(&args.service, &options)?;
    Ok(serde_json::json!({
        "service": args.service,
        "requests": summary.requests,
        "errors": summary.errors,
        "stopped_by": if summary.by_request { "shutdown request" } else { "signal" },
    })
    .to_string())
}
