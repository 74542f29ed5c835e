//! Lateral steering authority: the tip sensitivities `J_tip = dP_tip/dq` and `J_dir = dt_tip/dq`
//! along a straight inverse-controlled insertion to 110 mm depth, printed every 10 mm of depth;
//! then an open-loop insertion that shifts the base 10 mm sideways at 20 mm depth and holds it,
//! printing where the tip goes and where it points.
//!
//! Run: `cargo run --release -p needlers-core --example steering_authority` (`SCENE=file.toml`
//! or a packaged scene's name overrides the default scene).

use nalgebra::Vector3;
use needlers_core::control::ControlledInsertion;
use needlers_core::insertion::Insertion;
use needlers_core::scene::SceneConfig;

fn main() -> needlers_core::Result<()> {
    let config = match std::env::var("SCENE") {
        Ok(scene) => SceneConfig::from_name_or_path(&scene)?,
        Err(_) => SceneConfig::default_scene()?,
    };
    let end: Vector3<f64> = Vector3::new(0.0, 0.0, 0.11);
    let speed = config.controller.insertion_speed_m_s;
    let mut sim = ControlledInsertion::new(&config)?;
    let dt = sim.insertion().dt_s();
    let steps = (end.norm() / (speed * dt)).ceil() as usize;
    let mut next_report_m = 0.01;
    for k in 0..steps {
        let s = ((k + 1) as f64 * speed * dt).min(end.norm());
        let target = end * (s / end.norm());
        let (report, command) = sim.step_inverse(&target, None)?;
        if report.tip_position_m.z >= next_report_m {
            let j = command.sensitivities.tip_jacobian;
            println!(
                "depth {:5.1} mm  J_tip xx {:+.2e} xy {:+.2e} yy {:+.2e} zz {:+.2e}  J_dir xx {:+.3} yy {:+.3} 1/m  rows {}",
                1e3 * report.tip_position_m.z,
                j[(0, 0)],
                j[(0, 1)],
                j[(1, 1)],
                j[(2, 2)],
                command.sensitivities.tip_direction_jacobian[(0, 0)],
                command.sensitivities.tip_direction_jacobian[(1, 1)],
                command.sensitivities.active_rows
            );
            next_report_m += 0.01;
        }
    }
    hold_offset(&config)
}

/// Open loop: axial push at the insertion speed; from 20 mm depth the base also moves +x at the
/// speed limit until it is 10 mm off, then holds that offset.
fn hold_offset(config: &SceneConfig) -> needlers_core::Result<()> {
    let mut sim = Insertion::new(config.clone())?;
    let axial = config.controller.insertion_speed_m_s * sim.dt_s();
    let (offset_m, mut moved_m): (f64, f64) = (0.01, 0.0);
    println!("open loop: base shifted 10 mm along +x from 20 mm depth, then held");
    for k in 1..=900 {
        let tip = sim.tip_position_m();
        let dx = if tip.z > 0.02 {
            (offset_m - moved_m).min(sim.step_limit_m())
        } else {
            0.0
        };
        moved_m += dx;
        sim.step(&Vector3::new(dx, 0.0, axial))?;
        if k % 100 == 0 {
            let tip = sim.tip_position_m();
            println!(
                "step {k:4}  base offset {:5.2} mm  tip x {:+7.3} mm at depth {:6.2} mm  tip direction x {:+.4}",
                1e3 * moved_m,
                1e3 * tip.x,
                1e3 * tip.z,
                sim.needle().tip_direction().x
            );
        }
    }
    Ok(())
}
