//! Compares the tip and entry sensitivities with central finite differences of full steps.
//!
//! Run: `cargo run --release -p needlers-core --example sensitivity_check -- [steps]`.

use nalgebra::Vector3;
use needlers_core::insertion::Insertion;
use needlers_core::scene::SceneConfig;

fn replay(config: &SceneConfig, commands: &[Vector3<f64>]) -> needlers_core::Result<Insertion> {
    let mut sim = Insertion::new(config.clone())?;
    for c in commands {
        sim.step(c)?;
    }
    Ok(sim)
}

fn main() -> needlers_core::Result<()> {
    let steps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(80);
    let config = SceneConfig::default_scene()?;
    let commands: Vec<Vector3<f64>> = (0..steps)
        .map(|k| Vector3::new(if k > 30 { -4e-5 } else { 0.0 }, 0.0, 1.16e-4))
        .collect();
    let nominal = Vector3::new(-4e-5, 1e-5, 1.16e-4);
    let mut sim = replay(&config, &commands)?;
    println!(
        "tip {:?} punctured {}",
        sim.tip_position_m(),
        sim.punctured()
    );
    sim.begin_step_with(&nominal)?;
    let s = sim.sensitivities()?;
    println!("J_tip analytic {:.5}", s.tip_jacobian);
    println!("J_ent analytic {:.5}", s.entry_jacobian);
    let eps = 2e-6;
    let mut fd = nalgebra::Matrix3::zeros();
    for i in 0..3 {
        let mut tips = [Vector3::zeros(); 2];
        for (j, sign) in [1.0, -1.0].iter().enumerate() {
            let mut sim = replay(&config, &commands)?;
            let r = sim.step(&(nominal + Vector3::ith(i, sign * eps)))?;
            tips[j] = r.tip_position_m;
        }
        fd.set_column(i, &((tips[0] - tips[1]) / (2.0 * eps)));
    }
    println!("J_tip finite differences {fd:.5}");
    let mut sim = replay(&config, &commands)?;
    let r = sim.step(&nominal)?;
    println!(
        "predicted tip {:?} actual {:?}",
        s.predicted_tip_m, r.tip_position_m
    );
    Ok(())
}
