//! The population-balance host: aggregation by differential sedimentation on a sectional
//! size grid ([`sectional`], the fixed pivot of Kumar & Ramkrishna 1996) with the kernel
//! `beta(i, j) = E(i, j) pi (R_i + R_j)^2 |v_i - v_j|` ([`kernel`]) filled from the
//! service: class speeds from `Characterise` ([`ensemble`]), efficiencies from `Advance`
//! with `Stop` ([`trajectories`]). The kernel is cached by its inputs ([`cache`]); the same
//! initial population is also run with the two geometric kernels, and the outputs
//! ([`outputs`]) set the three predictions side by side.
//!
//! Units: the kernel is computed in engine units (`a`, `u0`) and converted with the sphere
//! radius `a`, the viscosity `eta` and the density difference `drho`:
//! `u0 = 2 drho g a^2 / (9 eta)` (Stokes law, thesis eq. 5.3, for one sphere under its own
//! weight), `beta_SI = beta a^2 u0` (m^3/s); concentrations in m^-3, time in s.

pub mod cache;
pub mod chart;
pub mod discs;
pub mod distribution;
pub mod ensemble;
pub mod kernel;
#[cfg(feature = "mpi")]
pub mod mpi_world;
pub mod offsets;
pub mod outputs;
pub mod sectional;
pub mod trajectories;

use crate::service::{OnDemand, Service};
use cache::{CachedKernel, KernelInputs};
use distribution::Group;
use easd::stokesian::Model;
use easd_protocol::limits::MAX_CLIENTS;
use ensemble::{Generation, Member};
use kernel::PairEfficiency;
use sectional::Sectional;
use std::path::PathBuf;
use std::time::Instant;
use trajectories::Sampling;

/// Gravity, m/s^2.
const GRAVITY: f64 = 9.81;

/// Version of the kernel procedure in the cache key ([`KernelInputs::procedure`]).
const PROCEDURE: u32 = 2;

/// Courant number of the population-balance time steps (fraction of the fastest loss time).
const COURANT: f64 = 0.05;

/// A failure of the run: bad input (exit code 2; nothing computed, the cache untouched) or
/// a failure while running (exit code 1).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum PbeError {
    /// The options or a kernel sample cannot give a prediction.
    Input(String),
    /// The service or a file failed.
    Run(String),
}

impl From<String> for PbeError {
    fn from(message: String) -> Self {
        PbeError::Run(message)
    }
}

/// Options of the population-balance run (SI unless stated).
#[derive(Debug, Clone, clap::Args)]
pub struct PbeArgs {
    /// Pivot sizes of the classes, monomers, strictly increasing.
    #[arg(long, value_delimiter = ',', default_values_t = [2usize, 4, 8, 16, 32, 64, 128, 256])]
    pub classes: Vec<usize>,
    /// Sizes of the initial aggregates, monomers (equal number concentration each; sizes off
    /// the pivots are shared between neighbouring classes, number and mass conserved).
    #[arg(long, value_delimiter = ',', default_values_t = [2usize, 4, 8])]
    pub initial_sizes: Vec<usize>,
    /// Volume fraction of the monomers at the start.
    #[arg(long, default_value_t = 1e-3)]
    pub volume_fraction: f64,
    /// Fractal dimension of the generated aggregates.
    #[arg(long, default_value_t = 1.8)]
    pub df: f64,
    /// Fractal prefactor of the generated aggregates.
    #[arg(long, default_value_t = 1.3)]
    pub kf: f64,
    /// Aggregates characterised per class.
    #[arg(long, default_value_t = 4)]
    pub ensemble: usize,
    /// Trajectories per pair of classes (the standard error of an efficiency falls as
    /// one over its square root; docs/population-balance.md, "Cost").
    #[arg(long, default_value_t = 192)]
    pub samples: usize,
    /// Hydrodynamic model of the settling speeds (one body: computed once per member).
    #[arg(long, default_value = "sd-fts-inter", value_parser = model_code)]
    pub model: u32,
    /// Hydrodynamic model of the pair trajectories (two bodies: every step).
    #[arg(long, default_value = "rpy-ft", value_parser = model_code)]
    pub trajectory_model: u32,
    /// Largest pair, in spheres, whose efficiency is computed by trajectories; larger pairs
    /// take the efficiency of the computed pair of the nearest size ratio.
    #[arg(long, default_value_t = 96)]
    pub trajectory_spheres: usize,
    /// Engine step of the trajectories, as a fraction of the time the pair takes to close
    /// one sum of collision radii (hits and misses were the same from 0.025 to 0.4;
    /// docs/population-balance.md, "Cost").
    #[arg(long, default_value_t = 0.2)]
    pub step: f64,
    /// Sphere (monomer) radius, m.
    #[arg(long, default_value_t = 1e-6)]
    pub radius: f64,
    /// Fluid viscosity, Pa s.
    #[arg(long, default_value_t = 1.0e-3)]
    pub viscosity: f64,
    /// Density difference monomer - fluid, kg/m^3.
    #[arg(long, default_value_t = 1000.0, allow_hyphen_values = true)]
    pub density_difference: f64,
    /// Simulated time, s.
    #[arg(long, default_value_t = 900.0)]
    pub duration: f64,
    /// Output times (evenly spaced, after t = 0).
    #[arg(long, default_value_t = 60)]
    pub outputs: usize,
    /// Seed of shapes, headings and offsets.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Members and trajectories computed at once, each lane on its own connection to the
    /// service (which answers one request per connection at a time); the results do not
    /// depend on it [default: the cores]
    #[arg(long, default_value_t = default_jobs(), hide_default_value = true)]
    pub jobs: usize,
    /// Folder of the kernel cache.
    #[arg(long, default_value = "host-output/kernel-cache")]
    pub cache: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "host-output")]
    pub out: PathBuf,
}

/// The default `--jobs`: this machine's cores (at most the service's [`MAX_CLIENTS`]).
fn default_jobs() -> usize {
    std::thread::available_parallelism()
        .map_or(1, usize::from)
        .min(MAX_CLIENTS)
}

/// The wire code of a named model (`auto` is refused: it would climb the multipole ladder
/// for every member and trajectory).
fn model_code(name: &str) -> Result<u32, String> {
    let model: Model = name.parse().map_err(|e| format!("{e}"))?;
    Ok(Model::ALL.iter().position(|m| *m == model).unwrap_or(0) as u32 + 1)
}

impl PbeArgs {
    /// Checks every option before anything is computed or any file touched.
    pub fn validate(&self) -> Result<(), PbeError> {
        let bad = |m: String| Err(PbeError::Input(m));
        if self.classes.len() < 2 || self.classes[0] == 0 {
            return bad("--classes needs at least two sizes of at least one monomer".into());
        }
        if let Some(w) = self.classes.windows(2).find(|w| w[1] <= w[0]) {
            return bad(format!(
                "--classes must be strictly increasing, but {} is followed by {}",
                w[0], w[1]
            ));
        }
        let (first, last) = (self.classes[0], self.classes[self.classes.len() - 1]);
        if self.initial_sizes.is_empty()
            || self.initial_sizes.iter().any(|&s| s < first || s > last)
        {
            return bad(format!(
                "--initial-sizes must lie within the classes, {first} to {last} monomers"
            ));
        }
        if !(self.density_difference.is_finite() && self.density_difference != 0.0) {
            return bad(format!(
                "--density-difference must be finite and non-zero (got {}): without it nothing settles",
                self.density_difference
            ));
        }
        let positive = [
            ("--volume-fraction", self.volume_fraction),
            ("--radius", self.radius),
            ("--viscosity", self.viscosity),
            ("--duration", self.duration),
            ("--kf", self.kf),
            ("--step", self.step),
        ];
        if let Some((name, value)) = positive.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
            return bad(format!("{name} must be a positive number (got {value})"));
        }
        if self.volume_fraction >= 1.0 || self.step > 1.0 || !(1.0..=3.0).contains(&self.df) {
            return bad("need --volume-fraction < 1, --step <= 1 and --df in [1, 3]".into());
        }
        if self.ensemble == 0 || self.samples == 0 || self.outputs == 0 {
            return bad("--ensemble, --samples and --outputs must be at least 1".into());
        }
        if !(1..=MAX_CLIENTS).contains(&self.jobs) {
            return bad(format!(
                "--jobs must be 1 to {MAX_CLIENTS} (the hosts a service serves at once), got {}",
                self.jobs
            ));
        }
        Ok(())
    }

    fn kernel_inputs(&self) -> KernelInputs {
        KernelInputs {
            classes: self.classes.clone(),
            df: self.df,
            kf: self.kf,
            ensemble: self.ensemble,
            samples: self.samples,
            seed: self.seed,
            model: self.model,
            trajectory_model: self.trajectory_model,
            trajectory_spheres: self.trajectory_spheres,
            step: self.step,
            procedure: PROCEDURE,
        }
    }
}

/// The engine kernel: class speeds, then the efficiency of every pair `i < j` of at most
/// `trajectory_spheres` spheres ([`measured`]), the others by [`extrapolate`]. The members
/// (one unit each, class by class) and then the pairs (in the order `j`, then `i`) are
/// shared among the ranks of `group` ([`distribution`]); every rank gets the whole kernel.
pub fn compute_kernel(
    inputs: &KernelInputs,
    group: &dyn Group,
    service: &mut OnDemand,
    jobs: usize,
) -> Result<CachedKernel, PbeError> {
    let start = Instant::now();
    let generation = Generation {
        df: inputs.df,
        kf: inputs.kf,
        seed: inputs.seed,
        model: inputs.model,
    };
    let sampling = Sampling {
        samples: inputs.samples,
        seed: inputs.seed,
        model: inputs.trajectory_model,
        step: inputs.step,
    };
    let sizes = &inputs.classes;
    let pairs: Vec<(usize, usize)> = (0..sizes.len())
        .flat_map(|j| (0..j).map(move |i| (i, j)))
        .filter(|&(i, j)| sizes[i] + sizes[j] <= inputs.trajectory_spheres)
        .collect();
    if pairs.is_empty() {
        return Err(PbeError::Input(format!(
            "no pair of classes has at most --trajectory-spheres {} spheres: no efficiency can be computed",
            inputs.trajectory_spheres
        )));
    }
    let per_class = inputs.ensemble;
    let member_units = sizes.len() * per_class;
    let progress = progress_bar(group, member_units, pairs.len());
    // Every lane connects to this rank's service, started here (a rank without units
    // starts none). A failed start is the failure of each lane's first unit, so that it
    // reaches the other ranks through the collective instead of leaving them waiting.
    let address = match group.rank() < member_units.max(pairs.len()) {
        true => service.get().map(|s| s.address()),
        false => Err("no service was started for this rank".into()),
    };
    let connect = || match &address {
        Ok((name, timeout)) => Ok(Service::connect(name, *timeout)?),
        Err(message) => Err(PbeError::Run(message.clone())),
    };
    // The dearest units first (by spheres), so that no long unit is left to run alone.
    let member_cost = |u: usize| sizes[u / per_class];
    let pair_cost = |u: usize| sizes[pairs[u].0] + sizes[pairs[u].1];
    let members: Vec<Member> = distribution::share(
        group,
        member_units,
        jobs,
        member_cost,
        connect,
        |u, lane| {
            let size = sizes[u / per_class];
            progress.set_message(format!("characterising {size}-mers"));
            let member = ensemble::characterise_member(size, u % per_class, &generation, lane)?;
            progress.inc(1);
            Ok(member)
        },
    )?;
    let members: Vec<&[Member]> = members.chunks(per_class).collect();
    let classes: Vec<_> = sizes
        .iter()
        .zip(&members)
        .map(|(&size, m)| ensemble::summary(size, m))
        .collect();
    let efficiencies =
        distribution::share(group, pairs.len(), jobs, pair_cost, connect, |u, lane| {
            let (i, j) = pairs[u];
            progress.set_message(format!("trajectories {}-{}", sizes[i], sizes[j]));
            let pair = trajectories::efficiency(
                (i, j),
                (members[i], members[j]),
                (&classes[i], &classes[j]),
                &sampling,
                lane,
            )?;
            progress.inc(1);
            measured(pair, sizes)
        })?;
    progress.finish_and_clear();
    Ok(CachedKernel {
        inputs: inputs.clone(),
        efficiencies: extrapolate(sizes, efficiencies),
        classes,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// Rank 0's progress over its own units of both batches; hidden on the other ranks.
fn progress_bar(group: &dyn Group, members: usize, pairs: usize) -> indicatif::ProgressBar {
    if group.rank() != 0 {
        return indicatif::ProgressBar::hidden();
    }
    let own = |units| distribution::assigned(units, 0, group.size()).count();
    let progress = indicatif::ProgressBar::new((own(members) + own(pairs)) as u64);
    progress.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg} ({elapsed})")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    progress
}

/// A pair's sample, or bad input when no trajectory hit: its efficiency would be an
/// unmeasured zero.
fn measured(pair: PairEfficiency, classes: &[usize]) -> Result<PairEfficiency, PbeError> {
    if pair.hits > 0 {
        return Ok(pair);
    }
    let (i, j) = pair.classes;
    Err(PbeError::Input(format!(
        "the efficiency sample of classes {} and {} found no collision at any of its {} offsets; raise --samples or lower --trajectory-spheres",
        classes[i], classes[j], pair.samples
    )))
}

/// Every pair `i < j`: the computed ones, and for each other pair a copy of the computed
/// pair whose size ratio `x_j / x_i` is nearest in logarithm (ties: the larger pair), with
/// `from` naming it. Aggregates of one `(D_f, k_f)` are statistically self-similar, so the
/// efficiency depends mainly on the size ratio; this is the kernel's main approximation
/// beyond `--trajectory-spheres`, and the table says which pairs it concerns.
pub fn extrapolate(classes: &[usize], computed: Vec<PairEfficiency>) -> Vec<PairEfficiency> {
    let ratio = |(i, j): (usize, usize)| (classes[j] as f64 / classes[i] as f64).ln();
    let mut all = Vec::new();
    for j in 0..classes.len() {
        for i in 0..j {
            let pair = computed.iter().find(|p| p.classes == (i, j)).cloned();
            all.push(pair.unwrap_or_else(|| {
                let nearest = computed
                    .iter()
                    .min_by(|a, b| {
                        let key = |p: &PairEfficiency| {
                            (
                                (ratio(p.classes) - ratio((i, j))).abs(),
                                -(classes[p.classes.1] as f64),
                            )
                        };
                        key(a)
                            .partial_cmp(&key(b))
                            .unwrap_or(std::cmp::Ordering::Equal)
                    })
                    .expect("at least one computed pair");
                PairEfficiency {
                    classes: (i, j),
                    from: Some(nearest.classes),
                    ..nearest.clone()
                }
            }));
        }
    }
    all
}

/// One prediction: the states at the output times.
pub struct Prediction {
    /// Kernel name.
    pub name: &'static str,
    /// The scheme.
    pub scheme: Sectional,
    /// `N_i` (m^-3) at each output time (the first at t = 0).
    pub states: Vec<Vec<f64>>,
}

/// Runs the job: kernel (cache or service), three predictions, outputs; returns the summary
/// on rank 0 of `group` and `None` on the others, which write no file.
pub fn run(
    args: &PbeArgs,
    group: &dyn Group,
    service: &mut OnDemand,
) -> Result<Option<serde_json::Value>, PbeError> {
    let start = Instant::now();
    args.validate()?;
    let inputs = args.kernel_inputs();
    let root = group.rank() == 0;
    let cached = if root {
        cache::load(&args.cache, &inputs)
    } else {
        None
    };
    // Rank 0 tells every rank whether it found the kernel (one collective).
    let found = group.all_gather(&[u8::from(cached.is_some())])[0] == [1];
    let (kernel, source) = match cached {
        Some(k) => (k, "cache"),
        None if found => return Ok(None),
        None => {
            let k = compute_kernel(&inputs, group, service, args.jobs)?;
            if !root {
                return Ok(None);
            }
            cache::store(&args.cache, &k)?;
            (k, "computed")
        }
    };
    let a = args.radius;
    let u0 = 2.0 * args.density_difference.abs() * GRAVITY * a * a / (9.0 * args.viscosity);
    let to_si = |beta: Vec<Vec<f64>>| -> Vec<Vec<f64>> {
        beta.into_iter()
            .map(|row| row.into_iter().map(|b| b * a * a * u0).collect())
            .collect()
    };
    let pivots: Vec<f64> = args.classes.iter().map(|&x| x as f64).collect();
    let n0 = initial_state(args, &pivots);
    let times: Vec<f64> = (0..=args.outputs)
        .map(|k| args.duration * k as f64 / args.outputs as f64)
        .collect();
    let [solid, sphere_r] = kernel::geometric(&kernel.classes);
    let predictions: Vec<Prediction> = [
        (
            "engine",
            kernel::engine(&kernel.classes, &kernel.efficiencies),
        ),
        ("geometric-solid", solid),
        ("geometric-radius", sphere_r),
    ]
    .into_iter()
    .map(|(name, beta)| {
        let scheme = Sectional::new(&pivots, to_si(beta));
        let states = scheme.solve(&n0, &times, COURANT);
        Prediction {
            name,
            scheme,
            states,
        }
    })
    .collect();
    let files = outputs::write_all(&args.out, &kernel, &times, &predictions)?;
    let summary = outputs::summary(
        &kernel,
        source,
        &cache::path(&args.cache, &inputs),
        u0,
        &times,
        &predictions,
        &files,
        start.elapsed().as_secs_f64(),
    );
    let path = &files[files.len() - 1];
    std::fs::write(
        path,
        serde_json::to_string_pretty(&summary).unwrap_or_default(),
    )
    .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(Some(summary))
}

/// The initial class populations: `--initial-sizes` at equal number concentration, scaled
/// to the volume fraction (`phi = sum n_k x_k 4/3 pi a^3`), each size assigned to the
/// pivots by [`sectional::assign`].
fn initial_state(args: &PbeArgs, pivots: &[f64]) -> Vec<f64> {
    let monomer = 4.0 / 3.0 * std::f64::consts::PI * args.radius.powi(3);
    let monomers: usize = args.initial_sizes.iter().sum();
    let each = args.volume_fraction / (monomer * monomers as f64);
    let mut n = vec![0.0; pivots.len()];
    for &size in &args.initial_sizes {
        for (i, share) in sectional::assign(pivots, size as f64).unwrap_or_default() {
            n[i] += share * each;
        }
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(classes: (usize, usize), value: f64, hits: usize) -> PairEfficiency {
        PairEfficiency {
            classes,
            value,
            error: 0.1,
            straight_path: 0.5,
            hits,
            samples: 8,
            unfinished: 0,
            from: None,
        }
    }

    #[test]
    fn a_sample_without_hits_is_bad_input() {
        let classes = [2, 4, 8];
        assert!(measured(pair((0, 1), 0.5, 3), &classes).is_ok());
        let Err(PbeError::Input(message)) = measured(pair((0, 2), 0.0, 0), &classes) else {
            panic!("no hit must be bad input");
        };
        assert!(message.contains("classes 2 and 8") && !message.contains('\n'));
    }

    #[test]
    fn uncomputed_pairs_take_the_nearest_size_ratio() {
        // Pivots 2, 4, 8, 16: computed (2,4) ratio 2, (2,8) ratio 4 and (4,8) ratio 2.
        let classes = [2, 4, 8, 16];
        let computed = vec![
            pair((0, 1), 0.1, 1),
            pair((0, 2), 0.2, 1),
            pair((1, 2), 0.3, 1),
        ];
        let all = extrapolate(&classes, computed);
        assert_eq!(all.len(), 6);
        let find = |c| all.iter().find(|p| p.classes == c).unwrap();
        // (8,16): ratio 2, the larger of the two ratio-2 pairs, (4,8).
        assert_eq!((find((2, 3)).value, find((2, 3)).from), (0.3, Some((1, 2))));
        // (4,16): ratio 4, (2,8); (2,16): ratio 8, nearest computed ratio 4, (2,8).
        assert_eq!(find((1, 3)).from, Some((0, 2)));
        assert_eq!(find((0, 3)).from, Some((0, 2)));
        assert_eq!(find((0, 1)).from, None);
    }

    fn args(extra: &[&str]) -> PbeArgs {
        use clap::Parser;
        #[derive(Parser)]
        struct Cli {
            #[command(flatten)]
            pbe: PbeArgs,
        }
        let argv = std::iter::once("pbe").chain(extra.iter().copied());
        Cli::parse_from(argv).pbe
    }

    #[test]
    fn options_are_checked_before_anything_runs() {
        assert_eq!(args(&[]).validate(), Ok(()));
        for bad in [
            &["--classes", "2,8,4"][..],
            &["--classes", "2,2"],
            &["--density-difference", "0"],
            &["--initial-sizes", "1"],
            &["--volume-fraction", "0"],
            &["--df", "3.5"],
        ] {
            let Err(PbeError::Input(message)) = args(bad).validate() else {
                panic!("{bad:?} must be refused");
            };
            assert!(!message.contains('\n'), "{message}");
        }
    }

    #[test]
    fn the_initial_state_has_the_volume_fraction() {
        let a = args(&["--initial-sizes", "2,3,8"]);
        let pivots: Vec<f64> = a.classes.iter().map(|&x| x as f64).collect();
        let n = initial_state(&a, &pivots);
        let monomer = 4.0 / 3.0 * std::f64::consts::PI * a.radius.powi(3);
        let phi: f64 = n.iter().zip(&pivots).map(|(n, x)| n * x * monomer).sum();
        assert!((phi / a.volume_fraction - 1.0).abs() < 1e-12);
        // Three aggregates per (equal) unit: size 3 is shared between 2 and 4.
        let number: f64 = n.iter().sum();
        assert!((number * monomer * 13.0 / 3.0 / a.volume_fraction - 1.0).abs() < 1e-12);
    }
}
