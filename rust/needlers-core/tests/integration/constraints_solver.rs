//! Solver behaviour: warm start, iteration limit, reports and input errors.

use crate::constraints_support::{random_spd, SplitMix};
use nalgebra::DMatrix;
use needlers_core::constraints::{ConstraintSolver, Law, SolveMethod, SolverSettings};
use needlers_core::NeedlersError;

fn needle_like_problem(rng: &mut SplitMix) -> (DMatrix<f64>, Vec<f64>, Vec<Law>) {
    // A tip block and four shaft blocks, all coupled through a soft body.
    let laws = vec![
        Law::AxialThreshold { limit: 0.15 },
        Law::AxialThreshold { limit: 0.005 },
        Law::AxialThreshold { limit: 0.005 },
        Law::AxialThreshold { limit: 0.005 },
        Law::Unilateral,
    ];
    let w = random_spd(rng, 13, 0.05, 0.05);
    let delta_free = rng.vector(13, -1e-3, 1e-3);
    (w, delta_free, laws)
}

fn tight() -> SolverSettings {
    SolverSettings {
        tolerance_m: 1e-12,
        max_iterations: 100_000,
        exact_where_possible: true,
    }
}

#[test]
fn warm_start_needs_fewer_iterations() {
    let mut rng = SplitMix(3);
    let (w, delta_free, laws) = needle_like_problem(&mut rng);
    let mut solver = ConstraintSolver::new(tight()).unwrap();
    let mut previous = vec![0.0; 13];
    solver.solve(&w, &delta_free, &laws, &mut previous).unwrap();
    // The next step's problem differs slightly.
    let next: Vec<f64> = delta_free.iter().map(|d| d * 1.01 + 1e-6).collect();
    let mut cold = vec![0.0; 13];
    let cold_report = solver.solve(&w, &next, &laws, &mut cold).unwrap();
    let mut warm = previous.clone();
    let warm_report = solver.solve(&w, &next, &laws, &mut warm).unwrap();
    assert!(cold_report.converged && warm_report.converged);
    assert!(
        warm_report.iterations < cold_report.iterations,
        "warm {} vs cold {}",
        warm_report.iterations,
        cold_report.iterations
    );
    let diff = cold
        .iter()
        .zip(&warm)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(diff < 1e-8, "warm and cold solutions differ by {diff:e} N");
}

#[test]
fn iteration_limit_is_reported_not_hidden() {
    let mut rng = SplitMix(3);
    let (w, delta_free, laws) = needle_like_problem(&mut rng);
    // Gauss-Seidel only: the exact active-set path would solve it.
    let settings = SolverSettings {
        max_iterations: 1,
        exact_where_possible: false,
        ..tight()
    };
    let mut solver = ConstraintSolver::new(settings).unwrap();
    let mut lambda = vec![0.0; 13];
    let report = solver.solve(&w, &delta_free, &laws, &mut lambda).unwrap();
    assert!(!report.converged);
    assert_eq!(report.iterations, 1);
    assert!(report.residual_m > 1e-12);
    match report.ensure_converged("step 17") {
        Err(NeedlersError::Solver(msg)) => assert!(msg.contains("step 17"), "{msg}"),
        other => panic!("expected a solver error, got {other:?}"),
    }
}

#[test]
fn repeated_solves_reuse_buffers_and_agree() {
    let mut rng = SplitMix(8);
    let (w, delta_free, laws) = needle_like_problem(&mut rng);
    let mut solver = ConstraintSolver::new(tight()).unwrap();
    let mut first = vec![0.0; 13];
    solver.solve(&w, &delta_free, &laws, &mut first).unwrap();
    let mut second = vec![0.0; 13];
    solver.solve(&w, &delta_free, &laws, &mut second).unwrap();
    assert_eq!(first, second);
}

fn expect_invalid(result: needlers_core::Result<impl std::fmt::Debug>, name_part: &str) {
    match result {
        Err(NeedlersError::InvalidParameter { name, .. }) => {
            assert!(
                name.contains(name_part),
                "`{name}` should name `{name_part}`"
            )
        }
        other => panic!("expected an invalid `{name_part}` error, got {other:?}"),
    }
}

#[test]
fn bad_inputs_are_errors() {
    let mut solver = ConstraintSolver::new(SolverSettings::default()).unwrap();
    let w2 = DMatrix::from_row_slice(2, 2, &[1.0, 0.1, 0.1, 1.0]);
    let two = [Law::Unilateral, Law::Unilateral];
    let mut l = [0.0; 2];
    let not_square = DMatrix::<f64>::zeros(2, 3);
    expect_invalid(solver.solve(&not_square, &[0.0; 2], &two, &mut l), "w");
    expect_invalid(
        solver.solve(
            &w2,
            &[0.0; 2],
            &[Law::AxialThreshold { limit: 1.0 }],
            &mut l,
        ),
        "w",
    );
    expect_invalid(solver.solve(&w2, &[0.0; 3], &two, &mut l), "delta_free");
    expect_invalid(
        solver.solve(&w2, &[0.0, f64::NAN], &two, &mut l),
        "delta_free[1]",
    );
    let mut bad_l = [f64::INFINITY, 0.0];
    expect_invalid(solver.solve(&w2, &[0.0; 2], &two, &mut bad_l), "lambda[0]");
    let nan_w = DMatrix::from_row_slice(2, 2, &[1.0, f64::NAN, f64::NAN, 1.0]);
    expect_invalid(solver.solve(&nan_w, &[0.0; 2], &two, &mut l), "w[(");
    let asym = DMatrix::from_row_slice(2, 2, &[1.0, 0.1, 0.3, 1.0]);
    expect_invalid(solver.solve(&asym, &[0.0; 2], &two, &mut l), "w[(1, 0)]");
    let neg_limit = [Law::ThresholdSlide { limit: -0.1 }, Law::Unilateral];
    expect_invalid(solver.solve(&w2, &[0.0; 2], &neg_limit, &mut l), "laws[0]");
    let mut l3 = [0.0; 3];
    let w3 = DMatrix::<f64>::identity(3, 3);
    let neg_mu = [Law::CoulombFriction { mu: -0.5 }];
    expect_invalid(solver.solve(&w3, &[0.0; 3], &neg_mu, &mut l3), "mu");
    let nan_limit = [Law::AxialThreshold { limit: f64::NAN }];
    expect_invalid(solver.solve(&w3, &[0.0; 3], &nan_limit, &mut l3), "limit");
    // A row without compliance of its own cannot be solved by Gauss-Seidel.
    let zero_row = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
    assert!(matches!(
        solver.solve(&zero_row, &[0.0; 2], &two, &mut l),
        Err(NeedlersError::Solver(msg)) if msg.contains("block 1")
    ));
    // Bad settings.
    for (tolerance_m, max_iterations) in [(0.0, 10), (f64::NAN, 10), (1e-9, 0)] {
        let s = SolverSettings {
            tolerance_m,
            max_iterations,
            exact_where_possible: true,
        };
        assert!(matches!(
            ConstraintSolver::new(s),
            Err(NeedlersError::InvalidParameter { .. })
        ));
    }
}

/// The exact active-set path and tightly converged Gauss-Seidel agree on bounded problems.
#[test]
fn active_set_matches_gauss_seidel() {
    for seed in 0..20 {
        let mut rng = SplitMix(100 + seed);
        let (w, delta_free, laws) = needle_like_problem(&mut rng);
        let mut exact = ConstraintSolver::new(tight()).unwrap();
        let mut lambda_exact = vec![0.0; delta_free.len()];
        let report = exact
            .solve(&w, &delta_free, &laws, &mut lambda_exact)
            .unwrap();
        assert_eq!(report.method, SolveMethod::ActiveSet, "seed {seed}");
        let mut iterative = ConstraintSolver::new(SolverSettings {
            exact_where_possible: false,
            max_iterations: 200_000,
            ..tight()
        })
        .unwrap();
        let mut lambda_gs = vec![0.0; delta_free.len()];
        let gs = iterative
            .solve(&w, &delta_free, &laws, &mut lambda_gs)
            .unwrap();
        assert!(gs.converged, "seed {seed}");
        let scale = lambda_gs.iter().fold(1e-12_f64, |a, b| a.max(b.abs()));
        let diff = lambda_exact
            .iter()
            .zip(&lambda_gs)
            .fold(0.0_f64, |a, (x, y)| a.max((x - y).abs()));
        assert!(
            diff < 1e-5 * scale,
            "seed {seed}: forces differ by {diff:e} N (scale {scale:e})"
        );
        assert!(report.max_bilateral_residual_m < 1e-10, "seed {seed}");
    }
}
