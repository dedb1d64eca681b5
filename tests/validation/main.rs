//! Physics validation of the free-space engine against exact theory and published figures.
//! Each module names its sources; tolerances are stated where they are asserted.

mod correlations;
mod doublet;
mod invariants;
mod multipole;
mod periodic;
mod random_suspension;
mod reference_data;
mod single_sphere;
mod sphere_chain;
mod two_body_dynamics;
mod two_spheres;
