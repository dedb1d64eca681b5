//! Shared by the benchmark examples (each uses what it needs).

#![allow(dead_code)]

use easd::characterize::collision_radius;
use easd::generate::{dlca, DlcaOptions};
use easd_protocol::{EntryKind, WireEntry};
use nalgebra::Vector3;
use std::time::Instant;

/// The shortest wall time of `repeats` runs of `f`, in seconds (a warm-process figure).
pub fn best_of<T>(repeats: usize, mut f: impl FnMut() -> T) -> f64 {
    (0..repeats)
        .map(|_| {
            let start = Instant::now();
            std::hint::black_box(f());
            start.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// DLCA aggregates of `sizes[k]` spheres (seed `seed + k`), each about its centroid, and
/// the largest bounding radius (sphere radius 1 included).
pub fn centred_dlca(sizes: &[usize], seed: u64) -> (Vec<Vec<Vector3<f64>>>, f64) {
    let shapes: Vec<Vec<Vector3<f64>>> = sizes
        .iter()
        .zip(seed..)
        .map(|(&n, seed)| {
            let shape = dlca(n, seed, &DlcaOptions::default()).expect("dlca");
            let c = shape.iter().sum::<Vector3<f64>>() / n as f64;
            shape.iter().map(|p| p - c).collect()
        })
        .collect();
    let radius = shapes
        .iter()
        .map(|shape| collision_radius(shape))
        .fold(0.0, f64::max);
    (shapes, radius)
}

/// Peak resident memory of this process so far (`VmHWM`), MiB; NaN where `/proc` has none.
pub fn peak_memory_mib() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// Comma-separated sphere counts from a command-line argument (`default` when absent).
pub fn sizes(arg: Option<&String>, default: &str) -> Vec<usize> {
    arg.map_or(default, |s| s.as_str())
        .split(',')
        .map(|s| s.parse().expect("sizes are comma-separated integers"))
        .collect()
}

/// Runs this example again as `EXE --child ARGS...` (a fresh process, so the peak memory it
/// reports is its own) and parses the whitespace-separated numbers it prints; `Err` holds
/// its standard error when it printed fewer than `at_least` numbers.
pub fn child_numbers(args: &[&str], at_least: usize) -> Result<Vec<f64>, String> {
    let exe = std::env::current_exe().expect("own path");
    let out = std::process::Command::new(exe)
        .arg("--child")
        .args(args)
        .output()
        .expect("child runs");
    let values: Vec<f64> = String::from_utf8_lossy(&out.stdout)
        .split_whitespace()
        .map(|t| t.parse().unwrap_or(f64::NAN))
        .collect();
    if values.len() < at_least {
        return Err(String::from_utf8_lossy(&out.stderr).trim().to_owned());
    }
    Ok(values)
}

/// Least-squares exponent `p` of `t ~ N^p` over `(N, t)` points (NaN for fewer than two).
pub fn scaling_exponent(points: &[(f64, f64)]) -> f64 {
    let (x, y): (Vec<f64>, Vec<f64>) = points.iter().copied().unzip();
    easd::characterize::fit_power_law(&x, &y).map_or(f64::NAN, |fit| fit.exponent)
}

/// Sphere radius of [`lattice_scene`], m.
pub const RADIUS: f64 = 1e-6;

/// A service request's entries: `n` spheres on a cubic lattice of spacing 3 a, ten
/// spheres a body, 1 pN each along -y (the service benchmarks' scene).
pub fn lattice_scene(n: usize) -> Vec<WireEntry> {
    let side = (n as f64).cbrt().ceil() as usize;
    let mut entries: Vec<WireEntry> = (0..n)
        .map(|i| {
            let (x, y, z) = (i % side, (i / side) % side, i / (side * side));
            WireEntry {
                kind: EntryKind::Sphere as u32,
                id: i as u64,
                body: (i / 10) as u64,
                position: [x, y, z].map(|c| 3.0 * c as f64 * RADIUS),
                force: [0.0, -1e-12, 0.0],
                ..WireEntry::default()
            }
        })
        .collect();
    for b in 0..n.div_ceil(10) {
        entries.push(WireEntry {
            kind: EntryKind::Body as u32,
            id: b as u64,
            orientation: [1.0, 0.0, 0.0, 0.0],
            ..WireEntry::default()
        });
    }
    entries
}
