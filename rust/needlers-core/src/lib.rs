//! Finite-element physics of robotic needle insertion.
//!
//! Units are SI throughout (m, s, kg, N, Pa, rad). The world frame has `z` pointing into the tissue;
//! the foam's top face is the plane `z = 0`.

pub mod constraints;
pub mod control;
mod cpu;
mod dot;
pub mod error;
pub mod insertion;
pub mod mesh;
pub mod needle;
pub mod scene;
pub mod sparse;
pub mod tissue;

pub use error::{NeedlersError, Result};
