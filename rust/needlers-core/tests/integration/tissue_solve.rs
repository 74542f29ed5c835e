//! Global solves of the tissue: static linear vs co-rotational, rotation invariance, dynamics
//! settling to statics, the phased step, and input validation.

use nalgebra::{Rotation3, Vector3};
use needlers_core::mesh::{box_mesh, BoxFace, TetMesh};
use needlers_core::sparse::FactorPrecision;
use needlers_core::tissue::{
    Material, Rayleigh, StaticLoad, StaticSolution, TangentRefresh, Tissue,
};
use needlers_core::NeedlersError;

use crate::tissue_support::TEST_FOAM;

/// Default foam block (100 x 100 x 140 mm), coarse grid; bottom and sides fixed.
fn container(mesh: &TetMesh) -> Vec<usize> {
    let mut fixed = Vec::new();
    for face in [
        BoxFace::ZMax,
        BoxFace::XMin,
        BoxFace::XMax,
        BoxFace::YMin,
        BoxFace::YMax,
    ] {
        fixed.extend(mesh.nodes_on_face(face, 1e-9));
    }
    fixed.sort_unstable();
    fixed.dedup();
    fixed
}

fn foam_block(cells: [usize; 3]) -> (TetMesh, Vec<usize>) {
    let mesh = box_mesh([0.1, 0.1, 0.14], cells).unwrap();
    let fixed = container(&mesh);
    (mesh, fixed)
}

/// A downward (+z, into the tissue) point load at the top-centre node.
fn centre_load(mesh: &TetMesh, newtons: f64) -> Vec<Vector3<f64>> {
    let c = mesh.nodes_where(|p| p.norm() < 1e-9)[0];
    let mut f = vec![Vector3::zeros(); mesh.node_count()];
    f[c] = Vector3::new(0.2 * newtons, -0.1 * newtons, newtons);
    f
}

fn rel_diff(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    let num = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max);
    num / b.iter().map(|y| y.norm()).fold(0.0, f64::max)
}

#[test]
fn corotational_static_tends_to_linear_as_load_vanishes() {
    let (mesh, fixed) = foam_block([4, 4, 4]);
    let loads = [centre_load(&mesh, 1e-4), centre_load(&mesh, 0.1)];
    let mut tissue = Tissue::new(mesh, TEST_FOAM, &fixed, Rayleigh::default()).unwrap();
    let mut diffs = Vec::new();
    for f in loads {
        let load = StaticLoad::forces(f);
        let linear = tissue.solve_static_linear(&load).unwrap();
        let corot = tissue.solve_static_corotational(&load, 1e-12, 100).unwrap();
        diffs.push(rel_diff(&corot.displacements, &linear));
    }
    assert!(
        diffs[0] < 1e-4,
        "small-load relative difference {:e}",
        diffs[0]
    );
    assert!(
        diffs[1] > 100.0 * diffs[0],
        "difference does not grow with load: {diffs:?}"
    );
}

#[test]
fn corotational_static_is_rotation_invariant() {
    let (mesh, fixed) = foam_block([4, 4, 3]);
    let q = Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
    let rotated = TetMesh::new(
        mesh.nodes().iter().map(|p| q * p).collect(),
        mesh.tets().to_vec(),
    )
    .unwrap();
    // A large load (millimetre displacements, ~6 % strain) so the co-rotational solve is truly nonlinear.
    let f = centre_load(&mesh, 2.0);
    let fq: Vec<_> = f.iter().map(|v| q * v).collect();
    let mut a = Tissue::new(mesh, TEST_FOAM, &fixed, Rayleigh::default()).unwrap();
    let mut b = Tissue::new(rotated, TEST_FOAM, &fixed, Rayleigh::default()).unwrap();
    let ua = a
        .solve_static_corotational(&StaticLoad::forces(f), 1e-12, 200)
        .unwrap();
    let ub = b
        .solve_static_corotational(&StaticLoad::forces(fq), 1e-12, 200)
        .unwrap();
    let expected: Vec<_> = ua.displacements.iter().map(|u| q * u).collect();
    let err = rel_diff(&ub.displacements, &expected);
    assert!(err < 1e-9, "rotated solution differs by {err:e}");
    let u_max = ua
        .displacements
        .iter()
        .map(|u| u.norm())
        .fold(0.0, f64::max);
    assert!(u_max > 1e-3, "load too small to be nonlinear: {u_max:e} m");
}

/// A damped 2 x 2 x 3 block under a centre load of `newtons`, with its co-rotational static solution.
fn damped_block_under_load(newtons: f64) -> (Tissue, Vec<Vector3<f64>>, StaticSolution) {
    let (mesh, fixed) = foam_block([2, 2, 3]);
    let f = centre_load(&mesh, newtons);
    let rayleigh = Rayleigh {
        mass: 0.1,
        stiffness: 0.02,
    };
    let mut tissue = Tissue::new(mesh, TEST_FOAM, &fixed, rayleigh).unwrap();
    let stat = tissue
        .solve_static_corotational(&StaticLoad::forces(f.clone()), 1e-13, 200)
        .unwrap();
    (tissue, f, stat)
}

#[test]
fn damped_dynamics_settle_to_the_static_solution() {
    let (mut tissue, f, stat) = damped_block_under_load(0.3);
    let steps = settle(&mut tissue, &f);
    let err = rel_diff(&displacements(&tissue), &stat.displacements);
    assert!(
        err < 1e-8,
        "after {steps} steps the dynamic state differs by {err:e}"
    );
}

#[test]
fn quasi_static_steps_converge_to_the_static_solution() {
    let (mesh, fixed) = foam_block([2, 2, 3]);
    let f = centre_load(&mesh, 0.3);
    let mut tissue = Tissue::new(mesh, TEST_FOAM, &fixed, Rayleigh::default()).unwrap();
    let stat = tissue
        .solve_static_corotational(&StaticLoad::forces(f.clone()), 1e-13, 200)
        .unwrap();
    for _ in 0..60 {
        tissue.quasi_static_step(&f).unwrap();
    }
    let err = rel_diff(&displacements(&tissue), &stat.displacements);
    assert!(err < 1e-10, "quasi-static iterate differs by {err:e}");
}

#[test]
fn phased_step_matches_plain_step_and_corrections_move_positions() {
    let (mesh, fixed) = foam_block([2, 2, 2]);
    let f = centre_load(&mesh, 0.2);
    let top_centre = mesh.nodes_where(|p| p.norm() < 1e-9)[0];
    let free_nodes = mesh.node_count() - fixed.len();
    let make = || {
        let (m, fx) = foam_block([2, 2, 2]);
        Tissue::new(m, TEST_FOAM, &fx, Rayleigh::default()).unwrap()
    };
    let (mut a, mut b) = (make(), make());
    assert_eq!(a.dof_count(), 3 * free_nodes);
    assert_eq!(a.dof_of_node(fixed[0]), None);
    let dt = 0.01;
    a.step(dt, &f).unwrap();
    b.assemble_step(dt, &f).unwrap();
    // solve_with_factor on the step's right-hand side reproduces the free increment.
    let rhs = b.step_rhs().to_vec();
    let mut dv = vec![0.0; rhs.len()];
    b.solve_with_factor(&rhs, &mut dv).unwrap();
    b.free_motion().unwrap();
    let gap = dv
        .iter()
        .zip(b.step_increment())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(
        gap == 0.0,
        "solve_with_factor differs from free motion by {gap:e}"
    );
    // A velocity correction dv_c moves the node by dt * dv_c.
    let free = b.predicted_positions().to_vec();
    let d = b.dof_of_node(top_centre).unwrap();
    let mut correction = vec![0.0; rhs.len()];
    correction[d + 2] = -0.05;
    b.apply_correction(&correction).unwrap();
    let moved = b.predicted_positions()[top_centre] - free[top_centre];
    assert!((moved - Vector3::new(0.0, 0.0, -0.05 * dt)).norm() < 1e-15);
    correction[d + 2] = 0.05;
    b.apply_correction(&correction).unwrap();
    b.commit().unwrap();
    let err = rel_diff(b.positions(), a.positions());
    assert!(err < 1e-15, "phased and plain steps differ by {err:e}");
    for &n in &fixed {
        assert_eq!(b.positions()[n], b.mesh().nodes()[n]);
    }
}

#[test]
fn inversion_after_a_commit_is_that_of_the_committed_positions() {
    // The commit's rotation pass gives the statistics; a fresh pass over the same positions
    // (the cache dropped by `set_positions`) must agree, on a block crushed until it inverts.
    let (mesh, fixed) = foam_block([2, 2, 2]);
    let mut tissue = Tissue::new(mesh, TEST_FOAM, &fixed, Rayleigh::default()).unwrap();
    let crushing = centre_load(tissue.mesh(), 1e5);
    for _ in 0..3 {
        tissue.step(0.01, &crushing).unwrap();
        let committed = tissue.inversion();
        let positions = tissue.positions().to_vec();
        tissue.set_positions(&positions).unwrap();
        assert_eq!(tissue.inversion(), committed);
    }
    assert!(tissue.inversion().inverted_elements > 0);
}

#[test]
fn divergence_is_reported_and_state_kept() {
    let (mesh, fixed) = foam_block([2, 2, 2]);
    // A load that crushes and inverts the block is not a divergence; one whose response overflows
    // to non-finite values is.
    let mut tissue = Tissue::new(mesh, TEST_FOAM, &fixed, Rayleigh::default()).unwrap();
    let crushing = centre_load(tissue.mesh(), 1e5);
    tissue.step(0.01, &crushing).unwrap();
    assert!(tissue.inversion().inverted_elements > 0);
    let overflowing = centre_load(tissue.mesh(), 1e300);
    let mut outcome = Ok(());
    for _ in 0..5 {
        let before = tissue.positions().to_vec();
        outcome = tissue.step(0.01, &overflowing);
        if outcome.is_err() {
            assert_eq!(tissue.positions(), &before[..]);
            break;
        }
    }
    match outcome {
        Err(NeedlersError::Diverged(msg)) => {
            assert!(msg.contains("node") || msg.contains("element"), "{msg}")
        }
        other => panic!("expected Diverged, got {other:?}"),
    }
}

fn param_name(r: Result<Tissue, NeedlersError>) -> String {
    match r {
        Err(NeedlersError::InvalidParameter { name, .. }) => name,
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn bad_inputs_are_rejected() {
    let (mesh, fixed) = foam_block([1, 1, 1]);
    let make = |m: Material, fx: &[usize], r: Rayleigh| Tissue::new(mesh.clone(), m, fx, r);
    let ok = TEST_FOAM;
    let none = Rayleigh::default();
    for (m, name) in [
        (
            Material {
                young_pa: 0.0,
                ..ok
            },
            "young_pa",
        ),
        (
            Material {
                young_pa: -1.0,
                ..ok
            },
            "young_pa",
        ),
        (
            Material {
                young_pa: f64::INFINITY,
                ..ok
            },
            "young_pa",
        ),
        (Material { poisson: 0.5, ..ok }, "poisson"),
        (
            Material {
                poisson: -1.0,
                ..ok
            },
            "poisson",
        ),
        (
            Material {
                density_kg_m3: 0.0,
                ..ok
            },
            "density_kg_m3",
        ),
        (
            Material {
                density_kg_m3: -40.0,
                ..ok
            },
            "density_kg_m3",
        ),
    ] {
        assert_eq!(param_name(make(m, &fixed, none)), name);
    }
    let bad_damping = Rayleigh {
        mass: -0.1,
        stiffness: 0.0,
    };
    assert_eq!(param_name(make(ok, &fixed, bad_damping)), "rayleigh.mass");
    match make(ok, &[], none) {
        Err(NeedlersError::Solver(msg)) => assert!(msg.contains("no fixed nodes"), "{msg}"),
        other => panic!("expected Solver error, got {other:?}"),
    }
    assert_eq!(param_name(make(ok, &[0, 99], none)), "fixed");
    let all: Vec<usize> = (0..mesh.node_count()).collect();
    assert_eq!(param_name(make(ok, &all, none)), "fixed");

    let (mesh, fixed) = foam_block([2, 2, 2]);
    let n = mesh.node_count();
    let mut tissue = Tissue::new(mesh, ok, &fixed, none).unwrap();
    let zero = vec![Vector3::zeros(); n];
    assert!(matches!(
        tissue.step(0.0, &zero),
        Err(NeedlersError::InvalidParameter { .. })
    ));
    assert!(matches!(
        tissue.step(0.01, &zero[1..]),
        Err(NeedlersError::InvalidParameter { .. })
    ));
    let mut nan = zero.clone();
    nan[3].x = f64::NAN;
    assert!(matches!(
        tissue.step(0.01, &nan),
        Err(NeedlersError::InvalidParameter { .. })
    ));
    assert!(matches!(
        tissue.free_motion(),
        Err(NeedlersError::Solver(_))
    ));
    let mut out = vec![0.0; tissue.dof_count()];
    let rhs = out.clone();
    assert!(matches!(
        tissue.solve_with_factor(&rhs, &mut out),
        Err(NeedlersError::Solver(_))
    ));
}

/// Node displacements from the rest positions (m).
fn displacements(tissue: &Tissue) -> Vec<Vector3<f64>> {
    tissue
        .positions()
        .iter()
        .zip(tissue.mesh().nodes())
        .map(|(x, r)| x - r)
        .collect()
}

/// Steps `tissue` under `f` until it is at rest (or 3000 steps); returns the step count.
fn settle(tissue: &mut Tissue, f: &[Vector3<f64>]) -> usize {
    for steps in 1..=3000 {
        tissue.step(0.01, f).unwrap();
        let v_max = tissue
            .velocities()
            .iter()
            .map(|v| v.norm())
            .fold(0.0, f64::max);
        if v_max < 1e-12 {
            return steps;
        }
    }
    3000
}

#[test]
fn lagged_tangent_settles_to_the_same_static_solution() {
    // The forces always use the current rotations, so a step matrix kept from the rest state is
    // only a different tangent: the damped dynamics must still come to rest at the static solution.
    let (mut tissue, f, stat) = damped_block_under_load(10.0);
    tissue
        .set_tangent_refresh(TangentRefresh::WhenRotated {
            max_rotation_rad: 1.0,
        })
        .unwrap();
    let steps = settle(&mut tissue, &f);
    assert_eq!(
        tissue.factorization_counts(),
        (1, steps as u64 - 1),
        "one factorisation, then reuses"
    );
    let u = displacements(&tissue);
    let largest = u.iter().map(|d| d.norm()).fold(0.0, f64::max);
    assert!(
        largest > 1e-3,
        "load too small to rotate elements: {largest:e} m"
    );
    let err = rel_diff(&u, &stat.displacements);
    assert!(
        err < 1e-8,
        "after {steps} lagged steps the state differs by {err:e}"
    );
}

#[test]
fn tangent_is_rebuilt_when_an_element_turns_past_the_tolerance() {
    let (mesh, fixed) = foam_block([2, 2, 3]);
    let f = centre_load(&mesh, 10.0);
    let mut every = Tissue::new(mesh.clone(), TEST_FOAM, &fixed, Rayleigh::default()).unwrap();
    let mut lagged = Tissue::new(mesh, TEST_FOAM, &fixed, Rayleigh::default()).unwrap();
    lagged
        .set_tangent_refresh(TangentRefresh::from_tolerance(1e-3).unwrap())
        .unwrap();
    let mut rebuilt = 0;
    for _ in 0..20 {
        every.step(0.01, &f).unwrap();
        lagged.step(0.01, &f).unwrap();
        rebuilt += usize::from(lagged.last_step_timings().refactorized);
    }
    assert_eq!(every.factorization_counts(), (20, 0));
    let (factorised, reused) = lagged.factorization_counts();
    assert_eq!(factorised as usize, rebuilt);
    // The first steps turn elements fast (rebuilt), the settling ones slowly (reused).
    assert!(
        factorised > 1 && reused > 1,
        "{factorised} factorisations, {reused} reuses"
    );
}

#[test]
fn a_kept_factor_is_stored_in_single_precision_and_the_exact_one_in_double() {
    let (mesh, fixed) = foam_block([2, 2, 2]);
    let mut tissue = Tissue::new(mesh, TEST_FOAM, &fixed, Rayleigh::default()).unwrap();
    assert_eq!(tissue.factor_precision(), FactorPrecision::Double);
    tissue
        .set_tangent_refresh(TangentRefresh::from_tolerance(0.1).unwrap())
        .unwrap();
    assert_eq!(tissue.factor_precision(), FactorPrecision::Single);
    tissue
        .set_tangent_refresh(TangentRefresh::EveryStep)
        .unwrap();
    assert_eq!(tissue.factor_precision(), FactorPrecision::Double);
    tissue
        .set_tangent_refresh(TangentRefresh::from_tolerance(0.1).unwrap())
        .unwrap();
    tissue.set_factor_precision(FactorPrecision::Double);
    assert_eq!(tissue.factor_precision(), FactorPrecision::Double);
}

#[test]
fn bad_tangent_tolerance_is_refused() {
    for bad in [-1e-3, f64::NAN, f64::INFINITY] {
        match TangentRefresh::from_tolerance(bad) {
            Err(NeedlersError::InvalidParameter { name, .. }) => {
                assert_eq!(name, "max_rotation_rad")
            }
            other => panic!("tolerance {bad} gave {other:?}"),
        }
    }
    assert_eq!(
        TangentRefresh::from_tolerance(0.0).unwrap(),
        TangentRefresh::EveryStep
    );
    let (mesh, fixed) = foam_block([2, 2, 2]);
    let mut tissue = Tissue::new(mesh, TEST_FOAM, &fixed, Rayleigh::default()).unwrap();
    let refused = tissue.set_tangent_refresh(TangentRefresh::WhenRotated {
        max_rotation_rad: -1.0,
    });
    assert!(refused.is_err());
    assert_eq!(tissue.tangent_refresh(), TangentRefresh::EveryStep);
}
