//! The lagged tissue tangent against the exact refactor-every-step solver on a reference
//! inverse-controlled insertion: the tip positions agree to 10 um at every step; the kept factor
//! stored in single precision follows the same factor in double to 1 nm.

use nalgebra::Vector3;
use needlers_core::control::ControlledInsertion;
use needlers_core::scene::SceneConfig;
use needlers_core::sparse::FactorPrecision;

/// Steps of the reference insertion: puncture, dimple and 35 mm of cutting toward the corner.
const STEPS: usize = 320;

/// Tip-position agreement required at every step (m).
const TIP_TOLERANCE_M: f64 = 10e-6;

/// Runs the inverse-controlled insertion toward the grid corner (21, 9, 110) mm, the needle first
/// aligned with the chord as in the rollout, its factor stored as its tangent policy chooses;
/// returns the tip position and whether the tissue refactorised, per step.
fn corner_insertion(config: SceneConfig) -> Vec<(Vector3<f64>, bool)> {
    corner_insertion_in(config, None)
}

/// [`corner_insertion`] with the factor's storage `precision` (`None`: the policy's).
fn corner_insertion_in(
    config: SceneConfig,
    precision: Option<FactorPrecision>,
) -> Vec<(Vector3<f64>, bool)> {
    let mut sim = ControlledInsertion::new(&config).unwrap();
    if let Some(precision) = precision {
        sim.insertion_mut().set_factor_precision(precision);
    }
    let end = Vector3::new(0.021, 0.009, 0.11);
    sim.insertion_mut().align_needle(&end).unwrap();
    let v = config.controller.insertion_speed_m_s * sim.insertion().dt_s();
    let along = |s: f64| end * (s / end.norm());
    (0..STEPS)
        .map(|k| {
            let s = (k + 1) as f64 * v;
            let ahead = along(s + sim.inverse().lookahead_m());
            let (report, _) = sim.step_inverse(&along(s), Some(&ahead)).unwrap();
            (report.tip_position_m, report.tissue_refactorized)
        })
        .collect()
}

#[test]
fn lagged_tangent_follows_the_exact_solver_within_10_um() {
    let lagged_config = SceneConfig::packaged("thin-needle").unwrap();
    let tolerance = lagged_config.simulation.tangent_max_rotation_rad;
    assert!(tolerance > 0.0, "the scene lags its tangent");
    let mut exact_config = lagged_config.clone();
    exact_config.simulation.tangent_max_rotation_rad = 0.0;
    let exact = corner_insertion(exact_config);
    let lagged = corner_insertion(lagged_config);
    assert!(exact.iter().all(|(_, refactorized)| *refactorized));
    let rebuilt = lagged.iter().filter(|(_, r)| *r).count();
    // Not every step (it does lag), not never (it does follow the rotations).
    assert!(
        rebuilt > 1 && rebuilt < STEPS / 2,
        "{rebuilt} of {STEPS} steps refactorised"
    );
    let (worst, step) = exact
        .iter()
        .zip(&lagged)
        .map(|((a, _), (b, _))| (a - b).norm())
        .enumerate()
        .map(|(k, d)| (d, k))
        .fold((0.0, 0), |acc, x| if x.0 > acc.0 { x } else { acc });
    assert!(
        worst <= TIP_TOLERANCE_M,
        "tip positions differ by {:.2} um at step {step}",
        1e6 * worst
    );
    let depth = exact.last().unwrap().0.z;
    assert!(depth > 0.03, "the reference insertion reached {depth} m");
}

/// Tip-position agreement required between the kept factor in single and in double precision (m):
/// the single-precision factorisation perturbs the kept matrix by about 1e-6 (relative), far less
/// than the lag does.
const PRECISION_TOLERANCE_M: f64 = 1e-9;

#[test]
fn a_kept_factor_in_single_precision_follows_the_double_one_within_1_nm() {
    let config = SceneConfig::packaged("thin-needle").unwrap();
    let single = corner_insertion(config.clone());
    let double = corner_insertion_in(config, Some(FactorPrecision::Double));
    let worst = single
        .iter()
        .zip(&double)
        .map(|((a, _), (b, _))| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(
        worst <= PRECISION_TOLERANCE_M,
        "tip positions differ by {:.3} nm",
        1e9 * worst
    );
    // The same steps refactorised: the storage does not move the rotation test.
    let flags = |run: &[(Vector3<f64>, bool)]| run.iter().map(|(_, r)| *r).collect::<Vec<_>>();
    assert_eq!(flags(&single), flags(&double));
}
