//! Boundary surface: the triangular faces that belong to exactly one element.

use std::collections::HashMap;

use super::tet_mesh::TetMesh;

/// The four faces of a tetrahedron `[a, b, c, d]`, each ordered so that its counter-clockwise
/// normal points out of a positively oriented element.
fn tet_faces(t: &[usize; 4]) -> [[usize; 3]; 4] {
    [
        [t[1], t[2], t[3]],
        [t[0], t[3], t[2]],
        [t[0], t[1], t[3]],
        [t[0], t[2], t[1]],
    ]
}

fn sorted(f: [usize; 3]) -> [usize; 3] {
    let mut s = f;
    s.sort_unstable();
    s
}

impl TetMesh {
    /// How many elements share each triangular face, keyed by the face's sorted node indices.
    /// In a conforming mesh interior faces have count 2 and boundary faces count 1.
    pub fn face_counts(&self) -> HashMap<[usize; 3], usize> {
        let mut counts = HashMap::with_capacity(2 * self.tet_count() + 16);
        for t in self.tets() {
            for f in tet_faces(t) {
                *counts.entry(sorted(f)).or_insert(0) += 1;
            }
        }
        counts
    }

    /// Boundary triangles (faces of exactly one element), oriented with the outward normal by the
    /// right-hand rule, in element order.
    pub fn surface_faces(&self) -> Vec<[usize; 3]> {
        let counts = self.face_counts();
        self.tets()
            .iter()
            .flat_map(tet_faces)
            .filter(|f| counts.get(&sorted(*f)) == Some(&1))
            .collect()
    }
}
