//! The validated tetrahedral mesh type.

use nalgebra::Vector3;

use super::locate::TetLocator;
use crate::error::{NeedlersError, Result};

/// Relative tolerance below which an element counts as degenerate: `|V| < tol * h^3`, with `h` the
/// element's longest edge.
const DEGENERATE_RELATIVE_VOLUME: f64 = 1e-12;

/// Signed volume (m^3) of the tetrahedron `(p0, p1, p2, p3)`: positive when `p3` lies on the side
/// of the triangle `(p0, p1, p2)` that its counter-clockwise normal points to.
pub fn signed_volume(p: [Vector3<f64>; 4]) -> f64 {
    (p[1] - p[0]).cross(&(p[2] - p[0])).dot(&(p[3] - p[0])) / 6.0
}

/// One face of the mesh's axis-aligned bounding box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoxFace {
    /// `x = x_min`.
    XMin,
    /// `x = x_max`.
    XMax,
    /// `y = y_min`.
    YMin,
    /// `y = y_max`.
    YMax,
    /// `z = z_min`: for the default foam block, the top face `z = 0` where the needle enters.
    ZMin,
    /// `z = z_max`: for the default foam block, the bottom face resting in the container.
    ZMax,
}

/// A mesh of linear tetrahedra.
///
/// Invariants (checked by [`TetMesh::new`]): every coordinate is finite, there is at least one
/// element, every node index is in range and distinct within its element, and every element has a
/// positive, non-degenerate signed volume (see [`signed_volume`]) in the rest configuration.
#[derive(Debug, Clone)]
pub struct TetMesh {
    nodes: Vec<Vector3<f64>>,
    tets: Vec<[usize; 4]>,
    rest_locator: TetLocator,
}

impl TetMesh {
    /// Builds a mesh from rest node positions (m, world frame) and elements (four node indices
    /// each, positively oriented).
    ///
    /// Returns [`NeedlersError::InvalidMesh`] naming the offending node or element (and its volume)
    /// when an invariant is violated.
    pub fn new(nodes: Vec<Vector3<f64>>, tets: Vec<[usize; 4]>) -> Result<TetMesh> {
        if let Some(i) = nodes.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(NeedlersError::InvalidMesh(format!(
                "node {i} has a non-finite coordinate {:?}",
                nodes[i].as_slice()
            )));
        }
        if tets.is_empty() {
            return Err(NeedlersError::InvalidMesh(
                "the mesh has no tetrahedra; expected at least one".into(),
            ));
        }
        for (e, tet) in tets.iter().enumerate() {
            if let Some(&bad) = tet.iter().find(|&&n| n >= nodes.len()) {
                return Err(NeedlersError::InvalidMesh(format!(
                    "tetrahedron {e} refers to node {bad}, but there are only {} nodes",
                    nodes.len()
                )));
            }
            for a in 0..4 {
                for b in a + 1..4 {
                    if tet[a] == tet[b] {
                        return Err(NeedlersError::InvalidMesh(format!(
                            "tetrahedron {e} repeats node {} ({tet:?})",
                            tet[a]
                        )));
                    }
                }
            }
            let p = tet.map(|n| nodes[n]);
            let volume = signed_volume(p);
            let mut longest: f64 = 0.0;
            for a in 0..4 {
                for b in a + 1..4 {
                    longest = longest.max((p[a] - p[b]).norm());
                }
            }
            if volume.abs() < DEGENERATE_RELATIVE_VOLUME * longest.powi(3) {
                return Err(NeedlersError::InvalidMesh(format!(
                    "tetrahedron {e} is degenerate: volume {volume:e} m^3 for longest edge {longest:e} m"
                )));
            }
            if volume < 0.0 {
                return Err(NeedlersError::InvalidMesh(format!(
                    "tetrahedron {e} is inverted: signed volume {volume:e} m^3, expected > 0"
                )));
            }
        }
        let rest_locator = TetLocator::new(&nodes, &tets);
        Ok(TetMesh {
            nodes,
            tets,
            rest_locator,
        })
    }

    /// Rest node positions (m, world frame), one per node.
    pub fn nodes(&self) -> &[Vector3<f64>] {
        &self.nodes
    }

    /// Elements: four node indices each, positively oriented.
    pub fn tets(&self) -> &[[usize; 4]] {
        &self.tets
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Number of tetrahedra.
    pub fn tet_count(&self) -> usize {
        self.tets.len()
    }

    /// Signed rest volume (m^3) of element `e`. Panics-free: returns `None` when `e` is out of range.
    pub fn tet_volume(&self, e: usize) -> Option<f64> {
        self.tets
            .get(e)
            .map(|t| signed_volume(t.map(|n| self.nodes[n])))
    }

    /// Signed volume (m^3) of element `e` with node positions taken from `positions` (one per node).
    /// Returns `None` when `e` or one of its nodes is out of range.
    pub fn tet_volume_in(&self, positions: &[Vector3<f64>], e: usize) -> Option<f64> {
        let t = self.tets.get(e)?;
        if t.iter().any(|&n| n >= positions.len()) {
            return None;
        }
        Some(signed_volume(t.map(|n| positions[n])))
    }

    /// Total rest volume (m^3).
    pub fn total_volume(&self) -> f64 {
        self.tets
            .iter()
            .map(|t| signed_volume(t.map(|n| self.nodes[n])))
            .sum()
    }

    /// Indices of the nodes whose rest position satisfies `pred`, in increasing order.
    pub fn nodes_where(&self, pred: impl Fn(&Vector3<f64>) -> bool) -> Vec<usize> {
        (0..self.nodes.len())
            .filter(|&i| pred(&self.nodes[i]))
            .collect()
    }

    /// Axis-aligned bounding box of the rest nodes: `(min, max)` corners (m).
    pub fn bounding_box(&self) -> (Vector3<f64>, Vector3<f64>) {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for p in &self.nodes {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        (lo, hi)
    }

    /// Nodes lying on a face of the bounding box, within `tol` metres of its plane.
    pub fn nodes_on_face(&self, face: BoxFace, tol: f64) -> Vec<usize> {
        let (lo, hi) = self.bounding_box();
        let (axis, value) = match face {
            BoxFace::XMin => (0, lo.x),
            BoxFace::XMax => (0, hi.x),
            BoxFace::YMin => (1, lo.y),
            BoxFace::YMax => (1, hi.y),
            BoxFace::ZMin => (2, lo.z),
            BoxFace::ZMax => (2, hi.z),
        };
        self.nodes_where(|p| (p[axis] - value).abs() <= tol)
    }

    /// Locates a point (m) in the rest configuration: the containing element and the barycentric
    /// coordinates of `p` in it (four weights summing to 1, node order of the element). `None` when
    /// the point is outside the mesh. Uses a bucket grid built once with the mesh.
    pub fn locate(&self, p: &Vector3<f64>) -> Option<(usize, [f64; 4])> {
        self.rest_locator.locate(&self.nodes, &self.tets, p)
    }

    /// Local element size (m) at `p` (m, rest configuration): `(6 V)^(1/3)` of the element
    /// containing `p`, `V` its volume, i.e. the edge of the cube that six such elements fill. On a
    /// box grid this is the cell's `(dx dy dz)^(1/3)` (see
    /// [`BoxGrid::local_size_at`](super::BoxGrid::local_size_at)), so a spacing set to it places
    /// about one point per cell. `None` when `p` is outside the mesh.
    pub fn local_size_at(&self, p: &Vector3<f64>) -> Option<f64> {
        let (e, _) = self.locate(p)?;
        self.tet_volume(e).map(|v| (6.0 * v).cbrt())
    }

    /// Locates a point (m) in a current configuration given by `positions` (one per node, m):
    /// the containing element and barycentric coordinates. A linear scan over the elements with a
    /// bounding-box rejection test and no allocation; for many queries on the same configuration
    /// build a [`TetLocator`] instead. `None` when outside or when `positions` has the wrong length.
    pub fn locate_in(
        &self,
        positions: &[Vector3<f64>],
        p: &Vector3<f64>,
    ) -> Option<(usize, [f64; 4])> {
        if positions.len() != self.nodes.len() {
            return None;
        }
        super::locate::locate_linear(positions, &self.tets, p)
    }

    /// The bucket grid used by [`TetMesh::locate`] (rest configuration).
    pub fn rest_locator(&self) -> &TetLocator {
        &self.rest_locator
    }
}
