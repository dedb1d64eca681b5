//! Golden vectors: a request and its expected response in a JSON file under
//! `tests/conformance/golden/`, with tolerances and the source of the expected values.
//!
//! ```text
//! { "name": ..., "source": "exact: ..." | "engine X.Y.Z: ...", "tolerance_note": ...,
//!   "request": { "kind": 2, "radius": 1e-6, "viscosity": 1e-3, ...header fields },
//!   "entries": [ { "kind": 1, "id": 7, "body": 3, "position": [...], "force": [...] }, ... ],
//!   "expect": { "status": [0, 1], "code": 0, "model": 7, "n_events": 1,
//!               "entries": [ { "kind": 1, "id": 7, "body": 3, "velocity": [...] }, ... ],
//!               "events": [ { "sphere_a": 2, "body_a": 7, "merged": 1 } ],
//!               "tolerance": { "velocity": [relative, absolute], ... } } }
//! ```
//!
//! The response must have exactly the expected entries, in the expected order (kind, id
//! and, where given, body of each); each expected vector component `w` is met by the
//! answer `g` when `|g - w| <= relative * scale + absolute`, `scale` the largest `|w|` of
//! that field over the expected entries (a field without a tolerance must match exactly).

use easd_protocol::{RequestHeader, ResponseHeader, WireEntry};
use serde_json::{json, Map, Value};

/// The golden files, compiled in so that the kit runs from anywhere.
pub const FILES: &[(&str, &str)] = &[
    (
        "stokes-mobility",
        include_str!("../conformance/golden/stokes-mobility.json"),
    ),
    (
        "stokes-resistance",
        include_str!("../conformance/golden/stokes-resistance.json"),
    ),
    (
        "doublet-axial",
        include_str!("../conformance/golden/doublet-axial.json"),
    ),
    (
        "doublet-broadside",
        include_str!("../conformance/golden/doublet-broadside.json"),
    ),
    (
        "stimson-jeffery-pair",
        include_str!("../conformance/golden/stimson-jeffery-pair.json"),
    ),
    (
        "hasimoto",
        include_str!("../conformance/golden/hasimoto.json"),
    ),
    (
        "hasimoto-5000a",
        include_str!("../conformance/golden/hasimoto-5000a.json"),
    ),
    (
        "characterise-sphere",
        include_str!("../conformance/golden/characterise-sphere.json"),
    ),
    (
        "advance-sphere",
        include_str!("../conformance/golden/advance-sphere.json"),
    ),
    (
        "validate-echo",
        include_str!("../conformance/golden/validate-echo.json"),
    ),
    (
        "engine-two-bodies",
        include_str!("../conformance/golden/engine-two-bodies.json"),
    ),
    (
        "engine-advance-merge",
        include_str!("../conformance/golden/engine-advance-merge.json"),
    ),
];

/// The vector fields of an entry, by JSON name.
const VECTORS: [&str; 6] = [
    "position",
    "velocity",
    "angular_velocity",
    "force",
    "torque",
    "orientation",
];

/// One golden vector, parsed.
pub struct Golden {
    /// The file's JSON.
    pub json: Value,
    /// The request header.
    pub header: RequestHeader,
    /// The request entries.
    pub entries: Vec<WireEntry>,
}

/// The reply's status is one of `expect.status` (default 0), and its code, model and
/// event count are those expected, where given.
fn check_header(expect: &Value, reply: &ResponseHeader) -> Result<(), String> {
    let statuses: Vec<u64> = expect["status"]
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_u64).collect())
        .unwrap_or_else(|| vec![0]);
    if !statuses.contains(&u64::from(reply.status)) {
        return Err(format!(
            "status {} (code {}: {}), expected one of {statuses:?}",
            reply.status,
            reply.code,
            reply.message_text()
        ));
    }
    let checks = [
        ("code", u64::from(reply.code)),
        ("model", u64::from(reply.model)),
        ("n_events", u64::from(reply.n_events)),
    ];
    check_integers(expect, &checks, "")
}

/// Each `(key, value)` equals the integer `expect[key]` where `expect` names one; errors
/// start with `prefix`.
fn check_integers(expect: &Value, fields: &[(&str, u64)], prefix: &str) -> Result<(), String> {
    for &(key, value) in fields {
        if let Some(want) = integer(expect, key)? {
            if want != value {
                return Err(format!("{prefix}{key} {value}, expected {want}"));
            }
        }
    }
    Ok(())
}

/// Every expected event is in the reply, with the spheres, bodies and merge flag given.
fn check_events(expect: &Value, reply: &ResponseHeader) -> Result<(), String> {
    for (k, want) in expect["events"]
        .as_array()
        .into_iter()
        .flatten()
        .enumerate()
    {
        let event = reply
            .contacts()
            .get(k)
            .ok_or_else(|| format!("event {k} missing"))?;
        let fields = [
            ("sphere_a", event.sphere_a),
            ("sphere_b", event.sphere_b),
            ("body_a", event.body_a),
            ("body_b", event.body_b),
            ("merged", u64::from(event.merged)),
        ];
        check_integers(want, &fields, &format!("event {k}: "))?;
    }
    Ok(())
}

/// The response has the expected entries in order: as many, each of the expected kind and
/// id, and each sphere in the expected body where one is given.
fn check_identities(got: &[WireEntry], wanted: &[Value]) -> Result<(), String> {
    if got.len() != wanted.len() {
        return Err(format!(
            "{} response entries, expected {}",
            got.len(),
            wanted.len()
        ));
    }
    let kind_name = |k: u32| match k {
        1 => "sphere",
        2 => "body",
        _ => "entry",
    };
    for (k, (g, w)) in got.iter().zip(wanted).enumerate() {
        let want = entry(w)?;
        if (g.kind, g.id) != (want.kind, want.id) {
            return Err(format!(
                "response entry {k} is {} {}, expected {} {} (spheres in request order, then bodies)",
                kind_name(g.kind),
                g.id,
                kind_name(want.kind),
                want.id
            ));
        }
        if let Some(body) = integer(w, "body")? {
            if g.body != body {
                return Err(format!(
                    "sphere {} has body {}, expected {body}",
                    g.id, g.body
                ));
            }
        }
    }
    Ok(())
}

/// Compares every vector field the expectation gives within its tolerance
/// `[relative, absolute]` (the bound `relative * largest expected |component| +
/// absolute`, NaN failing): `Ok` with the largest deviation as a share of its bound, or
/// the first component out of bounds.
fn largest_deviation(
    expect: &Value,
    got: &[WireEntry],
    wanted: &[Value],
) -> Result<String, String> {
    let mut worst = (0.0f64, String::from("no fields compared"));
    for name in VECTORS {
        let pairs: Vec<(WireEntry, WireEntry)> = got
            .iter()
            .zip(wanted)
            .filter(|(_, w)| w.get(name).is_some())
            .map(|(g, w)| Ok((*g, entry(w)?)))
            .collect::<Result<_, String>>()?;
        if pairs.is_empty() {
            continue;
        }
        let tolerance = &expect["tolerance"][name];
        let (relative, absolute) = (
            tolerance[0].as_f64().unwrap_or(0.0),
            tolerance[1].as_f64().unwrap_or(0.0),
        );
        let mut pairs = pairs;
        let scale = pairs
            .iter_mut()
            .flat_map(|(_, w)| field(w, name).to_vec())
            .fold(0.0f64, |m, x| m.max(x.abs()));
        let bound = relative * scale + absolute;
        for (g, w) in &mut pairs {
            let id = g.id;
            let (gv, wv) = (field(g, name).to_vec(), field(w, name).to_vec());
            for (c, (a, b)) in gv.iter().zip(&wv).enumerate() {
                let d = (a - b).abs();
                // NaN differences fail too.
                if d.is_nan() || d > bound {
                    return Err(format!(
                        "entry {id} {name}[{c}] = {a:e}, expected {b:e} (|difference| {d:.2e} > {bound:.2e})"
                    ));
                }
                let ratio = if bound > 0.0 { d / bound } else { 0.0 };
                if ratio > worst.0 || worst.1 == "no fields compared" {
                    worst = (
                        ratio,
                        format!(
                            "largest deviation {d:.2e} in {name} ({:.0}% of the tolerance)",
                            100.0 * ratio
                        ),
                    );
                }
            }
        }
    }
    Ok(worst.1)
}

fn number(v: &Value, key: &str) -> Result<Option<f64>, String> {
    match v.get(key) {
        None => Ok(None),
        Some(x) => x
            .as_f64()
            .map(Some)
            .ok_or_else(|| format!("{key} is not a number")),
    }
}

fn integer(v: &Value, key: &str) -> Result<Option<u64>, String> {
    match v.get(key) {
        None => Ok(None),
        Some(x) => x
            .as_u64()
            .map(Some)
            .ok_or_else(|| format!("{key} is not an integer")),
    }
}

fn field<'a>(entry: &'a mut WireEntry, name: &str) -> &'a mut [f64] {
    match name {
        "position" => &mut entry.position,
        "velocity" => &mut entry.velocity,
        "angular_velocity" => &mut entry.angular_velocity,
        "force" => &mut entry.force,
        "torque" => &mut entry.torque,
        _ => &mut entry.orientation,
    }
}

fn entry(v: &Value) -> Result<WireEntry, String> {
    let mut e = WireEntry {
        kind: integer(v, "kind")?.ok_or("an entry needs a kind")? as u32,
        id: integer(v, "id")?.unwrap_or(0),
        body: integer(v, "body")?.unwrap_or(0),
        ..WireEntry::default()
    };
    for name in VECTORS {
        if let Some(values) = v.get(name).and_then(Value::as_array) {
            let target = field(&mut e, name);
            if values.len() != target.len() {
                return Err(format!("{name} needs {} numbers", target.len()));
            }
            for (t, x) in target.iter_mut().zip(values) {
                *t = x.as_f64().ok_or_else(|| format!("{name} is not numeric"))?;
            }
        }
    }
    Ok(e)
}

impl Golden {
    /// Parses a golden file.
    pub fn parse(text: &str) -> Result<Self, String> {
        let json: Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
        let r = &json["request"];
        let mut header = RequestHeader {
            kind: integer(r, "kind")?.ok_or("the request needs a kind")? as u32,
            ..RequestHeader::default()
        };
        let codes = [
            ("model", &mut header.model),
            ("boundary", &mut header.boundary),
            ("integrator", &mut header.integrator),
            ("on_contact", &mut header.on_contact),
        ];
        for (key, slot) in codes {
            if let Some(v) = integer(r, key)? {
                *slot = v as u32;
            }
        }
        let reals = [
            ("radius", &mut header.radius),
            ("viscosity", &mut header.viscosity),
            ("box_length", &mut header.box_length),
            ("duration", &mut header.duration),
            ("dt", &mut header.dt),
            ("contact_distance", &mut header.contact_distance),
            ("sticking_probability", &mut header.sticking_probability),
            ("tolerance", &mut header.tolerance),
        ];
        for (key, slot) in reals {
            if let Some(v) = number(r, key)? {
                *slot = v;
            }
        }
        header.seed = integer(r, "seed")?.unwrap_or(0);
        let entries = json["entries"]
            .as_array()
            .ok_or("entries must be an array")?
            .iter()
            .map(entry)
            .collect::<Result<_, _>>()?;
        Ok(Self {
            json,
            header,
            entries,
        })
    }

    /// Checks a response against the expectation: `Ok` with a one-line summary of the
    /// largest deviation, or the first reason it fails.
    pub fn compare(&self, reply: &ResponseHeader, got: &[WireEntry]) -> Result<String, String> {
        let expect = &self.json["expect"];
        check_header(expect, reply)?;
        check_events(expect, reply)?;
        let wanted = expect["entries"].as_array().ok_or("expect.entries")?;
        check_identities(got, wanted)?;
        largest_deviation(expect, got, wanted)
    }

    /// The file with the expected entry fields (and events) replaced by `got`, for
    /// recording a golden vector of engine origin.
    pub fn recorded(&self, reply: &ResponseHeader, got: &[WireEntry]) -> Value {
        let mut json = self.json.clone();
        let expect = &mut json["expect"];
        let template: Vec<Value> = expect["entries"].as_array().cloned().unwrap_or_default();
        let fields: Vec<&str> = VECTORS
            .into_iter()
            .filter(|n| template.iter().any(|w| w.get(*n).is_some()))
            .collect();
        let entries = got
            .iter()
            .map(|g| {
                let mut m = Map::new();
                m.insert("kind".into(), json!(g.kind));
                m.insert("id".into(), json!(g.id));
                if g.kind == 1 {
                    m.insert("body".into(), json!(g.body));
                }
                let mut g = *g;
                for name in &fields {
                    m.insert((*name).into(), json!(field(&mut g, name)));
                }
                Value::Object(m)
            })
            .collect();
        expect["entries"] = Value::Array(entries);
        expect["n_events"] = json!(reply.n_events);
        expect["model"] = json!(reply.model);
        json
    }
}
