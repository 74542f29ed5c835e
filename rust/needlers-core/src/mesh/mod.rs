//! Tetrahedral meshes: validated storage, a structured box mesher, point location and the boundary
//! surface.
//!
//! Positions are in metres, in the world frame (`z` into the tissue, top face `z = 0`).

mod box_mesh;
mod locate;
mod surface;
mod tet_mesh;

pub use box_mesh::box_mesh;
pub use locate::{barycentric, TetLocator};
pub use tet_mesh::{signed_volume, BoxFace, TetMesh};
