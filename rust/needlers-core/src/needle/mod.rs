//! Flexible needle: co-rotational Timoshenko beams clamped to a robot-driven base.
//!
//! * [`params`](NeedleParams), [`Section`]: material, geometry, discretisation, validation;
//! * [`BeamStiffness`], [`element_kinematics`]: the element (local Timoshenko stiffness,
//!   corotated frame, exact gradient of the co-rotational strain energy) and its geometric
//!   stiffness (consistent tangent of the static solve);
//! * [`Needle`]: state, base pose, internal forces, static solve, backward-Euler step in phases
//!   (free motion, factor reuse, corrections) for constraint coupling;
//! * centreline interpolation, Jacobian and projection; RCM orientation of the base.

mod banded;
mod centreline;
mod dynamics;
mod element;
mod geometric;
mod loads;
mod model;
mod params;
mod rotation;
mod statics;

pub use banded::BandedSym;
pub use centreline::{centreline_point_of, project_onto, CentrelinePoint, Projection};
pub use dynamics::StepPhase;
pub use element::{element_kinematics, local_to_node, BeamStiffness, ElementKinematics};
pub use loads::NodalLoads;
pub use model::Needle;
pub use params::{NeedleParams, Section, MAX_NEEDLE_ELEMENTS};
pub use rotation::{
    check_unit_quaternion, inverse_left_jacobian, inverse_left_jacobian_transpose_derivative,
    quaternion_from_wxyz, rcm_orientation, skew, RCM_MIN_DISTANCE_M, UNIT_NORM_TOLERANCE,
};
pub use statics::StaticSolution;
