//! Documented run (not a test): the two-trimer scenes of thesis 8.2, the collision map, the
//! stability map of every integrator and the time-step error.
//!
//! `cargo run --release -p easd --example dynamics_study -- [OUT_DIR] [PART]`
//! (default `docs/figures`, all parts; PART: scenes, map, stability, dterror, dlca,
//! regimes, periodic: the collision boundary in the thesis' periodic cell of 40 a, held: the
//! boundary with the lower trimer held at rest). Writes PNG
//! figures and CSV tables into OUT_DIR and prints the summaries recorded in
//! `docs/dynamics.md`.

use easd::dynamics::{
    advance, advance_observed, body_velocities, inclination_deg, AdvanceOptions, BodyCoupling,
    ContactEvent, Integrator, OnContact, Scene, TrimerScene,
};
use easd::geometry::Configuration;
use easd::periodic::PeriodicCell;
use easd::render::chart::{Axis, Chart, Corner, Mark, Series, PALETTE};
use easd::stokesian::{Boundary, SdOptions};
use nalgebra::{UnitQuaternion, Vector3};
use rayon::prelude::*;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

type Result<T> = std::result::Result<T, Box<dyn std::error::Error + Send + Sync>>;

/// A sample of a two-trimer run: time, speeds, inclinations (deg), smallest gap.
type Sample = (f64, [f64; 2], [f64; 2], f64);

/// A contact and the upper trimer's inclination then (`None`: the bodies passed).
type Hit = Option<(ContactEvent, f64)>;

fn stop(integrator: Integrator, dt: f64) -> AdvanceOptions {
    AdvanceOptions {
        integrator,
        dt,
        on_contact: OnContact::Stop,
        ..AdvanceOptions::default()
    }
}

/// Speeds, inclinations and gap over time for a thesis 8.2.1 scene.
fn scenes(out: &Path) -> Result<()> {
    for (name, scene, t_end) in [
        ("t", TrimerScene::T { d_min: 1.0 }, 45.0),
        ("l", TrimerScene::L { d_min: 1.0 }, 45.0),
        (
            "inclined",
            TrimerScene::Inclined {
                phi_deg: 61.82,
                d_min: 8.19,
            },
            80.0,
        ),
    ] {
        let mut s = scene.build()?;
        let o = stop(Integrator::Rk4, 0.05);
        let first = body_velocities(&mut s, &o.sd, o.coupling)?;
        let mut rows = vec![(
            0.0,
            [first[0].v.norm(), first[1].v.norm()],
            [inclination_deg(&s.bodies[0]), inclination_deg(&s.bodies[1])],
            s.min_gap(),
        )];
        let report = advance_observed(&mut s, t_end, &o, |s, tw| {
            rows.push((
                s.time,
                [tw[0].v.norm(), tw[1].v.norm()],
                [inclination_deg(&s.bodies[0]), inclination_deg(&s.bodies[1])],
                s.min_gap(),
            ));
            ControlFlow::Continue(())
        })?;
        let mut csv = String::from("t,speed1,speed2,phi1_deg,phi2_deg,min_gap\n");
        for (t, v, phi, g) in &rows {
            csv.push_str(&format!(
                "{t},{},{},{},{},{g}\n",
                v[0], v[1], phi[0], phi[1]
            ));
        }
        std::fs::write(out.join(format!("trimers_{name}.csv")), csv)?;
        let title = match name {
            "t" => "T",
            "l" => "L",
            other => other,
        };
        let chart = |what: &str, unit: &str, f: &dyn Fn(&Sample, usize) -> f64| {
            let series = |k: usize| {
                Series::line(
                    &format!("aggregate {}", k + 1),
                    rows.iter().map(|r| (r.0, f(r, k))).collect(),
                )
            };
            Chart::new(
                &format!("Two trimers, {title} scene: {what} against time"),
                Axis::linear("time t (a/u0)"),
                Axis::linear(&format!("{what} ({unit})")),
            )
            .size(640, 380)
            .series(series(0))
            .series(series(1))
        };
        chart("speed |V|", "u0", &|r, k| r.1[k])
            .save(&out.join(format!("trimers_{name}_speed.png")))?;
        chart("inclination phi_h", "deg", &|r, k| r.2[k])
            .save(&out.join(format!("trimers_{name}_inclination.png")))?;
        let first = rows[0];
        let extreme = rows
            .iter()
            .fold((0.0f64, 0.0f64), |m, r| (m.0.max(r.1[0]), m.1.max(r.1[1])));
        let closest = rows.iter().map(|r| r.3).fold(f64::INFINITY, f64::min);
        let last = rows.last().expect("rows");
        println!(
            "{name}: start speeds {:.3} {:.3} u0, max {:.3} {:.3}, end {:.3} {:.3}; phi start {:.2} {:.2}, end {:.2} {:.2} deg; min gap {:.3} a; events {}",
            first.1[0], first.1[1], extreme.0, extreme.1, last.1[0], last.1[1], first.2[0], first.2[1], last.2[0], last.2[1], closest, report.events.len()
        );
    }
    Ok(())
}

/// Outcome of one collision run: `None` (pass) or the contact and the upper trimer's
/// inclination then.
fn collide(dx: f64, dz: f64, dt: f64) -> Result<Hit> {
    collide_in(dx, dz, dt, &SdOptions::default(), false)
}

/// [`collide`] with model and boundary `sd` (in a periodic cell "passed" is judged on the
/// nearest image of the upper trimer), the lower trimer held at rest if `hold_lower`.
fn collide_in(dx: f64, dz: f64, dt: f64, sd: &SdOptions, hold_lower: bool) -> Result<Hit> {
    let mut s = TrimerScene::Collision { dx, dz, d_min: 4.0 }.build()?;
    if hold_lower {
        s.held = vec![s.bodies[0].label];
    }
    let options = AdvanceOptions {
        sd: *sd,
        ..stop(Integrator::Rk4, dt)
    };
    let report = advance_observed(&mut s, 300.0, &options, |s, _| {
        let d = s.bodies[1].centre - s.bodies[0].centre;
        let d = match &sd.boundary {
            Boundary::Free => d,
            Boundary::Periodic { cell, .. } => cell.minimum_image(&d),
        };
        if d.y < -6.0 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })?;
    Ok(report
        .events
        .first()
        .map(|e| (*e, inclination_deg(&s.bodies[1]))))
}

/// Legend text and colour of each outcome of [`regime`].
const REGIMES: [(&str, [u8; 3]); 4] = [
    ("pass", [170, 170, 170]),
    ("(a) lowest sphere touches first", PALETTE[0]),
    ("(b) middle or top sphere, inclined", PALETTE[1]),
    ("(c) after the direction reversed", PALETTE[2]),
];

/// A scatter chart with one series per regime (index as [`regime`]'s).
fn regime_chart(title: &str, x: Axis, y: Axis, by_regime: Vec<Vec<(f64, f64)>>) -> Chart {
    let mut chart = Chart::new(title, x, y);
    for ((label, colour), points) in REGIMES.into_iter().zip(by_regime) {
        if !points.is_empty() {
            chart = chart.series(Series::points(label, points).colour(colour));
        }
    }
    chart
}

/// Regime after thesis 8.2.2.5: (a) the lowest sphere of the upper trimer (id 3) touches
/// first, (b) its middle or top sphere while still inclined, (c) after the settling
/// direction reversed (inclination below zero).
fn regime(hit: &Hit) -> usize {
    match hit {
        None => 0,
        Some((_, phi)) if *phi < 0.0 => 3,
        Some((e, _)) if e.spheres[1] == 3 => 1,
        Some(_) => 2,
    }
}

/// The dx (or dz) at which contact turns into passing, by bisection to 0.005 a.
fn boundary(along_x: bool, dt: f64) -> Result<f64> {
    boundary_in(along_x, dt, &SdOptions::default(), false)
}

/// [`boundary`] with model and boundary `sd`, the lower trimer held if `hold_lower`.
fn boundary_in(along_x: bool, dt: f64, sd: &SdOptions, hold_lower: bool) -> Result<f64> {
    let (mut lo, mut hi) = (0.0, 4.0);
    let run = |d: f64| {
        if along_x {
            collide_in(d, 0.0, dt, sd, hold_lower)
        } else {
            collide_in(0.0, d, dt, sd, hold_lower)
        }
    };
    while hi - lo > 0.005 {
        let mid = 0.5 * (lo + hi);
        if run(mid)?.is_some() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

fn map(out: &Path) -> Result<()> {
    let n = 13;
    let step = 0.25;
    let cells: Vec<(f64, f64)> = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i as f64 * step, j as f64 * step)))
        .collect();
    let start = std::time::Instant::now();
    let results: Vec<(f64, f64, Hit)> = cells
        .par_iter()
        .map(|&(dx, dz)| Ok((dx, dz, collide(dx, dz, 0.1)?)))
        .collect::<Result<_>>()?;
    let wall = start.elapsed().as_secs_f64();
    let mut csv = String::from("dx,dz,outcome,t_contact,upper_sphere,lower_sphere,phi_deg\n");
    let mut cells_by_regime = vec![Vec::new(); REGIMES.len()];
    for (dx, dz, hit) in &results {
        let r = regime(hit);
        cells_by_regime[r].push((*dx, *dz));
        match hit {
            Some((e, phi)) => csv.push_str(&format!(
                "{dx},{dz},{},{},{},{},{phi}\n",
                ["pass", "a", "b", "c"][r],
                e.t,
                e.spheres[1],
                e.spheres[0]
            )),
            None => csv.push_str(&format!("{dx},{dz},pass,,,,\n")),
        }
    }
    std::fs::write(out.join("collision_map.csv"), csv)?;
    let counts: Vec<usize> = cells_by_regime.iter().map(Vec::len).collect();
    regime_chart(
        "Collision map of two trimers: outcome by starting offset",
        Axis::linear("horizontal offset dx / a"),
        // Room above the grid for the legend.
        Axis::linear("vertical offset dz / a").range(-0.15, 4.0),
        cells_by_regime,
    )
    .legend(Corner::UpperRight)
    .size(620, 520)
    .save(&out.join("collision_map.png"))?;
    println!("collision map: {} runs (dx, dz in 0..{:.2} step {step}) in {wall:.1} s on {} threads; pass/a/b/c = {counts:?}", results.len(), (n - 1) as f64 * step, rayon::current_num_threads());
    let (bx, bz) = (boundary(true, 0.1)?, boundary(false, 0.1)?);
    println!(
        "collision boundary at dt 0.1: dx = {bx:.3} a (eta_x = dx^2/(2a)^2 = {:.3}), dz = {bz:.3} a (eta_z = dz^2/(4a)^2 = {:.3})",
        bx * bx / 4.0,
        bz * bz / 16.0
    );
    let bx05 = boundary(true, 0.05)?;
    println!("collision boundary at dt 0.05: dx = {bx05:.3} a");
    Ok(())
}

/// Gap sequence of the head-on collision set-up started at surface gap `g0`, fixed steps
/// `h`, 12 steps: stable when it takes them without shortening, error or growth of the
/// gap (the exact gap decreases monotonically on approach).
fn stable_near_contact(integrator: Integrator, g0: f64, h: f64) -> bool {
    let Ok(mut s) = (TrimerScene::Collision {
        dx: 0.0,
        dz: 0.0,
        d_min: g0,
    })
    .build() else {
        return false;
    };
    let o = AdvanceOptions {
        contact_distance: 1e-12,
        tolerance: f64::INFINITY,
        ..stop(integrator, h)
    };
    let mut gaps = vec![s.min_gap()];
    let result = advance_observed(&mut s, 12.0 * h, &o, |s, _| {
        gaps.push(s.min_gap());
        ControlFlow::Continue(())
    });
    match result {
        Ok(r) => r.shortened_steps == 0 && gaps.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-9)),
        Err(_) => false,
    }
}

/// Distance of an orientation from the settled one, blind to turns about gravity (a
/// neutral direction): the change of the vertical components of two body axes.
fn tilt_error(q: &UnitQuaternion<f64>, target: &UnitQuaternion<f64>) -> f64 {
    [Vector3::x(), Vector3::z()]
        .iter()
        .map(|e| ((q * e).y - (target * e).y).abs())
        .sum()
}

/// A bent trimer relaxing to its settled orientation under `force` per sphere, 40 fixed
/// steps: stable when its distance from the settled orientation never grows by more than
/// 0.02 between steps and ends no larger than it started (an unstable explicit step
/// overshoots with growing amplitude).
fn stable_rotation(
    integrator: Integrator,
    force: f64,
    h: f64,
    target: &UnitQuaternion<f64>,
) -> bool {
    let mut s = bent_trimer(force);
    let o = AdvanceOptions {
        tolerance: f64::INFINITY,
        ..stop(integrator, h)
    };
    let mut errors = vec![tilt_error(&s.bodies[0].orientation, target)];
    let r = advance_observed(&mut s, 40.0 * h, &o, |s, _| {
        errors.push(tilt_error(&s.bodies[0].orientation, target));
        ControlFlow::Continue(())
    });
    r.is_ok() && errors.windows(2).all(|w| w[1] <= w[0] + 0.02) && errors.last() <= errors.first()
}

fn bent_trimer(force: f64) -> Scene {
    let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.6);
    let p = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(2.0, 0.0, 0.0),
        Vector3::new(2.0, 2.0, 0.0),
    ]
    .map(|p| q * p)
    .to_vec();
    let mut s =
        Scene::from_configuration(&Configuration::single_body(p).expect("valid")).expect("valid");
    s.force_per_sphere *= force;
    s
}

/// Largest `h` in `[1e-4, 20]` with `stable(h)`, by bisection in `log h` (to 2%).
fn largest_stable(stable: impl Fn(f64) -> bool) -> f64 {
    let (mut lo, mut hi) = (1e-4f64.ln(), 20f64.ln());
    if !stable(lo.exp()) {
        return 1e-4;
    }
    if stable(hi.exp()) {
        return 20.0;
    }
    while hi - lo > 0.02 {
        let mid = 0.5 * (lo + hi);
        if stable(mid.exp()) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo.exp()
}

fn stability(out: &Path) -> Result<()> {
    let gaps = [0.001, 0.003, 0.01, 0.03, 0.1, 0.3, 1.0];
    let mut csv = String::from("integrator,min_gap,h_max\n");
    let mut gap_chart = Chart::new(
        "Largest stable step near contact, per integrator",
        Axis::log("starting surface gap g0 / a"),
        Axis::log("largest stable step h (a/u0)"),
    );
    for integrator in Integrator::ALL {
        let h: Vec<f64> = gaps
            .par_iter()
            .map(|&g| largest_stable(|h| stable_near_contact(integrator, g, h)))
            .collect();
        for (g, h) in gaps.iter().zip(&h) {
            csv.push_str(&format!("{integrator},{g},{h}\n"));
        }
        println!(
            "stability vs gap, {integrator}: {}",
            gaps.iter()
                .zip(&h)
                .map(|(g, h)| format!("g {g}: {h:.3}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let points = gaps.iter().copied().zip(h).collect();
        gap_chart = gap_chart.series(Series::new(integrator.name(), points, Mark::LinePoints));
    }
    std::fs::write(out.join("stability_gap.csv"), csv)?;
    gap_chart.save(&out.join("stability_gap.png"))?;

    let forces = [0.3, 1.0, 3.0, 10.0, 30.0];
    let mut csv = String::from("integrator,force,rotation_rate,h_max\n");
    let mut rotation_chart = Chart::new(
        "Largest stable step of a rotating trimer, per integrator",
        Axis::log("starting rotation rate |W| (u0/a)"),
        Axis::log("largest stable step h (a/u0)"),
    );
    for integrator in Integrator::ALL {
        let rows: Vec<(f64, f64)> = forces
            .par_iter()
            .map(|&f| {
                let mut settled = bent_trimer(f);
                advance(&mut settled, 400.0 / f, &stop(Integrator::Rk4, 0.02 / f))
                    .expect("reference");
                let target = settled.bodies[0].orientation;
                let mut s = bent_trimer(f);
                let rate = body_velocities(&mut s, &stop(integrator, 1.0).sd, BodyCoupling::Dense)
                    .expect("velocities")[0]
                    .w
                    .norm();
                (
                    rate,
                    largest_stable(|h| stable_rotation(integrator, f, h, &target)),
                )
            })
            .collect();
        for (f, (rate, h)) in forces.iter().zip(&rows) {
            csv.push_str(&format!("{integrator},{f},{rate},{h}\n"));
        }
        println!(
            "stability vs rotation rate, {integrator}: {}",
            rows.iter()
                .map(|(r, h)| format!("|W| {r:.3}: h {h:.3} (h|W| {:.2})", h * r))
                .collect::<Vec<_>>()
                .join(", ")
        );
        rotation_chart =
            rotation_chart.series(Series::new(integrator.name(), rows, Mark::LinePoints));
    }
    std::fs::write(out.join("stability_rotation.csv"), csv)?;
    rotation_chart.save(&out.join("stability_rotation.png"))?;
    Ok(())
}

/// Thesis Fig. 8.1: a DLCA aggregate of 32 spheres released in three orientations settles
/// at one terminal speed (rung 1, RK4, dt 0.1, the default stop rule of `settle`).
fn dlca_orientations(out: &Path) -> Result<()> {
    let body = easd::generate::dlca(32, 9, &easd::generate::DlcaOptions::default())?;
    let mut chart = Chart::new(
        "DLCA aggregate, N = 32, from three orientations: speed",
        Axis::linear("time t (a/u0)"),
        Axis::linear("speed |V| (u0)"),
    )
    .size(640, 380);
    let mut csv = String::from("orientation,t,speed\n");
    for (k, (axis, angle)) in [
        (Vector3::x(), 0.0),
        (Vector3::z(), 1.2),
        (Vector3::new(1.0, 1.0, 0.0), 2.5),
    ]
    .into_iter()
    .enumerate()
    {
        let q = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
        let rotated: Vec<_> = body.iter().map(|p| q * p).collect();
        let options = easd::dynamics::SettleOptions {
            dt: Some(0.1),
            ..Default::default()
        };
        let summary = easd::dynamics::settle(&Configuration::single_body(rotated)?, &options)?;
        // Every 4th step (0.4 a/u0): the runs last about 500 a/u0.
        for s in summary.samples.iter().step_by(4) {
            csv.push_str(&format!("{k},{},{}\n", s.t, s.velocity.norm()));
        }
        println!(
            "DLCA-32 orientation {k}: start speed {:.4}, terminal {:.7} u0 ({}, converged {}), stationary at {:?}",
            summary.samples[0].velocity.norm(),
            summary.motion.terminal_speed,
            summary.motion.motion.name(),
            summary.converged,
            summary.t_stationary
        );
        let points = summary
            .samples
            .iter()
            .map(|s| (s.t, s.velocity.norm()))
            .collect();
        chart = chart.series(Series::line(&format!("orientation {}", k + 1), points));
    }
    std::fs::write(out.join("dlca32_orientations.csv"), csv)?;
    chart.save(&out.join("dlca32_orientations.png"))?;
    Ok(())
}

/// Thesis Fig. 8.21: inclination of the upper trimer at contact against `dx` (dz = 0).
fn regimes(out: &Path) -> Result<()> {
    let dxs: Vec<f64> = (0..=40).map(|k| k as f64 * 0.05).collect();
    let hits: Vec<(f64, Hit)> = dxs
        .par_iter()
        .map(|&dx| Ok((dx, collide(dx, 0.0, 0.1)?)))
        .collect::<Result<_>>()?;
    let mut csv = String::from("dx,regime,phi_deg,t_contact\n");
    let mut hits_by_regime = vec![Vec::new(); REGIMES.len()];
    let mut summary = Vec::new();
    for (dx, hit) in &hits {
        let r = regime(hit);
        if let Some((e, phi)) = hit {
            hits_by_regime[r].push((*dx, *phi));
            csv.push_str(&format!(
                "{dx},{},{phi},{}\n",
                ["pass", "a", "b", "c"][r],
                e.t
            ));
        } else {
            csv.push_str(&format!("{dx},pass,,\n"));
        }
        summary.push(format!("{dx:.2}:{}", ["-", "a", "b", "c"][r]));
    }
    std::fs::write(out.join("collision_regimes.csv"), csv)?;
    regime_chart(
        "Two trimers along dz = 0: inclination at contact",
        Axis::linear("horizontal offset dx / a"),
        Axis::linear("inclination phi_h of the upper trimer at contact (deg)"),
        hits_by_regime,
    )
    .size(640, 380)
    .save(&out.join("collision_regimes.png"))?;
    println!("regimes along dx (dz = 0): {}", summary.join(" "));
    Ok(())
}

/// Relative velocity error over the T-configuration run at dt = 0.05 and 0.1 against RK4
/// at dt = 0.005 (thesis A.6, Fig. A.2: 2.2% and 4.2%).
fn dterror() -> Result<()> {
    let speeds = |integrator: Integrator, dt: f64| -> Result<Vec<(f64, f64)>> {
        let mut s = TrimerScene::T { d_min: 1.0 }.build()?;
        let mut v = Vec::new();
        let o = AdvanceOptions {
            tolerance: f64::INFINITY,
            ..stop(integrator, dt)
        };
        // Sample every 1 a/u0 by advancing in unit chunks.
        for _ in 0..40 {
            advance(&mut s, 1.0, &o)?;
            let tw = body_velocities(&mut s, &o.sd, o.coupling)?;
            v.push((tw[0].v.norm(), tw[1].v.norm()));
        }
        Ok(v)
    };
    let reference = speeds(Integrator::Rk4, 0.005)?;
    for integrator in Integrator::ALL {
        let mut line =
            format!("time-step error (T scene, speeds, max over t <= 40), {integrator}:");
        for dt in [0.05, 0.1] {
            let v = speeds(integrator, dt)?;
            let e = v
                .iter()
                .zip(&reference)
                .map(|(a, b)| ((a.0 - b.0) / b.0).abs().max(((a.1 - b.1) / b.1).abs()))
                .fold(0.0, f64::max);
            line.push_str(&format!(" dt {dt}: {:.2e}", e));
        }
        println!("{line}");
    }
    Ok(())
}

/// Side of the thesis' periodic cell for the collision map (8.2.2), units of `a`.
const THESIS_CELL: f64 = 40.0;

/// The collision boundary along `dx` and `dz` in the thesis' periodic cell (sd-fts, RK4,
/// `dt = 0.1`, Ewald tolerance 1e-6), with the efficiencies of thesis eq. 8.1 /
/// 8.2.2.1, and the outcome along `dz = 0` at 0.1 a spacing by regime.
fn periodic(out: &Path) -> Result<()> {
    let sd = SdOptions {
        boundary: Boundary::Periodic {
            cell: PeriodicCell::cubic(THESIS_CELL)?,
            tolerance: 1e-6,
        },
        ..SdOptions::default()
    };
    let start = std::time::Instant::now();
    let offsets: Vec<f64> = (0..=22).map(|k| 0.1 * k as f64).collect();
    let hits: Vec<(f64, Hit)> = offsets
        .par_iter()
        .map(|&dx| Ok((dx, collide_in(dx, 0.0, 0.1, &sd, false)?)))
        .collect::<Result<_>>()?;
    let mut csv = String::from("dx,outcome,t_contact,upper_sphere,phi_deg\n");
    for (dx, hit) in &hits {
        let r = regime(hit);
        match hit {
            Some((e, phi)) => csv.push_str(&format!(
                "{dx},{},{},{},{phi}\n",
                ["pass", "a", "b", "c"][r],
                e.t,
                e.spheres[1]
            )),
            None => csv.push_str(&format!("{dx},pass,,,\n")),
        }
    }
    std::fs::write(out.join("collision_regimes_periodic.csv"), &csv)?;
    print!("{csv}");
    let (bx, bz) = rayon::join(
        || boundary_in(true, 0.1, &sd, false),
        || boundary_in(false, 0.1, &sd, false),
    );
    let (bx, bz) = (bx?, bz?);
    println!(
        "periodic cell {THESIS_CELL} a: collision boundary dx = {bx:.3} a (eta_x = {:.3}), dz = {bz:.3} a (eta_z = {:.3}); {:.1} s on {} threads",
        bx * bx / 4.0,
        bz * bz / 16.0,
        start.elapsed().as_secs_f64(),
        rayon::current_num_threads()
    );
    Ok(())
}

/// The collision boundary in free space with the lower trimer held at rest (a collector,
/// as in the single-collector studies thesis 8.2.2 compares with) beside both trimers free,
/// `sd-fts`, RK4 at `dt = 0.05` and 0.025 (the step's effect on the boundary).
fn held(_out: &Path) -> Result<()> {
    let sd = SdOptions::default();
    for dt in [0.05, 0.025] {
        for hold_lower in [true, false] {
            let (bx, bz) = rayon::join(
                || boundary_in(true, dt, &sd, hold_lower),
                || boundary_in(false, dt, &sd, hold_lower),
            );
            let (bx, bz) = (bx?, bz?);
            println!(
                "{}, dt = {dt}: collision boundary dx = {bx:.3} a (eta_x = {:.3}), dz = {bz:.3} a (eta_z = {:.3})",
                if hold_lower { "lower trimer held" } else { "both free" },
                bx * bx / 4.0,
                bz * bz / 16.0,
            );
        }
    }
    Ok(())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let out = PathBuf::from(args.get(1).map_or("docs/figures", String::as_str));
    let part = args.get(2).map_or("all", String::as_str);
    std::fs::create_dir_all(&out)?;
    if matches!(part, "all" | "scenes") {
        scenes(&out)?;
    }
    if matches!(part, "all" | "map") {
        map(&out)?;
    }
    if matches!(part, "all" | "stability") {
        stability(&out)?;
    }
    if matches!(part, "all" | "dterror") {
        dterror()?;
    }
    if matches!(part, "all" | "dlca") {
        dlca_orientations(&out)?;
    }
    if matches!(part, "all" | "regimes") {
        regimes(&out)?;
    }
    if matches!(part, "all" | "periodic") {
        periodic(&out)?;
    }
    if matches!(part, "all" | "held") {
        held(&out)?;
    }
    Ok(())
}
