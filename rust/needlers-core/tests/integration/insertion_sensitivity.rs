//! The controller's sensitivities against central finite differences of full steps, and the
//! controller's invariants (RCM, speed limit, KKT) along a controlled insertion.

use crate::insertion_support::{small_config, small_scene};
use nalgebra::{Matrix3, Vector3};
use needlers_core::control::InverseController;
use needlers_core::insertion::Insertion;

/// The needle's centreline where it passes the entry point (m, world): the entry's wall.
fn entry_wall(sim: &Insertion) -> Vector3<f64> {
    let entry = sim.entry_point_m().unwrap();
    let p = sim.needle().project(&entry).unwrap();
    sim.needle()
        .centreline_point(p.element, p.s)
        .unwrap()
        .position
}

fn replay(commands: &[Vector3<f64>]) -> Insertion {
    let mut sim = small_scene("");
    for c in commands {
        sim.step(c).unwrap();
    }
    sim
}

/// The tip Jacobian must match to 2 % of its largest entry; the entry Jacobian's frame is
/// internal, so each column's lateral magnitude (perpendicular to the needle at the entry) is
/// compared, to 5 %. The entry gap is the needle wall's (the centreline where it passes the
/// entry point), not the tissue point's, which lags it by the interface's stretch.
#[test]
fn sensitivities_match_finite_differences_of_full_steps() {
    // Inserted 10 mm with a slight lateral drift: a smooth regime (tip cutting, shaft sliding).
    let commands: Vec<Vector3<f64>> = (0..110)
        .map(|k| Vector3::new(if k > 40 { -3e-5 } else { 0.0 }, 1e-5, 1.16e-4))
        .collect();
    let nominal = Vector3::new(-3e-5, 1e-5, 1.16e-4);
    let mut sim = replay(&commands);
    assert!(sim.punctured());
    sim.begin_step_with(&nominal).unwrap();
    let s = sim.sensitivities().unwrap();
    let eps = 2e-6;
    let mut tip_fd = Matrix3::zeros();
    let mut entry_fd = [Vector3::zeros(); 3];
    let mut direction_fd = Matrix3::zeros();
    for i in 0..3 {
        let mut tips = [Vector3::zeros(); 2];
        let mut entries = [Vector3::zeros(); 2];
        let mut directions = [Vector3::zeros(); 2];
        for (j, sign) in [1.0, -1.0].into_iter().enumerate() {
            let mut sim = replay(&commands);
            let r = sim.step(&(nominal + Vector3::ith(i, sign * eps))).unwrap();
            tips[j] = r.tip_position_m;
            entries[j] = entry_wall(&sim);
            directions[j] = sim.needle().tip_direction().into_inner();
        }
        direction_fd.set_column(i, &((directions[0] - directions[1]) / (2.0 * eps)));
        tip_fd.set_column(i, &((tips[0] - tips[1]) / (2.0 * eps)));
        entry_fd[i] = (entries[0] - entries[1]) / (2.0 * eps);
    }
    println!(
        "J_tip {:.6} finite differences {:.6}",
        s.tip_jacobian, tip_fd
    );
    let scale = tip_fd.amax();
    let err = (s.tip_jacobian - tip_fd).amax();
    assert!(
        err < 0.02 * scale,
        "J_tip differs by {err:e} (scale {scale:e})"
    );
    // The tip direction's Jacobian (1/m), to 2 % of its largest entry.
    println!(
        "J_dir {:.6} finite differences {:.6}",
        s.tip_direction_jacobian, direction_fd
    );
    let scale = direction_fd.amax();
    let err = (s.tip_direction_jacobian - direction_fd).amax();
    assert!(
        err < 0.02 * scale,
        "J_dir differs by {err:e} (scale {scale:e})"
    );
    // The entry rows: each column's lateral entry displacement has the analytic magnitude, to 5 %
    // of the largest column. The axial column's lateral response is a few % of the lateral ones
    // and carries the needle's slide through the entry over the step (the wall is read where the
    // needle passes the entry point, the rows hold fixed points of the needle), so it is held to
    // the same absolute bound, not to 5 % of itself.
    let lateral_fd: Vec<f64> = (0..3)
        .map(|i| {
            let entry = sim.entry_point_m().unwrap();
            let p = sim.needle().project(&entry).unwrap();
            let d = sim
                .needle()
                .centreline_point(p.element, p.s)
                .unwrap()
                .tangent
                .into_inner();
            let v = entry_fd[i];
            (v - d * d.dot(&v)).norm()
        })
        .collect();
    let scale = lateral_fd.iter().copied().fold(1e-3, f64::max);
    for (i, &fd_lateral) in lateral_fd.iter().enumerate() {
        let analytic = Vector3::new(s.entry_jacobian[(0, i)], s.entry_jacobian[(1, i)], 0.0).norm();
        println!("J_ent column {i}: analytic {analytic:e}, finite differences {fd_lateral:e}");
        assert!(
            (analytic - fd_lateral).abs() < 0.05 * scale,
            "column {i}: {analytic:e} vs {fd_lateral:e} (scale {scale:e})"
        );
    }
    // The prediction at the nominal command is the step's actual result.
    let mut sim_nominal = replay(&commands);
    let r = sim_nominal.step(&nominal).unwrap();
    assert!((r.tip_position_m - s.predicted_tip_m).norm() < 1e-9);
    let direction = sim_nominal.needle().tip_direction().into_inner();
    assert!((direction - s.predicted_tip_direction).norm() < 1e-9);
    // The predicted entry gap is the wall's lateral displacement from the entry's rest point.
    let d = sim_nominal.needle().tip_direction().into_inner();
    let moved = entry_wall(&sim_nominal) - sim_nominal.entry_rest_point_m().unwrap();
    let lateral = (moved - d * d.dot(&moved)).norm();
    let tissue_moved =
        sim_nominal.entry_point_m().unwrap() - sim_nominal.entry_rest_point_m().unwrap();
    let tissue_lateral = (tissue_moved - d * d.dot(&tissue_moved)).norm();
    println!(
        "entry gap: predicted {:e}, wall {lateral:e}, tissue point {tissue_lateral:e}",
        s.entry_gap_m.norm()
    );
    assert!(
        (s.entry_gap_m.norm() - lateral).abs() < 0.02 * lateral,
        "entry gap {:e} vs the wall's {lateral:e}",
        s.entry_gap_m.norm()
    );
}

#[test]
fn controlled_insertion_keeps_the_rcm_the_speed_limit_and_the_kkt_conditions() {
    let config = small_config("");
    let mut sim = Insertion::new(config.clone()).unwrap();
    let mut controller = InverseController::new(&config).unwrap();
    let end = Vector3::new(0.004, -0.002, 0.03);
    sim.align_needle(&end).unwrap();
    let limit = sim.step_limit_m();
    let speed = config.controller.insertion_speed_m_s;
    let mut worst_rcm = 0.0_f64;
    let mut worst_kkt = 0.0_f64;
    let steps = (end.norm() / (speed * sim.dt_s())).ceil() as usize;
    let mut errors = Vec::new();
    // Each step is linearised about the previous command, as a controlled insertion does.
    let mut last_command = Vector3::zeros();
    for k in 0..steps {
        let s = ((k + 1) as f64 * speed * sim.dt_s()).min(end.norm());
        let target = end * (s / end.norm());
        sim.begin_step_with(&last_command).unwrap();
        let ahead = end * ((s + controller.lookahead_m()) / end.norm());
        let c = controller
            .command_along(&mut sim, &target, Some(&ahead))
            .unwrap();
        let input = controller.qp_input(&c.sensitivities, &target, Some(&ahead));
        assert!(input.lookahead_jacobian.amax() > 0.0);
        worst_kkt = worst_kkt.max(controller.qp().kkt_residual(&input, &c.displacement_m));
        let r = sim.finish_step(&c.displacement_m).unwrap();
        last_command = c.displacement_m;
        assert!(
            c.displacement_m.amax() <= limit + 1e-12,
            "step {k}: command {:?}",
            c.displacement_m
        );
        let axis = r.base_orientation * Vector3::z();
        let to_rcm = -r.base_position_m;
        worst_rcm = worst_rcm.max((to_rcm - axis * axis.dot(&to_rcm)).norm());
        if r.punctured {
            errors.push((r.tip_position_m - target).norm());
        }
    }
    let rmse = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    println!("RCM {worst_rcm:e} m, KKT {worst_kkt:e}, tip RMSE {rmse:e} m");
    assert!(worst_rcm < 1e-6);
    assert!(worst_kkt < 1e-6, "KKT residual {worst_kkt:e}");
    assert!(rmse < 2e-4, "tip RMSE {rmse:e} m on a short straight path");
}
