//! Structured box mesher: a hexahedral grid with every cell split into six tetrahedra.

use nalgebra::Vector3;

use super::tet_mesh::{signed_volume, TetMesh};
use crate::error::{NeedlersError, Result};

/// Meshes the box `x in [-sx/2, sx/2]`, `y in [-sy/2, sy/2]`, `z in [0, sz]` (m; `size_m =
/// [sx, sy, sz]`) with `cells = [nx, ny, nz]` hexahedra per axis, each split into six tetrahedra.
///
/// The split is Kuhn's (the "path" split), mirrored about the planes `x = 0` and `y = 0`: every
/// tetrahedron runs from one cell corner to the opposite one along a permutation of the three
/// axes, starting at the corner nearest the `z` axis (the insertion axis) in `x` and `y` and at
/// the lowest `z`. On every face the diagonal then joins the corners at the path's start and end
/// in the face's two directions, which depend only on the cell's half in those directions, so
/// neighbours agree and the mesh is conforming. With even cell counts in `x` and `y` the mesh is
/// symmetric under `x -> -x` and `y -> -y`: an axial push on the `z` axis has no lateral
/// response (a plain Kuhn split couples axial load into lateral motion). Nodes are
/// numbered `i + (nx + 1) (j + (ny + 1) k)`; the result has `(nx+1)(ny+1)(nz+1)` nodes and
/// `6 nx ny nz` positively oriented tetrahedra.
///
/// Errors: [`NeedlersError::InvalidParameter`] for a non-finite or non-positive size or a zero
/// cell count.
pub fn box_mesh(size_m: [f64; 3], cells: [usize; 3]) -> Result<TetMesh> {
    for (k, &s) in size_m.iter().enumerate() {
        if !(s.is_finite() && s > 0.0) {
            return Err(NeedlersError::invalid(
                &format!("size_m[{k}]"),
                s,
                "a finite length > 0 (m)",
            ));
        }
    }
    for (k, &c) in cells.iter().enumerate() {
        if c == 0 {
            return Err(NeedlersError::invalid(
                &format!("cells[{k}]"),
                c,
                "at least 1 cell",
            ));
        }
    }
    let [nx, ny, nz] = cells;
    let node = |i: usize, j: usize, k: usize| i + (nx + 1) * (j + (ny + 1) * k);
    let mut nodes = Vec::with_capacity((nx + 1) * (ny + 1) * (nz + 1));
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                nodes.push(Vector3::new(
                    size_m[0] * (i as f64 / nx as f64 - 0.5),
                    size_m[1] * (j as f64 / ny as f64 - 0.5),
                    size_m[2] * (k as f64 / nz as f64),
                ));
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
    let mut tets = Vec::with_capacity(6 * nx * ny * nz);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                // Start corner and step direction per axis: towards +x/+y on the positive
                // side, towards -x/-y on the negative one (mirror image), always +z.
                let flip = [2 * i + 1 < nx, 2 * j + 1 < ny, false];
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
