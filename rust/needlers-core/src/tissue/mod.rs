//! Tissue model: co-rotational linear tetrahedra (SOFA `TetrahedronFEMForceField`, "polar"
//! method) with lumped mass, Rayleigh damping, eliminated fixed nodes (which a step may move:
//! `supports`), static solves and a phased
//! backward-Euler step for constraint-based interaction. Elements may invert: the sign-fixed
//! rotation keeps their forces finite and restoring, and [`InversionStats`] counts them.
//!
//! Units: SI (m, s, kg, N, Pa), world frame.

mod dynamics;
mod element;
mod inversion;
mod lanes;
mod material;
mod model;
mod parallel;
mod polar;
mod statics;
mod supports;
mod system;
mod tangent;

pub use dynamics::StepTimings;
pub use element::TetElement;
pub use inversion::InversionStats;
pub use material::{Material, Rayleigh};
pub use model::Tissue;
pub use parallel::MAX_ELEMENT_THREADS;
pub use polar::{polar_rotation, polar_rotation_near};
pub use statics::{Prescribed, StaticLoad, StaticSolution};
pub use system::DofMap;
pub use tangent::TangentRefresh;
