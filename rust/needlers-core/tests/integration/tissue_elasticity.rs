//! Element-level physics of the tissue: patch test, uniaxial stretch, rigid-motion invariance and
//! finite-difference checks of forces and tangent.

use nalgebra::{Matrix3, Rotation3, Vector3};
use needlers_core::mesh::{box_mesh, BoxFace, TetMesh};
use needlers_core::tissue::{Material, Prescribed, Rayleigh, StaticLoad, Tissue};

use crate::random_support::Rng;
use crate::tissue_support::TEST_FOAM;

fn foam() -> Material {
    TEST_FOAM
}

fn max_norm(v: &[Vector3<f64>]) -> f64 {
    v.iter().map(|f| f.norm()).fold(0.0, f64::max)
}

fn bottom_fixed(mesh: &TetMesh) -> Vec<usize> {
    mesh.nodes_on_face(BoxFace::ZMax, 1e-9)
}

#[test]
fn patch_test_reproduces_a_linear_field() {
    let mesh = box_mesh([0.1, 0.1, 0.14], [3, 3, 4]).unwrap();
    let g = Matrix3::new(1e-3, 2e-4, -3e-4, 5e-4, -2e-3, 1e-4, -4e-4, 3e-4, 1.5e-3);
    let x0 = mesh.nodes()[0];
    let exact = |p: &Vector3<f64>| g * (p - x0);
    let (lo, hi) = mesh.bounding_box();
    let on_boundary = |p: &Vector3<f64>| {
        (0..3).any(|k| (p[k] - lo[k]).abs() < 1e-12 || (p[k] - hi[k]).abs() < 1e-12)
    };
    let boundary = mesh.nodes_where(on_boundary);
    let interior = mesh.nodes_where(|p| !on_boundary(p));
    assert!(!interior.is_empty());
    let prescribed = boundary
        .iter()
        .filter(|&&n| n != 0)
        .map(|&n| Prescribed::node(n, exact(&mesh.nodes()[n])))
        .collect();
    let nodes = mesh.nodes().to_vec();
    let n = mesh.node_count();
    let mut tissue = Tissue::new(mesh, foam(), &[0], Rayleigh::default()).unwrap();
    let load = StaticLoad {
        forces: vec![Vector3::zeros(); n],
        prescribed,
    };
    let u = tissue.solve_static_linear(&load).unwrap();
    let scale = interior
        .iter()
        .map(|&i| exact(&nodes[i]).norm())
        .fold(0.0, f64::max);
    let err = interior
        .iter()
        .map(|&i| (u[i] - exact(&nodes[i])).norm())
        .fold(0.0, f64::max);
    assert!(
        err <= 1e-10 * scale,
        "patch test error {err:e} (scale {scale:e})"
    );
    // The co-rotational solve of the same (small-strain) patch agrees with it to first order.
    let uc = tissue.solve_static_corotational(&load, 1e-12, 50).unwrap();
    let diff = max_norm(
        &uc.displacements
            .iter()
            .zip(&u)
            .map(|(a, b)| a - b)
            .collect::<Vec<_>>(),
    );
    assert!(
        diff < 1e-2 * scale,
        "co-rotational patch differs by {diff:e}"
    );
}

#[test]
fn uniaxial_stretch_recovers_young_and_poisson() {
    let (a, l) = (0.02, 0.04);
    let mesh = box_mesh([a, a, l], [2, 2, 3]).unwrap();
    let material = Material {
        young_pa: 30e3,
        poisson: 0.45,
        density_kg_m3: 40.0,
    };
    let node_at = |m: &TetMesh, p: Vector3<f64>| m.nodes_where(|q| (q - p).norm() < 1e-12)[0];
    let corner = node_at(&mesh, Vector3::new(-a / 2.0, -a / 2.0, 0.0));
    let x_neighbour = node_at(&mesh, Vector3::new(a / 2.0, -a / 2.0, 0.0));
    // Bottom (z = 0) held in z only; one corner pinned, a second node stops the spin about z.
    let mut prescribed: Vec<_> = mesh
        .nodes_on_face(BoxFace::ZMin, 1e-12)
        .into_iter()
        .filter(|&n| n != corner)
        .map(|n| Prescribed::axis(n, 2, 0.0))
        .collect();
    prescribed.push(Prescribed::axis(x_neighbour, 1, 0.0));
    // Consistent nodal loads of a uniform traction sigma on the top face z = l.
    let sigma = 10.0;
    let mut forces = vec![Vector3::zeros(); mesh.node_count()];
    for f in mesh.surface_faces() {
        let p = f.map(|n| mesh.nodes()[n]);
        if p.iter().all(|q| (q.z - l).abs() < 1e-12) {
            let area = 0.5 * (p[1] - p[0]).cross(&(p[2] - p[0])).norm();
            for &n in &f {
                forces[n].z += sigma * area / 3.0;
            }
        }
    }
    let total: f64 = forces.iter().map(|f| f.z).sum();
    assert!((total - sigma * a * a).abs() < 1e-12 * sigma * a * a);
    let top = mesh.nodes_on_face(BoxFace::ZMax, 1e-12);
    let right = mesh.nodes_on_face(BoxFace::XMax, 1e-12);
    let left = mesh.nodes_on_face(BoxFace::XMin, 1e-12);
    let nodes = mesh.nodes().to_vec();
    let mut tissue = Tissue::new(mesh, material, &[corner], Rayleigh::default()).unwrap();
    let u = tissue
        .solve_static_linear(&StaticLoad { forces, prescribed })
        .unwrap();
    let eps_z = u[top[0]].z / l;
    for &n in &top {
        assert!(
            (u[n].z - u[top[0]].z).abs() < 1e-10 * u[top[0]].z.abs(),
            "top not flat"
        );
    }
    let eps_x = (u[right[0]].x - u[left[0]].x) / (nodes[right[0]].x - nodes[left[0]].x);
    let young = sigma / eps_z;
    let poisson = -eps_x / eps_z;
    let e_err = (young - material.young_pa).abs() / material.young_pa;
    let nu_err = (poisson - material.poisson).abs() / material.poisson;
    assert!(e_err < 1e-8, "E recovered {young} (rel err {e_err:e})");
    assert!(nu_err < 1e-8, "nu recovered {poisson} (rel err {nu_err:e})");
}

#[test]
fn rigid_motions_give_zero_corotational_force() {
    let mesh = box_mesh([0.1, 0.1, 0.14], [2, 2, 3]).unwrap();
    let fixed = bottom_fixed(&mesh);
    let rest = mesh.nodes().to_vec();
    let mut tissue = Tissue::new(mesh, foam(), &fixed, Rayleigh::default()).unwrap();
    // Force scale of a unit-strain state: E h^2 with h ~ 0.05 m.
    let scale = foam().young_pa * 0.05 * 0.05;
    let t = Vector3::new(0.3, -0.2, 0.5);
    let half_pi = std::f64::consts::FRAC_PI_2;
    let rotations = [
        Rotation3::identity(),
        Rotation3::from_axis_angle(&Vector3::x_axis(), half_pi),
        Rotation3::from_axis_angle(&Vector3::y_axis(), half_pi),
        Rotation3::from_axis_angle(&Vector3::z_axis(), -half_pi),
        Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        Rotation3::new(Vector3::new(0.7, -1.1, 1.9)),
    ];
    for q in rotations {
        let moved: Vec<_> = rest.iter().map(|p| q * p + t).collect();
        tissue.set_positions(&moved).unwrap();
        let f = tissue.internal_forces(true).unwrap();
        let err = max_norm(&f) / scale;
        assert!(
            err < 1e-12,
            "rotation {:?}: relative force {err:e}",
            q.scaled_axis()
        );
    }
    // The linear force is not zero under a large rotation: this is why co-rotation is needed.
    let q = Rotation3::from_axis_angle(&Vector3::x_axis(), half_pi);
    let moved: Vec<_> = rest.iter().map(|p| q * p).collect();
    tissue.set_positions(&moved).unwrap();
    let linear = max_norm(&tissue.internal_forces(false).unwrap()) / scale;
    assert!(
        linear > 1e-2,
        "linear force under 90 deg rotation only {linear:e}"
    );
}

#[test]
fn linear_force_is_minus_energy_gradient() {
    let mesh = box_mesh([0.1, 0.1, 0.14], [2, 2, 2]).unwrap();
    let fixed = bottom_fixed(&mesh);
    let rest = mesh.nodes().to_vec();
    let mut tissue = Tissue::new(mesh, foam(), &fixed, Rayleigh::default()).unwrap();
    let mut rng = Rng(12345);
    let x: Vec<_> = rest.iter().map(|p| p + 5e-3 * rng.vector()).collect();
    tissue.set_positions(&x).unwrap();
    let f = tissue.internal_forces(false).unwrap();
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for n in 0..x.len() {
        for c in 0..3 {
            let mut xp = x.clone();
            xp[n][c] += h;
            tissue.set_positions(&xp).unwrap();
            let ep = tissue.linear_energy();
            xp[n][c] -= 2.0 * h;
            tissue.set_positions(&xp).unwrap();
            let em = tissue.linear_energy();
            let fd = -(ep - em) / (2.0 * h);
            worst = worst.max((fd - f[n][c]).abs());
        }
    }
    let rel = worst / max_norm(&f);
    assert!(rel < 1e-7, "force vs -dE/dx: relative error {rel:e}");
}

/// Relative error between the tangent `-R K R^T dx` and central differences of the
/// co-rotational force, at a random state of strain amplitude `strain`.
fn tangent_error(strain: f64) -> f64 {
    let mesh = box_mesh([0.1, 0.1, 0.14], [2, 2, 2]).unwrap();
    let fixed = bottom_fixed(&mesh);
    let rest = mesh.nodes().to_vec();
    let mut tissue = Tissue::new(mesh, foam(), &fixed, Rayleigh::default()).unwrap();
    let mut rng = Rng(777);
    // A large rigid rotation plus a small random deformation.
    let q = Rotation3::new(Vector3::new(0.4, 1.2, -0.3));
    let x: Vec<_> = rest
        .iter()
        .map(|p| q * (p + strain * 0.05 * rng.vector()))
        .collect();
    let dir: Vec<_> = rest.iter().map(|_| rng.vector()).collect();
    tissue.set_positions(&x).unwrap();
    let mut tangent = vec![Vector3::zeros(); x.len()];
    tissue.tangent_product(&dir, &mut tangent).unwrap();
    let h = 1e-7;
    let shifted =
        |s: f64| -> Vec<Vector3<f64>> { x.iter().zip(&dir).map(|(p, d)| p + s * d).collect() };
    tissue.set_positions(&shifted(h)).unwrap();
    let fp = tissue.internal_forces(true).unwrap();
    tissue.set_positions(&shifted(-h)).unwrap();
    let fm = tissue.internal_forces(true).unwrap();
    let diff: Vec<_> = (0..x.len())
        .map(|i| (fp[i] - fm[i]) / (2.0 * h) - tangent[i])
        .collect();
    max_norm(&diff) / max_norm(&tangent)
}

#[test]
fn corotational_tangent_matches_finite_differences_at_small_strain() {
    // The dropped dR/dx term is proportional to the stress, so the mismatch scales with strain.
    let e3 = tangent_error(1e-3);
    let e4 = tangent_error(1e-4);
    assert!(e3 < 1e-2, "strain 1e-3: relative tangent error {e3:e}");
    assert!(e4 < 1e-3, "strain 1e-4: relative tangent error {e4:e}");
    assert!(
        e4 < 0.2 * e3,
        "error does not shrink with strain: {e3:e} -> {e4:e}"
    );
}
