//! The co-rotational tetrahedron through strong compression and inversion: finite, restoring
//! forces that are the gradient of a continuous energy, and a released block that recovers.

use nalgebra::Vector3;
use needlers_core::mesh::{box_mesh, BoxFace, TetMesh};
use needlers_core::tissue::{Rayleigh, Tissue};

use crate::tissue_support::TEST_FOAM;

/// Height of the single test tetrahedron (m).
const H: f64 = 0.01;

/// One tetrahedron with its base triangle (`z = 0`) fixed and its apex (node 3) free at
/// `(0, 0, H)` at rest.
fn single_tet() -> Tissue {
    let nodes = vec![
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(H, 0.0, 0.0),
        Vector3::new(0.0, H, 0.0),
        Vector3::new(0.0, 0.0, H),
    ];
    let mesh = TetMesh::new(nodes, vec![[0, 1, 2, 3]]).unwrap();
    Tissue::new(mesh, TEST_FOAM, &[0, 1, 2], Rayleigh::default()).unwrap()
}

fn with_apex(tissue: &mut Tissue, apex: Vector3<f64>) {
    let mut x = tissue.mesh().nodes().to_vec();
    x[3] = apex;
    tissue.set_positions(&x).unwrap();
}

fn energy_at(tissue: &mut Tissue, x: &[Vector3<f64>]) -> f64 {
    tissue.set_positions(x).unwrap();
    tissue.corotational_energy().unwrap()
}

/// Largest relative difference between the co-rotational force and `-dE/dx` by central
/// differences over the free nodes' coordinates.
fn gradient_mismatch(tissue: &mut Tissue, x: &[Vector3<f64>], step_m: f64) -> f64 {
    tissue.set_positions(x).unwrap();
    let force = tissue.internal_forces(true).unwrap();
    let scale = force.iter().map(|f| f.amax()).fold(0.0, f64::max);
    let mut worst = 0.0_f64;
    for n in 0..x.len() {
        if tissue.is_fixed(n) {
            continue;
        }
        for c in 0..3 {
            let mut plus = x.to_vec();
            plus[n][c] += step_m;
            let mut minus = x.to_vec();
            minus[n][c] -= step_m;
            let fd = -(energy_at(tissue, &plus) - energy_at(tissue, &minus)) / (2.0 * step_m);
            worst = worst.max((fd - force[n][c]).abs() / scale);
        }
    }
    worst
}

#[test]
fn an_apex_pushed_through_the_base_is_pushed_back_by_a_finite_force() {
    let mut tissue = single_tet();
    // From 90 % through the base (inverted) up to 80 % of the rest height: while the apex is less than
    // one height through, the flipped singular direction is the element's own z axis.
    let mut last_energy = f64::INFINITY;
    for k in 0..=34 {
        let z = H * (-0.9 + 0.05 * k as f64);
        let apex = Vector3::new(0.1 * H, 0.2 * H, z);
        with_apex(&mut tissue, apex);
        let inverted = tissue.inversion().inverted_elements;
        assert_eq!(inverted, usize::from(z <= 0.0), "apex at z = {z:e} m");
        let f = tissue.internal_forces(true).unwrap()[3];
        assert!(f.iter().all(|c| c.is_finite()), "z = {z:e}: force {f:?}");
        let back = (Vector3::new(0.0, 0.0, H) - apex).normalize();
        assert!(
            f.dot(&back) > 0.0,
            "apex at z = {z:e} m: force {f:?} does not point back to rest"
        );
        let energy = tissue.corotational_energy().unwrap();
        assert!(
            energy < last_energy,
            "energy rose from {last_energy:e} to {energy:e} J moving back toward rest"
        );
        last_energy = energy;
    }
}

#[test]
fn the_force_is_minus_the_energy_gradient_before_and_after_inversion() {
    let mut tissue = single_tet();
    for (label, apex) in [
        ("compressed", Vector3::new(0.2 * H, -0.1 * H, 0.3 * H)),
        ("inverted", Vector3::new(0.2 * H, -0.1 * H, -0.4 * H)),
    ] {
        let mut x = tissue.mesh().nodes().to_vec();
        x[3] = apex;
        let err = gradient_mismatch(&mut tissue, &x, 1e-7 * H);
        println!("{label}: force vs -dE/dx {err:e}");
        assert!(err < 1e-6, "{label}: force differs from -dE/dx by {err:e}");
    }
}

/// A 40 x 40 x 40 mm foam block, `cells` per axis, bottom (`z = 40 mm`) fixed.
fn block_on_floor(cells: usize) -> Tissue {
    let mesh = box_mesh([0.04, 0.04, 0.04], [cells; 3]).unwrap();
    let fixed = mesh.nodes_on_face(BoxFace::ZMax, 1e-9);
    let rayleigh = Rayleigh {
        mass: 20.0,
        stiffness: 0.01,
    };
    Tissue::new(mesh, TEST_FOAM, &fixed, rayleigh).unwrap()
}

#[test]
fn a_block_squashed_to_a_tenth_or_through_its_floor_pushes_back_up() {
    let mut tissue = block_on_floor(3);
    let floor = 0.04;
    // Height fraction 0.1: squashed; -0.1: flattened through the floor (every element inverted).
    for fraction in [0.1, -0.1] {
        let x: Vec<Vector3<f64>> = tissue
            .mesh()
            .nodes()
            .iter()
            .map(|p| Vector3::new(p.x, p.y, floor - fraction * (floor - p.z)))
            .collect();
        tissue.set_positions(&x).unwrap();
        let inverted = tissue.inversion().inverted_elements;
        let expected = if fraction < 0.0 {
            tissue.elements().len()
        } else {
            0
        };
        assert_eq!(inverted, expected, "height fraction {fraction}");
        let f = tissue.internal_forces(true).unwrap();
        let e0 = tissue.corotational_energy().unwrap();
        let mut power = 0.0;
        for (n, (p, fx)) in tissue.mesh().nodes().iter().zip(&f).enumerate() {
            assert!(fx.iter().all(|c| c.is_finite()), "node {n}: {fx:?}");
            if p.z < 1e-9 {
                // The top face (z = 0 at rest, above the floor) is pushed back up (toward -z).
                assert!(
                    fx.z < 0.0,
                    "fraction {fraction}, top node {n}: force {fx:?}"
                );
            }
            if !tissue.is_fixed(n) {
                power += fx.dot(&(p - x[n]));
            }
        }
        assert!(
            power > 0.0,
            "fraction {fraction}: the force does not point back to rest"
        );
        // A short move along the force lowers the energy.
        let scale = 1e-4 / f.iter().map(|v| v.amax()).fold(0.0, f64::max);
        let moved: Vec<Vector3<f64>> = x
            .iter()
            .zip(&f)
            .enumerate()
            .map(|(n, (p, fx))| {
                if tissue.is_fixed(n) {
                    *p
                } else {
                    p + fx * scale
                }
            })
            .collect();
        let e1 = energy_at(&mut tissue, &moved);
        assert!(
            e1 < e0,
            "fraction {fraction}: energy {e0:e} -> {e1:e} J along the force"
        );
    }
}

#[test]
fn a_node_dragged_through_its_neighbours_and_released_returns_to_rest() {
    let mut tissue = block_on_floor(4);
    let rest = tissue.mesh().nodes().to_vec();
    // The centre node, dragged 1.5 cells (15 mm) sideways past its neighbours.
    let centre = tissue
        .mesh()
        .nodes_where(|p| (p - Vector3::new(0.0, 0.0, 0.02)).norm() < 1e-9)[0];
    let mut x = rest.clone();
    x[centre] += Vector3::new(0.015, 0.004, -0.003);
    tissue.set_positions(&x).unwrap();
    let start = tissue.inversion();
    println!(
        "released with {} inverted elements",
        start.inverted_elements
    );
    assert!(start.inverted_elements > 0);
    let zero = vec![Vector3::zeros(); rest.len()];
    for _ in 0..400 {
        tissue.step(0.01, &zero).unwrap();
    }
    let end = tissue.inversion();
    let offset = tissue
        .positions()
        .iter()
        .zip(&rest)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    println!(
        "after 4 s: largest offset {offset:e} m, {} inverted, smallest volume ratio {}",
        end.inverted_elements, end.smallest_volume_ratio
    );
    assert_eq!(end.inverted_elements, 0);
    assert!(
        offset < 1e-5,
        "the block did not return to rest: {offset:e} m"
    );
}
