//! The command QP: optimality (KKT), the speed-limit box, fallbacks and weight validation.

use nalgebra::{Matrix2x3, Matrix3, Vector2, Vector3};
use needlers_core::control::{CommandQp, QpInput, QpStatus, QpWeights};
use needlers_core::NeedlersError;

const LIMIT_M: f64 = 2e-4;

fn weights() -> QpWeights {
    QpWeights {
        entry_weight: 0.5,
        regularisation: 1e-3,
        lookahead_weight: 2.0,
        step_limit_m: LIMIT_M,
    }
}

fn input(error_m: Vector3<f64>) -> QpInput {
    QpInput {
        tip_jacobian: Matrix3::new(0.9, 0.05, 0.0, -0.04, 0.85, 0.02, 0.01, 0.0, 0.98),
        tip_error_m: error_m,
        entry_jacobian: Matrix2x3::new(0.2, 0.0, 0.01, 0.0, 0.25, -0.01),
        entry_gap_m: Vector2::new(1e-5, -2e-5),
        lookahead_jacobian: Matrix3::new(-0.1, 0.0, 0.01, 0.0, -0.12, 0.0, 0.0, 0.02, 1.0),
        lookahead_error_m: Vector3::new(-2e-6, 1e-6, 3e-6),
    }
}

#[test]
fn interior_solution_is_the_unconstrained_minimiser() {
    let mut qp = CommandQp::new(weights()).unwrap();
    let data = input(Vector3::new(3e-5, -2e-5, 1e-4));
    let outcome = qp.solve(&data);
    assert_eq!(outcome.status, QpStatus::Solved);
    let (p, c) = qp.objective(&data);
    let exact = p.cholesky().unwrap().solve(&(-c));
    assert!(exact.amax() < LIMIT_M, "test data must be interior");
    let relative = (outcome.command_m - exact).norm() / exact.norm();
    assert!(relative < 1e-6, "relative difference {relative:e}");
    assert!(qp.kkt_residual(&data, &outcome.command_m) < 1e-9);
}

#[test]
fn large_errors_saturate_at_the_speed_limit_and_satisfy_kkt() {
    let mut qp = CommandQp::new(weights()).unwrap();
    let data = input(Vector3::new(5e-3, -4e-3, 1e-2));
    let outcome = qp.solve(&data);
    assert_eq!(outcome.status, QpStatus::Solved);
    assert!(outcome.command_m.amax() <= LIMIT_M);
    assert!(
        (outcome.command_m.amax() - LIMIT_M).abs() < 1e-12,
        "should sit on the box"
    );
    let kkt = qp.kkt_residual(&data, &outcome.command_m);
    assert!(kkt < 1e-8, "KKT residual {kkt:e}");
    // A perturbed command inside the box is no better.
    let (p, c) = qp.objective(&data);
    let cost = |x: &Vector3<f64>| 0.5 * x.dot(&(p * x)) + c.dot(x);
    let shrunk = outcome.command_m * 0.99;
    assert!(cost(&outcome.command_m) <= cost(&shrunk));
}

#[test]
fn zero_errors_and_gap_give_zero_command() {
    let mut qp = CommandQp::new(weights()).unwrap();
    let mut data = input(Vector3::zeros());
    data.entry_gap_m = Vector2::zeros();
    data.lookahead_error_m = Vector3::zeros();
    let outcome = qp.solve(&data);
    assert!(outcome.command_m.norm() < 1e-10, "{:?}", outcome.command_m);
}

#[test]
fn non_finite_data_falls_back_to_hold_and_is_counted() {
    let mut qp = CommandQp::new(weights()).unwrap();
    let data = input(Vector3::new(f64::NAN, 0.0, 0.0));
    let outcome = qp.solve(&data);
    assert_eq!(outcome.status, QpStatus::FallbackHold);
    assert_eq!(outcome.command_m, Vector3::zeros());
    assert_eq!(qp.status_counts, [0, 0, 1]);
}

#[test]
fn bad_weights_name_the_key() {
    let cases = [
        (
            QpWeights {
                entry_weight: -1.0,
                ..weights()
            },
            "controller.entry_weight",
        ),
        (
            QpWeights {
                regularisation: 0.0,
                ..weights()
            },
            "controller.regularisation",
        ),
        (
            QpWeights {
                lookahead_weight: -0.5,
                ..weights()
            },
            "controller.lookahead_weight",
        ),
        (
            QpWeights {
                step_limit_m: f64::NAN,
                ..weights()
            },
            "controller.step_limit_m",
        ),
    ];
    for (bad, key) in cases {
        match CommandQp::new(bad) {
            Err(NeedlersError::InvalidParameter { name, .. }) => assert_eq!(name, key),
            other => panic!("expected an error naming {key}, got {other:?}"),
        }
    }
}
