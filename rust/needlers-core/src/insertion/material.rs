//! Tissue material points: fixed barycentric coordinates in one tetrahedron, so the point moves
//! with the mesh.

use nalgebra::Vector3;

use crate::mesh::TetMesh;

/// A point of the tissue's material: element and barycentric weights (sum 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaterialPoint {
    /// Tetrahedron index.
    pub tet: usize,
    /// Barycentric weights of the element's four nodes.
    pub weights: [f64; 4],
}

impl MaterialPoint {
    /// The point's position (m) in the configuration `positions` (one per mesh node).
    pub fn position(&self, tets: &[[usize; 4]], positions: &[Vector3<f64>]) -> Vector3<f64> {
        let t = tets[self.tet];
        (0..4).map(|k| positions[t[k]] * self.weights[k]).sum()
    }

    /// The material point at `p` (m) in the configuration `positions`: the previous element
    /// `hint` is tried first (points move little per step), then every element.
    pub fn locate(
        mesh: &TetMesh,
        positions: &[Vector3<f64>],
        p: &Vector3<f64>,
        hint: Option<usize>,
    ) -> Option<MaterialPoint> {
        if let Some(tet) = hint {
            let t = mesh.tets()[tet];
            let corners = [
                positions[t[0]],
                positions[t[1]],
                positions[t[2]],
                positions[t[3]],
            ];
            if let Some(w) = crate::mesh::barycentric(corners, p) {
                if w.iter().all(|&wk| wk >= -1e-12) {
                    return Some(MaterialPoint { tet, weights: w });
                }
            }
        }
        mesh.locate_in(positions, p)
            .map(|(tet, weights)| MaterialPoint { tet, weights })
    }
}
