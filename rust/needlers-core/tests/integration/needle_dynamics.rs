//! Backward-Euler dynamics: a damped run settles to the static solution; the phased step equals
//! the one-call step; the factorisation reuse gives a symmetric compliance; misuse is reported.

use nalgebra::Vector3;
use needlers_core::needle::{Needle, NeedleParams, NodalLoads, StepPhase};
use needlers_core::NeedlersError;

fn needle() -> Needle {
    Needle::new(NeedleParams {
        elements: 12,
        ..NeedleParams::default()
    })
    .unwrap()
}

#[test]
fn damped_run_settles_to_static_solution() {
    let mut stat = needle();
    let (l, ei) = (0.18, 200e9 * stat.section().inertia_m4);
    let force = Vector3::new(0.3, -0.2, 0.05) * ei / (l * l);
    stat.solve_static_tip(force, 100, 1e-10).unwrap();
    let mut dynamic = needle();
    let loads = NodalLoads::tip_force(dynamic.node_count(), force);
    for _ in 0..400 {
        dynamic.step(0.01, &loads).unwrap();
    }
    let deflection = (stat.tip_position() - Vector3::new(0.0, 0.0, l)).norm();
    let err = (dynamic.tip_position() - stat.tip_position()).norm();
    println!("settled tip error {:e} of deflection", err / deflection);
    assert!(err < 1e-6 * deflection);
    assert!(dynamic.velocities().iter().all(|v| v.abs() < 1e-8));
}

#[test]
fn phased_step_equals_single_call() {
    let mut a = needle();
    let loads = NodalLoads::tip_force(a.node_count(), Vector3::new(0.01, 0.0, 0.0));
    let mut b = a.clone();
    for _ in 0..3 {
        a.step(0.01, &loads).unwrap();
        b.assemble_step(0.01, &loads).unwrap();
        assert_eq!(b.step_phase(), StepPhase::Assembled);
        b.free_motion().unwrap();
        b.apply_correction(&vec![0.0; b.free_dofs()]).unwrap();
        b.commit().unwrap();
    }
    assert_eq!(a.positions(), b.positions());
    assert_eq!(a.velocities(), b.velocities());
}

#[test]
fn factor_reuse_gives_symmetric_compliance_and_corrections_apply() {
    let mut n = needle();
    let loads = NodalLoads::zeros(n.node_count());
    n.assemble_step(0.01, &loads).unwrap();
    n.free_motion().unwrap();
    let nf = n.free_dofs();
    let (i, j) = (nf - 1, nf - 10);
    let unit = |k: usize| {
        let mut e = vec![0.0; nf];
        e[k] = 1.0;
        e
    };
    let (mut ci, mut cj) = (vec![0.0; nf], vec![0.0; nf]);
    n.solve_with_factor(&unit(i), &mut ci).unwrap();
    n.solve_with_factor(&unit(j), &mut cj).unwrap();
    assert!((ci[j] - cj[i]).abs() < 1e-12 * ci[i].abs());
    assert!(ci[i] > 0.0);
    // A unit impulse on the tip's x velocity moves the tip along +x after commit.
    n.apply_correction(&ci).unwrap();
    let mut pos = Vec::new();
    let mut rot = Vec::new();
    n.predicted_configuration(&mut pos, &mut rot);
    n.commit().unwrap();
    assert_eq!(pos.last().copied(), Some(n.tip_position()));
}

#[test]
fn misuse_is_reported() {
    let mut n = needle();
    let loads = NodalLoads::zeros(n.node_count());
    assert!(matches!(n.free_motion(), Err(NeedlersError::Solver(_))));
    assert!(matches!(n.commit(), Err(NeedlersError::Solver(_))));
    let mut out = vec![0.0; n.free_dofs()];
    assert!(n.solve_with_factor(&out.clone(), &mut out).is_err());
    assert!(matches!(
        n.assemble_step(0.0, &loads),
        Err(NeedlersError::InvalidParameter { ref name, .. }) if name == "dt"
    ));
    assert!(matches!(
        n.assemble_step(0.01, &NodalLoads::zeros(3)),
        Err(NeedlersError::InvalidParameter { ref name, .. }) if name == "forces"
    ));
    let mut bad = NodalLoads::zeros(n.node_count());
    bad.forces[2].x = f64::NAN;
    assert!(n.solve_static(&bad, 10, 1e-8).is_err());
    assert!(n.solve_static(&loads, 0, 1e-8).is_err());
    assert!(n.solve_static(&loads, 10, -1.0).is_err());
    n.assemble_step(0.01, &loads).unwrap();
    assert!(n.solve_with_factor(&[1.0], &mut out).is_err());
}

/// A base moving at constant velocity carries the needle rigidly: with the base velocity in the
/// damping term no spurious drag bends or compresses it. Without it the stiffness-proportional
/// damping (0.1 s) would lag the free nodes behind the base by about `v r_K` (1.2 mm measured);
/// with it the lag is 0.4 um (start-up transient and mass-proportional drag).
#[test]
fn moving_base_carries_needle_rigidly() {
    let mut n = needle();
    let dt = 0.01;
    let velocity = Vector3::new(0.004, -0.002, 0.0116); // m/s
    let loads = NodalLoads::zeros(n.node_count());
    let q = nalgebra::UnitQuaternion::identity();
    for k in 1..=50 {
        n.set_base_motion(velocity * (k as f64 * dt), q, dt)
            .unwrap();
        n.step(dt, &loads).unwrap();
    }
    let base = n.positions()[0];
    let tip_offset = n.tip_position() - base - Vector3::new(0.0, 0.0, 0.18);
    println!(
        "tip offset from the rigidly carried position: {:e} m",
        tip_offset.norm()
    );
    assert!(
        tip_offset.norm() < 2e-6,
        "tip lags by {:e} m",
        tip_offset.norm()
    );
}
