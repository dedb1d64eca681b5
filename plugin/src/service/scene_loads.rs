//! From a validated protocol scene to what the engine needs: models, external loads per
//! body, and engine errors as protocol errors that name the host's ids.

use crate::conjugate_gradients::IterationFailure;
use crate::geometry::{Configuration, GeometryError};
use crate::periodic::{PeriodicError, SolveError};
use crate::stokesian::{choose_auto, AutoError, Boundary, IterativeSdError, Model, SdError};
use easd_protocol::{ErrorCode, ModelCode, ProtocolError, ValidatedScene};
use nalgebra::Vector3;

/// The engine model for a request, with `auto`'s estimated error: `auto` is the cheapest
/// rung within the request's tolerance for every body ([`crate::stokesian::choose_auto`];
/// a tolerance no model reaches is `ModelFailure`), a named code its model.
pub(super) fn model_for(
    scene: &ValidatedScene,
    config: &Configuration,
    boundary: &Boundary,
) -> Result<(Model, Option<f64>), ProtocolError> {
    let Some(tolerance) = scene.tolerance.filter(|_| scene.model == ModelCode::Auto) else {
        return Ok((named_model(scene.model), None));
    };
    match choose_auto(config, boundary, tolerance) {
        Ok(choice) => Ok((choice.model, Some(choice.estimated_error))),
        Err(AutoError::Sd(error)) => Err(sd_error(error)),
        Err(AutoError::Tolerance(_)) => Err(ProtocolError::new(
            ErrorCode::BadHeader,
            format!("tolerance {tolerance} is not in (0, 1)"),
        )),
        Err(error @ AutoError::Unreachable { .. }) => Err(ProtocolError::new(
            ErrorCode::ModelFailure,
            error.to_string(),
        )),
        Err(error @ AutoError::TooLarge { .. }) => {
            Err(ProtocolError::new(ErrorCode::TooLarge, error.to_string()))
        }
    }
}

/// The model of a named code (`auto` falls back to sd-fts-inter where no scene is at hand).
fn named_model(code: ModelCode) -> Model {
    match code {
        ModelCode::Auto => Model::SdFtsInter,
        ModelCode::SdFts => Model::SdFts,
        ModelCode::RpyFt => Model::RpyFt,
        ModelCode::RpyFts => Model::RpyFts,
        ModelCode::SdFt => Model::SdFt,
        ModelCode::SdFtsInter => Model::SdFtsInter,
        ModelCode::MpL1 => Model::MpL1,
        ModelCode::MpL2 => Model::MpL2,
        ModelCode::MpL3 => Model::MpL3,
        ModelCode::MpL4 => Model::MpL4,
    }
}

/// External force and torque on each body about its centroid, `[F, T]` per body (engine
/// units): `F_b = F_body + sum_i F_i`, `T_b = T_body + sum_i (T_i + (x_i - c_b) x F_i)`.
pub(super) fn external_loads(scene: &ValidatedScene, config: &Configuration) -> Vec<f64> {
    let mut loads = per_body(&scene.body_force, &scene.body_torque);
    let centres = config.body_centres();
    for (s, &b) in scene.sphere_body.iter().enumerate() {
        let f = Vector3::from(scene.sphere_force[s]);
        let arm = config.positions()[s] - centres[b];
        let t = Vector3::from(scene.sphere_torque[s]) + arm.cross(&f);
        for k in 0..3 {
            loads[6 * b + k] += f[k];
            loads[6 * b + 3 + k] += t[k];
        }
    }
    loads
}

/// Two 3-vectors per body stacked as six numbers per body (`[F, T]` or `[V, W]`).
pub(super) fn per_body(first: &[[f64; 3]], second: &[[f64; 3]]) -> Vec<f64> {
    first
        .iter()
        .zip(second)
        .flat_map(|(a, b)| a.iter().chain(b).copied())
        .collect()
}

/// A geometry error, with sphere indices replaced by the host's sphere ids and gaps in m.
pub(super) fn map_geometry_error(error: &GeometryError, scene: &ValidatedScene) -> ProtocolError {
    let id = |i: usize| scene.sphere_ids.get(i).copied().unwrap_or(u64::MAX);
    let a = scene.scales.radius;
    match *error {
        GeometryError::Overlap { i, j, gap } => ProtocolError::new(
            ErrorCode::Overlap,
            format!(
                "spheres {} and {} of different bodies overlap or touch: surface gap {:.6e} m (must be > 0)",
                id(i),
                id(j),
                gap * a
            ),
        ),
        GeometryError::IntraBodyOverlap { i, j, gap } => ProtocolError::new(
            ErrorCode::Overlap,
            format!(
                "spheres {} and {} of one body overlap: surface gap {:.6e} m (tolerance {:e} radii)",
                id(i),
                id(j),
                gap * a,
                crate::geometry::INTRA_BODY_OVERLAP_TOLERANCE
            ),
        ),
        GeometryError::Empty => ProtocolError::new(ErrorCode::NoSpheres, error.to_string()),
        GeometryError::NonFinite { .. } => ProtocolError::new(ErrorCode::NonFinite, error.to_string()),
        GeometryError::LabelCount { .. } => ProtocolError::new(ErrorCode::Internal, error.to_string()),
    }
}

/// An engine failure as a protocol error.
pub(super) fn sd_error(error: SdError) -> ProtocolError {
    let code = match &error {
        SdError::Geometry(_) => ErrorCode::Overlap,
        SdError::FarFieldNotPositiveDefinite { .. }
        | SdError::BodyResistanceNotPositiveDefinite
        | SdError::FarFieldIterations {
            failure: IterationFailure::NotPositiveDefinite { .. },
        } => ErrorCode::ModelFailure,
        SdError::FarFieldIterations {
            failure: IterationFailure::NotConverged { .. },
        } => ErrorCode::NonConvergence,
        SdError::TooLarge { .. } => ErrorCode::TooLarge,
        SdError::Periodic(PeriodicError::ImageOverlap { .. }) => ErrorCode::Overlap,
        SdError::Periodic(PeriodicError::GridTooLarge { .. }) => ErrorCode::TooLarge,
        SdError::Periodic(_) => ErrorCode::BadHeader,
        SdError::MultipoleNeedsFreeSpace(_) => ErrorCode::Unsupported,
        SdError::StrainNeedsStresslets | SdError::Length { .. } => ErrorCode::Internal,
    };
    ProtocolError::new(code, error.to_string())
}

/// A failed matrix-free periodic solve as a protocol error: non-convergence is
/// `NonConvergence` (with the residual reached), scene refusals map as in [`sd_error`].
pub(super) fn iterative_error(error: IterativeSdError) -> ProtocolError {
    match error {
        IterativeSdError::Periodic(e) => sd_error(SdError::Periodic(e)),
        IterativeSdError::Solve(e @ SolveError::NotConverged { .. }) => {
            ProtocolError::new(ErrorCode::NonConvergence, e.to_string())
        }
        IterativeSdError::TooManyPairs { .. } => {
            ProtocolError::new(ErrorCode::TooLarge, error.to_string())
        }
        IterativeSdError::SingularPreconditioner(_) => {
            ProtocolError::new(ErrorCode::ModelFailure, error.to_string())
        }
        IterativeSdError::NeedsFt(_) | IterativeSdError::Solve(_) => {
            ProtocolError::new(ErrorCode::Internal, error.to_string())
        }
    }
}
