//! The `easd` command line as a user runs it: JSON field contract, and one-line errors with
//! a non-zero exit (never a panic) for bad input.

use std::io::Write;
use std::process::{Command, Output};

fn easd(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_easd"))
        .args(args)
        .output()
        .expect("easd runs")
}

fn xyz_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("easd-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::File::create(&path)
        .unwrap()
        .write_all(text.as_bytes())
        .unwrap();
    path
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

fn assert_one_line_error(out: &Output, needle: &str) {
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    assert!(stderr.contains(needle), "{needle:?} not in {stderr:?}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn resistance_of_free_spheres_has_the_contract_fields() {
    let file = xyz_file("pair.xyz", "2\npair\nS 0 0 0 1\nS 30 0 0 2\n");
    let v = json(&easd(&["resistance", file.to_str().unwrap(), "--json"]));
    // The default `auto` with two bodies: sd-fts-inter, exact for lone spheres (their
    // multipole ladders agree to round-off, so the estimate is zero to rounding).
    assert_eq!(v["model"], "sd-fts-inter");
    assert!(v["estimated_error"].as_f64().unwrap() < 1e-12, "{v}");
    assert_eq!(v["bodies"], serde_json::json!([1, 2]));
    let m = v["matrix"].as_array().unwrap();
    assert_eq!(m.len(), 12);
    // Far apart (s = 30): Stokes' law plus the first reflection, X^A_11 = 1 + 9/(4 s^2) and
    // Y^C_11 = 4/3 + O(s^-6); the neglected terms are below 1e-5.
    assert!((m[0][0].as_f64().unwrap() - (1.0 + 2.25 / 900.0)).abs() < 1e-5);
    assert!((m[3][3].as_f64().unwrap() - 4.0 / 3.0).abs() < 1e-5);
    assert!(v["wall_s"].as_f64().unwrap() >= 0.0);
}

#[test]
fn auto_on_one_body_answers_the_resistance_of_the_model_it_names() {
    // One body: auto hands over the resistance it computed while climbing the ladder
    // (not computed twice); it must be that of the model it reports, evaluated afresh by
    // name, to rounding (the two are the same evaluation about the same centroid; the
    // positions differ by a translation: 1e-12 of the largest entry).
    let file = xyz_file(
        "bent4.xyz",
        "4\nbent\nS 0 0 0 1\nS 2 0 0 1\nS 2 2 0 1\nS 2 2 2 1\n",
    );
    let auto = json(&easd(&["resistance", file.to_str().unwrap(), "--json"]));
    let model = auto["model"].as_str().unwrap().to_string();
    assert!(model.starts_with("mp-l"), "{auto}");
    let named = json(&easd(&[
        "resistance",
        file.to_str().unwrap(),
        "--model",
        &model,
        "--json",
    ]));
    let entries = |v: &serde_json::Value| -> Vec<f64> {
        v["matrix"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|row| row.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
            .collect()
    };
    let (a, b) = (entries(&auto), entries(&named));
    let largest = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert_eq!(a.len(), 36);
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < 1e-12 * largest, "{x} {y}");
    }
    assert_eq!(auto["lubricated_pairs"], named["lubricated_pairs"]);
}

#[test]
fn drag_of_a_single_sphere_is_one() {
    let file = xyz_file("one.xyz", "1\none\nS 1 2 3\n");
    for model in ["rpy-ft", "rpy-fts", "sd-ft", "sd-fts", "sd-fts-inter"] {
        let v = json(&easd(&[
            "drag",
            file.to_str().unwrap(),
            "--direction",
            "0,-1,0",
            "--model",
            model,
            "--json",
        ]));
        assert!(
            (v["drag"].as_f64().unwrap() - 1.0).abs() < 1e-12,
            "{model}: {v}"
        );
        assert!((v["drag_torque_free"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn bad_inputs_give_one_line_errors() {
    let missing = easd(&["drag", "/nonexistent/geometry.xyz"]);
    assert_one_line_error(&missing, "cannot read");

    let malformed = xyz_file("bad.xyz", "2\nc\nS 0 0 0\nS 1 two 0\n");
    assert_one_line_error(&easd(&["drag", malformed.to_str().unwrap()]), "line 4");

    let nan = xyz_file("nan.xyz", "1\nc\nS 0 NaN 0\n");
    assert_one_line_error(&easd(&["resistance", nan.to_str().unwrap()]), "line 3");

    let overlap = xyz_file("overlap.xyz", "2\nc\nS 0 0 0 0\nS 1.5 0 0 1\n");
    assert_one_line_error(
        &easd(&["resistance", overlap.to_str().unwrap()]),
        "spheres 0 and 1",
    );

    // A scene too large for the dense engine is refused before allocating.
    let n = 3000;
    let big: String = (0..n)
        .map(|k| format!("S {} 0 0\n", 3.0 * k as f64))
        .collect();
    let big = xyz_file("big.xyz", &format!("{n}\nline\n{big}"));
    assert_one_line_error(&easd(&["drag", big.to_str().unwrap()]), "GiB");

    let ok = xyz_file("ok.xyz", "1\nc\nS 0 0 0\n");
    assert_one_line_error(
        &easd(&["drag", ok.to_str().unwrap(), "--model", "stokes"]),
        "unknown model",
    );
    assert_one_line_error(
        &easd(&["drag", ok.to_str().unwrap(), "--direction", "0,0,0"]),
        "direction",
    );
    assert_one_line_error(
        &easd(&["drag", ok.to_str().unwrap(), "--direction", "1,x"]),
        "--direction",
    );
}

#[test]
fn characterize_a_touching_doublet() {
    // Exact: R_gyr = a, R_c = 2a, l_max = 2a, one contact.
    let file = xyz_file("doublet.xyz", "2\nd\nS -1 0 0\nS 1 0 0\n");
    let v = json(&easd(&["characterize", file.to_str().unwrap(), "--json"]));
    assert!((v["rgyr"].as_f64().unwrap() - 1.0).abs() < 1e-15);
    assert!((v["rc"].as_f64().unwrap() - 2.0).abs() < 1e-15);
    assert!((v["lmax"].as_f64().unwrap() - 2.0).abs() < 1e-15);
    assert_eq!(v["contacts"], 1);
    assert_eq!(v["connected"], true);
    // Seen along -y (default) the doublet along x shows two disks; posdrag lays it across
    // the flow (area 2 pi) with drag (R_gyr * A / A_p)^0.38 = 2^0.38 (eq. 7.4).
    let two_pi = 2.0 * std::f64::consts::PI;
    assert!((v["projected_area"].as_f64().unwrap() - two_pi).abs() < 1e-12);
    assert!((v["posdrag"]["projected_area"].as_f64().unwrap() - two_pi).abs() < 1e-9);
    assert!((v["posdrag"]["drag"].as_f64().unwrap() - 2f64.powf(0.38)).abs() < 1e-9);
    assert_eq!(v["posdrag"]["orientation"].as_array().unwrap().len(), 4);
    let missing = easd(&["characterize", "/nonexistent.xyz"]);
    assert_one_line_error(&missing, "cannot read");
}

#[test]
fn render_writes_a_png_of_the_requested_size() {
    let file = xyz_file("render.xyz", "2\nd\nS -1 0 0\nS 1 0 0\n");
    let out = file.with_extension("png");
    let result = easd(&[
        "render",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--size",
        "64",
    ]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    // IHDR: width and height, big-endian, at bytes 16..24.
    assert_eq!(u32::from_be_bytes(bytes[16..20].try_into().unwrap()), 64);
    assert_eq!(u32::from_be_bytes(bytes[20..24].try_into().unwrap()), 64);
    let bad = easd(&[
        "render",
        file.to_str().unwrap(),
        "--out",
        "/nonexistent/dir/x.png",
    ]);
    assert_one_line_error(&bad, "cannot write");
}

#[test]
fn generated_aggregates_are_valid_xyz() {
    // DLCA: N spheres, connected, read back by characterize. Tunable: R_gyr follows
    // N = kf (R_gyr/a)^Df exactly by construction (1e-6 relative).
    let out = easd(&["generate", "dlca", "--n", "24", "--seed", "5"]);
    let text = String::from_utf8(out.stdout).unwrap();
    let file = xyz_file("dlca.xyz", &text);
    let v = json(&easd(&["characterize", file.to_str().unwrap(), "--json"]));
    assert_eq!(v["n"], 24);
    assert_eq!(v["connected"], true);
    let file = xyz_file("tunable.xyz", "");
    let out = easd(&[
        "generate",
        "tunable",
        "--n",
        "40",
        "--df",
        "2.0",
        "--kf",
        "1.2",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&easd(&["characterize", file.to_str().unwrap(), "--json"]));
    let rgyr = v["rgyr"].as_f64().unwrap();
    let want = (40.0f64 / 1.2).powf(0.5);
    assert!((rgyr / want - 1.0).abs() < 1e-6, "R_gyr {rgyr} vs {want}");
    assert_one_line_error(
        &easd(&["generate", "tunable", "--n", "10", "--df", "3.5"]),
        "error",
    );
}

#[test]
fn settle_reports_the_contract_fields() {
    // A touching doublet falls broadside without turning at 1 / (Y^A_11 + Y^A_12) = 1.3800
    // (exact two-sphere theory at contact, 2 / 1.4493).
    let file = xyz_file("settle.xyz", "2\nd\nS -1 0 0\nS 1 0 0\n");
    let csv = file.with_extension("csv");
    let v = json(&easd(&[
        "settle",
        file.to_str().unwrap(),
        "--dt",
        "0.5",
        "--json",
        "--csv",
        csv.to_str().unwrap(),
    ]));
    assert!(
        (v["terminal_speed"].as_f64().unwrap() - 2.0 / 1.44932).abs() < 1e-4,
        "{v}"
    );
    assert!(
        v["terminal_velocity"][1].as_f64().unwrap() < 0.0,
        "falls along -y"
    );
    assert_eq!(v["orientation"].as_array().unwrap().len(), 4);
    assert!(v["t_stationary"].as_f64().is_some());
    assert_eq!(v["converged"], true, "{v}");
    assert_eq!(v["state"], "translating");
    assert_eq!(v["rotation_rate"], 0.0);
    assert_eq!(v["helix_radius"], 0.0);
    assert!(v["helix_pitch"].is_null());
    let stable = v["stable_states"].as_array().unwrap();
    assert_eq!(
        stable.len(),
        1,
        "a doublet: every orientation steady, the start"
    );
    assert_eq!(stable[0]["basin_fraction"], 1.0);
    assert_eq!(stable[0]["state"], "translating");
    let steps = v["steps"].as_u64().unwrap() as usize;
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count();
    assert_eq!(rows, steps + 2, "header plus one row per state");
    let two = xyz_file("two.xyz", "2\nd\nS 0 0 0 1\nS 5 0 0 2\n");
    assert_one_line_error(&easd(&["settle", two.to_str().unwrap()]), "one rigid body");
    assert_one_line_error(
        &easd(&["settle", file.to_str().unwrap(), "--dt", "0"]),
        "dt",
    );
    assert_one_line_error(
        &easd(&["settle", file.to_str().unwrap(), "--integrator", "ab9"]),
        "unknown integrator",
    );
}

#[test]
fn settle_shows_progress_on_stderr_only_when_asked_here() {
    // The test's stderr is a pipe, not a terminal: no progress unless `--progress`;
    // `--quiet` silences it and cannot be combined with `--progress`.
    let file = xyz_file("settle-progress.xyz", "2\nd\nS -1 0 0\nS 1 0 0\n");
    let path = file.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec!["settle", path, "--model", "rpy-ft", "--dt", "0.5"];
        args.extend_from_slice(extra);
        easd(&args)
    };
    for quiet in [run(&[]), run(&["--quiet"])] {
        assert!(quiet.status.success());
        assert!(
            quiet.stderr.is_empty(),
            "{:?}",
            String::from_utf8_lossy(&quiet.stderr)
        );
    }
    let shown = run(&["--progress"]);
    assert!(shown.status.success());
    let stderr = String::from_utf8_lossy(&shown.stderr);
    assert!(
        stderr.starts_with("\reasd: settle: 2 spheres, rpy-ft, rk4, dt 0.5: "),
        "{stderr:?}"
    );
    assert!(stderr.ends_with('\n'), "{stderr:?}");
    assert!(String::from_utf8_lossy(&shown.stdout).contains("2 spheres, model rpy-ft"));
    let both = run(&["--progress", "--quiet"]);
    assert_eq!(both.status.code(), Some(2), "a usage error");
}

#[test]
fn settle_finds_a_helix_and_refuses_bad_input_with_exit_status_2() {
    // Six touching spheres on a right-handed helix (radius 1.5 a, 1.2 rad a sphere): a
    // chiral body settles on a helix; the fixed-point-only answer is the integrated one's.
    let (r, phi) = (1.5f64, 1.2f64);
    let chord = 2.0 * r * (phi / 2.0).sin();
    let rise = (4.0 - chord * chord).sqrt();
    let mut text = String::from("6\nhelix\n");
    for k in 0..6 {
        let t = phi * k as f64;
        text.push_str(&format!(
            "S {} {} {}\n",
            r * t.cos(),
            r * t.sin(),
            rise * k as f64
        ));
    }
    let file = xyz_file("settle-helix.xyz", &text);
    let path = file.to_str().unwrap();
    let full = json(&easd(&["settle", path, "--json"]));
    let fixed = json(&easd(&["settle", path, "--fixed-point-only", "--json"]));
    for v in [&full, &fixed] {
        assert_eq!(v["converged"], true, "{v}");
        assert_eq!(v["state"], "helical", "{v}");
        assert!(v["helix_radius"].as_f64().unwrap() > 0.0);
        assert!(v["helix_pitch"].as_f64().unwrap() > 0.0);
        let basins: f64 = v["stable_states"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["basin_fraction"].as_f64().unwrap())
            .sum();
        assert!(basins > 0.99, "{v}");
    }
    assert_eq!(full["rotation_rate"], fixed["rotation_rate"]);
    assert!(fixed["t_stationary"].is_null() && fixed["steps"] == 0);
    let empty = xyz_file("settle-empty.xyz", "0\nnothing\n");
    for (args, needle) in [
        (vec!["settle", path, "--gravity", "0,0,0"], "gravity"),
        (vec!["settle", path, "--gravity", "nan,-1,0"], "gravity"),
        (
            vec!["settle", path, "--stationary-tolerance", "0"],
            "tolerance",
        ),
        (vec!["settle", path, "--window-time=-1"], "window"),
        (vec!["settle", empty.to_str().unwrap()], ""),
    ] {
        let out = easd(&args);
        assert_one_line_error(&out, needle);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
    }
}

#[test]
fn settle_in_a_periodic_cell_follows_hasimoto() {
    // One sphere settling in a cubic cell of side L (rpy-ft): U/U0 = 1 - 2.83729748/L +
    // (4 pi/3)/L^3 (Hasimoto 1959, exact for RPY); default Ewald tolerance 1e-6 per entry,
    // so 1e-5. A cell too small for the body is a one-line error.
    let file = xyz_file("settle-periodic.xyz", "1\ns\nS 0.4 0.1 0.2\n");
    let side: f64 = 8.0;
    let v = json(&easd(&[
        "settle",
        file.to_str().unwrap(),
        "--model",
        "rpy-ft",
        "--boundary",
        "periodic",
        "--box",
        "8",
        "--json",
    ]));
    let hasimoto = easd::periodic::hasimoto_speed(side);
    assert!(
        (v["terminal_speed"].as_f64().unwrap() - hasimoto).abs() < 1e-5,
        "{v} vs {hasimoto}"
    );
    let doublet = xyz_file("settle-periodic-2.xyz", "2\nd\nS -1 0 0\nS 1 0 0\n");
    assert_one_line_error(
        &easd(&[
            "settle",
            doublet.to_str().unwrap(),
            "--boundary",
            "periodic",
            "--box",
            "3",
        ]),
        "cell",
    );
}

#[test]
fn collide_reports_a_contact_and_writes_an_extended_xyz_trajectory() {
    // Head-on (dx = 0.5): the vertical trimer lands on the horizontal one; far apart
    // (dx = 3) they pass. The trajectory has one 6-sphere frame per recorded step.
    let dir = xyz_file("unused.xyz", "1\n\nS 0 0 0\n");
    let trajectory = dir.with_file_name("collide.xyz");
    let v = json(&easd(&[
        "collide",
        "--dx",
        "0.5",
        "--dt",
        "0.1",
        "--json",
        "--trajectory",
        trajectory.to_str().unwrap(),
        "--every",
        "5",
    ]));
    assert_eq!(v["outcome"], "contact", "{v}");
    let event = &v["events"][0];
    assert!(event["gap"].as_f64().unwrap() <= 0.0008);
    assert_eq!(event["t"], v["t_contact"]);
    let text = std::fs::read_to_string(&trajectory).unwrap();
    let frames = text
        .lines()
        .filter(|l| l.starts_with("Properties="))
        .count();
    let steps = v["steps"].as_u64().unwrap() as usize;
    assert_eq!(frames, 1 + steps / 5);
    assert!(text.starts_with("6\nProperties=species:S:1:pos:R:3:body:I:1 Time=0\n"));
    let pass = json(&easd(&["collide", "--dx", "3", "--dt", "0.2", "--json"]));
    assert_eq!(pass["outcome"], "pass", "{pass}");
    assert_one_line_error(&easd(&["collide", "--scene", "x"]), "unknown scene");
    assert_one_line_error(&easd(&["collide", "--dt", "nan"]), "dt");
}

#[test]
fn collide_with_the_lower_trimer_held_misses_where_the_free_pair_collides() {
    // At dx = 1.5 a the free pair collides (its boundary is 1.893 a) and the upper trimer
    // passes a held lower one (boundary 1.037 a; docs/dynamics.md, "Collision map").
    let free = json(&easd(&["collide", "--dx", "1.5", "--dt", "0.1", "--json"]));
    assert_eq!(
        (free["outcome"].as_str(), free["held"].clone()),
        (Some("contact"), serde_json::json!([])),
        "{free}"
    );
    let held = json(&easd(&[
        "collide",
        "--dx",
        "1.5",
        "--dt",
        "0.1",
        "--hold-lower",
        "--json",
    ]));
    assert_eq!(
        (held["outcome"].as_str(), held["held"].clone()),
        (Some("pass"), serde_json::json!([0])),
        "{held}"
    );
    assert_one_line_error(
        &easd(&[
            "collide",
            "--hold-lower",
            "--boundary",
            "periodic",
            "--box",
            "30",
        ]),
        "free-space only",
    );
}

#[test]
fn periodic_drag_reports_the_cell_and_refuses_bad_cells() {
    // One sphere of a simple cubic array, phi = 0.027 (L = 5.3733): Hasimoto's RPY value
    // 1/(1 - 2.83729748/L + (4 pi/3)/L^3) = 2.00415 to the 1e-8 Ewald tolerance.
    let one = xyz_file("periodic-one.xyz", "1\nc\nS 1 2 3\n");
    let file = one.to_str().unwrap();
    let args = ["drag", file, "--model", "rpy-ft", "--boundary", "periodic"];
    let v = json(&easd(&[&args[..], &["--box", "5.3733", "--json"]].concat()));
    let l: f64 = 5.3733;
    let want = 1.0 / easd::periodic::hasimoto_speed(l);
    assert!((v["drag"].as_f64().unwrap() - want).abs() < 1e-6, "{v}");
    assert_eq!(v["boundary"], "periodic");
    assert_eq!(v["box"], serde_json::json!([l, l, l]));
    assert!(v["ewald"]["error_estimate"].as_f64().unwrap() <= 1e-8);
    assert_eq!(v["warnings"], serde_json::json!([]));

    assert_one_line_error(&easd(&args), "--box");
    assert_one_line_error(&easd(&["drag", file, "--box", "10"]), "--boundary periodic");
    // A flag that does not apply is an error, not silence.
    let free_with_ewald = ["drag", file, "--ewald-tolerance", "1e-6"];
    assert_one_line_error(&easd(&free_with_ewald), "--ewald-tolerance needs");
    // The default model in a periodic cell (`auto`: sd-fts-inter, the multipole rung being
    // free-space only): one sphere per cell has the rpy-ft
    // drag (inversion symmetry decouples the stresslets) and at L = 10 no image is within
    // the lubrication cut-off (8 a), so Hasimoto's value again.
    let v = json(&easd(&[
        "drag",
        file,
        "--boundary",
        "periodic",
        "--box",
        "10",
        "--json",
    ]));
    let want = 1.0 / easd::periodic::hasimoto_speed(10.0);
    assert!((v["drag"].as_f64().unwrap() - want).abs() < 1e-6, "{v}");
    assert_eq!(v["model"], "sd-fts-inter", "{v}");
    assert_one_line_error(
        &easd(&[&args[..], &["--box", "1.5"]].concat()),
        "at least 2",
    );
    let doublet = xyz_file("periodic-doublet.xyz", "2\nc\nS 0 0 0\nS 2 0 0\n");
    let d = doublet.to_str().unwrap();
    let args = ["drag", d, "--model", "sd-ft", "--boundary", "periodic"];
    assert_one_line_error(
        &easd(&[&args[..], &["--box", "3.5"]].concat()),
        "across the periodic boundary",
    );
    // Below 3 l_max (12 a): computed, with the thesis 8.1 warning.
    let v = json(&easd(&[&args[..], &["--box", "10", "--json"]].concat()));
    assert_eq!(v["warnings"].as_array().unwrap().len(), 1, "{v}");
}

/// A reader that closes the pipe before reading (`easd ... | head -0`) ends the command
/// quietly with success, not with a "failed printing to stdout" panic.
#[test]
fn a_closed_stdout_pipe_is_not_a_panic() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_easd"))
        .args(["generate", "dlca", "--n", "64", "--seed", "3"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("easd runs");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("easd ends");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.status.success(), "{stderr}");
}

#[test]
fn settle_of_several_bodies_in_a_periodic_cell_runs_and_refuses_overlaps_through_the_boundary() {
    // The two spheres of a body-centred cubic cell (side 12, rpy-ft) settle together at the
    // BCC lattice speed 1 - c phi^(1/3) + phi (exact for RPY), c = 1.7918 (Hasimoto 1959,
    // 5 digits): 1e-4 for the constant's last digit (times phi^(1/3) = 0.17) and the
    // default Ewald tolerance 1e-8.
    let bcc = xyz_file("settle-bcc.xyz", "2\nbcc\nS 1 1 1 0\nS 7 7 7 1\n");
    let file = bcc.to_str().unwrap();
    let args = [
        "settle",
        file,
        "--model",
        "rpy-ft",
        "--boundary",
        "periodic",
    ];
    let v = json(&easd(
        &[
            &args[..],
            &["--box", "12", "--dt", "0.5", "--window-time", "5", "--json"],
        ]
        .concat(),
    ));
    assert_eq!(v["converged"], true, "{v}");
    assert_eq!(
        (v["bodies"].as_u64(), v["merges"].as_u64()),
        (Some(2), Some(0))
    );
    let phi = 2.0 * 4.0 * std::f64::consts::PI / 3.0 / 12f64.powi(3);
    let want = 1.0 - 1.7918 * phi.cbrt() + phi;
    let speed = v["terminal_speed"].as_f64().unwrap();
    assert!((speed - want).abs() < 1e-4, "{speed} vs {want}");
    let states = v["body_states"].as_array().unwrap();
    // Both at one velocity (symmetry), to the rounding of the dense solve (1e-12).
    for k in 0..3 {
        let (a, b) = (&states[0]["velocity"][k], &states[1]["velocity"][k]);
        assert!(
            (a.as_f64().unwrap() - b.as_f64().unwrap()).abs() < 1e-12,
            "{v}"
        );
    }
    // Free space keeps one body per settle; overlapping through the boundary is bad input.
    let free = easd(&["settle", file, "--model", "rpy-ft"]);
    assert_eq!(free.status.code(), Some(2));
    let across = xyz_file("settle-across.xyz", "2\nx\nS 0.5 5 5 0\nS 11 5 5 1\n");
    let across = across.to_str().unwrap();
    let out = easd(&[
        "settle",
        across,
        "--model",
        "rpy-ft",
        "--boundary",
        "periodic",
        "--box",
        "12",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert_one_line_error(&out, "overlap");
}

#[test]
fn collide_in_a_periodic_cell_reports_the_contact() {
    // Head-on (dx = 0.5) in a cell of side 30: the trimers meet as in free space, the
    // contact reported with its time, bodies and gap (at most the contact distance).
    let v = json(&easd(&[
        "collide",
        "--dx",
        "0.5",
        "--dt",
        "0.1",
        "--model",
        "sd-ft",
        "--boundary",
        "periodic",
        "--box",
        "30",
        "--json",
    ]));
    assert_eq!(
        (v["outcome"].as_str(), v["boundary"].as_str()),
        (Some("contact"), Some("periodic")),
        "{v}"
    );
    let event = &v["events"][0];
    assert!(event["gap"].as_f64().unwrap() <= 0.0008, "{v}");
    assert_eq!(event["bodies"], serde_json::json!([0, 1]));
    assert_eq!(event["t"], v["t_contact"]);
    assert_one_line_error(
        &easd(&["collide", "--boundary", "periodic", "--box", "8", "--json"]),
        "half the shortest cell side",
    );
}
