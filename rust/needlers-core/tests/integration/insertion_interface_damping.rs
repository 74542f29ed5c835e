//! The interface compliance is damped like the foam it stands for (a Kelvin-Voigt interface with
//! the tissue's Rayleigh stiffness coefficient): at rest it is the static compliance whatever the
//! damping, and within a step it scales like the mesh's own compliance, so the controller's
//! one-step sensitivity to the base converges with the mesh.

use nalgebra::Vector3;
use needlers_core::insertion::{Insertion, StepReport};
use needlers_core::scene::SceneConfig;

fn scene(cells: [usize; 3], rayleigh_stiffness_s: f64) -> Insertion {
    let mut config = SceneConfig::packaged("thin-needle").unwrap();
    config.tissue.cells = cells;
    config.tissue.rayleigh_stiffness = rayleigh_stiffness_s;
    Insertion::new(config).unwrap()
}

fn push_to(sim: &mut Insertion, depth_m: f64) -> f64 {
    let step = sim.config().controller.insertion_speed_m_s * sim.dt_s();
    while sim.tip_position_m().z < depth_m {
        sim.step(&Vector3::new(0.0, 0.0, step)).unwrap();
    }
    step
}

/// Push to 40 mm, move the base 2 mm along +x, hold it for `hold` steps. Returns the tip's
/// displacement over the pivot (m) and the last report.
fn settled_pivot(rayleigh_stiffness_s: f64, hold: usize) -> (Vector3<f64>, StepReport) {
    let mut sim = scene([6, 6, 8], rayleigh_stiffness_s);
    let step = push_to(&mut sim, 0.04);
    let before = sim.tip_position_m();
    let moves = (0.002 / step).ceil() as usize;
    for _ in 0..moves {
        sim.step(&Vector3::new(0.002 / moves as f64, 0.0, 0.0))
            .unwrap();
    }
    let mut last = None;
    for _ in 0..hold {
        last = Some(sim.step(&Vector3::zeros()).unwrap());
    }
    (sim.tip_position_m() - before, last.unwrap())
}

/// With ten times the default damping the settled pivot is the undamped one (measured 0.8 %
/// apart on the tip, 1.4 % on the interface gap): the interface carries its stretch from step to
/// step and relaxes to the static `c lambda`. Scaling the compliance by `h / (h + r_K)` without
/// that memory would leave it 11 times too stiff at rest.
#[test]
fn the_interface_relaxes_to_its_static_compliance_whatever_the_damping() {
    let (undamped, r0) = settled_pivot(0.0, 150);
    let (damped, r1) = settled_pivot(0.1, 150);
    println!(
        "tip {:.3} / {:.3} um, interface gap {:.3} / {:.3} um, lateral {:.5} / {:.5} N",
        undamped.x * 1e6,
        damped.x * 1e6,
        r0.interface_gap_m * 1e6,
        r1.interface_gap_m * 1e6,
        r0.shaft_lateral_force_n,
        r1.shaft_lateral_force_n
    );
    assert!(undamped.x < 0.0);
    assert!(
        (damped.x / undamped.x - 1.0).abs() < 0.01,
        "tip {:e} vs {:e} m",
        damped.x,
        undamped.x
    );
    assert!(
        (r1.interface_gap_m / r0.interface_gap_m - 1.0).abs() < 0.02,
        "gap {:e} vs {:e} m",
        r1.interface_gap_m,
        r0.interface_gap_m
    );
}

/// The lateral one-step sensitivity of the tip to the base, `J_tip[x, x]`, after a 60 mm push,
/// on 8 x 8 x 12 and 12 x 12 x 18 cells, averaged over the steps of one coupling spacing (a point
/// is added every spacing). Measured 1.5 % apart; with the undamped interface compliance in the
/// damped step they were 4.8 % apart, and the gap grew with every refinement (`needlers
/// convergence`, docs/physics.md).
#[test]
fn the_one_step_tip_sensitivity_converges_with_the_mesh() {
    let jacobian = |cells: [usize; 3]| {
        let mut sim = scene(
            cells,
            SceneConfig::packaged("thin-needle")
                .unwrap()
                .tissue
                .rayleigh_stiffness,
        );
        let step = push_to(&mut sim, 0.06);
        let spacing = sim.config().interaction.coupling_spacing_m;
        let samples = (spacing / step).round() as usize;
        let mut sum = 0.0;
        for _ in 0..samples {
            let dq = Vector3::new(0.0, 0.0, step);
            sim.begin_step_with(&dq).unwrap();
            sum += sim.sensitivities().unwrap().tip_jacobian[(0, 0)];
            sim.step(&dq).unwrap();
        }
        sum / samples as f64
    };
    let (coarse, fine) = (jacobian([8, 8, 12]), jacobian([12, 12, 18]));
    println!("J_tip xx {coarse:.5} / {fine:.5}");
    assert!(coarse < 0.0 && fine < 0.0);
    assert!(
        (coarse / fine - 1.0).abs() < 0.03,
        "J_tip xx {coarse} vs {fine}"
    );
}
