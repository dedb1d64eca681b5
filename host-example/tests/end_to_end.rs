//! Host and service as real processes: the aggregation job end to end, and the faults a
//! host must survive (a host killed mid-request, a dead service).

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const HOST: &str = env!("CARGO_BIN_EXE_host-example");

fn json(output: &std::process::Output) -> serde_json::Value {
    assert!(
        output.status.success(),
        "host failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_str(&String::from_utf8_lossy(&output.stdout)).expect("JSON summary")
}

fn unique(tag: &str) -> String {
    format!("e2e-{tag}-{}", std::process::id())
}

#[test]
fn aggregation_merges_bodies_and_conserves_spheres() {
    // Three aggregates stacked in a narrow column: the largest catches the others.
    let out = std::env::temp_dir().join(unique("aggregate"));
    let output = Command::new(HOST)
        .args([
            "aggregate",
            "--aggregates",
            "3",
            "--size-min",
            "1",
            "--size-max",
            "8",
        ])
        .args([
            "--column-radius",
            "1",
            "--column-height",
            "16",
            "--duration",
            "40",
        ])
        .args(["--interval", "2", "--out"])
        .arg(&out)
        .output()
        .expect("host runs");
    let summary = json(&output);
    assert!(summary["aggregates_final"].as_u64() < summary["aggregates_initial"].as_u64());
    assert_eq!(summary["spheres_final"], summary["spheres_initial"]);
    let csv = std::fs::read_to_string(out.join("aggregation.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!(rows.len() > 2, "a time series was written");
    let png = std::fs::read(out.join("aggregation.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let xyz = std::fs::read_to_string(out.join("trajectory.xyz")).unwrap();
    assert!(xyz
        .lines()
        .nth(1)
        .unwrap()
        .starts_with("Properties=species:S:1:pos:R:3"));
}

#[test]
fn a_killed_host_does_not_stop_the_service_and_a_dead_service_is_reported() {
    let name = unique("faults");
    let mut service = Command::new(HOST)
        .args(["serve", "--service", &name])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("service starts");
    // A host in the middle of a long run, killed with SIGKILL.
    let mut host = Command::new(HOST)
        .args(["--service", &name, "aggregate", "--duration", "1000"])
        .args(["--out"])
        .arg(std::env::temp_dir().join(unique("killed")))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("host starts");
    std::thread::sleep(Duration::from_millis(1500));
    host.kill().expect("SIGKILL");
    host.wait().unwrap();
    // A new host is served.
    let doublet = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/doublet.xyz");
    let output = Command::new(HOST)
        .args(["--service", &name, "--timeout", "60", "settle", doublet])
        .output()
        .unwrap();
    let settled = json(&output);
    assert!(settled["terminal_speed"].as_f64().unwrap() > 1.0);
    // The service dies; the next host says so within its timeout.
    service.kill().unwrap();
    service.wait().unwrap();
    let start = Instant::now();
    let output = Command::new(HOST)
        .args(["--service", &name, "--timeout", "3", "settle", doublet])
        .output()
        .unwrap();
    assert!(!output.status.success());
    assert!(
        start.elapsed() < Duration::from_secs(15),
        "reported within the timeout"
    );
    let message = String::from_utf8_lossy(&output.stderr);
    assert!(message.contains("service"), "{message}");
}
