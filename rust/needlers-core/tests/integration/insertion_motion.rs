//! The foam's fixed faces under a prescribed motion (`[tissue.motion]`) in a whole insertion, and
//! targets carried by the foam (material points located in the rest mesh).

use nalgebra::Vector3;
use needlers_core::insertion::Insertion;
use needlers_core::scene::SceneConfig;

use super::insertion_support::{axial_step, push, small_config, small_scene};

const SINE: &str = "[tissue.motion]\nkind = \"sine\"\namplitude_m = [0.005, 0.0, 0.002]\n\
                    frequency_hz = 0.25\nphase_rad = 0.3\n";

fn sine_displacement(t: f64) -> Vector3<f64> {
    let p = |t: f64| Vector3::new(0.005, 0.0, 0.002) * (0.5 * std::f64::consts::PI * t + 0.3).sin();
    p(t) - p(0.0)
}

fn fixed_nodes(sim: &Insertion) -> Vec<usize> {
    (0..sim.tissue().mesh().node_count())
        .filter(|&n| sim.tissue().is_fixed(n))
        .collect()
}

#[test]
fn a_scripted_insertion_under_a_breathing_motion_stays_finite_and_follows_the_supports() {
    let mut sim = small_scene(SINE);
    let fixed = fixed_nodes(&sim);
    let rest = sim.tissue().mesh().nodes().to_vec();
    let mut largest_relative: f64 = 0.0;
    for k in 1..=300 {
        let report = sim.step(&axial_step()).expect("step under motion");
        let d = sine_displacement(k as f64 * sim.dt_s());
        assert!((sim.support_displacement_m(sim.time_s()) - d).norm() < 1e-15);
        for &n in &fixed {
            assert!(
                (sim.tissue().positions()[n] - rest[n] - d).norm() < 1e-12,
                "step {k}"
            );
        }
        assert!(report.tip_position_m.iter().all(|c| c.is_finite()));
        // Bounded: no node strays more than 2 mm from where the rigidly moved block puts it (0.28 mm
        // measured: the needle's own push on the foam).
        for (x, x0) in sim.tissue().positions().iter().zip(&rest) {
            largest_relative = largest_relative.max((x - x0 - d).norm());
        }
    }
    assert!(sim.punctured());
    assert!(largest_relative < 0.002, "{largest_relative} m");
    // The foam carries the entry point with it: its lateral (x) displacement is most of the
    // supports' (the needle, held at the fixed remote centre of motion, holds it back a little).
    let d = sine_displacement(sim.time_s());
    let entry = sim.entry_point_m().unwrap() - sim.entry_rest_point_m().unwrap();
    println!("supports {d:?} m, entry point {entry:?} m, largest departure {largest_relative} m");
    let share = entry.x / d.x;
    assert!(
        d.x.abs() > 1e-3 && share > 0.5 && share < 1.1,
        "{entry:?} vs {d:?}"
    );
}

#[test]
fn a_motion_of_zero_amplitude_is_bit_identical_to_no_motion() {
    let run = |extra: &str| {
        let mut sim = small_scene(extra);
        push(&mut sim, 60, axial_step() + Vector3::new(2e-5, 0.0, 0.0));
        (
            sim.tissue().positions().to_vec(),
            sim.needle().positions().to_vec(),
        )
    };
    let zero = "[tissue.motion]\nkind = \"sine\"\namplitude_m = [0.0, 0.0, 0.0]\nfrequency_hz = 0.25\nphase_rad = 0.0\n";
    assert_eq!(run(""), run(zero));
}

#[test]
fn a_recorded_motion_matches_the_sine_it_samples() {
    let dir = std::env::temp_dir().join(format!("needlers-motion-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("sine.csv");
    let p = |t: f64| Vector3::new(0.005, 0.0, 0.002) * (0.5 * std::f64::consts::PI * t + 0.3).sin();
    let mut text = String::from("t_s,x_m,y_m,z_m\n");
    for i in 0..=400 {
        let t = i as f64 * 0.005;
        let q = p(t);
        text += &format!("{t},{},{},{}\n", q.x, q.y, q.z);
    }
    std::fs::write(&csv, text).unwrap();
    let recorded = format!(
        "[tissue.motion]\nkind = \"recorded\"\nrecording_csv = {:?}\n",
        csv.display().to_string()
    );
    let mut a = small_scene(SINE);
    let mut b = small_scene(&recorded);
    push(&mut a, 100, axial_step());
    push(&mut b, 100, axial_step());
    // Samples every 5 ms, linear between them: within A w^2 dt^2 / 8 = 4e-8 m of the sine at
    // the step times, which coincide with samples here (1e-15 then).
    let gap = a
        .tissue()
        .positions()
        .iter()
        .zip(b.tissue().positions())
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max);
    assert!(gap < 1e-9, "{gap} m");
    // After the recording's last sample (2 s) the supports hold.
    let held = b.support_displacement_m(2.0);
    assert_eq!(b.support_displacement_m(5.0), held);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_motions_are_refused_naming_the_key() {
    let error = |extra: &str| {
        let mut doc = String::from(extra);
        doc.push('\n');
        SceneConfig::from_toml_with_defaults(&doc)
            .unwrap_err()
            .to_string()
    };
    let e = error("[tissue.motion]\nkind = \"sine\"\namplitude_m = [0.005, 0, 0]\nfrequency_hz = 0\nphase_rad = 0");
    assert!(
        e.contains("tissue.motion.frequency_hz") && e.contains("> 0"),
        "{e}"
    );
    let e = error("[tissue.motion]\nkind = \"wobble\"");
    assert!(e.contains("tissue.motion") && e.contains("wobble"), "{e}");
    let e = error("[tissue.motion]\nkind = \"sine\"\namplitude_m = [0.005, 0, 0]\nfrequency_hz = 1\nphase_rad = 0\nrecording_csv = \"x.csv\"");
    assert!(
        e.contains("tissue.motion") && e.contains("recording_csv"),
        "{e}"
    );
    let e = error("[tissue.motion]\nkind = \"sine\"\namplitude = 1");
    assert!(e.contains("tissue.motion.amplitude"), "{e}");
    let e =
        error("[tissue.motion]\nkind = \"recorded\"\nrecording_csv = \"/nonexistent/motion.csv\"");
    assert!(
        e.contains("tissue.motion.recording_csv") && e.contains("/nonexistent/motion.csv"),
        "{e}"
    );

    let dir = std::env::temp_dir().join(format!("needlers-bad-motion-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text, expected) in [
        (
            "header.csv",
            "t,x,y,z\n0,0,0,0\n1,0,0,0\n",
            "line 1: the header t_s,x_m,y_m,z_m",
        ),
        (
            "start.csv",
            "t_s,x_m,y_m,z_m\n0.5,0,0,0\n1,0,0,0\n",
            "line 2: the first time t_s = 0",
        ),
        (
            "order.csv",
            "t_s,x_m,y_m,z_m\n0,0,0,0\n1,0,0,0\n1,0,0,0\n",
            "line 4: times increasing",
        ),
        (
            "number.csv",
            "t_s,x_m,y_m,z_m\n0,0,0,0\n1,0,zero,0\n",
            "line 3: four numbers",
        ),
        (
            "columns.csv",
            "t_s,x_m,y_m,z_m\n0,0,0,0\n1,0,0\n",
            "line 3: four finite numbers",
        ),
        (
            "short.csv",
            "t_s,x_m,y_m,z_m\n0,0,0,0\n",
            "at least two rows",
        ),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let e = error(&format!(
            "[tissue.motion]\nkind = \"recorded\"\nrecording_csv = {:?}",
            path.display().to_string()
        ));
        assert!(
            e.contains("tissue.motion.recording_csv") && e.contains(expected),
            "{name}: {e}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn optional_keys_stay_out_of_the_written_default_scene() {
    let default = SceneConfig::default_scene().unwrap();
    let text = default.to_toml().unwrap();
    assert!(
        !text.contains("motion") && !text.contains("targets_follow_tissue"),
        "{text}"
    );
    // A complete file without them is complete; with them it reads back equal.
    assert_eq!(SceneConfig::from_toml(&text).unwrap(), default);
    let moving = small_config(&format!(
        "{SINE}[trajectory]\ntargets_follow_tissue = true\n"
    ));
    assert!(moving.trajectory.targets_follow_tissue);
    let written = moving.to_toml().unwrap();
    assert_eq!(SceneConfig::from_toml(&written).unwrap(), moving);
}

#[test]
fn material_points_located_at_rest_move_with_the_foam() {
    let mut sim = small_scene(SINE);
    let points = [
        Vector3::new(0.0, 0.0, 0.03),
        Vector3::new(0.004, -0.002, 0.06),
        Vector3::new(0.01, 0.01, 0.09),
    ];
    let material: Vec<_> = sim
        .locate_rest_points(&points)
        .into_iter()
        .map(|m| m.expect("inside the foam"))
        .collect();
    let at_rest = sim.material_positions_m(&material, 0.0).unwrap();
    for (p, q) in points.iter().zip(&at_rest) {
        assert!((p - q).norm() < 1e-15);
    }
    push(&mut sim, 150, axial_step());
    let now = sim.material_positions_m(&material, 0.0).unwrap();
    let d = sine_displacement(sim.time_s());
    // Far from the needle, deep in the block, a point moves about as the supports do.
    assert!(
        (now[2] - points[2] - d).norm() < 0.2 * d.norm(),
        "{:?} vs {d:?}",
        now[2] - points[2]
    );
    // Moved on at its velocity: one step ahead is within the step's motion of the next position.
    let ahead = sim.material_positions_m(&material, sim.dt_s()).unwrap();
    push(&mut sim, 1, axial_step());
    let next = sim.material_positions_m(&material, 0.0).unwrap();
    for ((a, n), x) in ahead.iter().zip(&next).zip(&now) {
        assert!(
            (a - n).norm() < 0.1 * (n - x).norm().max(1e-7),
            "{a:?} vs {n:?}"
        );
    }
    let found =
        sim.locate_rest_points(&[Vector3::new(0.0, 0.0, 0.01), Vector3::new(0.0, 0.0, -0.01)]);
    assert!(found[0].is_some() && found[1].is_none());
    let bad = needlers_core::insertion::MaterialPoint {
        tet: usize::MAX,
        weights: [0.25; 4],
    };
    let e = sim
        .material_positions_m(&[bad], 0.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("points[0]"), "{e}");
}
