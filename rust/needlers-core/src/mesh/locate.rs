//! Point location: barycentric coordinates and a uniform bucket grid of element bounding boxes.

use nalgebra::{Matrix3, Vector3};

/// Barycentric tolerance: a point counts as inside when every weight is `>= -INSIDE_TOL`, so points
/// on shared faces and edges are found despite rounding.
const INSIDE_TOL: f64 = 1e-10;

/// Barycentric coordinates of `p` in the tetrahedron `t` (positions in m): weights `w` with
/// `sum w = 1` and `p = sum w_i t_i`. `None` when the tetrahedron is degenerate.
pub fn barycentric(t: [Vector3<f64>; 4], p: &Vector3<f64>) -> Option<[f64; 4]> {
    let m = Matrix3::from_columns(&[t[1] - t[0], t[2] - t[0], t[3] - t[0]]);
    let w = m.lu().solve(&(p - t[0]))?;
    Some([1.0 - w.x - w.y - w.z, w.x, w.y, w.z])
}

fn inside(positions: &[Vector3<f64>], tet: &[usize; 4], p: &Vector3<f64>) -> Option<[f64; 4]> {
    let w = barycentric(tet.map(|n| positions[n]), p)?;
    w.iter().all(|&wi| wi >= -INSIDE_TOL).then_some(w)
}

/// Linear scan with a bounding-box rejection test (no allocation).
pub(crate) fn locate_linear(
    positions: &[Vector3<f64>],
    tets: &[[usize; 4]],
    p: &Vector3<f64>,
) -> Option<(usize, [f64; 4])> {
    tets.iter().enumerate().find_map(|(e, tet)| {
        let (lo, hi) = tet_bounds(positions, tet);
        let outside = (0..3).any(|k| p[k] < lo[k] - INSIDE_TOL || p[k] > hi[k] + INSIDE_TOL);
        if outside {
            return None;
        }
        inside(positions, tet, p).map(|w| (e, w))
    })
}

fn tet_bounds(positions: &[Vector3<f64>], tet: &[usize; 4]) -> (Vector3<f64>, Vector3<f64>) {
    let mut lo = positions[tet[0]];
    let mut hi = lo;
    for &n in &tet[1..] {
        lo = lo.inf(&positions[n]);
        hi = hi.sup(&positions[n]);
    }
    (lo, hi)
}

/// A uniform grid over the mesh's bounding box; each cell lists the elements whose bounding box
/// overlaps it. Built for one configuration (the node positions passed to [`TetLocator::new`]);
/// rebuild it after the mesh deforms.
#[derive(Debug, Clone)]
pub struct TetLocator {
    origin: Vector3<f64>,
    cell_size: f64,
    dims: [usize; 3],
    /// CSR layout: elements of cell `c` are `items[starts[c]..starts[c + 1]]`.
    starts: Vec<usize>,
    items: Vec<usize>,
}

impl TetLocator {
    /// Builds the grid for node `positions` (m, one per node) and elements `tets` (indices must be
    /// in range). The cell size is the mean element bounding-box extent, so each cell holds a few
    /// elements.
    pub fn new(positions: &[Vector3<f64>], tets: &[[usize; 4]]) -> TetLocator {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        let mut extent_sum = 0.0;
        for tet in tets {
            let (a, b) = tet_bounds(positions, tet);
            lo = lo.inf(&a);
            hi = hi.sup(&b);
            extent_sum += (b - a).max();
        }
        let span = hi - lo;
        let mean_extent = extent_sum / tets.len().max(1) as f64;
        // Guard against a flat or empty set of elements, and cap the grid at ~2^21 cells.
        let mut cell_size = if mean_extent.is_finite() && mean_extent > 0.0 {
            mean_extent
        } else {
            1.0
        };
        let cells_for = |h: f64| span.map(|s| ((s / h).ceil() as usize).max(1));
        while cells_for(cell_size).iter().product::<usize>() > 1 << 21 {
            cell_size *= 2.0;
        }
        let d = cells_for(cell_size);
        let dims = [d.x, d.y, d.z];
        let origin = if lo.iter().all(|c| c.is_finite()) {
            lo
        } else {
            Vector3::zeros()
        };
        let mut locator = TetLocator {
            origin,
            cell_size,
            dims,
            starts: vec![0; dims[0] * dims[1] * dims[2] + 1],
            items: Vec::new(),
        };
        // Two passes (count, then fill) give the CSR arrays without per-cell vectors.
        for pass in 0..2 {
            let mut fill = locator.starts.clone();
            for (e, tet) in tets.iter().enumerate() {
                let (a, b) = tet_bounds(positions, tet);
                let (ca, cb) = (locator.cell_of(&a), locator.cell_of(&b));
                for i in ca[0]..=cb[0] {
                    for j in ca[1]..=cb[1] {
                        for k in ca[2]..=cb[2] {
                            let c = locator.flat(i, j, k);
                            if pass == 0 {
                                locator.starts[c + 1] += 1;
                            } else {
                                locator.items[fill[c]] = e;
                                fill[c] += 1;
                            }
                        }
                    }
                }
            }
            if pass == 0 {
                for c in 0..locator.starts.len() - 1 {
                    locator.starts[c + 1] += locator.starts[c];
                }
                locator.items = vec![0; locator.starts[locator.starts.len() - 1]];
            }
        }
        locator
    }

    fn cell_of(&self, p: &Vector3<f64>) -> [usize; 3] {
        let mut c = [0; 3];
        for k in 0..3 {
            let f = ((p[k] - self.origin[k]) / self.cell_size).floor();
            c[k] = if f.is_finite() && f > 0.0 {
                (f as usize).min(self.dims[k] - 1)
            } else {
                0
            };
        }
        c
    }

    fn flat(&self, i: usize, j: usize, k: usize) -> usize {
        (k * self.dims[1] + j) * self.dims[0] + i
    }

    /// Locates `p` (m) using the grid; `positions` and `tets` must be the ones the grid was built
    /// for. Returns the element index and the barycentric coordinates of `p`, or `None` outside.
    pub fn locate(
        &self,
        positions: &[Vector3<f64>],
        tets: &[[usize; 4]],
        p: &Vector3<f64>,
    ) -> Option<(usize, [f64; 4])> {
        let c = self.cell_of(p);
        let cell = self.flat(c[0], c[1], c[2]);
        self.items[self.starts[cell]..self.starts[cell + 1]]
            .iter()
            .find_map(|&e| {
                let tet = tets.get(e)?;
                if tet.iter().any(|&n| n >= positions.len()) {
                    return None;
                }
                inside(positions, tet, p).map(|w| (e, w))
            })
    }
}
