//! Probe of the coupling: push to DEPTH_MM, pivot the base LATERAL_MM along +x, print the tip
//! deflection and the forces. Env: SCENE (toml path), CELLS ("8,8,12"), SPACING_MM.
use nalgebra::Vector3;
use needlers_core::insertion::Insertion;
use needlers_core::scene::SceneConfig;

fn main() -> needlers_core::Result<()> {
    let mut config = match std::env::var("SCENE") {
        Ok(scene) => SceneConfig::from_name_or_path(&scene)?,
        Err(_) => SceneConfig::default_scene()?,
    };
    if let Ok(c) = std::env::var("CELLS") {
        let v: Vec<usize> = c.split(',').map(|s| s.trim().parse().unwrap()).collect();
        config.tissue.cells = [v[0], v[1], v[2]];
    }
    if let Ok(s) = std::env::var("SPACING_MM") {
        config.interaction.coupling_spacing_m = s.parse::<f64>().unwrap() * 1e-3;
    }
    let depth = std::env::var("DEPTH_MM").map_or(60.0, |s| s.parse().unwrap()) * 1e-3;
    let lateral = std::env::var("LATERAL_MM").map_or(3.0, |s| s.parse().unwrap()) * 1e-3;
    let mut sim = Insertion::new(config.clone())?;
    let step = config.controller.insertion_speed_m_s * sim.dt_s();
    let t0 = std::time::Instant::now();
    while sim.tip_position_m().z < depth {
        sim.step(&Vector3::new(0.0, 0.0, step))?;
    }
    let before = sim.tip_position_m();
    let pivots = (lateral / step).ceil() as usize;
    let mut last = None;
    for _ in 0..pivots {
        last = Some(sim.step(&Vector3::new(lateral / pivots as f64, 0.0, 0.0))?);
    }
    // Let it settle with the base held.
    for _ in 0..50 {
        last = Some(sim.step(&Vector3::zeros())?);
    }
    let r = last.unwrap();
    let after = sim.tip_position_m();
    let on_tissue = sim.constraint_force_on_tissue_n();
    println!(
        "cells {:?} spacing {:.1} mm depth {:.1} mm: tip dx {:+.2} um dz {:+.2} um; shaft lateral sum {:.4} N, tip lateral {:.4} N, tip axial {:.4} N, points {}, net on tissue ({:+.4}, {:+.4}, {:+.4}) N, steps {} in {:.1} s",
        config.tissue.cells,
        config.interaction.coupling_spacing_m * 1e3,
        before.z * 1e3,
        (after.x - before.x) * 1e6,
        (after.z - before.z) * 1e6,
        r.shaft_lateral_force_n,
        r.tip_lateral_force_n,
        r.tip_axial_force_n,
        r.coupling_points,
        on_tissue.x,
        on_tissue.y,
        on_tissue.z,
        sim.step_index(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
