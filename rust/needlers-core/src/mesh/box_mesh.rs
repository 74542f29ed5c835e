//! Structured box mesher: a hexahedral grid with every cell split into six tetrahedra.

use super::box_grid::BoxGrid;
use super::grading::Grading;
use super::tet_mesh::{signed_volume, TetMesh};
use crate::error::Result;

/// Meshes the box `x in [-sx/2, sx/2]`, `y in [-sy/2, sy/2]`, `z in [0, sz]` (m; `size_m =
/// [sx, sy, sz]`) with `cells = [nx, ny, nz]` equal hexahedra per axis, each split into six
/// tetrahedra (see [`BoxGrid::mesh`]). The result has `(nx+1)(ny+1)(nz+1)` nodes and `6 nx ny nz`
/// positively oriented tetrahedra.
///
/// Errors: [`NeedlersError::InvalidParameter`](crate::NeedlersError::InvalidParameter) for a
/// non-finite or non-positive size, a zero cell count or more than
/// [`MAX_BOX_NODES`](super::MAX_BOX_NODES) nodes.
pub fn box_mesh(size_m: [f64; 3], cells: [usize; 3]) -> Result<TetMesh> {
    BoxGrid::uniform(size_m, cells)?.mesh()
}

/// Meshes the same box as [`box_mesh`] on the graded grid of `grading`: fine cells of
/// `fine_spacing_m` around the `z` axis and below the top face, growing toward the walls (see
/// [`Grading`] and [`BoxGrid::graded`] for the rule and the errors).
pub fn graded_box_mesh(size_m: [f64; 3], grading: &Grading) -> Result<TetMesh> {
    BoxGrid::graded(size_m, grading)?.mesh()
}

impl BoxGrid {
    /// Splits every cell into six tetrahedra; the mesh is conforming for any grid.
    ///
    /// The split is Kuhn's (the "path" split), mirrored about the planes `x = 0` and `y = 0`: every
    /// tetrahedron runs from one cell corner to the opposite one along a permutation of the three
    /// axes, starting at the corner nearest the `z` axis (the insertion axis) in `x` and `y` and at
    /// the lowest `z`. On every face the diagonal then joins the corners at the path's start and
    /// end in the face's two directions, which depend only on the cell's side of the mirror planes
    /// in those directions, so neighbours agree and the mesh is conforming. A grid symmetric about
    /// `x = 0` and `y = 0` (uniform with even cell counts, or graded) gives a mesh symmetric under
    /// `x -> -x` and `y -> -y`: an axial push on the `z` axis has no lateral response (a plain Kuhn
    /// split couples axial load into lateral motion). Nodes are numbered
    /// `i + (nx + 1) (j + (ny + 1) k)`.
    ///
    /// Errors: [`NeedlersError::InvalidMesh`](crate::NeedlersError::InvalidMesh) only if
    /// [`TetMesh::new`] finds a degenerate element (cells too thin for `f64`).
    pub fn mesh(&self) -> Result<TetMesh> {
        let [nx, ny, nz] = self.cells();
        let [xs, ys, zs] = [0, 1, 2].map(|k| self.axis(k));
        let node = |i: usize, j: usize, k: usize| i + (nx + 1) * (j + (ny + 1) * k);
        let mut nodes = Vec::with_capacity(self.node_count());
        for &z in zs {
            for &y in ys {
                for &x in xs {
                    nodes.push(nalgebra::Vector3::new(x, y, z));
                }
            }
        }
        const PERMUTATIONS: [[usize; 3]; 6] = [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ];
        let mut tets = Vec::with_capacity(self.tet_count());
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    // Start corner and step direction per axis: towards +x/+y on the positive
                    // side, towards -x/-y for cells wholly on the negative side (mirror image),
                    // always +z.
                    let flip = [xs[i + 1] <= 0.0, ys[j + 1] <= 0.0, false];
                    let start = [
                        if flip[0] { i + 1 } else { i },
                        if flip[1] { j + 1 } else { j },
                        k,
                    ];
                    for perm in PERMUTATIONS {
                        let mut corner = start;
                        let mut path = [node(start[0], start[1], start[2]); 4];
                        for (step, &axis) in perm.iter().enumerate() {
                            if flip[axis] {
                                corner[axis] -= 1;
                            } else {
                                corner[axis] += 1;
                            }
                            path[step + 1] = node(corner[0], corner[1], corner[2]);
                        }
                        // Odd permutations give negative volume; swapping two vertices fixes it.
                        if signed_volume(path.map(|n| nodes[n])) < 0.0 {
                            path.swap(2, 3);
                        }
                        tets.push(path);
                    }
                }
            }
        }
        TetMesh::new(nodes, tets)
    }
}
