//! Moving supports (`Tissue::move_supports`): rigid translation without internal force, quasi-static
//! and dynamic; the discrete backward-Euler equations with the free-to-prescribed coupling; the
//! static equilibrium and the work done by the supports.

use nalgebra::Vector3;
use needlers_core::mesh::{box_mesh, BoxFace, TetMesh};
use needlers_core::tissue::{Material, Prescribed, Rayleigh, StaticLoad, Tissue};

const FOAM: Material = Material {
    young_pa: 30e3,
    poisson: 0.3,
    density_kg_m3: 40.0,
};

fn block() -> TetMesh {
    box_mesh([0.04, 0.04, 0.06], [2, 2, 3]).unwrap()
}

fn face(mesh: &TetMesh, faces: &[BoxFace]) -> Vec<usize> {
    let mut nodes: Vec<usize> = faces
        .iter()
        .flat_map(|&f| mesh.nodes_on_face(f, 1e-9))
        .collect();
    nodes.sort_unstable();
    nodes.dedup();
    nodes
}

const SIDES: [BoxFace; 4] = [BoxFace::XMin, BoxFace::XMax, BoxFace::YMin, BoxFace::YMax];

/// Rest positions moved by `d` on `nodes` (the others at rest).
fn moved(
    mesh: &TetMesh,
    nodes: &[usize],
    d: impl Fn(&Vector3<f64>) -> Vector3<f64>,
) -> Vec<Vector3<f64>> {
    let mut x = mesh.nodes().to_vec();
    for &n in nodes {
        x[n] += d(&mesh.nodes()[n]);
    }
    x
}

/// The bottom's nodes that are not on a side (the ones that move), the sides' nodes (held), and
/// both together (the supports).
fn bottom_and_sides(mesh: &TetMesh) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let bottom = face(mesh, &[BoxFace::ZMax]);
    let sides = face(mesh, &SIDES);
    let bottom_only: Vec<usize> = bottom
        .iter()
        .filter(|b| !sides.contains(b))
        .copied()
        .collect();
    let fixed: Vec<usize> = bottom.iter().chain(&sides).copied().collect();
    (bottom_only, sides, fixed)
}

fn max_norm(v: &[Vector3<f64>]) -> f64 {
    v.iter().map(|f| f.norm()).fold(0.0, f64::max)
}

/// Scale of the elastic force one element would feel at displacement `d` (N): `E h d`.
fn force_scale(d_m: f64) -> f64 {
    FOAM.young_pa * 0.02 * d_m
}

#[test]
fn a_quasi_static_step_translates_the_block_with_its_bottom() {
    let mesh = block();
    let bottom = face(&mesh, &[BoxFace::ZMax]);
    let mut tissue = Tissue::new(mesh.clone(), FOAM, &bottom, Rayleigh::default()).unwrap();
    let d = Vector3::new(0.003, -0.001, 0.002);
    tissue.move_supports(&moved(&mesh, &bottom, |_| d)).unwrap();
    tissue
        .quasi_static_step(&vec![Vector3::zeros(); mesh.node_count()])
        .unwrap();
    // Every node, free or not, moved by d (the free ones only through the coupling K_fp d).
    for (x, rest) in tissue.positions().iter().zip(mesh.nodes()) {
        assert!((x - rest - d).norm() < 1e-12, "{x} vs {}", rest + d);
    }
    let f = tissue.internal_forces(true).unwrap();
    assert!(
        max_norm(&f) < 1e-9 * force_scale(d.norm()),
        "{}",
        max_norm(&f)
    );
}

#[test]
fn dynamic_steps_carry_the_block_at_the_supports_velocity_without_internal_force() {
    // With r_M = 0 a uniform velocity is force-free; the stiffness damping of the free nodes next
    // to the supports sees the supports' end-of-step velocity (their own stored one is zero).
    let mesh = block();
    let fixed = face(&mesh, &[BoxFace::ZMax, BoxFace::XMin]);
    let rayleigh = Rayleigh {
        mass: 0.0,
        stiffness: 0.05,
    };
    let mut tissue = Tissue::new(mesh.clone(), FOAM, &fixed, rayleigh).unwrap();
    let (h, v0) = (0.01, Vector3::new(0.004, 0.002, -0.003));
    tissue.set_velocities(&vec![v0; mesh.node_count()]).unwrap();
    let zero = vec![Vector3::zeros(); mesh.node_count()];
    for k in 1..=20 {
        let t = k as f64 * h;
        tissue
            .move_supports(&moved(&mesh, &fixed, |_| v0 * t))
            .unwrap();
        tissue.step(h, &zero).unwrap();
        for (n, (x, rest)) in tissue.positions().iter().zip(mesh.nodes()).enumerate() {
            assert!((x - rest - v0 * t).norm() < 1e-12, "step {k}, node {n}");
        }
        for v in tissue.velocities() {
            assert!((v - v0).norm() < 1e-10, "step {k}: {v}");
        }
    }
    let f = tissue.internal_forces(true).unwrap();
    assert!(max_norm(&f) < 1e-9 * force_scale((v0 * 0.2).norm()));
}

#[test]
fn the_step_solves_backward_euler_with_the_supports_coupled_in() {
    // The one-linearisation backward-Euler equations on the free nodes, written out with the full
    // state (prescribed nodes included):
    //   M (v+ - v) / h = f(x) + K (x+ - x) + f_ext - r_M M v+ + r_K K v+,
    // K the tangent at x. A step that ignored the supports' motion in K (x+ - x) or in r_K K v+
    // leaves a residual of the order of the elastic force of that motion.
    let mesh = block();
    let bottom = face(&mesh, &[BoxFace::ZMax]);
    let sides = face(&mesh, &SIDES);
    let fixed: Vec<usize> = bottom.iter().chain(&sides).copied().collect();
    let rayleigh = Rayleigh {
        mass: 0.1,
        stiffness: 0.02,
    };
    let mut tissue = Tissue::new(mesh.clone(), FOAM, &fixed, rayleigh).unwrap();
    let n = mesh.node_count();
    let mut load = vec![Vector3::zeros(); n];
    let top = mesh.nodes_where(|p| p.z.abs() < 1e-9);
    for &i in &top {
        load[i] = Vector3::new(0.002, 0.0, 0.004);
    }
    let h = 0.01;
    // A deformed, moving state with the bottom already moving (shear and stretch).
    for k in 1..=5 {
        let s = k as f64 * 2e-4;
        tissue
            .move_supports(&moved(&mesh, &bottom, |p| {
                Vector3::new(s, 0.5 * s, s * p.x / 0.02)
            }))
            .unwrap();
        tissue.step(h, &load).unwrap();
    }
    let s = 1.6e-3;
    tissue
        .move_supports(&moved(&mesh, &bottom, |p| {
            Vector3::new(s, 0.5 * s, s * p.x / 0.02)
        }))
        .unwrap();
    let (x, v) = (tissue.positions().to_vec(), tissue.velocities().to_vec());
    tissue.assemble_step(h, &load).unwrap();
    tissue.free_motion().unwrap();
    let (x1, v1) = (
        tissue.predicted_positions().to_vec(),
        tissue.predicted_velocities().to_vec(),
    );
    for &b in &bottom {
        assert!((x1[b] - tissue.support_end_positions()[b]).norm() < 1e-15);
        assert!((v1[b] - (x1[b] - x[b]) / h).norm() < 1e-10);
    }
    let dx: Vec<Vector3<f64>> = x1.iter().zip(&x).map(|(a, b)| a - b).collect();
    let (mut k_dx, mut k_v1) = (vec![Vector3::zeros(); n], vec![Vector3::zeros(); n]);
    tissue.tangent_product(&dx, &mut k_dx).unwrap();
    tissue.tangent_product(&v1, &mut k_v1).unwrap();
    let f = tissue.internal_forces(true).unwrap();
    let mut worst: f64 = 0.0;
    let mut coupling: f64 = 0.0;
    for &i in tissue.free_nodes() {
        let m = tissue.masses()[i];
        let residual = m * (v1[i] - v[i]) / h
            - (f[i] + k_dx[i] + load[i] - rayleigh.mass * m * v1[i] + rayleigh.stiffness * k_v1[i]);
        worst = worst.max(residual.norm());
        coupling = coupling.max(k_dx[i].norm());
    }
    // Round-off against the forces involved; the supports' coupling is far above it.
    assert!(
        worst < 1e-10 * coupling,
        "residual {worst:e} N, coupling {coupling:e} N"
    );
    assert!(coupling > 1e-4, "{coupling}");
}

#[test]
fn quasi_static_steps_reach_the_static_solution_with_the_bottom_prescribed() {
    // Bottom sheared and lifted while the sides hold: the quasi-static steps under moving supports
    // converge to the co-rotational static solve that prescribes the same bottom displacement on a
    // block fixed at its sides only.
    let mesh = block();
    let (bottom_only, sides, fixed) = bottom_and_sides(&mesh);
    let d = |p: &Vector3<f64>| {
        Vector3::new(
            0.002 * (1.0 - (p.y / 0.02).powi(2)),
            0.0,
            -0.001 * (1.0 - (p.x / 0.02).powi(2)),
        )
    };
    let mut moving = Tissue::new(mesh.clone(), FOAM, &fixed, Rayleigh::default()).unwrap();
    let zero = vec![Vector3::zeros(); mesh.node_count()];
    moving
        .move_supports(&moved(&mesh, &bottom_only, d))
        .unwrap();
    for _ in 0..30 {
        moving.quasi_static_step(&zero).unwrap();
    }
    let mut reference = Tissue::new(mesh.clone(), FOAM, &sides, Rayleigh::default()).unwrap();
    let load = StaticLoad {
        forces: zero.clone(),
        prescribed: bottom_only
            .iter()
            .map(|&b| Prescribed::node(b, d(&mesh.nodes()[b])))
            .collect(),
    };
    let solution = reference
        .solve_static_corotational(&load, 1e-12, 50)
        .unwrap();
    let mut worst: f64 = 0.0;
    for (i, (x, rest)) in moving.positions().iter().zip(mesh.nodes()).enumerate() {
        worst = worst.max((x - rest - solution.displacements[i]).norm());
    }
    assert!(worst < 1e-10, "{worst:e} m");
    // Newton's third law across the foam: the forces the bottom and the sides must supply balance.
    let f = moving.internal_forces(true).unwrap();
    let free_worst = moving
        .free_nodes()
        .iter()
        .map(|&i| f[i].norm())
        .fold(0.0, f64::max);
    let on_bottom: Vector3<f64> = bottom_only.iter().map(|&b| f[b]).sum();
    let on_sides: Vector3<f64> = sides.iter().map(|&s| f[s]).sum();
    let scale = force_scale(0.002);
    assert!(free_worst < 1e-9 * scale, "{free_worst:e}");
    assert!(on_bottom.norm() > 1e-2 * scale, "{on_bottom}");
    assert!(
        (on_bottom + on_sides).norm() < 1e-9 * on_bottom.norm(),
        "{on_bottom} vs {on_sides}"
    );
}

#[test]
fn the_supports_work_equals_the_strain_energy() {
    // Moving the bottom in small quasi-static increments (each step converged by holding it), the
    // work the supports do, the trapezoid sum of -f_int . dx over the moved nodes, equals the
    // co-rotational strain energy at the end (an elastic, path-independent process).
    let mesh = block();
    let (bottom_only, _, fixed) = bottom_and_sides(&mesh);
    let mut tissue = Tissue::new(mesh.clone(), FOAM, &fixed, Rayleigh::default()).unwrap();
    let zero = vec![Vector3::zeros(); mesh.node_count()];
    let d = Vector3::new(0.003, 0.001, -0.004);
    let increments = 20;
    let mut work = 0.0;
    let mut previous = vec![Vector3::zeros(); mesh.node_count()];
    for k in 1..=increments {
        let share = k as f64 / increments as f64;
        tissue
            .move_supports(&moved(&mesh, &bottom_only, |_| d * share))
            .unwrap();
        for _ in 0..4 {
            tissue.quasi_static_step(&zero).unwrap();
        }
        let f = tissue.internal_forces(true).unwrap();
        for &b in &bottom_only {
            work += -0.5 * (f[b] + previous[b]).dot(&(d / increments as f64));
        }
        previous = f;
    }
    let energy = tissue.corotational_energy().unwrap();
    assert!(energy > 0.0);
    assert!(
        (work - energy).abs() < 2e-3 * energy,
        "work {work:e} J, energy {energy:e} J"
    );
}

#[test]
fn move_supports_refuses_bad_input() {
    let mesh = block();
    let bottom = face(&mesh, &[BoxFace::ZMax]);
    let mut tissue = Tissue::new(mesh.clone(), FOAM, &bottom, Rayleigh::default()).unwrap();
    let e = tissue
        .move_supports(&mesh.nodes()[1..])
        .unwrap_err()
        .to_string();
    assert!(e.contains("end_positions_m.len()"), "{e}");
    let mut bad = mesh.nodes().to_vec();
    bad[bottom[0]].x = f64::NAN;
    let e = tissue.move_supports(&bad).unwrap_err().to_string();
    assert!(
        e.contains(&format!("end_positions_m[{}]", bottom[0])),
        "{e}"
    );
}
