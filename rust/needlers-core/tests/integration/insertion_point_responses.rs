//! The tissue's responses at the constraint points, kept between factorisations, against solving
//! them again at every step: an inverse-controlled insertion toward a grid corner, then a
//! retraction that drops the coupling points, give the same steps up to round-off.

use nalgebra::Vector3;
use needlers_core::control::ControlledInsertion;
use needlers_core::scene::SceneConfig;

/// Steps of the controlled insertion (puncture, then about 30 mm of cutting) and of the
/// retraction that follows.
const INSERT_STEPS: usize = 280;
const RETRACT_STEPS: usize = 60;

/// Agreement required at every step: tip position (m) and the lateral shaft force (N, relative).
const TIP_TOLERANCE_M: f64 = 1e-10;
const FORCE_TOLERANCE: f64 = 1e-7;

struct Trace {
    tips: Vec<Vector3<f64>>,
    shaft_lateral_n: Vec<f64>,
    refactorized: usize,
    most_points: usize,
    last_points: usize,
}

/// Coupling points closer than the scene's 3 mm, so that more points are live at once than the
/// responses' first allocation holds (16) and their storage grows during the run.
const COUPLING_SPACING_M: f64 = 0.0015;

fn run(keep: bool) -> Trace {
    let mut config = SceneConfig::packaged("thin-needle").unwrap();
    config.interaction.coupling_spacing_m = COUPLING_SPACING_M;
    let mut sim = ControlledInsertion::new(&config).unwrap();
    sim.insertion_mut().set_keep_point_responses(keep);
    let end = Vector3::new(0.021, 0.009, 0.11);
    sim.insertion_mut().align_needle(&end).unwrap();
    let v = config.controller.insertion_speed_m_s * sim.insertion().dt_s();
    let along = |s: f64| end * (s / end.norm());
    let mut trace = Trace {
        tips: Vec::new(),
        shaft_lateral_n: Vec::new(),
        refactorized: 0,
        most_points: 0,
        last_points: 0,
    };
    for k in 0..INSERT_STEPS + RETRACT_STEPS {
        let report = if k < INSERT_STEPS {
            let s = (k + 1) as f64 * v;
            let ahead = along(s + sim.inverse().lookahead_m());
            sim.step_inverse(&along(s), Some(&ahead)).unwrap().0
        } else {
            sim.insertion_mut()
                .step(&Vector3::new(0.0, 0.0, -2e-4))
                .unwrap()
        };
        trace.tips.push(report.tip_position_m);
        trace.shaft_lateral_n.push(report.shaft_lateral_force_n);
        trace.refactorized += usize::from(report.tissue_refactorized);
        trace.most_points = trace.most_points.max(report.coupling_points);
        trace.last_points = report.coupling_points;
    }
    trace
}

#[test]
fn kept_point_responses_give_the_steps_of_solving_every_step() {
    let kept = run(true);
    let fresh = run(false);
    let steps = INSERT_STEPS + RETRACT_STEPS;
    // The kept path is exercised: most steps keep the factorisation, points come and go.
    assert!(
        kept.refactorized > 1 && kept.refactorized < steps / 2,
        "{} of {steps} steps refactorised",
        kept.refactorized
    );
    assert!(
        kept.most_points >= 8,
        "{} coupling points",
        kept.most_points
    );
    assert!(
        kept.last_points < kept.most_points,
        "the retraction dropped no point"
    );
    for k in 0..steps {
        let d = (kept.tips[k] - fresh.tips[k]).norm();
        assert!(d <= TIP_TOLERANCE_M, "step {k}: tips differ by {d:e} m");
        let (a, b) = (kept.shaft_lateral_n[k], fresh.shaft_lateral_n[k]);
        assert!(
            (a - b).abs() <= FORCE_TOLERANCE * a.abs().max(b.abs()).max(1e-6),
            "step {k}: lateral shaft force {a:e} vs {b:e} N"
        );
    }
    let depth = kept.tips[INSERT_STEPS - 1].z;
    assert!(depth > 0.025, "the insertion reached {depth} m");
}
