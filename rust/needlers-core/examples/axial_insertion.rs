//! Straight axial insertion on the default scene: prints the tip path, forces and step times.
//!
//! Run: `cargo run --release -p needlers-core --example axial_insertion -- [steps]`.

use nalgebra::Vector3;
use needlers_core::insertion::Insertion;
use needlers_core::scene::SceneConfig;

fn main() -> needlers_core::Result<()> {
    let steps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(400);
    let mut sim = Insertion::new(SceneConfig::default_scene()?)?;
    let dq = Vector3::new(0.0, 0.0, 0.000116);
    for k in 0..steps {
        let r = sim.step(&dq)?;
        if k % 20 == 0 || r.punctured_this_step {
            println!(
                "step {:4} tip z {:8.3} mm lat {:8.3} um punct {} cp {:2} rows {:3} contact {:.3} N tip ax {:.3} N shaft {:.4} N res {:.1e} m it {:4} t {:.2} ms (fact {:.2} comp {:.2} solve {:.2})",
                r.step,
                1e3 * r.tip_position_m.z,
                1e6 * r.tip_position_m.xy().norm(),
                r.punctured,
                r.coupling_points,
                r.rows,
                r.contact_force_n,
                r.tip_axial_force_n,
                r.shaft_axial_force_n,
                r.max_bilateral_residual_m,
                r.solver_iterations,
                1e3 * r.timings.total_s(),
                1e3 * r.timings.factorization_s,
                1e3 * r.timings.compliance_s,
                1e3 * r.timings.constraint_solve_s,
            );
        }
    }
    Ok(())
}
