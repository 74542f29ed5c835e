//! Tensor-product box grids: node coordinates per axis, uniform or graded, with their limits.

use nalgebra::Vector3;

use super::grading::Grading;
use crate::error::{NeedlersError, Result};

/// Largest number of nodes a box grid may have. A tissue of this size already needs gigabytes for
/// its factorised step matrix, so bigger requests are refused before anything is allocated.
pub const MAX_BOX_NODES: usize = 200_000;

/// Largest box side (m): ten thousand times the default foam, and small enough that volumes and
/// stiffnesses of its cells stay far inside the floating-point range.
pub const MAX_BOX_SIZE_M: f64 = 1e3;

/// Largest accepted aspect ratio (longest / shortest edge) of a cell of a graded grid. The six
/// Kuhn tetrahedra of a cell with edges `1 x 1 x 8` have radius ratios down to about 0.18 (1 for
/// the regular tetrahedron, 0.72 for the tetrahedra of a cube); beyond that linear elements lock
/// in bending. Uniform grids are not checked: their shape is the user's explicit choice of cells.
pub const MAX_CELL_ASPECT_RATIO: f64 = 8.0;

/// The nodes of a structured box grid: strictly increasing coordinates (m) along each axis, node
/// `(i, j, k)` at `(x[i], y[j], z[k])`. Meshed into tetrahedra by [`BoxGrid::mesh`].
#[derive(Debug, Clone, PartialEq)]
pub struct BoxGrid {
    axes: [Vec<f64>; 3],
}

impl BoxGrid {
    /// The uniform grid of the box `x in [-sx/2, sx/2]`, `y in [-sy/2, sy/2]`, `z in [0, sz]` (m;
    /// `size_m = [sx, sy, sz]`) with `cells = [nx, ny, nz]` equal cells per axis.
    ///
    /// Errors: [`NeedlersError::InvalidParameter`] for a non-finite or non-positive size, a zero
    /// cell count or more than [`MAX_BOX_NODES`] nodes.
    pub fn uniform(size_m: [f64; 3], cells: [usize; 3]) -> Result<BoxGrid> {
        check_size(size_m)?;
        for (k, &c) in cells.iter().enumerate() {
            if c == 0 {
                return Err(NeedlersError::invalid(
                    &format!("cells[{k}]"),
                    c,
                    "at least 1 cell",
                ));
            }
        }
        check_node_limit("cells", &format!("{cells:?}"), cells.map(Some))?;
        // This exact expression (not a running sum) keeps meshes identical to earlier versions.
        let axis = |k: usize, offset: f64| -> Vec<f64> {
            (0..=cells[k])
                .map(|i| size_m[k] * (i as f64 / cells[k] as f64 - offset))
                .collect()
        };
        Ok(BoxGrid {
            axes: [axis(0, 0.5), axis(1, 0.5), axis(2, 0.0)],
        })
    }

    /// The graded grid of the same box (see [`Grading`]): fine around the `z` axis and below the
    /// top face, coarse toward the walls.
    ///
    /// Errors: [`NeedlersError::InvalidParameter`] for an invalid size (`size_m[k]`) or grading
    /// value (named by its field), more than [`MAX_BOX_NODES`] nodes (named `grading`, refused
    /// before allocating) or a cell aspect ratio above [`MAX_CELL_ASPECT_RATIO`] (named
    /// `coarse_spacing_m`, the value that sets the longest edges).
    pub fn graded(size_m: [f64; 3], grading: &Grading) -> Result<BoxGrid> {
        check_size(size_m)?;
        let counts = grading.cell_counts(size_m, MAX_BOX_NODES)?;
        let shown =
            counts.map(|c| c.map_or(format!("more than {MAX_BOX_NODES}"), |c| c.to_string()));
        check_node_limit("grading", &format!("cells {shown:?}"), counts)?;
        let grid = BoxGrid {
            axes: grading.axes(size_m)?,
        };
        let aspect = grid.max_cell_aspect_ratio();
        // The slack absorbs the rounding of widths taken as differences of coordinates.
        if aspect > MAX_CELL_ASPECT_RATIO * (1.0 + 1e-9) {
            return Err(NeedlersError::invalid(
                "coarse_spacing_m",
                grading.coarse_spacing_m,
                &format!(
                    "cells with an aspect ratio (longest / shortest edge) of at most \
                     {MAX_CELL_ASPECT_RATIO}; this grading reaches {aspect:.2} (lower \
                     coarse_spacing_m or raise fine_spacing_m)"
                ),
            ));
        }
        Ok(grid)
    }

    /// A grid from explicit node coordinates per axis (m): each axis at least two finite,
    /// strictly increasing values, at most [`MAX_BOX_NODES`] nodes in all.
    ///
    /// Errors: [`NeedlersError::InvalidParameter`] naming `axes[k]` or `axes[k][i]`.
    pub fn from_axes(axes: [Vec<f64>; 3]) -> Result<BoxGrid> {
        for (k, a) in axes.iter().enumerate() {
            if a.len() < 2 {
                return Err(NeedlersError::invalid(
                    &format!("axes[{k}]"),
                    format!("{} coordinates", a.len()),
                    "at least 2 coordinates (one cell)",
                ));
            }
            for i in 0..a.len() {
                if !a[i].is_finite() || (i > 0 && a[i] <= a[i - 1]) {
                    return Err(NeedlersError::invalid(
                        &format!("axes[{k}][{i}]"),
                        a[i],
                        "a finite coordinate (m) above the previous one",
                    ));
                }
            }
        }
        let cells = [0, 1, 2].map(|k| Some(axes[k].len() - 1));
        check_node_limit("axes", &format!("cells {cells:?}"), cells)?;
        Ok(BoxGrid { axes })
    }

    /// Node coordinates along `axis` (0 = x, 1 = y, 2 = z; m), strictly increasing.
    ///
    /// Panics when `axis > 2`.
    pub fn axis(&self, axis: usize) -> &[f64] {
        &self.axes[axis]
    }

    /// Cells per axis `[nx, ny, nz]`.
    pub fn cells(&self) -> [usize; 3] {
        [0, 1, 2].map(|k| self.axes[k].len() - 1)
    }

    /// Number of nodes, `(nx + 1)(ny + 1)(nz + 1)`.
    pub fn node_count(&self) -> usize {
        self.axes.iter().map(Vec::len).product()
    }

    /// Number of tetrahedra of [`BoxGrid::mesh`], `6 nx ny nz`.
    pub fn tet_count(&self) -> usize {
        6 * self.cells().iter().product::<usize>()
    }

    /// Width (m) along `axis` of the cell containing the coordinate `coord` (m); a coordinate on a
    /// node belongs to the cell above it, the last node to the last cell. `None` outside the grid
    /// or for `axis > 2`.
    pub fn spacing_at(&self, axis: usize, coord: f64) -> Option<f64> {
        let a = self.axes.get(axis)?;
        let i = cell_index(a, coord)?;
        Some(a[i + 1] - a[i])
    }

    /// Edge lengths `(dx, dy, dz)` (m) of the cell containing `p` (m); `None` outside the grid.
    pub fn cell_size_at(&self, p: &Vector3<f64>) -> Option<Vector3<f64>> {
        Some(Vector3::new(
            self.spacing_at(0, p.x)?,
            self.spacing_at(1, p.y)?,
            self.spacing_at(2, p.z)?,
        ))
    }

    /// Local element size (m) at `p` (m): the edge of the cube with the volume of the cell
    /// containing `p`, `(dx dy dz)^(1/3)`; the fine spacing inside a graded grid's fine band.
    /// Equals [`TetMesh::local_size_at`](super::TetMesh::local_size_at) of the meshed grid.
    /// `None` outside the grid.
    pub fn local_size_at(&self, p: &Vector3<f64>) -> Option<f64> {
        self.cell_size_at(p).map(|d| (d.x * d.y * d.z).cbrt())
    }

    /// Largest aspect ratio (longest / shortest edge) over all cells (1 for cubes). In a tensor
    /// product the worst cell pairs the longest width of one axis with the shortest of another.
    pub fn max_cell_aspect_ratio(&self) -> f64 {
        let widths = |a: &[f64]| {
            a.windows(2)
                .map(|w| w[1] - w[0])
                .fold((f64::INFINITY, 0.0_f64), |(lo, hi), d| {
                    (lo.min(d), hi.max(d))
                })
        };
        let range = [0, 1, 2].map(|k| widths(&self.axes[k]));
        let mut worst: f64 = 1.0;
        for a in 0..3 {
            for b in 0..3 {
                if a != b {
                    worst = worst.max(range[a].1 / range[b].0);
                }
            }
        }
        worst
    }
}

/// Index of the cell of a sorted axis that contains `coord`.
fn cell_index(axis: &[f64], coord: f64) -> Option<usize> {
    let (first, last) = (axis[0], axis[axis.len() - 1]);
    if !(coord >= first && coord <= last) {
        return None;
    }
    let above = axis.partition_point(|&x| x <= coord);
    Some(above.clamp(1, axis.len() - 1) - 1)
}

fn check_size(size_m: [f64; 3]) -> Result<()> {
    for (k, &s) in size_m.iter().enumerate() {
        if !(s.is_finite() && s > 0.0 && s <= MAX_BOX_SIZE_M) {
            return Err(NeedlersError::invalid(
                &format!("size_m[{k}]"),
                s,
                &format!("a length in (0, {MAX_BOX_SIZE_M}] m"),
            ));
        }
    }
    Ok(())
}

/// Refuses more than [`MAX_BOX_NODES`] nodes; `None` stands for an axis already known to exceed
/// the limit. Checked arithmetic, since the counts come straight from user input.
fn check_node_limit(name: &str, shown: &str, cells: [Option<usize>; 3]) -> Result<()> {
    let nodes = cells.iter().try_fold(1_usize, |n, c| {
        c.and_then(|c| c.checked_add(1))
            .and_then(|c| n.checked_mul(c))
    });
    match nodes {
        Some(n) if n <= MAX_BOX_NODES => Ok(()),
        _ => Err(NeedlersError::invalid(
            name,
            format!(
                "{shown} ({} nodes)",
                nodes.map_or(format!("more than {MAX_BOX_NODES}"), |n| n.to_string())
            ),
            &format!("at most {MAX_BOX_NODES} nodes"),
        )),
    }
}
