//! The `easd` command line (DESIGN section 6). Every failure is one line on stderr and a
//! non-zero exit; field names of the JSON output are a contract.

mod commands;
mod dynamics;
mod progress;

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

pub use commands::{run, CliError};

/// eASD: Stokesian Dynamics for rigid aggregates of equal spheres.
///
/// Units: sphere radius a = 1 and 6*pi*eta = 1 (forces in 6*pi*eta*a*U, torques in
/// 6*pi*eta*a^2*U). Geometries are XYZ files: N, a comment, then `S x y z [body]`.
#[derive(Debug, Parser)]
#[command(name = "easd", version, about, long_about = None)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Rigid-body resistance matrix (6B x 6B) about each body's centroid.
    Resistance(ResistanceArgs),
    /// Drag of the bodies translating along a direction, held fixed and torque-free.
    Drag(DragArgs),
    /// Geometric measures of the aggregate (thesis ch. 5): radii, l_max, contacts.
    Characterize(CharacterizeArgs),
    /// Picture of the spheres: orthographic view coloured by depth, as PNG.
    Render(RenderArgs),
    /// Generate an aggregate as XYZ (stdout or --out).
    Generate(GenerateArgs),
    /// Settle one rigid aggregate under gravity to its stationary orientation.
    Settle(SettleArgs),
    /// Two linear trimers settling towards each other (thesis 8.2): contact or pass.
    Collide(CollideArgs),
    /// Run the co-simulation service on iceoryx2 shared memory (see docs/protocol.md).
    Serve(ServeArgs),
}

/// `easd serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// eASD service name; hosts connect with the same name.
    #[arg(long, default_value = "easd")]
    pub service: String,
    /// Honour Shutdown requests from any host (default: only from the process that
    /// started the service).
    #[arg(long)]
    pub allow_remote_shutdown: bool,
    /// Wall-clock budget of one request, s: an advance still running then stops at the
    /// next step with status Warning and the state reached.
    #[arg(long, default_value_t = easd_protocol::limits::DEFAULT_WALL_BUDGET_S)]
    pub max_request_seconds: f64,
    /// Requests answered at once, one per worker thread, 1 to 16 (default: the cores,
    /// at least 4); a host's own requests run one at a time.
    #[arg(long)]
    pub workers: Option<usize>,
    /// Start every matrix-free periodic solve from zero: answers then never depend on
    /// earlier requests, which otherwise start a scene's solves from the same host's
    /// previous request's solutions (velocities within the GMRES tolerance, for a fraction of the
    /// cost of a solve from zero; an Advance's contacts can follow that difference).
    #[arg(long)]
    pub fresh_solves: bool,
}

/// `easd collide`.
#[derive(Debug, Args)]
pub struct CollideArgs {
    /// Scene: collision (vertical trimer above a horizontal one, thesis 8.2.2), t, l or
    /// inclined (thesis 8.2.1).
    #[arg(long, default_value = "collision")]
    pub scene: String,
    /// Offset of the upper trimer across the lower one, units of a (collision scene).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub dx: f64,
    /// Offset of the upper trimer along the lower one, units of a (collision scene).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub dz: f64,
    /// Starting surface gap, units of a [default: 4 (collision), 1 (t, l), 8.19 (inclined)].
    #[arg(long)]
    pub d_min: Option<f64>,
    /// Inclination of the upper trimer from the horizontal, degrees (inclined scene).
    #[arg(long, default_value_t = 61.82)]
    pub phi: f64,
    /// Time step in a/u0 (bs32: the first and largest step).
    #[arg(long, default_value_t = 0.05)]
    pub dt: f64,
    /// Largest simulated time in a/u0.
    #[arg(long, default_value_t = 200.0)]
    pub t_end: f64,
    /// Integrator: euler, rk4, ab2, ab4, bs32.
    #[arg(long, default_value = "rk4")]
    pub integrator: String,
    /// Local error tolerance of bs32 (sphere displacement per step, units of a).
    #[arg(long, default_value_t = 1e-6)]
    pub tolerance: f64,
    /// Model: sd-fts (the thesis' method, the default here so that the encounters compare
    /// with its figures), auto (the cheapest rung within 1% for the trimers), rpy-ft,
    /// rpy-fts, sd-ft, sd-fts-inter, mp-l1 .. mp-l4.
    #[arg(long, default_value = "sd-fts")]
    pub model: String,
    /// Contact distance (surface gap), units of a.
    #[arg(long, default_value_t = 0.0008)]
    pub contact_distance: f64,
    /// Hold the lower trimer (aggregate 1) at rest, a collector, as the single-collector
    /// studies the thesis compares with do (8.2.2); free space only.
    #[arg(long)]
    pub hold_lower: bool,
    /// Merge bodies on contact (with --sticking-probability) instead of stopping.
    #[arg(long)]
    pub merge: bool,
    /// Probability that a contact sticks (with --merge).
    #[arg(long, default_value_t = 1.0)]
    pub sticking_probability: f64,
    /// Seed of the sticking draws.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write every --every-th step as extended XYZ (OVITO), spheres labelled by body
    /// [default: not written].
    #[arg(long)]
    pub trajectory: Option<PathBuf>,
    /// Trajectory and CSV sampling: every this many steps.
    #[arg(long, default_value_t = 1)]
    pub every: usize,
    /// Write the time series (t, body, position, orientation, velocities, inclination,
    /// min gap) as CSV, one row per body and sample [default: not written].
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Progress on stderr.
    #[command(flatten)]
    pub progress: ProgressArgs,
    /// The fluid's boundary: with --boundary periodic --box L the two trimers are one cell
    /// of a periodic lattice (contacts by nearest image, a merged body kept whole, the whole
    /// scene's periodic SD solve at every evaluation; docs/periodic.md). "Passed" is then
    /// judged on the nearest images.
    #[command(flatten)]
    pub boundary: BoundaryArgs,
    /// Print one JSON object instead of text (its fields: README.md, "Commands").
    #[arg(long)]
    pub json: bool,
}

/// `--progress` and `--quiet` (the long-running commands).
#[derive(Debug, Args)]
pub struct ProgressArgs {
    /// Show progress on stderr, one line rewritten in place, even when stderr is not a
    /// terminal [default: only when stderr is a terminal].
    #[arg(long, conflicts_with = "quiet")]
    pub progress: bool,
    /// No progress display.
    #[arg(long)]
    pub quiet: bool,
}

/// `easd settle`.
#[derive(Debug, Args)]
pub struct SettleArgs {
    /// XYZ geometry file (one rigid body).
    pub file: PathBuf,
    /// Time step in a/u0 [default: the body's own, a step that turns it by at most 0.1 rad
    /// (0.1 / (|F| ||C||_F) from its mobility), within 0.1 .. 5; 0.1 in a periodic cell].
    #[arg(long)]
    pub dt: Option<f64>,
    /// Largest simulated time in a/u0 [default: 1000, or 100 of the body's slowest time
    /// scales if longer].
    #[arg(long)]
    pub t_end: Option<f64>,
    /// Integrator: euler, rk4, ab2, ab4, bs32.
    #[arg(long, default_value = "rk4")]
    pub integrator: String,
    /// Local error tolerance of bs32 (sphere displacement per step, units of a).
    #[arg(long, default_value_t = 1e-6)]
    pub tolerance: f64,
    /// Stop rule: largest relative change of the body-frame velocity and angular velocity
    /// (times the body radius) over the window.
    #[arg(long, default_value_t = 1e-8)]
    pub stationary_tolerance: f64,
    /// Seeded starts on the sphere of orientations for the basins of the stable states.
    #[arg(long, default_value_t = 256)]
    pub seeds: usize,
    /// Only the terminal states from the mobility (no time stepping; free space).
    #[arg(long)]
    pub fixed_point_only: bool,
    /// Direction of gravity `x,y,z` (unit force per sphere along it).
    #[arg(long, default_value = "0,-1,0", allow_hyphen_values = true)]
    pub gravity: String,
    /// Model: auto (the cheapest rung within 1% on the body's resistance, chosen once;
    /// see docs/physics.md), rpy-ft, rpy-fts, sd-ft, sd-fts, sd-fts-inter, mp-l1 .. mp-l4.
    #[arg(long, default_value = "auto")]
    pub model: String,
    /// Stop window in simulated time (a/u0) [default: 5 of the body's slowest time scales
    /// from the linearised orientation dynamics; 50 where there is none].
    #[arg(long)]
    pub window_time: Option<f64>,
    /// The fluid's boundary (a periodic cell: the bodies are stepped with the whole scene's
    /// periodic mobility at every evaluation; several bodies are allowed there, merging on
    /// contact by nearest image, see docs/periodic.md).
    #[command(flatten)]
    pub boundary: BoundaryArgs,
    /// Write the time series (t, position, orientation, velocity, angular velocity) as CSV
    /// [default: not written].
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write every --every-th step as extended XYZ (OVITO) [default: not written].
    #[arg(long)]
    pub trajectory: Option<PathBuf>,
    /// Trajectory sampling: every this many steps.
    #[arg(long, default_value_t = 1)]
    pub every: usize,
    /// Progress on stderr (wall time of the model choice and of the run).
    #[command(flatten)]
    pub progress: ProgressArgs,
    /// Print one JSON object instead of text (its fields: README.md, "Commands").
    #[arg(long)]
    pub json: bool,
}

/// `easd generate`.
#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// The generator.
    #[command(subcommand)]
    pub generator: Generator,
    /// Output XYZ file (default: standard output).
    #[arg(long, global = true)]
    pub out: Option<PathBuf>,
}

/// Aggregate generators.
#[derive(Debug, Subcommand)]
pub enum Generator {
    /// Diffusion-limited cluster-cluster aggregation (D_f near 1.8).
    Dlca {
        /// Number of spheres.
        #[arg(long)]
        n: usize,
        /// Random seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Prescribed fractal dimension and prefactor, N = kf (R_gyr/a)^df.
    Tunable {
        /// Number of spheres.
        #[arg(long)]
        n: usize,
        /// Fractal dimension D_f.
        #[arg(long, default_value_t = 1.8)]
        df: f64,
        /// Prefactor k_f.
        #[arg(long, default_value_t = 1.3)]
        kf: f64,
        /// Random seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
}

/// `easd render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// XYZ geometry file.
    pub file: PathBuf,
    /// Output PNG file.
    #[arg(long)]
    pub out: PathBuf,
    /// Viewing direction `x,y,z` (from the viewer into the scene).
    #[arg(long, default_value = "0,0,-1", allow_hyphen_values = true)]
    pub view: String,
    /// Image side in pixels (16 to 4096).
    #[arg(long, default_value_t = 600)]
    pub size: usize,
}

/// `easd characterize`.
#[derive(Debug, Args)]
pub struct CharacterizeArgs {
    /// XYZ geometry file (units of the sphere radius a); all spheres are measured together.
    pub file: PathBuf,
    /// Direction of projection and of settling for posdrag, `x,y,z`.
    #[arg(long, default_value = "0,-1,0", allow_hyphen_values = true)]
    pub direction: String,
    /// Print one JSON object instead of text (its fields: README.md, "Commands").
    #[arg(long)]
    pub json: bool,
}

/// Options every hydrodynamic command shares.
#[derive(Debug, Args)]
pub struct SceneArgs {
    /// XYZ geometry file (units of the sphere radius a).
    pub file: PathBuf,
    /// Model: auto (the cheapest rung within --tolerance, see docs/physics.md), rpy-ft,
    /// rpy-fts, sd-ft, sd-fts, sd-fts-inter, mp-l1, mp-l2, mp-l3, mp-l4.
    #[arg(long, default_value = "auto")]
    pub model: String,
    /// With --model auto: the largest relative error of the body resistance allowed, in
    /// (0, 1) [default: 0.01].
    #[arg(long)]
    pub tolerance: Option<f64>,
    /// The fluid's boundary.
    #[command(flatten)]
    pub boundary: BoundaryArgs,
    /// Lubrication cutoff: pairs closer than this centre distance (units of a) get the
    /// near-field correction [default: 8 for F/T/S models, 12 for F/T].
    #[arg(long)]
    pub lubrication_cutoff: Option<f64>,
    /// Print one JSON object instead of text (its fields: README.md, "Commands").
    #[arg(long)]
    pub json: bool,
}

/// `--boundary`, `--box` and `--ewald-tolerance` (shared by the commands that take a
/// periodic cell).
#[derive(Debug, Args)]
pub struct BoundaryArgs {
    /// Boundary condition.
    #[arg(long, value_enum, default_value_t = BoundaryArg::Free)]
    pub boundary: BoundaryArg,
    /// Periodic box side in units of a (with --boundary periodic): a cube, or three
    /// sides `Lx,Ly,Lz` of an orthorhombic cell [default: none; --boundary periodic needs
    /// it].
    #[arg(long = "box")]
    pub box_side: Option<String>,
    /// Largest error of a periodic far-field mobility entry (Ewald sum), relative to the
    /// isolated-sphere mobility (with --boundary periodic) [default: 1e-8,
    /// `stokesian::DEFAULT_EWALD_TOLERANCE`]. In a settling cell of N spheres the body
    /// velocities' relative error is about 0.04 N times it (docs/performance.md).
    #[arg(long)]
    pub ewald_tolerance: Option<f64>,
}

/// The fluid's boundary as `--boundary` names it (the engine's is
/// [`crate::stokesian::Boundary`], with the cell).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BoundaryArg {
    /// Unbounded fluid.
    Free,
    /// Periodic cell (needs --box; every model, F/T and F/T/S).
    Periodic,
}

/// `easd resistance`.
#[derive(Debug, Args)]
pub struct ResistanceArgs {
    /// The scene.
    #[command(flatten)]
    pub scene: SceneArgs,
}

/// `easd drag`.
#[derive(Debug, Args)]
pub struct DragArgs {
    /// The scene.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Direction of translation, `x,y,z`.
    #[arg(long, default_value = "0,-1,0", allow_hyphen_values = true)]
    pub direction: String,
}
