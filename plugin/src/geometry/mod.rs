//! Geometry of a scene: sphere centres, their rigid bodies, and the checks a scene must pass
//! before any hydrodynamics is computed (finite coordinates, no overlap between bodies).

mod configuration;
mod random_cluster;
mod xyz;

pub(crate) use configuration::point_pairs_within;
pub use configuration::{Configuration, GeometryError, INTRA_BODY_OVERLAP_TOLERANCE};
pub use random_cluster::random_cluster;
pub use xyz::{parse_xyz, write_xyz, XyzError, XyzGeometry};
