//! Needle insertion: the foam, the needle driven by the robot base, and their constraint-based
//! interaction (Duriez et al. 2009, as SOFA's needle scenes).
//!
//! * before puncture the tip meets the top surface as a unilateral contact; when the contact
//!   force passes `interaction.puncture_force_n` the contact point becomes the entry point;
//! * inside, the tip's lateral rows are bilateral and its axial row holds up to
//!   `interaction.cutting_force_n` (cutting), against the material point at the tip, re-located
//!   after every step;
//! * every `interaction.coupling_spacing_m` of tip path a coupling point is made at the tip's
//!   material point; each step it is projected onto the current centreline, its lateral rows
//!   are bilateral and its axial row slides at `interaction.shaft_friction_force_n`; points the
//!   tip retracts past are removed, and retracting past the entry point leaves the tissue;
//! * every shaft row and the tip's lateral rows hold through the interface compliance
//!   ([`Interface`]): the near field of the needle's wall that the mesh does not resolve, so the
//!   forces stay those of a distributed load at any point spacing and converge with the mesh
//!   (`docs/physics.md`).
//!
//! See [`step`](self) for the algorithm and units.

mod build;
mod finish;
mod frame;
mod interface;
mod material;
mod motion;
mod point_response;
mod report;
mod rows;
mod sensitivity;
mod step;
mod system;

pub use frame::frame_around;
pub use interface::{
    across_size_m, node_line_lateral_factor, Interface, MAX_CALIBRATED_POISSON,
    NODE_LINE_AXIAL_FACTOR,
};
pub use material::MaterialPoint;
pub use report::{StageTimings, StepReport};
pub use rows::BlockKind;
pub use sensitivity::Sensitivities;
pub use system::{CouplingPoint, Insertion};
