//! The population-balance host as a real process: a small run through the service, its
//! cache, and the refusals of bad input (exit code 2, one line, the cache untouched).

use std::path::Path;
use std::process::Command;

const HOST: &str = env!("CARGO_BIN_EXE_host-example");

fn folder(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("pbe-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn pbe(out: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(HOST)
        .args(["pbe", "--out"])
        .arg(out)
        .arg("--cache")
        .arg(out.join("cache"))
        .args(extra)
        .output()
        .expect("host runs")
}

/// Three classes, two members each, four trajectories per pair: a few seconds.
const SMALL: [&str; 10] = [
    "--classes",
    "2,4,8",
    "--initial-sizes",
    "2,4",
    "--ensemble",
    "2",
    "--samples",
    "4",
    "--duration",
    "300",
];

#[test]
fn a_small_run_conserves_mass_and_a_second_run_reads_the_cache() {
    let out = folder("run");
    let first = pbe(&out, &SMALL);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&first.stdout).unwrap();
    assert_eq!(summary["kernel_source"], "computed");
    // Mass: RK4 keeps the exact linear invariant of the fixed pivot to rounding.
    assert!(summary["mass_conservation_error"].as_f64().unwrap() < 1e-12);
    for prediction in summary["predictions"].as_array().unwrap() {
        assert_eq!(prediction["number_non_increasing"], true, "{prediction}");
        assert!(prediction["number_final_m3"].as_f64() < prediction["number_initial_m3"].as_f64());
    }
    let table = std::fs::read_to_string(out.join("pbe-kernel.csv")).unwrap();
    assert_eq!(table.lines().count(), 1 + 6, "a row per pair i <= j");
    let png = std::fs::read(out.join("pbe.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let distribution = std::fs::read_to_string(out.join("pbe-distribution.csv")).unwrap();
    assert_eq!(
        distribution.lines().count(),
        1 + 3 * 61,
        "3 kernels x 61 times"
    );

    let second = pbe(&out, &SMALL);
    let again: serde_json::Value = serde_json::from_slice(&second.stdout).unwrap();
    assert_eq!(again["kernel_source"], "cache");
    // The same kernel read back from JSON (serde_json parses floats to within an ulp).
    for (a, b) in again["predictions"]
        .as_array()
        .unwrap()
        .iter()
        .zip(summary["predictions"].as_array().unwrap())
    {
        let (a, b) = (
            a["number_final_m3"].as_f64().unwrap(),
            b["number_final_m3"].as_f64().unwrap(),
        );
        assert!((a / b - 1.0).abs() < 1e-12, "{a} vs {b}");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn the_kernel_and_the_predictions_do_not_depend_on_the_jobs() {
    // One lane, and three lanes on three connections to the one service: the same
    // members and trajectories (each seeded by its own unit), so the same bytes.
    let tables: Vec<(String, String)> = ["1", "3"]
        .iter()
        .map(|jobs| {
            let out = folder(&format!("jobs{jobs}"));
            let run = pbe(&out, &[&SMALL[..], &["--jobs", jobs]].concat());
            assert!(
                run.status.success(),
                "{}",
                String::from_utf8_lossy(&run.stderr)
            );
            let read = |name| std::fs::read_to_string(out.join(name)).unwrap();
            let tables = (read("pbe-kernel.csv"), read("pbe-distribution.csv"));
            std::fs::remove_dir_all(&out).unwrap();
            tables
        })
        .collect();
    assert_eq!(tables[0].0, tables[1].0, "kernel tables differ");
    assert_eq!(tables[0].1, tables[1].1, "distributions differ");
}

#[test]
fn bad_input_exits_with_code_2_in_one_line_and_leaves_the_cache_alone() {
    let out = folder("bad");
    let cache = out.join("cache");
    std::fs::create_dir_all(&cache).unwrap();
    let entry = cache.join("kernel-0000000000000000.json");
    std::fs::write(&entry, "an existing entry").unwrap();
    for bad in [
        &["--classes", "2,8,4"][..],
        &["--density-difference", "0"],
        &["--jobs", "0"],
        &["--jobs", "17"],
    ] {
        let output = pbe(&out, bad);
        assert_eq!(output.status.code(), Some(2), "{bad:?}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(output.stdout.is_empty());
        let files: Vec<_> = std::fs::read_dir(&cache).unwrap().collect();
        assert_eq!(files.len(), 1, "nothing added to the cache");
        assert_eq!(
            std::fs::read_to_string(&entry).unwrap(),
            "an existing entry"
        );
    }
    std::fs::remove_dir_all(&out).unwrap();
}
