//! Building the tissue and the needle of a scene from its configuration.

use nalgebra::{UnitQuaternion, Vector3};

use crate::error::Result;
use crate::mesh::{BoxFace, TetMesh};
use crate::needle::Needle;
use crate::scene::{FoamFace, SceneConfig};
use crate::tissue::{TangentRefresh, Tissue};

/// Geometric tolerance for picking the nodes of a face (m).
const FACE_TOLERANCE_M: f64 = 1e-9;

fn box_faces(face: FoamFace) -> &'static [BoxFace] {
    match face {
        FoamFace::Top => &[BoxFace::ZMin],
        FoamFace::Bottom => &[BoxFace::ZMax],
        FoamFace::Sides => &[BoxFace::XMin, BoxFace::XMax, BoxFace::YMin, BoxFace::YMax],
        FoamFace::XMin => &[BoxFace::XMin],
        FoamFace::XMax => &[BoxFace::XMax],
        FoamFace::YMin => &[BoxFace::YMin],
        FoamFace::YMax => &[BoxFace::YMax],
    }
}

/// The foam block: meshed box (uniform or graded), material, fixed faces.
pub fn build_tissue(config: &SceneConfig) -> Result<Tissue> {
    let t = &config.tissue;
    let mesh: TetMesh = t.mesh()?;
    let mut fixed: Vec<usize> = t
        .fixed_faces
        .iter()
        .flat_map(|&f| box_faces(f).iter())
        .flat_map(|&f| mesh.nodes_on_face(f, FACE_TOLERANCE_M))
        .collect();
    fixed.sort_unstable();
    fixed.dedup();
    let mut tissue = Tissue::new(mesh, t.material(), &fixed, t.rayleigh())?;
    tissue.set_tangent_refresh(TangentRefresh::from_tolerance(
        config.simulation.tangent_max_rotation_rad,
    )?)?;
    Ok(tissue)
}

/// The needle, straight along `+z` with its tip `tip_start_height_m` above the entry point.
pub fn build_needle(config: &SceneConfig) -> Result<Needle> {
    let n = &config.needle;
    let mut needle = Needle::new(*n)?;
    let base = Vector3::new(
        0.0,
        0.0,
        -(n.length_m + config.simulation.tip_start_height_m),
    );
    let le = n.length_m / n.elements as f64;
    for i in 0..needle.node_count() {
        needle.set_node_pose(
            i,
            base + Vector3::new(0.0, 0.0, i as f64 * le),
            UnitQuaternion::identity(),
        )?;
    }
    Ok(needle)
}
