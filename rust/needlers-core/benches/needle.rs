//! Needle timings: static solve under a small tip load and one backward-Euler step, for several
//! discretisations. Prints the median wall time in milliseconds.

use std::time::Instant;

use nalgebra::Vector3;
use needlers_core::needle::{Needle, NeedleParams, NodalLoads};

fn median_ms(mut samples: Vec<f64>) -> f64 {
    samples.sort_by(f64::total_cmp);
    samples[samples.len() / 2]
}

fn main() -> needlers_core::Result<()> {
    println!("elements  static_ms  step_ms");
    for elements in [10, 20, 50, 100, 200] {
        let params = NeedleParams {
            elements,
            ..NeedleParams::default()
        };
        let fresh = Needle::new(params)?;
        let force = Vector3::new(0.01, 0.0, 0.0);
        let mut statics = Vec::new();
        for _ in 0..21 {
            let mut n = fresh.clone();
            let t = Instant::now();
            n.solve_static_tip(force, 50, 1e-9)?;
            statics.push(t.elapsed().as_secs_f64() * 1e3);
        }
        let loads = NodalLoads::tip_force(fresh.node_count(), force);
        let mut n = fresh.clone();
        let mut steps = Vec::new();
        for _ in 0..101 {
            let t = Instant::now();
            n.step(0.01, &loads)?;
            steps.push(t.elapsed().as_secs_f64() * 1e3);
        }
        println!(
            "{elements:>8}  {:>9.4}  {:>7.4}",
            median_ms(statics),
            median_ms(steps)
        );
    }
    Ok(())
}
