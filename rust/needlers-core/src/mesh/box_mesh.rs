//! Structured box mesher: a hexahedral grid with every cell split into six tetrahedra.

use nalgebra::Vector3;

use super::tet_mesh::{signed_volume, TetMesh};
use crate::error::{NeedlersError, Result};

/// Meshes the box `x in [-sx/2, sx/2]`, `y in [-sy/2, sy/2]`, `z in [0, sz]` (m; `size_m =
/// [sx, sy, sz]`) with `cells = [nx, ny, nz]` hexahedra per axis, each split into six tetrahedra.
///
/// The split is Kuhn's (the "path" split): every tetrahedron runs from the cell corner with the
/// lowest coordinates to the opposite corner along one permutation of the three axes. All cells use
/// the same split, so the diagonals on shared faces match and the mesh is conforming. Nodes are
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
                for perm in PERMUTATIONS {
                    let mut corner = [i, j, k];
                    let mut path = [node(i, j, k); 4];
                    for (step, &axis) in perm.iter().enumerate() {
                        corner[axis] += 1;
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
