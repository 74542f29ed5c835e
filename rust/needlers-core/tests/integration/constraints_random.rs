//! Random positive definite problems with mixed laws: every law must hold at the solution.

use crate::constraints_support::{check_laws, delta_of, random_spd, SplitMix};
use needlers_core::constraints::{ConstraintSolver, Law, SolverSettings};

fn random_laws(rng: &mut SplitMix, blocks: usize, with_coulomb: bool) -> Vec<Law> {
    (0..blocks)
        .map(|_| {
            let kinds = if with_coulomb { 6 } else { 5 };
            match rng.next_u64() % kinds {
                0 => Law::Bilateral,
                1 => Law::Unilateral,
                2 => Law::ThresholdSlide {
                    limit: rng.uniform(0.0, 0.05),
                },
                3 => Law::AxialThreshold {
                    limit: rng.uniform(0.0, 0.05),
                },
                4 => Law::AxialRange {
                    lower: -rng.uniform(0.0, 0.05),
                    upper: rng.uniform(0.0, 0.02),
                },
                _ => Law::CoulombFriction {
                    mu: rng.uniform(0.0, 0.8),
                },
            }
        })
        .collect()
}

fn settings() -> SolverSettings {
    SolverSettings {
        tolerance_m: 1e-13,
        max_iterations: 50_000,
        exact_where_possible: true,
    }
}

#[test]
fn unilateral_complementarity_on_random_problems() {
    let mut rng = SplitMix(2024);
    let mut solver = ConstraintSolver::new(settings()).unwrap();
    for _ in 0..20 {
        let m = 1 + (rng.next_u64() % 15) as usize;
        let w = random_spd(&mut rng, m, 0.1, 0.02);
        let delta_free = rng.vector(m, -1e-3, 1e-3);
        let laws = vec![Law::Unilateral; m];
        let mut lambda = vec![0.0; m];
        let report = solver.solve(&w, &delta_free, &laws, &mut lambda).unwrap();
        assert!(report.converged, "{report:?}");
        let delta = delta_of(&w, &delta_free, &lambda);
        check_laws(&laws, &delta, &lambda, 1e-10, 1e-9).unwrap();
        let gap: f64 = delta.iter().zip(&lambda).map(|(d, l)| d * l).sum();
        assert!(gap.abs() < 1e-12, "complementarity gap {gap:e} N m");
    }
}

#[test]
fn mixed_laws_hold_on_random_problems() {
    let mut rng = SplitMix(99);
    let mut solver = ConstraintSolver::new(settings()).unwrap();
    for case in 0..20 {
        let blocks = 1 + (rng.next_u64() % 8) as usize;
        let laws = random_laws(&mut rng, blocks, false);
        let m: usize = laws.iter().map(Law::rows).sum();
        let w = random_spd(&mut rng, m, 0.2, 0.05);
        let delta_free = rng.vector(m, -2e-3, 2e-3);
        let mut lambda = vec![0.0; m];
        let report = solver.solve(&w, &delta_free, &laws, &mut lambda).unwrap();
        assert!(report.converged, "case {case}: {report:?}");
        let delta = delta_of(&w, &delta_free, &lambda);
        check_laws(&laws, &delta, &lambda, 1e-10, 1e-9)
            .unwrap_or_else(|e| panic!("case {case}: {e}"));
    }
}

#[test]
fn coulomb_contacts_hold_on_diagonally_dominant_problems() {
    // Several contacts whose coupling is weaker than their own compliance, as for contacts far
    // apart on a soft body.
    let mut rng = SplitMix(5);
    let mut solver = ConstraintSolver::new(settings()).unwrap();
    for case in 0..10 {
        let laws = random_laws(&mut rng, 4, true);
        let m: usize = laws.iter().map(Law::rows).sum();
        let w = random_spd(&mut rng, m, 1.0, 0.05);
        let delta_free = rng.vector(m, -2e-3, 2e-3);
        let mut lambda = vec![0.0; m];
        let report = solver.solve(&w, &delta_free, &laws, &mut lambda).unwrap();
        assert!(report.converged, "case {case}: {report:?}");
        let delta = delta_of(&w, &delta_free, &lambda);
        check_laws(&laws, &delta, &lambda, 1e-10, 1e-9)
            .unwrap_or_else(|e| panic!("case {case}: {e}"));
    }
}
