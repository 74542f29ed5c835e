//! Single-block problems with closed-form solutions, one per law.

use crate::constraints_support::{check_laws, delta_of};
use nalgebra::DMatrix;
use needlers_core::constraints::{ConstraintSolver, Law, SolverSettings};

fn solve(w: &DMatrix<f64>, delta_free: &[f64], laws: &[Law]) -> (Vec<f64>, Vec<f64>) {
    let settings = SolverSettings {
        tolerance_m: 1e-15,
        max_iterations: 10_000,
        exact_where_possible: true,
    };
    let mut solver = ConstraintSolver::new(settings).unwrap();
    let mut lambda = vec![0.0; delta_free.len()];
    let report = solver.solve(w, delta_free, laws, &mut lambda).unwrap();
    assert!(report.converged, "{report:?}");
    let delta = delta_of(w, delta_free, &lambda);
    (lambda, delta)
}

#[test]
fn unilateral_contact_closes_or_stays_open() {
    let w = DMatrix::from_element(1, 1, 0.04); // m/N
                                               // Penetrating free motion: the contact pushes back until the gap is closed.
    let (l, d) = solve(&w, &[-3e-3], &[Law::Unilateral]);
    assert!((l[0] - 3e-3 / 0.04).abs() < 1e-14, "lambda {}", l[0]);
    assert!(d[0].abs() < 1e-17);
    // Separating free motion: no force.
    let (l, d) = solve(&w, &[2e-3], &[Law::Unilateral]);
    assert_eq!(l[0], 0.0);
    assert_eq!(d[0], 2e-3);
}

#[test]
fn threshold_row_holds_below_and_slides_at_the_limit() {
    let w = DMatrix::from_element(1, 1, 0.5);
    let limit = 0.15;
    // Holding needs 0.1 N < 0.15 N: held.
    let (l, d) = solve(&w, &[-0.05], &[Law::ThresholdSlide { limit }]);
    assert!(
        (l[0] - 0.1).abs() < 1e-14 && d[0].abs() < 1e-16,
        "{l:?} {d:?}"
    );
    // Holding would need 0.4 N: slides forward at the limit, force opposing the slide.
    let (l, d) = solve(&w, &[-0.2], &[Law::ThresholdSlide { limit }]);
    assert!((l[0] - limit).abs() < 1e-15, "{l:?}");
    assert!((d[0] - (-0.2 + 0.5 * limit)).abs() < 1e-15, "{d:?}");
    assert!(d[0] < 0.0);
    // The same backwards (retraction).
    let (l, d) = solve(&w, &[0.2], &[Law::ThresholdSlide { limit }]);
    assert!((l[0] + limit).abs() < 1e-15 && d[0] > 0.0, "{l:?} {d:?}");
}

fn coupled3() -> DMatrix<f64> {
    DMatrix::from_row_slice(
        3,
        3,
        &[0.30, 0.05, -0.02, 0.05, 0.20, 0.03, -0.02, 0.03, 0.25],
    )
}

#[test]
fn axial_threshold_block_holds_laterally_and_slides_axially() {
    let w = coupled3();
    let limit = 0.15;
    let law = [Law::AxialThreshold { limit }];
    // Small push: everything held, forces equal the bilateral solve.
    let df = [-0.01, 0.004, -0.002];
    let (l, d) = solve(&w, &df, &law);
    let direct = w
        .clone()
        .lu()
        .solve(&-nalgebra::DVector::from_row_slice(&df))
        .unwrap();
    assert!(
        l.iter()
            .zip(direct.iter())
            .all(|(a, b)| (a - b).abs() < 1e-13),
        "{l:?}"
    );
    assert!(d.iter().all(|x| x.abs() < 1e-15), "{d:?}");
    // Large axial push: the axial force saturates, the lateral rows stay closed.
    let df = [-0.2, 0.004, -0.002];
    let (l, d) = solve(&w, &df, &law);
    assert!((l[0] - limit).abs() < 1e-15, "{l:?}");
    assert!(
        d[0] < -0.1 && d[1].abs() < 1e-15 && d[2].abs() < 1e-15,
        "{d:?}"
    );
    check_laws(&law, &d, &l, 1e-14, 1e-14).unwrap();
}

#[test]
fn coulomb_sticks_inside_and_slips_on_the_cone() {
    // Decoupled, isotropic tangential compliance: closed form.
    let (a, b, mu) = (0.2, 0.1, 0.4);
    let w = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&[a, b, b]));
    let law = [Law::CoulombFriction { mu }];
    // Stick: tangential force needed 0.01/0.1 = 0.1 N < mu * 0.5 N.
    let (l, d) = solve(&w, &[-0.1, 0.01, 0.0], &law);
    assert!(
        (l[0] - 0.5).abs() < 1e-14 && (l[1] + 0.1).abs() < 1e-14,
        "{l:?}"
    );
    assert!(d.iter().all(|x| x.abs() < 1e-15), "{d:?}");
    // Slip: needed tangential force |(0.06, 0.08)| / 0.1 = 1 N > 0.2 N.
    let (l, d) = solve(&w, &[-0.1, 0.06, 0.08], &law);
    let ln = 0.5;
    let expected_t = [-mu * ln * 0.6, -mu * ln * 0.8];
    assert!((l[0] - ln).abs() < 1e-14, "{l:?}");
    assert!(
        (l[1] - expected_t[0]).abs() < 1e-12 && (l[2] - expected_t[1]).abs() < 1e-12,
        "{l:?}"
    );
    assert!((d[1] - (0.06 + b * expected_t[0])).abs() < 1e-12, "{d:?}");
    check_laws(&law, &d, &l, 1e-12, 1e-12).unwrap();
    // Separation: no force at all.
    let (l, _) = solve(&w, &[0.01, 0.06, 0.08], &law);
    assert_eq!(l, vec![0.0; 3]);
}

#[test]
fn coulomb_slip_with_coupled_compliance_opposes_the_slip() {
    let w = coupled3();
    let law = [Law::CoulombFriction { mu: 0.3 }];
    let (l, d) = solve(&w, &[-0.05, 0.08, -0.06], &law);
    assert!(l[0] > 0.0);
    let lt = l[1].hypot(l[2]);
    assert!((lt - 0.3 * l[0]).abs() < 1e-12, "on the cone: {l:?}");
    assert!(d[1].hypot(d[2]) > 1e-3, "slipping: {d:?}");
    check_laws(&law, &d, &l, 1e-12, 1e-12).unwrap();
}
