//! Tetrahedral meshes: validated storage, a structured box mesher (uniform or graded), point
//! location and the boundary surface.
//!
//! Positions are in metres, in the world frame (`z` into the tissue, top face `z = 0`).

mod box_grid;
mod box_mesh;
mod grading;
mod locate;
mod surface;
mod tet_mesh;

pub use box_grid::{BoxGrid, MAX_BOX_NODES, MAX_BOX_SIZE_M, MAX_CELL_ASPECT_RATIO};
pub use box_mesh::{box_mesh, graded_box_mesh};
pub use grading::{Grading, MAX_GROWTH_RATIO};
pub use locate::{barycentric, TetLocator};
pub use tet_mesh::{signed_volume, BoxFace, TetMesh};
