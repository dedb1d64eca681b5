//! Stokesian Dynamics in an unbounded fluid or a periodic cell ([`Boundary`]): far field by the inverted grand mobility,
//! near field by pairwise exact two-sphere lubrication, rigid bodies by exact projection.

mod auto;
mod boundary;
mod coarse_correction;
mod correction_table;
mod coupled;
mod coupled_preconditioner;
mod drag;
mod far_field;
mod group_response;
mod iterative;
#[cfg(test)]
mod iterative_tests;
mod model;
mod near_field;
mod principal_frame;
mod reused_factorisation;
mod solution_history;
mod system;

pub use auto::{
    choose as choose_auto, choose_with_resistance, diagonal_error, AutoChoice, AutoError,
    ChosenResistance, DEFAULT_TOLERANCE,
};
pub use boundary::{Boundary, DEFAULT_EWALD_TOLERANCE};
pub use correction_table::CorrectionTable;
pub use drag::{drag_along, Drag, DragError};
pub use far_field::FarField;
pub use group_response::GroupResponse;
pub use iterative::{
    IterativeSd, IterativeSdError, IterativeSdOptions, IterativeSolution, Preconditioner,
    GMRES_TOLERANCE, ITERATIVE_FROM_SPHERES, RESIDUAL_PER_EWALD_TOLERANCE,
};
pub use model::{Lubrication, Model, UnknownModel};
pub use near_field::{
    near_field_corrections_at, pair_correction, pair_correction_direct, LubricatedPair,
    NearFieldOptions, PairCorrection, PairEvaluation, PairFarField, FTS_CUTOFF, FT_CUTOFF,
};
pub use reused_factorisation::{FactoredReference, SequenceMobility, REUSE_FROM_UNKNOWNS};
pub(crate) use solution_history::SolutionHistory;
pub use system::{
    dense_peak_bytes, SdError, SdOptions, SphereLoads, StokesianSystem, GRAND_COARSE_PER_SPHERE,
    GRAND_ITERATIVE_FROM, GRAND_REFINED_FROM, MAX_DENSE_BYTES,
};
