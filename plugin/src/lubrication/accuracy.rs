//! Accuracy of the scalar functions (test-only): the shipped tables (recurrences solved to
//! order [`ORDER`] by `build.rs`) against a reference solved here to [`REFERENCE_ORDER`],
//! and the convergence of the remainder series in the number of terms.
//!
//! Print the error table with
//! `cargo test -p easd --lib lubrication::accuracy -- --ignored --nocapture`.

use super::far_field::{solutions_to, Problem, ORDER, PROBLEMS};
use super::near_field::{BasisValues, CombinedForm};
use super::scalars::FORMS;

const NAMES: [&str; 22] = [
    "xa11", "xa12", "ya11", "ya12", "yb11", "yb12", "xc11", "xc12", "yc11", "yc12", "xg11", "xg12",
    "yg11", "yg12", "yh11", "yh12", "xm11", "xm12", "ym11", "ym12", "zm11", "zm12",
];

const SEPARATIONS: [f64; 8] = [2.0001, 2.001, 2.01, 2.1, 2.5, 3.0, 4.0, 10.0];

fn forms(p: &Problem, sols: &[super::recurrence::Solution], l: usize) -> [CombinedForm; 2] {
    let (f11, f12) = p.combined(sols, l);
    [f11, f12]
}

/// The scale against which an error counts: `max(|F(s)|, 0.1 max_grid |F|)`, so that a
/// function crossing zero is measured against its own size, not its value near the crossing.
fn scale(values: &[f64], v: f64) -> f64 {
    let big = values.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    v.abs().max(0.1 * big)
}

/// Order of the reference recurrences (solved at test time).
const REFERENCE_ORDER: usize = 600;

/// One function's estimated errors of the shipped order at [`SEPARATIONS`]: its name, the
/// relative errors (against [`scale`]) and the absolute ones (engine units).
type ErrorRow = (&'static str, Vec<f64>, Vec<f64>);

/// The estimated errors of every shipped function against the reference `sols` (order
/// [`REFERENCE_ORDER`]), each difference times the truncation `factor` (see
/// [`error_table`]).
fn estimated_errors(sols: &[super::recurrence::Solution], factor: f64) -> Vec<ErrorRow> {
    let mut rows = Vec::new();
    for (k, p) in PROBLEMS.iter().enumerate() {
        let reference = forms(p, sols, REFERENCE_ORDER);
        for half in 0..2 {
            let i = 2 * k + half;
            let f = &reference[half];
            let vals: Vec<f64> = SEPARATIONS
                .iter()
                .map(|&s| f.eval(&BasisValues::new(s)))
                .collect();
            let mut rel = Vec::new();
            let mut abs = Vec::new();
            for (j, &s) in SEPARATIONS.iter().enumerate() {
                let got = FORMS[i].0.eval(&BasisValues::new(s));
                let err = (got - vals[j]).abs() * factor;
                rel.push(err / scale(&vals, vals[j]));
                abs.push(err * p.scale);
            }
            rows.push((NAMES[i], rel, abs));
        }
    }
    rows
}

/// Prints the relative and the absolute error tables, a row per function and a column
/// per separation.
fn print_error_tables(rows: &[ErrorRow]) {
    for (title, pick) in [("relative", 0), ("absolute (engine units)", 1)] {
        println!("estimated {title} error, order {ORDER} (reference order {REFERENCE_ORDER})");
        print!("{:>6}", "s =");
        for s in SEPARATIONS {
            print!(" {s:>8}");
        }
        println!();
        for (name, rel, abs) in rows {
            print!("{name:>6}");
            for v in if pick == 0 { rel } else { abs } {
                print!(" {v:>8.1e}");
            }
            println!();
        }
    }
}

/// Prints what the shipped functions cost: solving the order-[`ORDER`] recurrences once,
/// one [`super::resistance_scalars`] call (near contact and over the whole range) and one
/// [`super::pair_resistance`] call (wall-clock times of this run, for information only).
fn print_costs() {
    let t0 = std::time::Instant::now();
    let _ = solutions_to(ORDER);
    println!(
        "solving the order-{ORDER} recurrences (what build.rs does): {:.2} s",
        t0.elapsed().as_secs_f64()
    );
    let n = 200_000;
    for (lo, width) in [(2.0001, 0.1), (2.0001, 8.0)] {
        let t0 = std::time::Instant::now();
        let mut acc = 0.0;
        for k in 0..n {
            acc += super::resistance_scalars(lo + width * k as f64 / n as f64).xa11;
        }
        let per_call = t0.elapsed().as_secs_f64() / n as f64;
        println!(
            "resistance_scalars, s in [{lo}, {:.4}]: {:.2} us per call (checksum {acc:.3e})",
            lo + width,
            per_call * 1e6
        );
    }
    let t0 = std::time::Instant::now();
    let mut acc = 0.0;
    for k in 0..20_000 {
        let d = nalgebra::Vector3::new(0.3, -0.8, 0.52).normalize()
            * (2.0001 + 8.0 * k as f64 / 20_000.0);
        acc += super::pair_resistance(&d)[(0, 0)];
    }
    println!(
        "pair_resistance: {:.2} us per call (checksum {acc:.3e})",
        t0.elapsed().as_secs_f64() / 20_000.0 * 1e6
    );
}

/// Error table. The truncation error of the remainder series falls like `M^-3` with the
/// number `M` of terms (its coefficients decay like `m^-3`, modulated), so the error of the
/// shipped order is estimated as `|F_shipped - F_ref| / (1 - (ORDER/REFERENCE_ORDER)^3)`
/// with `F_ref` from the reference recurrences (an underestimate where the convergence is
/// slower or oscillates, as for `Y^M_12`, whose estimate here is ~10x too small: see
/// [`ym12_against_order_800`]). Prints the relative error (against [`scale`]) and the
/// absolute error in engine units, and the cost of one [`super::resistance_scalars`] call.
/// Asserts relative and absolute errors below 1e-4 for all functions.
#[test]
#[ignore = "slow (order-600 recurrences, ~1 min); prints the error table"]
fn error_table() {
    let sols = solutions_to(REFERENCE_ORDER);
    let factor = 1.0 / (1.0 - (ORDER as f64 / REFERENCE_ORDER as f64).powi(3));
    let rows = estimated_errors(&sols, factor);
    let worst = |pick: fn(&ErrorRow) -> &Vec<f64>| {
        rows.iter()
            .flat_map(|row| pick(row).iter())
            .fold(0.0f64, |a, &b| a.max(b))
    };
    let worst_rel = worst(|row| &row.1);
    let worst_abs = worst(|row| &row.2);
    print_error_tables(&rows);
    println!("worst relative {worst_rel:.2e}, worst absolute {worst_abs:.2e}");
    print_costs();
    assert!(
        worst_abs < 1e-4,
        "worst estimated absolute error {worst_abs:.2e}"
    );
    assert!(
        worst_rel < 1e-4,
        "worst estimated relative error {worst_rel:.2e}"
    );
}

/// Cheap convergence check of the shipped tables: dropping the last quarter of the
/// remainder terms changes no function by more than 3e-4 of its [`scale`], or by more than
/// 3e-5 absolute (JO units; this floor matters only for `Y^M_12`, which crosses zero near
/// `s = 2.001`, where its scale is a tenth of its grid maximum), at any separation. The
/// error of the full tables is several times smaller; see [`error_table`].
#[test]
fn shipped_tables_converge_in_the_number_of_terms() {
    for (i, (f, _)) in FORMS.iter().enumerate() {
        let vals: Vec<f64> = SEPARATIONS
            .iter()
            .map(|&s| f.eval(&BasisValues::new(s)))
            .collect();
        for (j, &s) in SEPARATIONS.iter().enumerate() {
            let b = BasisValues::new(s);
            let n = f.len();
            let diff = (f.eval_truncated(&b, 3 * n / 4) - vals[j]).abs();
            let ok = diff < 3e-4 * scale(&vals, vals[j]) || diff < 3e-5;
            assert!(ok, "{} at s={s}: {diff:.2e}", NAMES[i]);
        }
    }
}

/// `Y^M_12`, the slowest-converging function, against a reference of order 800 (only its
/// recurrence family is solved, ~1 min): prints the relative error (against [`scale`]) and
/// the absolute error (JO units) of the shipped order-480 table, and of the same order with
/// Jeffrey's published `g3 = 333/2500` (module `far_field`) for comparison. This is the
/// truncation error of order 480 less that of order 800; the latter is estimated (offline,
/// from a least-squares model of the coefficients, module doc) at 7e-7 at contact and 4e-7
/// at `s = 2.001`, with the same sign. Asserts the printed relative error below 1e-4 for
/// `s < 2.2`.
#[test]
#[ignore = "slow (order-800 recurrence, ~1 min); prints the Y^M_12 error"]
fn ym12_against_order_800() {
    use super::far_field::combined_form;
    use super::near_field::Parity;
    use super::recurrence::{solve, Family, Initial};
    let p = PROBLEMS[9];
    assert_eq!(p.name, "YM");
    let init = Initial {
        n0: 2,
        pv: true,
        q: false,
    };
    let form = |l: usize, g: [f64; 3]| {
        let e: Vec<f64> = solve(Family::Transverse, init, l)
            .coefficients(p.source, p.n, l - p.n)
            .iter()
            .map(|c| c * p.factor)
            .collect();
        combined_form(Parity::Odd, p.sigma12, &e, g)
    };
    let reference = form(800, p.g12);
    let published = form(ORDER, [0.0, 0.03, 333.0 / 2500.0]);
    let shipped = &FORMS[19].0;
    let vals: Vec<f64> = SEPARATIONS
        .iter()
        .map(|&s| reference.eval(&BasisValues::new(s)))
        .collect();
    for (label, f) in [("shipped", shipped), ("published g3", &published)] {
        print!("ym12 {label:>13}, order {ORDER} vs 800: rel");
        let mut worst: f64 = 0.0;
        for (j, &s) in SEPARATIONS.iter().enumerate() {
            let err = (f.eval(&BasisValues::new(s)) - vals[j]).abs();
            let rel = err / scale(&vals, vals[j]);
            if s < 2.2 {
                worst = worst.max(rel);
            }
            print!(" {rel:.1e}");
        }
        print!("; abs");
        for (j, &s) in SEPARATIONS.iter().enumerate() {
            print!(" {:.1e}", (f.eval(&BasisValues::new(s)) - vals[j]).abs());
        }
        println!();
        if label == "shipped" {
            assert!(worst < 1e-4, "ym12: {worst:.2e} relative near contact");
        }
    }
}
