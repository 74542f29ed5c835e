//! `ControlledInsertion`: one linearisation point whoever commands the step, and the split step
//! (command, then a step with any translation) equal to the whole one.

use nalgebra::Vector3;
use needlers_core::control::ControlledInsertion;

use crate::insertion_support::small_config;

/// Targets along a shallow straight path, one per step.
fn target(k: usize) -> Vector3<f64> {
    Vector3::new(0.002, -0.001, 0.02) * ((k + 1) as f64 / 40.0)
}

#[test]
fn a_split_step_equals_the_whole_one_and_the_next_is_linearised_about_what_was_applied() {
    let config = small_config("");
    let mut whole = ControlledInsertion::new(&config).unwrap();
    let mut split = ControlledInsertion::new(&config).unwrap();
    for k in 0..30 {
        let (report, command) = whole.step_inverse(&target(k), None).unwrap();
        let label = split.inverse_command(&target(k), None).unwrap();
        assert_eq!(label.displacement_m, command.displacement_m, "step {k}");
        let split_report = split.step_command(&label.displacement_m).unwrap();
        assert_eq!(
            split_report.tip_position_m, report.tip_position_m,
            "step {k}"
        );
        assert_eq!(whole.last_command_m(), command.displacement_m);
    }
    // A step finished with another translation than the label (as a learned controller's is):
    // the next step is linearised about the translation applied, not the label.
    let label = split.inverse_command(&target(30), None).unwrap();
    let applied = label.displacement_m * 0.5 + Vector3::new(1e-5, 0.0, 0.0);
    split.step_command(&applied).unwrap();
    assert_eq!(split.last_command_m(), applied);
    let next = split.inverse_command(&target(31), None).unwrap();
    assert_eq!(next.sensitivities.nominal_dq_m, applied);
}
