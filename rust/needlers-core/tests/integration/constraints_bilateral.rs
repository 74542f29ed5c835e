//! All-bilateral problems are linear systems: both solve paths must match a direct LU solve.

use crate::constraints_support::{delta_of, random_spd, SplitMix};
use nalgebra::{DMatrix, DVector};
use needlers_core::constraints::{ConstraintSolver, Law, SolveMethod, SolverSettings};

fn reference(w: &DMatrix<f64>, delta_free: &[f64]) -> DVector<f64> {
    let rhs = -DVector::from_column_slice(delta_free);
    w.clone()
        .lu()
        .solve(&rhs)
        .expect("test matrix is invertible")
}

fn rel_err(a: &[f64], b: &DVector<f64>) -> f64 {
    let diff = a
        .iter()
        .zip(b.iter())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    diff / b.amax()
}

#[test]
fn direct_path_equals_lu_solve() {
    let mut rng = SplitMix(7);
    let mut solver = ConstraintSolver::new(SolverSettings::default()).unwrap();
    for m in [1, 5, 30] {
        let w = random_spd(&mut rng, m, 0.2, 0.05);
        let delta_free = rng.vector(m, -1e-3, 1e-3);
        let laws = vec![Law::Bilateral; m];
        let mut lambda = vec![0.0; m];
        let report = solver.solve(&w, &delta_free, &laws, &mut lambda).unwrap();
        assert_eq!(report.method, SolveMethod::DirectCholesky);
        assert!(report.converged);
        let err = rel_err(&lambda, &reference(&w, &delta_free));
        assert!(err < 1e-12, "m = {m}: relative error {err:e}");
        let delta = delta_of(&w, &delta_free, &lambda);
        let worst = delta.iter().map(|d| d.abs()).fold(0.0, f64::max);
        assert!(worst < 1e-15, "residual {worst:e} m");
        assert!(report.max_bilateral_residual_m < 1e-15);
        // The solver exposes the same violations.
        assert!(solver
            .delta()
            .iter()
            .zip(&delta)
            .all(|(a, b)| (a - b).abs() < 1e-16));
    }
}

#[test]
fn gauss_seidel_path_converges_to_lu_solve() {
    let mut rng = SplitMix(11);
    let settings = SolverSettings {
        tolerance_m: 1e-14,
        max_iterations: 20_000,
        exact_where_possible: false,
    };
    let mut solver = ConstraintSolver::new(settings).unwrap();
    let m = 12;
    let w = random_spd(&mut rng, m, 0.5, 0.05);
    let delta_free = rng.vector(m, -1e-3, 1e-3);
    let laws = vec![Law::Bilateral; m];
    let mut lambda = vec![0.0; m];
    let report = solver.solve(&w, &delta_free, &laws, &mut lambda).unwrap();
    assert_eq!(report.method, SolveMethod::GaussSeidel);
    assert!(report.converged, "{report:?}");
    let err = rel_err(&lambda, &reference(&w, &delta_free));
    assert!(
        err < 1e-9,
        "relative error {err:e} after {} sweeps",
        report.iterations
    );
    assert!(report.max_bilateral_residual_m < 1e-12, "{report:?}");
}

#[test]
fn singular_bilateral_system_is_still_solved() {
    // Two identical rows (a constraint written twice): W is singular but consistent.
    let w = DMatrix::from_row_slice(2, 2, &[0.01, 0.01, 0.01, 0.01]);
    let delta_free = [-2e-3, -2e-3];
    let mut lambda = [0.0; 2];
    let mut solver = ConstraintSolver::new(SolverSettings::default()).unwrap();
    let report = solver
        .solve(
            &w,
            &delta_free,
            &[Law::Bilateral, Law::Bilateral],
            &mut lambda,
        )
        .unwrap();
    // Dense Cholesky refuses it; the active-set path solves it with its relative shift.
    assert_eq!(report.method, SolveMethod::ActiveSet);
    assert!(report.converged);
    // Any split of the 0.2 N total is a solution; the gap must close.
    assert!((lambda[0] + lambda[1] - 0.2).abs() < 1e-6, "{lambda:?}");
    assert!(report.max_bilateral_residual_m < 1e-8);
}
