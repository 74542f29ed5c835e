//! Closed-loop insertion benchmark: the inverse controller steers the needle along a straight
//! trajectory on the default scene (its mesh-converged graded foam), on the packaged `uniform-10mm`
//! scene (the former default's uniform 10 mm foam) and on a finer uniform foam, and every stage of
//! every step is timed.
//! Prints medians and interquartile ranges per stage (ms) and writes them as JSON when
//! `NEEDLERS_BENCH_JSON` names a file.
//!
//! Run: `cargo bench -p needlers-core --bench insertion` (release build). `NEEDLERS_BENCH_DEPTH_MM`
//! sets the insertion depth (default 110 mm on the default scene; the fine scene stops at 40 mm);
//! `NEEDLERS_BENCH_SCENES=default` (or `uniform-10mm`, `fine`, comma-separated) runs only those scenes.
//!
//! Each scene runs twice: with its default solver (the tissue's factorisation kept while element
//! rotations stay within `simulation.tangent_max_rotation_rad`) and with the straightforward
//! refactor-every-step solver (`tangent_max_rotation_rad = 0`), so the ratio is measured in the same
//! run. Besides the medians the table gives each stage's mean, which is what a long job pays when
//! only some steps refactorise.

use std::fmt::Write as _;
use std::time::Instant;

use nalgebra::Vector3;
use needlers_core::control::ControlledInsertion;
use needlers_core::insertion::StageTimings;
use needlers_core::scene::SceneConfig;
use needlers_core::Result;

struct Case {
    name: &'static str,
    config: SceneConfig,
    depth_m: f64,
}

/// The two solvers each scene runs with: label and tangent tolerance (`None`: the scene's own).
const SOLVERS: [(&str, Option<f64>); 2] =
    [("default solver", None), ("refactor every step", Some(0.0))];

fn quartiles(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    (at(0.25), at(0.5), at(0.75))
}

type Stage = (&'static str, fn(&StageTimings) -> f64);

const STAGES: [Stage; 9] = [
    ("assembly", |t| t.assembly_s),
    ("factorization", |t| t.factorization_s),
    ("free_motion", |t| t.free_motion_s),
    ("compliance", |t| t.compliance_s),
    ("constraint_solve", |t| t.constraint_solve_s),
    ("sensitivity", |t| t.sensitivity_s),
    ("qp", |t| t.qp_s),
    ("correction", |t| t.correction_s),
    ("total", |t| t.total_s()),
];

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Runs one scene with one solver; returns the mean total step time (ms).
fn run(case: &Case, solver: (&str, Option<f64>), json: &mut String) -> Result<f64> {
    let mut config = case.config.clone();
    if let Some(tolerance) = solver.1 {
        config.simulation.tangent_max_rotation_rad = tolerance;
    }
    let nodes = config.tissue.node_count();
    let mut sim = ControlledInsertion::new(&config)?;
    let dofs = sim.insertion().tissue().dof_count();
    let end = Vector3::new(0.0, 0.0, case.depth_m);
    let v = config.controller.insertion_speed_m_s * sim.insertion().dt_s();
    let steps = (case.depth_m / v).ceil() as usize;
    let mut timings = Vec::with_capacity(steps);
    let mut commands = Vec::with_capacity(steps);
    let mut rows = Vec::with_capacity(steps);
    let mut refactorized = 0usize;
    let wall = Instant::now();
    for k in 0..steps {
        let travelled = ((k + 1) as f64 * v).min(case.depth_m);
        let target = end * (travelled / case.depth_m);
        // The look-ahead target continues straight on past the end, as in the Python rollout.
        let ahead = end * ((travelled + sim.inverse().lookahead_m()) / case.depth_m);
        let (report, command) = sim.step_inverse(&target, Some(&ahead))?;
        timings.push(report.timings);
        commands.push(command.time_s);
        rows.push(report.rows as f64);
        refactorized += usize::from(report.tissue_refactorized);
    }
    let wall_s = wall.elapsed().as_secs_f64();
    let share = refactorized as f64 / steps.max(1) as f64;
    println!(
        "\n{}, {} ({} nodes, {} tissue DOFs, {} steps to {:.0} mm, wall {:.1} s, up to {} constraint rows, \
         tissue refactorised on {:.1} % of steps)",
        case.name,
        solver.0,
        nodes,
        dofs,
        steps,
        1e3 * case.depth_m,
        wall_s,
        rows.iter().cloned().fold(0.0, f64::max),
        100.0 * share
    );
    println!(
        "{:<18} {:>10} {:>10} {:>10} {:>10}",
        "stage", "median ms", "q25 ms", "q75 ms", "mean ms"
    );
    let _ = write!(
        json,
        "{{\"case\":\"{}\",\"solver\":\"{}\",\"nodes\":{nodes},\"tissue_dofs\":{dofs},\"steps\":{steps},\"wall_s\":{wall_s:.3},\"refactorized_share\":{share:.4},\"stages_ms\":{{",
        case.name, solver.0
    );
    let mut first = true;
    let mut stages: Vec<(&str, Vec<f64>)> = STAGES
        .iter()
        .map(|(name, f)| (*name, timings.iter().map(|t| 1e3 * f(t)).collect()))
        .collect();
    stages.push(("command", commands.iter().map(|c| 1e3 * c).collect()));
    let total_mean = mean(&stages[STAGES.len() - 1].1);
    for (name, values) in stages {
        let m = mean(&values);
        let (q25, q50, q75) = quartiles(values);
        println!("{name:<18} {q50:>10.3} {q25:>10.3} {q75:>10.3} {m:>10.3}");
        let _ = write!(
            json,
            "{}\"{name}\":{{\"median\":{q50:.4},\"q25\":{q25:.4},\"q75\":{q75:.4},\"mean\":{m:.4}}}",
            if first { "" } else { "," }
        );
        first = false;
    }
    json.push_str("}}");
    Ok(total_mean)
}

fn main() -> Result<()> {
    let depth_m = std::env::var("NEEDLERS_BENCH_DEPTH_MM")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .map_or(0.11, |mm| 1e-3 * mm);
    let cases = [
        Case {
            name: "default scene (graded 7 mm foam)",
            config: SceneConfig::default_scene()?,
            depth_m,
        },
        Case {
            name: "uniform-10mm scene (the former default's foam)",
            config: SceneConfig::packaged("uniform-10mm")?,
            depth_m,
        },
        Case {
            name: "fine foam (16 x 16 x 18 cells)",
            config: SceneConfig::from_toml_with_defaults("[tissue]\ncells = [16, 16, 18]\n")?,
            depth_m: depth_m.min(0.04),
        },
    ];
    let only = std::env::var("NEEDLERS_BENCH_SCENES").ok();
    let selected = cases
        .iter()
        .zip(["default", "uniform-10mm", "fine"])
        .filter(|(_, key)| {
            only.as_deref()
                .is_none_or(|s| s.split(',').any(|k| k.trim() == *key))
        });
    let mut json = String::from("[");
    for (i, (case, _)) in selected.enumerate() {
        let mut means = Vec::new();
        for (j, &solver) in SOLVERS.iter().enumerate() {
            if i + j > 0 {
                json.push(',');
            }
            means.push(run(case, solver, &mut json)?);
        }
        println!(
            "{}: mean step {:.3} ms against {:.3} ms refactorising every step ({:.2}x faster)",
            case.name,
            means[0],
            means[1],
            means[1] / means[0]
        );
    }
    json.push(']');
    if let Ok(path) = std::env::var("NEEDLERS_BENCH_JSON") {
        std::fs::write(&path, &json).map_err(|e| {
            needlers_core::NeedlersError::invalid("NEEDLERS_BENCH_JSON", path, &e.to_string())
        })?;
    }
    Ok(())
}
