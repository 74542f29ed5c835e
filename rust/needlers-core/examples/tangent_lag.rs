//! The kept tangent against the exact refactor-every-step solver: two inverse-controlled insertions
//! toward the same endpoint (mm) run side by side, the needle first aligned with the chord as in the
//! rollout; one refactorises every step, the other keeps its factorisation until an element turns by
//! more than `TOL_RAD`. Prints the largest tip and tissue-node differences, the share of steps that
//! refactorised, each run's tip RMSE and the step times.
//!
//! Run: `cargo run --release -p needlers-core --example tangent_lag -- [x_mm y_mm z_mm]`. Environment:
//! `TOL_RAD` (default: the scene's `simulation.tangent_max_rotation_rad`), `CURVE_MM` (sine overlay
//! along x, default 0), `SCENE=file.toml` (keys over the default scene, or a packaged scene's name), `PRINT_FROM=k` (print every
//! step for 20 steps from step k, then every 10th; default every 100th and the last 25).
//! `REFERENCE=double-factor` makes the reference run keep its factorisation to the same tolerance,
//! stored in double precision instead of every step: it isolates the effect of the kept factor's
//! single-precision storage.
//! `PERTURB_M=d` is the control experiment: both runs refactorise every step and the second one's
//! target is moved by `d` (m) along x, which shows how far the closed loop itself amplifies a small
//! difference.

use nalgebra::Vector3;
use needlers_core::control::ControlledInsertion;
use needlers_core::scene::SceneConfig;
use needlers_core::sparse::FactorPrecision;

fn env_f64(key: &str, default: f64) -> f64 {
    std::env::var(key)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn main() -> needlers_core::Result<()> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|s| s.parse().ok())
        .collect();
    let end = if args.len() == 3 {
        Vector3::new(args[0], args[1], args[2]) * 1e-3
    } else {
        Vector3::new(0.0, 0.0, 0.11)
    };

    let amplitude_m = 1e-3 * env_f64("CURVE_MM", 0.0);
    let scene = match std::env::var("SCENE") {
        Ok(scene) => SceneConfig::from_name_or_path(&scene)?,
        Err(_) => SceneConfig::default_scene()?,
    };
    let tol = env_f64("TOL_RAD", scene.simulation.tangent_max_rotation_rad);
    let double_factor = std::env::var("REFERENCE").is_ok_and(|r| r == "double-factor");
    let mut exact_config = scene.clone();
    exact_config.simulation.tangent_max_rotation_rad = if double_factor { tol } else { 0.0 };
    let perturb_m = env_f64("PERTURB_M", 0.0);
    let from = env_f64("PRINT_FROM", f64::INFINITY) as usize;
    let mut lagged_config = scene;
    lagged_config.simulation.tangent_max_rotation_rad = if perturb_m != 0.0 { 0.0 } else { tol };
    let mut exact = ControlledInsertion::new(&exact_config)?;
    let mut lagged = ControlledInsertion::new(&lagged_config)?;
    if double_factor {
        exact
            .insertion_mut()
            .set_factor_precision(FactorPrecision::Double);
    }
    // As the rollout: the robot first aligns the needle with the chord.
    exact.insertion_mut().align_needle(&end)?;
    lagged.insertion_mut().align_needle(&end)?;
    let length = end.norm();
    let at = |s: f64| {
        end * (s / length) + Vector3::x() * amplitude_m * (std::f64::consts::PI * s / length).sin()
    };
    // Past the end the path (and so the look-ahead target) runs straight on along its tangent.
    let path = |s: f64| {
        if s <= length {
            at(s)
        } else {
            at(length) + (at(length) - at(length - 1e-6)).normalize() * (s - length)
        }
    };
    let v = exact_config.controller.insertion_speed_m_s * exact.insertion().dt_s();
    let steps = (length / v).ceil() as usize;
    let (mut worst, mut worst_step, mut worst_tissue) = (0.0_f64, 0, 0.0_f64);
    // (step, node) of the largest tissue-node difference.
    let mut worst_tissue_at = (0, 0);
    // Largest differences of the command (m) and of the shaft's and tip's lateral forces (N).
    let (mut worst_command, mut worst_shaft_n, mut worst_tip_n) = (0.0_f64, 0.0_f64, 0.0_f64);
    let (mut t_exact, mut t_lagged) = (Vec::new(), Vec::new());
    // Sums of squared tip-to-target distances after puncture, and their counts.
    let (mut se_exact, mut se_lagged, mut n_exact, mut n_lagged) = (0.0, 0.0, 0usize, 0usize);
    for k in 0..steps {
        let s = (k + 1) as f64 * v;
        let (target, ahead) = (path(s.min(length)), path(s + exact.inverse().lookahead_m()));
        let (re, ce) = exact.step_inverse(&target, Some(&ahead))?;
        let shifted = target + Vector3::x() * perturb_m;
        let (rl, cl) = lagged.step_inverse(&shifted, Some(&ahead))?;
        worst_command = worst_command.max((ce.displacement_m - cl.displacement_m).norm());
        worst_shaft_n =
            worst_shaft_n.max((re.shaft_lateral_force_n - rl.shaft_lateral_force_n).abs());
        worst_tip_n = worst_tip_n.max((re.tip_lateral_force_n - rl.tip_lateral_force_n).abs());
        if re.punctured {
            se_exact += (re.tip_position_m - target).norm_squared();
            n_exact += 1;
        }
        if rl.punctured {
            se_lagged += (rl.tip_position_m - shifted).norm_squared();
            n_lagged += 1;
        }
        t_exact.push(re.timings.total_s());
        t_lagged.push(rl.timings.total_s());
        let d = (re.tip_position_m - rl.tip_position_m).norm();
        let (tissue_node, tissue_d) = exact
            .insertion()
            .tissue()
            .positions()
            .iter()
            .zip(lagged.insertion().tissue().positions())
            .map(|(a, b)| (a - b).norm())
            .enumerate()
            .fold((0, 0.0), |acc, (i, d)| if d > acc.1 { (i, d) } else { acc });
        if tissue_d > worst_tissue {
            worst_tissue = tissue_d;
            worst_tissue_at = (k, tissue_node);
        }
        if d > worst {
            (worst, worst_step) = (d, k);
        }
        if k % 100 == 0
            || (k >= from && k % 10 == 0)
            || k + 25 >= steps
            || (from..from.saturating_add(20)).contains(&k)
        {
            println!(
                "step {k:4}: tip difference {:.3e} m, largest tissue node difference {tissue_d:.3e} m; tips {:?} {:?} mm, rows {} {}, axial {:.4} {:.4}",
                d,
                (1e3 * re.tip_position_m).as_slice(),
                (1e3 * rl.tip_position_m).as_slice(),
                re.rows,
                rl.rows,
                re.tip_axial_force_n,
                rl.tip_axial_force_n
            );
        }
    }
    if let Some((node, d)) = exact
        .insertion()
        .tissue()
        .positions()
        .iter()
        .zip(lagged.insertion().tissue().positions())
        .map(|(a, b)| (a - b).norm())
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(&b.1))
    {
        let rest = exact.insertion().tissue().mesh().nodes()[node];
        println!(
            "final largest tissue difference {d:.3e} m at node {node}, rest {:?} mm, exact {:?} mm, kept {:?} mm",
            (1e3 * rest).as_slice(),
            (1e3 * exact.insertion().tissue().positions()[node]).as_slice(),
            (1e3 * lagged.insertion().tissue().positions()[node]).as_slice()
        );
    }
    let (f, r) = lagged.insertion().tissue().factorization_counts();
    let stats = |v: &mut Vec<f64>| {
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        v.sort_by(f64::total_cmp);
        (1e3 * mean, 1e3 * v[v.len() / 2])
    };
    let (me, de) = stats(&mut t_exact);
    let (ml, dl) = stats(&mut t_lagged);
    println!(
        "tol {tol:e} rad: largest tip difference {:.3e} m (step {worst_step}), tissue node {worst_tissue:.3e} m (step {}, node {}, rest {:?} mm); {f} factorisations, {r} reuses ({:.1} % refactorised)",
        worst,
        worst_tissue_at.0,
        worst_tissue_at.1,
        (1e3 * exact.insertion().tissue().mesh().nodes()[worst_tissue_at.1]).as_slice(),
        100.0 * f as f64 / (f + r) as f64
    );
    println!(
        "largest command difference {:.3e} m, shaft lateral force {worst_shaft_n:.3e} N, tip lateral {worst_tip_n:.3e} N",
        worst_command
    );
    println!(
        "tip RMSE exact {:.1} um, lagged {:.1} um",
        1e6 * (se_exact / n_exact.max(1) as f64).sqrt(),
        1e6 * (se_lagged / n_lagged.max(1) as f64).sqrt()
    );
    println!("step time exact mean {me:.3} ms median {de:.3} ms; lagged mean {ml:.3} ms median {dl:.3} ms");
    Ok(())
}
