//! `auto`: the cheapest rung whose a-posteriori error for every body is within a tolerance
//! (DESIGN section 3, "model no more than a scene needs").
//!
//! The error is that of the body resistance, the largest relative deviation of a diagonal
//! entry, `e(A, B) = max_i |A_ii - B_ii| / B_ii`. Each body alone climbs the multipole ladder
//! `mp-l1, mp-l2, ...` until two successive orders agree, `e(Z_K, Z_K-1) <= T`; `mp-lK` is
//! then that body's reference and `e(Z_K, Z_K-1)` its estimated error. Because the orders
//! converge geometrically (each step 0.07 to 0.5 of the one before, median 0.19, measured in
//! `docs/derivations/multipole.md`), that difference bounds the error of `mp-lK` from above.
//! Each rung's resistance of a body geometry is computed once, in the body's principal
//! frame, and cached there, so the same body turned (a settling aggregate that rotates
//! between a host's requests) costs no new solve; the estimates are taken in the frame of
//! the request, as without the cache.
//!
//! One body in free space: its ladder rung is the answer, and its resistance has been
//! computed already ([`choose_with_resistance`] hands it over).
//! Several bodies, or a periodic cell (where the multipole rung does not exist): the first
//! of `sd-fts-inter` (exact two-sphere lubrication between bodies, far field inside them)
//! and `sd-fts` (lubrication on all pairs: exact for doublets, too high for compact bodies)
//! with `e(Z_model, Z_ref) + estimate <= T` for every body, else in free space the highest
//! rung the bodies' ladders reached, for the whole scene (in a cell: an error).

use super::boundary::Boundary;
use super::model::Model;
use super::principal_frame::PrincipalFrame;
use super::system::{SdError, SdOptions, StokesianSystem};
use crate::geometry::Configuration;
use nalgebra::{DMatrix, Matrix3, Vector3};
use std::collections::HashMap;
use std::sync::Mutex;

/// Default tolerance of `auto`: 1% on every diagonal entry of each body's resistance.
pub const DEFAULT_TOLERANCE: f64 = 1e-2;

/// The rungs of the multipole ladder, in order.
const LADDER: [Model; 4] = [Model::MpL1, Model::MpL2, Model::MpL3, Model::MpL4];

/// Body geometries kept in the cache; it is emptied when a new one would exceed this.
const CACHE_ENTRIES: usize = 256;

/// Largest Galerkin matrix the ladder climbs to (1 GiB: `mp-l3` to 160 spheres, `mp-l4`
/// to 110), so that `auto` costs seconds, not minutes; a larger body stops at the last
/// rung that fits and is refused if that rung's estimate is above the tolerance.
const LADDER_BYTES: usize = 1 << 30;

/// What `auto` chose for a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutoChoice {
    /// The model to use.
    pub model: Model,
    /// Its estimated relative error on the body resistance (largest over the bodies).
    pub estimated_error: f64,
}

/// Why `auto` could not choose.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AutoError {
    /// The tolerance is not a number in `(0, 1)`.
    #[error("tolerance must be a finite number in (0, 1), got {0}")]
    Tolerance(f64),
    /// No rung available for the scene reaches the tolerance (the highest multipole order
    /// in free space, `sd-fts-inter` in a periodic cell).
    #[error("no model reaches tolerance {tolerance:e} for body {body}: the best available is estimated at {best:.2e}; ask for a larger tolerance or a model by name")]
    Unreachable {
        /// The tolerance asked for.
        tolerance: f64,
        /// The index of the body.
        body: usize,
        /// The best estimate reached.
        best: f64,
    },
    /// The body is too large for the ladder to certify the tolerance within its budget.
    #[error("body {body} ({spheres} spheres) is too large for auto to reach tolerance {tolerance:e} (the last rung within {budget_gib} GiB, {model}, is estimated at {best:.2e}); name a model")]
    TooLarge {
        /// The index of the body.
        body: usize,
        /// Its spheres.
        spheres: usize,
        /// The tolerance asked for.
        tolerance: f64,
        /// The highest rung that fits.
        model: Model,
        /// Its estimate (infinite when not even `mp-l2` fits).
        best: f64,
        /// The budget, GiB.
        budget_gib: usize,
    },
    /// A model failed.
    #[error(transparent)]
    Sd(#[from] SdError),
}

/// One body's climb of the ladder.
#[derive(Debug, Clone)]
struct Ladder {
    /// The rung reached (first whose difference to the one below is within the tolerance).
    model: Model,
    estimated_error: f64,
    resistance: DMatrix<f64>,
    lubricated_pairs: usize,
}

/// The resistance `auto` computed for the model it chose: the 6x6 body resistance about the
/// centroid (the engine's default near field) and its number of lubricated pairs.
#[derive(Debug, Clone, PartialEq)]
pub struct ChosenResistance {
    /// `R_body` about the centroid, in the frame of the given positions.
    pub matrix: DMatrix<f64>,
    /// Pairs that received the lubrication correction.
    pub lubricated_pairs: usize,
}

/// `e(a, b)`: the largest relative deviation of a diagonal entry of `a` from `b`.
pub fn diagonal_error(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (0..b.nrows())
        .map(|i| ((a[(i, i)] - b[(i, i)]) / b[(i, i)]).abs())
        .fold(0.0, f64::max)
}

/// Chooses the model for `config` (see the module doc).
pub fn choose(
    config: &Configuration,
    boundary: &Boundary,
    tolerance: f64,
) -> Result<AutoChoice, AutoError> {
    choose_with_resistance(config, boundary, tolerance).map(|(choice, _)| choice)
}

/// [`choose`], with the chosen model's resistance when the choice computed it (one body in
/// free space), so that it need not be computed again.
pub fn choose_with_resistance(
    config: &Configuration,
    boundary: &Boundary,
    tolerance: f64,
) -> Result<(AutoChoice, Option<ChosenResistance>), AutoError> {
    if !(tolerance.is_finite() && tolerance > 0.0 && tolerance < 1.0) {
        return Err(AutoError::Tolerance(tolerance));
    }
    let bodies = body_offsets(config);
    let ladders: Vec<Ladder> = bodies
        .iter()
        .enumerate()
        .map(|(b, offsets)| ladder(offsets, tolerance, b))
        .collect::<Result<_, _>>()?;
    let periodic = *boundary != Boundary::Free;
    if bodies.len() == 1 && !periodic {
        let ladder = &ladders[0];
        let choice = AutoChoice {
            model: ladder.model,
            estimated_error: ladder.estimated_error,
        };
        let resistance = ChosenResistance {
            matrix: ladder.resistance.clone(),
            lubricated_pairs: ladder.lubricated_pairs,
        };
        return Ok((choice, Some(resistance)));
    }
    // Several bodies (or a cell, where the multipole rung does not exist): the cheaper of
    // sd-fts-inter and sd-fts whose error allows it on every body.
    let mut best = (f64::INFINITY, 0);
    for model in [Model::SdFtsInter, Model::SdFts] {
        let mut worst = (0.0_f64, 0);
        for (b, (offsets, ladder)) in bodies.iter().zip(&ladders).enumerate() {
            let error = diagonal_error(&resistance_of(offsets, model)?.0, &ladder.resistance)
                + ladder.estimated_error;
            if error > worst.0 {
                worst = (error, b);
            }
        }
        if worst.0 <= tolerance {
            let choice = AutoChoice {
                model,
                estimated_error: worst.0,
            };
            return Ok((choice, None));
        }
        if worst.0 < best.0 {
            best = worst;
        }
    }
    if periodic {
        return Err(AutoError::Unreachable {
            tolerance,
            body: best.1,
            best: best.0,
        });
    }
    let top = ladders
        .iter()
        .max_by_key(|l| LADDER.iter().position(|&m| m == l.model))
        .expect("at least one body");
    let choice = AutoChoice {
        model: top.model,
        estimated_error: ladders
            .iter()
            .map(|l| l.estimated_error)
            .fold(0.0, f64::max),
    };
    Ok((choice, None))
}

/// Each body's sphere positions relative to its centroid.
fn body_offsets(config: &Configuration) -> Vec<Vec<Vector3<f64>>> {
    let centres = config.body_centres();
    let mut out = vec![Vec::new(); config.n_bodies()];
    for (p, &b) in config.positions().iter().zip(config.body_of()) {
        out[b].push(p - centres[b]);
    }
    out
}

/// The 6x6 resistance of one body alone in free space, and its lubricated pairs.
fn alone(offsets: &[Vector3<f64>], model: Model) -> Result<(DMatrix<f64>, usize), SdError> {
    let config = Configuration::single_body(offsets.to_vec())?;
    let options = SdOptions {
        model,
        ..SdOptions::default()
    };
    let system = StokesianSystem::new(&config, &options)?;
    Ok((system.body_resistance(), system.lubricated_pairs()))
}

/// What is known of one body geometry, in its principal frame where it has one
/// ([`PrincipalFrame`]): the 6x6 resistances of the rungs computed so far, with their
/// lubricated pairs.
#[derive(Debug, Clone, Default)]
struct KnownBody {
    resistances: HashMap<Model, (DMatrix<f64>, usize)>,
}

/// The cache key of a body: its principal coordinates to 1e-9 a (the same body turned, or
/// moved on by a host, is found again), or, for a body without a principal frame, its
/// offsets bit for bit.
type CacheKey = (bool, Vec<[i64; 3]>);

static CACHE: Mutex<Option<HashMap<CacheKey, KnownBody>>> = Mutex::new(None);

/// `R_body` of the body with centroid offsets `offsets` for `model` and its lubricated
/// pairs, from the cache where this geometry was seen in any orientation (the rotation
/// `G R G^T`, `G = diag(Q, Q)`, of the resistance computed in the principal frame), else
/// computed there and kept.
fn resistance_of(offsets: &[Vector3<f64>], model: Model) -> Result<(DMatrix<f64>, usize), SdError> {
    let (key, frame) = cache_key(offsets);
    let (local, rotation) = match &frame {
        Some(f) => (f.offsets.as_slice(), f.rotation),
        None => (offsets, Matrix3::identity()),
    };
    let cached = CACHE.lock().ok().and_then(|cache| {
        cache
            .as_ref()
            .and_then(|c| c.get(&key))
            .and_then(|known| known.resistances.get(&model).cloned())
    });
    let (matrix, pairs) = match cached {
        Some(hit) => hit,
        None => {
            let computed = alone(local, model)?;
            if let Ok(mut cache) = CACHE.lock() {
                let map = cache.get_or_insert_with(HashMap::new);
                if map.len() >= CACHE_ENTRIES && !map.contains_key(&key) {
                    map.clear();
                }
                map.entry(key)
                    .or_default()
                    .resistances
                    .insert(model, computed.clone());
            }
            computed
        }
    };
    let mut g = DMatrix::zeros(6, 6);
    g.view_mut((0, 0), (3, 3)).copy_from(&rotation);
    g.view_mut((3, 3), (3, 3)).copy_from(&rotation);
    Ok((&g * matrix * g.transpose(), pairs))
}

/// The cache key of a body with centroid offsets `offsets`, and its principal frame.
fn cache_key(offsets: &[Vector3<f64>]) -> (CacheKey, Option<PrincipalFrame>) {
    let frame = PrincipalFrame::of(offsets);
    let key: CacheKey = match &frame {
        Some(f) => (
            true,
            f.offsets
                .iter()
                .map(|q| q.map(|c| (c * 1e9).round() as i64).into())
                .collect(),
        ),
        None => (
            false,
            offsets
                .iter()
                .map(|p| p.map(|c| c.to_bits() as i64).into())
                .collect(),
        ),
    };
    (key, frame)
}

/// The ladder of one body geometry for `tolerance`: each rung's resistance from
/// [`resistance_of`] (cached per geometry, whatever its orientation), the estimates
/// `e(Z_K, Z_K-1)` taken in the frame of `offsets`.
fn ladder(offsets: &[Vector3<f64>], tolerance: f64, body: usize) -> Result<Ladder, AutoError> {
    let mut below = resistance_of(offsets, LADDER[0])?.0;
    let mut reached = (LADDER[0], f64::INFINITY);
    for &model in &LADDER[1..] {
        let order = model.multipole_order().expect("a multipole rung");
        if crate::multipole::galerkin_bytes(offsets.len(), order) > LADDER_BYTES {
            return Err(AutoError::TooLarge {
                body,
                spheres: offsets.len(),
                tolerance,
                model: reached.0,
                best: reached.1,
                budget_gib: LADDER_BYTES >> 30,
            });
        }
        let (resistance, lubricated_pairs) = resistance_of(offsets, model)?;
        let estimated_error = diagonal_error(&below, &resistance);
        if estimated_error <= tolerance {
            return Ok(Ladder {
                model,
                estimated_error,
                resistance,
                lubricated_pairs,
            });
        }
        reached = (model, estimated_error);
        below = resistance;
    }
    Err(AutoError::Unreachable {
        tolerance,
        body,
        best: reached.1,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    use super::super::principal_frame::irregular_body as body;

    #[test]
    fn a_turned_body_is_found_again_and_its_resistance_turned_with_it() {
        // The key of the body turned is the key of the body (its principal coordinates to
        // 1e-9), so the turned body costs no solve; the cached resistance, turned, is the
        // one computed in the turned frame directly to rounding: 1e-10 of the largest entry
        // (measured 9e-12 for mp-l2, whose multipole rotations round more than the far
        // field's tensors; a wrong rotation, G^T R G for G R G^T, gives O(1)).
        let q = UnitQuaternion::from_euler_angles(0.7, -0.4, 2.2);
        let turned: Vec<_> = body().iter().map(|p| q * p).collect();
        assert!(
            cache_key(&body()).1.is_some(),
            "the body has a principal frame"
        );
        assert_eq!(cache_key(&turned).0, cache_key(&body()).0);
        for model in [Model::SdFtsInter, Model::MpL2] {
            let _ = resistance_of(&body(), model).unwrap();
            let (cached, pairs) = resistance_of(&turned, model).unwrap();
            let (direct, direct_pairs) = alone(&turned, model).unwrap();
            let scale = direct.amax();
            let difference = (&cached - &direct).amax() / scale;
            assert!(difference < 1e-10, "{model}: {difference:e}");
            assert_eq!(pairs, direct_pairs);
        }
    }

    #[test]
    fn auto_chooses_for_the_request_frame_as_without_the_cache() {
        // The choice and its estimate for a turned body are those of the uncached ladder
        // in the turned frame, to rounding: entries to 1e-10 of the largest (see above),
        // so the estimate, a difference of diagonal entries, to 1e-9.
        let q = UnitQuaternion::from_euler_angles(-1.3, 0.2, 0.5);
        let turned: Vec<_> = body().iter().map(|p| q * p).collect();
        let config = Configuration::single_body(turned.clone()).unwrap();
        let (choice, resistance) = choose_with_resistance(&config, &Boundary::Free, 1e-3).unwrap();
        let mut below = alone(&turned, LADDER[0]).unwrap().0;
        for &model in &LADDER[1..] {
            let here = alone(&turned, model).unwrap().0;
            let estimate = diagonal_error(&below, &here);
            if estimate <= 1e-3 {
                assert_eq!(choice.model, model);
                assert!((choice.estimated_error - estimate).abs() <= 1e-9);
                let matrix = resistance.unwrap().matrix;
                assert!((&matrix - &here).amax() < 1e-10 * here.amax());
                return;
            }
            below = here;
        }
        panic!("no rung within 1e-3");
    }
}
