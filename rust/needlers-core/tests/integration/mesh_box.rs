//! Box mesher invariants, point location and mesh validation errors.

use nalgebra::Vector3;
use needlers_core::mesh::{barycentric, box_mesh, BoxFace, TetLocator, TetMesh};
use needlers_core::NeedlersError;

use crate::random_support::Rng;

#[test]
fn counts_volume_orientation_and_conformity() {
    let (size, cells) = ([0.1, 0.08, 0.14], [3, 2, 4]);
    let mesh = box_mesh(size, cells).unwrap();
    assert_eq!(mesh.node_count(), 4 * 3 * 5);
    assert_eq!(mesh.tet_count(), 6 * 3 * 2 * 4);
    for e in 0..mesh.tet_count() {
        assert!(mesh.tet_volume(e).unwrap() > 0.0, "element {e}");
    }
    let box_volume = size[0] * size[1] * size[2];
    assert!((mesh.total_volume() - box_volume).abs() < 1e-14 * box_volume.max(1.0));
    // Conformity: interior faces are shared by exactly 2 elements, boundary faces by 1, and the
    // boundary faces lie on the box (2 triangles per boundary quad).
    let counts = mesh.face_counts();
    assert!(counts.values().all(|&c| c == 1 || c == 2));
    let boundary = counts.values().filter(|&&c| c == 1).count();
    let [nx, ny, nz] = cells;
    assert_eq!(boundary, 4 * (nx * ny + ny * nz + nx * nz));
    let (lo, hi) = mesh.bounding_box();
    for f in mesh.surface_faces() {
        let on_box = (0..3).any(|k| {
            f.iter()
                .all(|&n| (mesh.nodes()[n][k] - lo[k]).abs() < 1e-12)
                || f.iter()
                    .all(|&n| (mesh.nodes()[n][k] - hi[k]).abs() < 1e-12)
        });
        assert!(on_box, "boundary face {f:?} is not on the box surface");
    }
    assert!((lo - Vector3::new(-0.05, -0.04, 0.0)).norm() < 1e-15);
    assert_eq!(mesh.nodes_on_face(BoxFace::ZMin, 1e-9).len(), 4 * 3);
    assert_eq!(mesh.nodes_on_face(BoxFace::XMax, 1e-9).len(), 3 * 5);
}

#[test]
fn surface_faces_point_outwards() {
    let mesh = box_mesh([1.0, 1.0, 1.0], [2, 2, 2]).unwrap();
    let centre = Vector3::new(0.0, 0.0, 0.5);
    for f in mesh.surface_faces() {
        let p = f.map(|n| mesh.nodes()[n]);
        let normal = (p[1] - p[0]).cross(&(p[2] - p[0]));
        assert!(
            normal.dot(&(p[0] - centre)) > 0.0,
            "face {f:?} points inwards"
        );
    }
}

#[test]
fn single_cell_meshes() {
    let mesh = box_mesh([1.0, 2.0, 3.0], [1, 1, 1]).unwrap();
    assert_eq!((mesh.node_count(), mesh.tet_count()), (8, 6));
    assert!((mesh.total_volume() - 6.0).abs() < 1e-12);
}

#[test]
fn locate_returns_barycentrics_that_reproduce_the_point() {
    let mesh = box_mesh([0.1, 0.1, 0.14], [4, 4, 5]).unwrap();
    let mut rng = Rng(0x9e3779b97f4a7c15);
    let locator = TetLocator::new(mesh.nodes(), mesh.tets());
    for _ in 0..500 {
        let p = Vector3::new(
            0.1 * (rng.unit() - 0.5),
            0.1 * (rng.unit() - 0.5),
            0.14 * rng.unit(),
        );
        let (e, w) = mesh.locate(&p).expect("point inside the box");
        let sum: f64 = w.iter().sum();
        assert!((sum - 1.0).abs() < 1e-12);
        assert!(w.iter().all(|&wi| wi >= -1e-10));
        let q: Vector3<f64> = (0..4).map(|i| w[i] * mesh.nodes()[mesh.tets()[e][i]]).sum();
        assert!(
            (q - p).norm() < 1e-14,
            "reconstruction error {}",
            (q - p).norm()
        );
        // The linear scan and an explicit locator agree on containment.
        let (e2, w2) = mesh.locate_in(mesh.nodes(), &p).unwrap();
        let q2: Vector3<f64> = (0..4)
            .map(|i| w2[i] * mesh.nodes()[mesh.tets()[e2][i]])
            .sum();
        assert!((q2 - p).norm() < 1e-14);
        assert!(locator.locate(mesh.nodes(), mesh.tets(), &p).is_some());
    }
    assert!(mesh.locate(&Vector3::new(0.0, 0.0, -0.01)).is_none());
    assert!(mesh.locate(&Vector3::new(0.2, 0.0, 0.05)).is_none());
}

#[test]
fn locate_in_deformed_configuration() {
    let mesh = box_mesh([1.0, 1.0, 1.0], [2, 2, 2]).unwrap();
    // Shear the mesh: x += 0.3 z. The material point (0.1, 0.2, 0.4) moves to (0.22, 0.2, 0.4).
    let moved: Vec<_> = mesh
        .nodes()
        .iter()
        .map(|p| p + Vector3::new(0.3 * p.z, 0.0, 0.0))
        .collect();
    let (e, w) = mesh
        .locate_in(&moved, &Vector3::new(0.22, 0.2, 0.4))
        .unwrap();
    let rest: Vector3<f64> = (0..4).map(|i| w[i] * mesh.nodes()[mesh.tets()[e][i]]).sum();
    assert!((rest - Vector3::new(0.1, 0.2, 0.4)).norm() < 1e-14);
}

#[test]
fn barycentric_of_vertices_is_unit() {
    let t = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, 1.0, 0.0),
        Vector3::new(0.0, 0.0, 1.0),
    ];
    for i in 0..4 {
        let w = barycentric(t, &t[i]).unwrap();
        for j in 0..4 {
            assert!((w[j] - if i == j { 1.0 } else { 0.0 }).abs() < 1e-15);
        }
    }
}

fn unit_tet() -> Vec<Vector3<f64>> {
    vec![
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, 1.0, 0.0),
        Vector3::new(0.0, 0.0, 1.0),
        Vector3::new(1.0, 1.0, 1.0),
    ]
}

fn mesh_error(nodes: Vec<Vector3<f64>>, tets: Vec<[usize; 4]>) -> String {
    match TetMesh::new(nodes, tets) {
        Err(NeedlersError::InvalidMesh(msg)) => msg,
        other => panic!("expected InvalidMesh, got {other:?}"),
    }
}

#[test]
fn bad_meshes_are_rejected_with_the_culprit_named() {
    let mut nan = unit_tet();
    nan[2].y = f64::NAN;
    assert!(mesh_error(nan, vec![[0, 1, 2, 3]]).contains("node 2"));
    assert!(mesh_error(unit_tet(), vec![]).contains("no tetrahedra"));
    let msg = mesh_error(unit_tet(), vec![[0, 1, 2, 3], [1, 2, 3, 9]]);
    assert!(
        msg.contains("tetrahedron 1") && msg.contains("node 9"),
        "{msg}"
    );
    assert!(mesh_error(unit_tet(), vec![[0, 1, 1, 3]]).contains("repeats node 1"));
    let msg = mesh_error(unit_tet(), vec![[0, 1, 2, 3], [0, 2, 1, 3]]);
    assert!(
        msg.contains("tetrahedron 1") && msg.contains("inverted") && msg.contains("-1.6"),
        "{msg}"
    );
    let mut flat = unit_tet();
    flat[3] = Vector3::new(0.5, 0.5, 0.0);
    assert!(mesh_error(flat, vec![[0, 1, 2, 3]]).contains("degenerate"));
}

#[test]
fn bad_box_parameters_are_rejected() {
    for (size, cells, name) in [
        ([0.0, 1.0, 1.0], [1, 1, 1], "size_m[0]"),
        ([1.0, f64::NAN, 1.0], [1, 1, 1], "size_m[1]"),
        ([1.0, 1.0, -2.0], [1, 1, 1], "size_m[2]"),
        // Beyond 1 km the volume checks overflow (a 1e150 m box was reported as degenerate tets).
        ([1.0, 1.0e150, 1.0], [1, 1, 1], "size_m[1]"),
        ([1.0, 1.0, 1.0], [2, 4, 1 << 31], "cells"),
        ([1.0, 1.0, 1.0], [1, 0, 1], "cells[1]"),
        ([1.0, 1.0, 1.0], [100, 100, 100], "cells"),
    ] {
        match box_mesh(size, cells) {
            Err(NeedlersError::InvalidParameter { name: got, .. }) => assert_eq!(got, name),
            other => panic!("expected InvalidParameter for {name}, got {other:?}"),
        }
    }
}

/// The uniform mesher as it was before box grids could be graded, kept verbatim as the reference
/// that `box_mesh` must still reproduce bit for bit.
fn reference_uniform_mesh(
    size_m: [f64; 3],
    cells: [usize; 3],
) -> (Vec<Vector3<f64>>, Vec<[usize; 4]>) {
    use needlers_core::mesh::signed_volume;
    let [nx, ny, nz] = cells;
    let node = |i: usize, j: usize, k: usize| i + (nx + 1) * (j + (ny + 1) * k);
    let mut nodes = Vec::new();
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
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let mut tets = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let flip = [2 * i + 1 < nx, 2 * j + 1 < ny, false];
                let start = [
                    if flip[0] { i + 1 } else { i },
                    if flip[1] { j + 1 } else { j },
                    k,
                ];
                for perm in perms {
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
                    if signed_volume(path.map(|n| nodes[n])) < 0.0 {
                        path.swap(2, 3);
                    }
                    tets.push(path);
                }
            }
        }
    }
    (nodes, tets)
}

#[test]
fn uniform_meshes_are_bit_identical_to_the_reference() {
    for (size, cells) in [
        ([0.1, 0.1, 0.14], [8, 8, 12]),
        ([0.1, 0.1, 0.14], [10, 10, 14]),
        ([0.1, 0.08, 0.14], [3, 2, 4]),
        ([0.07, 0.13, 0.3], [5, 7, 3]),
        ([1.0, 2.0, 3.0], [1, 1, 1]),
    ] {
        let mesh = box_mesh(size, cells).unwrap();
        let (nodes, tets) = reference_uniform_mesh(size, cells);
        assert_eq!(mesh.tets(), &tets[..], "{cells:?}");
        assert_eq!(mesh.node_count(), nodes.len());
        for (a, b) in mesh.nodes().iter().zip(&nodes) {
            assert!(
                a.iter()
                    .zip(b.iter())
                    .all(|(x, y)| x.to_bits() == y.to_bits()),
                "{cells:?}: {a:?} vs {b:?}"
            );
        }
    }
}
