//! Scripted base motion on a scene: insert along +z, then translate the base sideways, then hold.
//! Prints progress every five steps (and on every step with inverted foam elements) and the largest
//! foam node displacement.
//!
//! Run: `cargo run --release -p needlers-core --example sideways_push -- [depth_mm side_mm
//! side_steps hold_steps]` with `SCENE=file.toml` or a packaged scene's name (default: the built-in scene).

use nalgebra::Vector3;
use needlers_core::insertion::Insertion;
use needlers_core::scene::SceneConfig;

fn main() -> needlers_core::Result<()> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|s| s.parse().ok())
        .collect();
    let arg = |i: usize, d: f64| args.get(i).copied().unwrap_or(d);
    let (depth_m, side_m) = (arg(0, 10.0) * 1e-3, arg(1, 8.0) * 1e-3);
    let (side_steps, hold_steps) = (arg(2, 10.0) as usize, arg(3, 20.0) as usize);
    let config = match std::env::var("SCENE") {
        Ok(scene) => SceneConfig::from_name_or_path(&scene)?,
        Err(_) => SceneConfig::default_scene()?,
    };
    let mut sim = Insertion::new(config)?;
    let axial = 0.5 * sim.step_limit_m();
    let insert_steps = ((depth_m + 0.0005) / axial).ceil() as usize;
    let side = Vector3::new(side_m / side_steps as f64, 0.0, 0.0);
    let mut plan = vec![Vector3::new(0.0, 0.0, axial); insert_steps];
    plan.extend(std::iter::repeat_n(side, side_steps));
    plan.extend(std::iter::repeat_n(Vector3::zeros(), hold_steps));
    let mut largest = 0.0_f64;
    for (k, dq) in plan.iter().enumerate() {
        match sim.step(dq) {
            Ok(r) => {
                let t = sim.tissue();
                let u = t
                    .positions()
                    .iter()
                    .zip(t.mesh().nodes())
                    .map(|(x, p)| (x - p).norm())
                    .fold(0.0, f64::max);
                largest = largest.max(u);
                let inverted = r.tissue_inverted_elements;
                if k % 5 == 0 || inverted > 0 {
                    println!(
                        "step {k}: tip {:.2?} mm, largest |u| {:.2} mm, inverted {inverted}",
                        (r.tip_position_m * 1e3).as_slice(),
                        u * 1e3
                    );
                }
            }
            Err(e) => {
                println!("stopped at step {k} of {}: {e}", plan.len());
                println!("largest |u| {:.2} mm", largest * 1e3);
                return Ok(());
            }
        }
    }
    println!(
        "completed {} steps, largest |u| {:.2} mm",
        plan.len(),
        largest * 1e3
    );
    Ok(())
}
