//! Behaviour of the constraint-based needle-tissue interaction on small scenes.

use crate::insertion_support::{axial_step, push, small_config, small_scene};
use nalgebra::Vector3;
use needlers_core::insertion::Insertion;

/// Mean axial (z) displacement (m) of free tissue nodes whose rest distance to the z axis lies
/// in `[r0, r1)` and whose depth is in `[z0, z1]`.
fn mean_axial_drag(sim: &Insertion, r0: f64, r1: f64, z0: f64, z1: f64) -> f64 {
    let rest = sim.tissue().mesh().nodes();
    let now = sim.tissue().positions();
    let picked: Vec<f64> = rest
        .iter()
        .zip(now)
        .filter(|(p, _)| {
            let r = p.xy().norm();
            r >= r0 && r < r1 && p.z >= z0 && p.z <= z1
        })
        .map(|(p, x)| x.z - p.z)
        .collect();
    assert!(!picked.is_empty(), "no nodes in ring [{r0}, {r1})");
    picked.iter().sum::<f64>() / picked.len() as f64
}

#[test]
fn straight_axial_insertion_stays_on_axis_and_drags_tissue_along() {
    let mut sim = small_scene("");
    let reports = push(&mut sim, 200, axial_step());
    assert!(reports.last().unwrap().punctured);
    let worst_lateral = reports
        .iter()
        .map(|r| r.tip_position_m.xy().norm())
        .fold(0.0, f64::max);
    assert!(
        worst_lateral < 10e-6,
        "tip left the axis by {worst_lateral:e} m"
    );
    for r in &reports {
        assert!(
            r.max_bilateral_residual_m < 1e-7,
            "step {}: residual {:e}",
            r.step,
            r.max_bilateral_residual_m
        );
    }
    // Friction drags the tissue into the foam, less and less away from the path.
    let near = mean_axial_drag(&sim, 0.0, 0.001, 0.0, 0.02);
    let mid = mean_axial_drag(&sim, 0.015, 0.02, 0.0, 0.02);
    let far = mean_axial_drag(&sim, 0.03, 0.045, 0.0, 0.02);
    println!("axial drag near {near:e} mid {mid:e} far {far:e} m");
    assert!(
        near > mid && mid > far && far >= -1e-9,
        "near {near:e} mid {mid:e} far {far:e}"
    );
    assert!(near > 1e-6);
}

#[test]
fn coupling_points_every_spacing_move_with_the_tissue_and_stay_on_the_needle() {
    let mut sim = small_scene("");
    push(&mut sim, 150, axial_step());
    let points = sim.coupling_points();
    assert!(points.len() >= 4, "{} points", points.len());
    assert!(points[0].entry);
    for pair in points.windows(2) {
        let gap = pair[1].path_m - pair[0].path_m;
        assert!((gap - 0.003).abs() < 2e-4, "spacing {gap:e} m");
    }
    let tets = sim.tissue().mesh().tets();
    for c in points {
        let now = c.material.position(tets, sim.tissue().positions());
        let rest = c.material.position(tets, sim.tissue().mesh().nodes());
        assert!(
            (now - rest).norm() > 1e-7,
            "a coupling point did not move with the tissue"
        );
        let off = sim.needle().project(&now).unwrap().distance_m;
        assert!(off < 1e-6, "coupling point {off:e} m off the needle");
    }
}

/// Surface depression (m) under the tip at puncture, pushing slowly.
fn dimple_at_puncture(threshold_n: f64, max_steps: usize) -> Option<f64> {
    let mut sim = small_scene(&format!(
        "[interaction]\npuncture_force_n = {threshold_n}\n"
    ));
    let dq = Vector3::new(0.0, 0.0, 2e-5);
    for _ in 0..max_steps {
        let r = sim.step(&dq).unwrap();
        if r.punctured_this_step {
            return Some(r.tip_position_m.z);
        }
        assert!(r.contact_force_n <= threshold_n + 1e-12 || r.punctured);
    }
    None
}

#[test]
fn puncture_needs_the_threshold_and_the_surface_dimples_more_for_a_higher_one() {
    let low = dimple_at_puncture(0.1, 600).expect("punctures at 0.1 N");
    let high = dimple_at_puncture(0.3, 900).expect("punctures at 0.3 N");
    println!("dimple at puncture: {low:e} m (0.1 N), {high:e} m (0.3 N)");
    assert!(
        low > 0.0 && high > 1.5 * low,
        "dimples {low:e} and {high:e} m"
    );
    // Far above any force this push reaches: the surface only dimples.
    assert!(dimple_at_puncture(50.0, 300).is_none());
}

#[test]
fn lateral_base_motion_bends_the_needle_and_pushes_the_tissue_the_same_way() {
    let mut sim = small_scene("");
    push(&mut sim, 130, axial_step());
    let tip_before = sim.tip_position_m();
    let entry_before = sim.entry_point_m().unwrap();
    // Base swung towards +x about the RCM at constant distance (no pull-out): the needle pivots
    // and its inserted part pushes towards -x.
    let swing = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), -1e-3);
    let mut gap = 0.0;
    for _ in 0..40 {
        let b = sim.base_position_m();
        gap = sim.step(&(swing * b - b)).unwrap().interface_gap_m;
    }
    let tip_shift = sim.tip_position_m() - tip_before;
    let nodes = sim.needle().positions();
    let chord = (nodes[nodes.len() - 1] - nodes[0]).normalize();
    let mid = nodes[nodes.len() / 2];
    let bend = (mid - nodes[0]) - chord * chord.dot(&(mid - nodes[0]));
    println!("tip shift {tip_shift:?}, bend {:e} m", bend.norm());
    assert!(tip_shift.x < -1e-6, "tip moved {tip_shift:?}");
    assert!(bend.norm() > 1e-5, "the needle stayed straight");
    // The bent shaft crosses the surface displaced towards the base's motion and carries the
    // entry tissue with it (the tissue moves the way the needle pushes it).
    let entry_shift = sim.entry_point_m().unwrap() - entry_before;
    println!("entry point moved {entry_shift:?}");
    assert!(entry_shift.x > 1e-5, "entry moved {entry_shift:?}");
    // The entry's mesh point stays on the needle up to the interface's elastic stretch (the
    // compressed tissue next to the wall that the mesh does not resolve), itself well below the
    // needle's radius.
    let entry = sim.entry_point_m().unwrap();
    let on_needle = sim.needle().project(&entry).unwrap();
    println!(
        "entry {:e} m off the needle, largest interface gap {gap:e} m",
        on_needle.distance_m
    );
    assert!(
        on_needle.distance_m <= 1.05 * gap + 1e-7,
        "entry tissue {:e} m off the needle, interface gap {gap:e} m",
        on_needle.distance_m
    );
    assert!(gap < 0.5 * sim.config().needle.radius_m);
    assert!((sim.entry_point_m().unwrap() - entry_before).norm() < 1e-3);
}

#[test]
fn more_friction_drags_the_tissue_more() {
    let drag = |friction: f64| {
        let mut sim = small_scene(&format!(
            "[interaction]\nshaft_friction_force_n = {friction}\n"
        ));
        let reports = push(&mut sim, 150, axial_step());
        let force = reports.last().unwrap().shaft_axial_force_n;
        (mean_axial_drag(&sim, 0.0, 0.001, 0.0, 0.015), force)
    };
    let ((low, f_low), (high, f_high)) = (drag(0.002), drag(0.02));
    println!("drag {low:e} m at {f_low:e} N (2 mN) vs {high:e} m at {f_high:e} N (20 mN)");
    assert!(
        f_high > 3.0 * f_low,
        "shaft friction {f_low:e} vs {f_high:e} N"
    );
    // The tip's cutting force (0.15 N) drags the same nodes too, so the drag grows less.
    assert!(high > 1.2 * low, "{low:e} vs {high:e}");
}

#[test]
fn retraction_removes_coupling_points_and_the_tip_leaves() {
    let mut sim = small_scene("");
    push(&mut sim, 100, axial_step());
    let inserted = sim.coupling_points().len();
    assert!(inserted >= 3 && sim.punctured());
    let mut counts = Vec::new();
    for _ in 0..140 {
        let r = sim.step(&Vector3::new(0.0, 0.0, -1.5e-4)).unwrap();
        counts.push(r.coupling_points);
    }
    assert!(
        counts.windows(2).all(|w| w[1] <= w[0]),
        "points reappeared: {counts:?}"
    );
    assert_eq!(*counts.last().unwrap(), 0);
    assert!(!sim.punctured());
    assert!(
        sim.tip_position_m().z < 0.0,
        "tip still inside at z = {:e}",
        sim.tip_position_m().z
    );
}

#[test]
fn constraint_forces_balance_the_reactions_at_rest() {
    let config = small_config("");
    let mut sim = Insertion::new(config).unwrap();
    push(&mut sim, 120, axial_step());
    // Hold the base until the foam settles.
    push(&mut sim, 150, Vector3::zeros());
    let applied = sim.constraint_force_on_tissue_n();
    let forces = sim.tissue_internal_forces().unwrap();
    let reaction: Vector3<f64> = (0..forces.len())
        .filter(|&n| sim.tissue().is_fixed(n))
        .map(|n| forces[n])
        .sum();
    println!("applied {applied:?} N, support reaction {reaction:?} N");
    assert!(applied.norm() > 1e-3, "no load left to balance");
    assert!(
        (applied - reaction).norm() < 0.02 * applied.norm(),
        "{applied:?} vs {reaction:?}"
    );
}

#[test]
fn identical_inputs_give_bit_identical_outputs() {
    let run = || {
        let mut sim = small_scene("");
        let mut dq = Vector3::new(2e-5, -1e-5, 1.16e-4);
        for k in 0..80 {
            if k == 40 {
                dq.x = -3e-5;
            }
            sim.step(&dq).unwrap();
        }
        (
            sim.tissue().positions().to_vec(),
            sim.needle().positions().to_vec(),
        )
    };
    assert_eq!(run(), run());
}

#[test]
fn a_collapsing_foam_inverts_elements_and_runs_on_with_a_finite_state() {
    // A foam 3e6 times softer than the default: the needle crushes it. Inverted elements are
    // reported, not fatal, and the state stays finite.
    let mut sim = small_scene("[tissue]\nyoung_pa = 0.01\nrayleigh_stiffness = 0.0\n");
    let mut most_inverted = 0;
    for _ in 0..400 {
        let r = sim
            .step(&Vector3::new(0.0, 0.0, 2e-4))
            .unwrap_or_else(|e| panic!("{e}"));
        most_inverted = most_inverted.max(r.tissue_inverted_elements);
        let finite = sim
            .tissue()
            .positions()
            .iter()
            .all(|p| p.iter().all(|c| c.is_finite()));
        assert!(finite, "step {}: non-finite foam", sim.step_index());
    }
    println!("up to {most_inverted} inverted elements");
    assert_eq!(sim.step_index(), 400);
    assert!(most_inverted > 0);
}

#[test]
fn commands_beyond_the_speed_limit_are_rejected() {
    let mut sim = small_scene("");
    let err = sim.step(&Vector3::new(0.0, 0.0, 1e-3)).unwrap_err();
    assert!(err.to_string().contains("base_displacement_m[2]"), "{err}");
    let err = sim.step(&Vector3::new(f64::NAN, 0.0, 0.0)).unwrap_err();
    assert!(err.to_string().contains("base_displacement_m[0]"), "{err}");
    assert_eq!(sim.step_index(), 0);
}

#[test]
fn a_command_that_takes_the_base_below_the_foams_top_face_stops_and_keeps_the_state() {
    // A 12 mm needle pushed straight down at the speed limit (1 mm per step): its base reaches the
    // top face (z = 0) after about 12 steps, and the step that would take it further is refused.
    let mut sim = small_scene(
        "[needle]\nlength_m = 0.012\nelements = 6\n[controller]\nrobot_speed_limit_m_s = 0.1\n",
    );
    let dq = Vector3::new(0.0, 0.0, sim.step_limit_m());
    for k in 0..40 {
        let before = (sim.base_position_m(), sim.tip_position_m());
        match sim.step(&dq) {
            Ok(_) => assert!(
                sim.base_position_m().z <= 0.0,
                "step {k}: base below the top face"
            ),
            Err(err) => {
                let message = err.to_string();
                assert!(
                    matches!(err, needlers_core::NeedlersError::Diverged(_)),
                    "{message}"
                );
                assert!(message.contains(&format!("step {k}:")), "{message}");
                assert!(message.contains("below the foam's top face"), "{message}");
                assert!(before.0.z + dq.z > 0.0 && before.0.z <= 0.0, "{message}");
                assert!(k >= 10, "refused too early, at step {k}: {message}");
                // Nothing moved: the refused step left the committed state as it was.
                assert_eq!(sim.step_index(), k);
                assert_eq!((sim.base_position_m(), sim.tip_position_m()), before);
                return;
            }
        }
    }
    panic!("the base went below the foam's top face without an error");
}
