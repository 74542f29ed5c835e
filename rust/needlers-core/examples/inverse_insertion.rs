//! Inverse-controlled straight insertion on the default scene toward an endpoint (mm):
//! prints the tip error along the way and the RMSE.
//!
//! Run: `cargo run --release -p needlers-core --example inverse_insertion -- [x_mm y_mm z_mm]`.
//! `CURVE_MM=a` adds a sine overlay of amplitude `a` mm along x (the evaluation's curved
//! trajectories), along y with `CURVE_AXIS=y`; `ALIGN=1` aligns the needle with the chord
//! first; `SCENE=file.toml` (or a packaged scene's name) overrides the default scene; `VERBOSE=1` adds the lateral
//! sensitivities to the periodic lines. At the end it prints the largest foam node
//! displacement and entry gap over the run, and the final tip error.

use nalgebra::Vector3;
use needlers_core::control::ControlledInsertion;
use needlers_core::scene::SceneConfig;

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
    let config = match std::env::var("SCENE") {
        Ok(scene) => SceneConfig::from_name_or_path(&scene)?,
        Err(_) => SceneConfig::default_scene()?,
    };
    let speed = config.controller.insertion_speed_m_s;
    let mut controlled = ControlledInsertion::new(&config)?;
    if std::env::var("ALIGN").is_ok() {
        controlled.insertion_mut().align_needle(&end)?;
    }
    let amplitude_m: f64 = std::env::var("CURVE_MM")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.0)
        * 1e-3;
    let axis = match std::env::var("CURVE_AXIS").as_deref() {
        Ok("y") => Vector3::y(),
        _ => Vector3::x(),
    };
    let length = end.norm();
    let path = |s: f64| -> Vector3<f64> {
        let at = |s: f64| {
            end * (s / length) + axis * amplitude_m * (std::f64::consts::PI * s / length).sin()
        };
        if s <= length {
            at(s)
        } else {
            // Past the end: straight on along the final tangent.
            let tangent = (at(length) - at(length - 1e-6)).normalize();
            at(length) + tangent * (s - length)
        }
    };
    let lookahead = controlled.inverse().lookahead_m();
    let dt = controlled.insertion().dt_s();
    let steps = (end.norm() / (speed * dt)).ceil() as usize;
    let (mut sum2, mut n) = (0.0, 0usize);
    let mut final_err = 0.0;
    let mut times = Vec::new();
    // Largest displacement of any foam node and largest entry gap over the run (m).
    let (mut max_tissue_m, mut max_gap_m) = (0.0f64, 0.0f64);
    for k in 0..steps {
        let s = ((k + 1) as f64 * speed * dt).min(end.norm());
        let target = path(s);
        let ahead = path(s + lookahead);
        let (r, c) = controlled.step_inverse(&target, Some(&ahead))?;
        let sim = controlled.insertion();
        times.push(c.time_s);
        max_gap_m = max_gap_m.max(c.sensitivities.entry_gap_m.norm());
        let tissue = sim.tissue();
        for (x, x0) in tissue.positions().iter().zip(tissue.mesh().nodes()) {
            max_tissue_m = max_tissue_m.max((x - x0).norm());
        }
        let err = (r.tip_position_m - target).norm();
        final_err = err;
        if r.punctured {
            sum2 += err * err;
            n += 1;
        }
        if k % 50 == 0 {
            println!(
                "step {:4} tip ({:7.3}, {:7.3}, {:7.3}) mm err {:7.1} um ({:+6.1},{:+6.1},{:+6.1}) cmd ({:6.3},{:6.3},{:6.3}) mm {:?} gap {:.2e} cmd {:.2} ms step {:.2} ms",
                k,
                1e3 * r.tip_position_m.x,
                1e3 * r.tip_position_m.y,
                1e3 * r.tip_position_m.z,
                1e6 * err,
                1e6 * (target - r.tip_position_m).x,
                1e6 * (target - r.tip_position_m).y,
                1e6 * (target - r.tip_position_m).z,
                1e3 * c.displacement_m.x,
                1e3 * c.displacement_m.y,
                1e3 * c.displacement_m.z,
                c.status,
                c.sensitivities.entry_gap_m.norm(),
                1e3 * c.time_s,
                1e3 * r.timings.total_s()
            );
            if std::env::var("VERBOSE").is_ok() {
                let sens = &c.sensitivities;
                println!(
                    "      J_tip xx {:+.3e} J_dir xx {:+.3} 1/m  J_ent x {:+.3e}  tip dir x {:+.4}  ahead x {:7.3} mm",
                    sens.tip_jacobian[(0, 0)],
                    sens.tip_direction_jacobian[(0, 0)],
                    sens.entry_jacobian[(0, 0)],
                    sens.predicted_tip_direction.x,
                    1e3 * ahead.x
                );
            }
        }
    }
    times.sort_by(f64::total_cmp);
    println!(
        "largest foam node displacement {:.2} mm, largest entry gap {:.2} mm, final tip error {:.1} um",
        1e3 * max_tissue_m,
        1e3 * max_gap_m,
        1e6 * final_err
    );
    println!(
        "RMSE {:.1} um over {} punctured steps; median command {:.3} ms",
        1e6 * (sum2 / n.max(1) as f64).sqrt(),
        n,
        1e3 * times[times.len() / 2]
    );
    Ok(())
}
