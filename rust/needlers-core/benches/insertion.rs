//! Closed-loop insertion benchmark: the inverse controller steers the needle along a straight
//! trajectory on the default scene (its mesh-converged graded foam), along a curve on it (the
//! evaluation's 10 mm sine), on the packaged `uniform-10mm` scene (the former default's uniform
//! 10 mm foam) and on a finer uniform foam, and every stage of every step is timed.
//! Prints medians and interquartile ranges per stage (ms) and writes them as JSON when
//! `NEEDLERS_BENCH_JSON` names a file. `total` is the sum of the timed stages; `step_wall` is the
//! wall time of the whole `step_inverse` call, which also counts the step's report (its forces and
//! the tissue's inverted-element count), and `outside_stages` the difference. The summary's mean
//! step is `step_wall`'s.
//!
//! Run: `cargo bench -p needlers-core --bench insertion` (release build). `NEEDLERS_BENCH_DEPTH_MM`
//! sets the insertion depth (default 110 mm on the default scene; the fine scene stops at 40 mm);
//! `NEEDLERS_BENCH_SCENES=default` (or `default-curved`, `uniform-10mm`, `fine`, comma-separated)
//! runs only those cases.
//!
//! Each case runs seven times: with the default solver (the tissue's factorisation kept while
//! element rotations stay within `simulation.tangent_max_rotation_rad`, computed and stored in single
//! precision,
//! and the tissue's responses at the constraint points kept with it; key `default`), with the same
//! factorisation computed and stored in double precision (`double-factor`), with the point responses solved
//! again every step (the solver before they were kept; `responses-every-step`), with the
//! straightforward refactor-every-step solver (`tangent_max_rotation_rad = 0`, double precision;
//! `refactor-every-step`), with the default solver whose tissue element passes use two threads (an
//! insertion running alone; `threads-2`), and with the factorisation kept to 0.1 rad and to 0.02 rad,
//! the default scene's tolerances until 2026-12-24 and 2026-12-23 (`tangent-0.1`, `tangent-0.02`), so
//! the ratios are measured in the same run;
//! `NEEDLERS_BENCH_SOLVERS` (keys, comma-separated) runs only those. Besides the medians the table
//! gives each stage's mean, which is what a long job pays when
//! only some steps refactorise.

use std::fmt::Write as _;
use std::time::Instant;

use nalgebra::Vector3;
use needlers_core::control::ControlledInsertion;
use needlers_core::insertion::StageTimings;
use needlers_core::scene::SceneConfig;
use needlers_core::sparse::FactorPrecision;
use needlers_core::Result;

struct Case {
    name: &'static str,
    config: SceneConfig,
    depth_m: f64,
    /// Amplitude (m) of the sine along x added to the straight line (0: straight).
    sine_m: f64,
}

/// A solver each case runs with.
#[derive(Clone, Copy)]
struct Solver {
    label: &'static str,
    /// Its name in `NEEDLERS_BENCH_SOLVERS`.
    key: &'static str,
    /// Tangent tolerance (rad; `None`: the scene's own).
    tangent_rad: Option<f64>,
    keep_point_responses: bool,
    /// Threads of the tissue's element passes (`Insertion::set_threads`).
    threads: usize,
    /// Storage of the tissue's factor (`None`: the one its tangent policy chooses).
    precision: Option<FactorPrecision>,
}

const SOLVERS: [Solver; 7] = [
    Solver {
        label: "default solver",
        key: "default",
        tangent_rad: None,
        keep_point_responses: true,
        threads: 1,
        precision: None,
    },
    Solver {
        label: "factor kept in double precision",
        key: "double-factor",
        tangent_rad: None,
        keep_point_responses: true,
        threads: 1,
        precision: Some(FactorPrecision::Double),
    },
    Solver {
        label: "point responses every step",
        key: "responses-every-step",
        tangent_rad: None,
        keep_point_responses: false,
        threads: 1,
        precision: None,
    },
    Solver {
        label: "refactor every step",
        key: "refactor-every-step",
        tangent_rad: Some(0.0),
        keep_point_responses: false,
        threads: 1,
        precision: None,
    },
    Solver {
        label: "default solver, element passes on 2 threads",
        key: "threads-2",
        tangent_rad: None,
        keep_point_responses: true,
        threads: 2,
        precision: None,
    },
    Solver {
        label: "tangent kept to 0.1 rad",
        key: "tangent-0.1",
        tangent_rad: Some(0.1),
        keep_point_responses: true,
        threads: 1,
        precision: None,
    },
    Solver {
        label: "tangent kept to 0.02 rad",
        key: "tangent-0.02",
        tangent_rad: Some(0.02),
        keep_point_responses: true,
        threads: 1,
        precision: None,
    },
];

/// The target at path length `s` (m): the chord to `end` plus `sine_m sin(pi u / S)` along x, `u`
/// the distance along the chord of length `S` (the evaluation's curves, `needlers.trajectories`).
fn target_at(end: &Vector3<f64>, sine_m: f64, s: f64) -> Vector3<f64> {
    let chord = end.norm();
    let u = s.min(chord);
    end * (s / chord) + Vector3::x() * (sine_m * (std::f64::consts::PI * u / chord).sin())
}

/// Quartiles and maximum.
fn quartiles(mut v: Vec<f64>) -> (f64, f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    (at(0.25), at(0.5), at(0.75), at(1.0))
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

/// Runs one scene with one solver; returns the mean wall time of a step (ms).
fn run(case: &Case, solver: Solver, json: &mut String) -> Result<f64> {
    let mut config = case.config.clone();
    if let Some(tolerance) = solver.tangent_rad {
        config.simulation.tangent_max_rotation_rad = tolerance;
    }
    let nodes = config.tissue.node_count();
    let mut sim = ControlledInsertion::new(&config)?;
    sim.insertion_mut()
        .set_keep_point_responses(solver.keep_point_responses);
    sim.insertion_mut().set_threads(solver.threads)?;
    if let Some(precision) = solver.precision {
        sim.insertion_mut().set_factor_precision(precision);
    }
    let dofs = sim.insertion().tissue().dof_count();
    let end = Vector3::new(0.0, 0.0, case.depth_m);
    let v = config.controller.insertion_speed_m_s * sim.insertion().dt_s();
    let steps = (case.depth_m / v).ceil() as usize;
    let mut timings = Vec::with_capacity(steps);
    let mut commands = Vec::with_capacity(steps);
    let mut walls = Vec::with_capacity(steps);
    let mut rows = Vec::with_capacity(steps);
    let mut refactorized = 0usize;
    let wall = Instant::now();
    for k in 0..steps {
        let travelled = ((k + 1) as f64 * v).min(case.depth_m);
        let target = target_at(&end, case.sine_m, travelled);
        // The look-ahead target continues straight on past the end, as in the Python rollout.
        let ahead = target_at(&end, case.sine_m, travelled + sim.inverse().lookahead_m());
        let started = Instant::now();
        let (report, command) = sim.step_inverse(&target, Some(&ahead))?;
        walls.push(started.elapsed().as_secs_f64());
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
        solver.label,
        nodes,
        dofs,
        steps,
        1e3 * case.depth_m,
        wall_s,
        rows.iter().cloned().fold(0.0, f64::max),
        100.0 * share
    );
    println!(
        "{:<18} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "stage", "median ms", "q25 ms", "q75 ms", "max ms", "mean ms"
    );
    let _ = write!(
        json,
        "{{\"case\":\"{}\",\"solver\":\"{}\",\"nodes\":{nodes},\"tissue_dofs\":{dofs},\"steps\":{steps},\"wall_s\":{wall_s:.3},\"refactorized_share\":{share:.4},\"stages_ms\":{{",
        case.name, solver.label
    );
    let mut first = true;
    let mut stages: Vec<(&str, Vec<f64>)> = STAGES
        .iter()
        .map(|(name, f)| (*name, timings.iter().map(|t| 1e3 * f(t)).collect()))
        .collect();
    stages.push(("command", commands.iter().map(|c| 1e3 * c).collect()));
    let outside = walls
        .iter()
        .zip(&timings)
        .map(|(w, t)| 1e3 * (w - t.total_s()));
    stages.push(("outside_stages", outside.collect()));
    stages.push(("step_wall", walls.iter().map(|w| 1e3 * w).collect()));
    let wall_mean = 1e3 * mean(&walls);
    for (name, values) in stages {
        let m = mean(&values);
        let (q25, q50, q75, max) = quartiles(values);
        println!("{name:<18} {q50:>10.3} {q25:>10.3} {q75:>10.3} {max:>10.3} {m:>10.3}");
        let _ = write!(
            json,
            "{}\"{name}\":{{\"median\":{q50:.4},\"q25\":{q25:.4},\"q75\":{q75:.4},\"max\":{max:.4},\"mean\":{m:.4}}}",
            if first { "" } else { "," }
        );
        first = false;
    }
    json.push_str("}}");
    Ok(wall_mean)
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
            sine_m: 0.0,
        },
        Case {
            name: "default scene, curved (10 mm sine along x)",
            config: SceneConfig::default_scene()?,
            depth_m,
            sine_m: 0.01,
        },
        Case {
            name: "uniform-10mm scene (the former default's foam)",
            config: SceneConfig::packaged("uniform-10mm")?,
            depth_m,
            sine_m: 0.0,
        },
        Case {
            name: "fine foam (16 x 16 x 18 cells)",
            config: SceneConfig::from_toml_with_defaults("[tissue]\ncells = [16, 16, 18]\n")?,
            depth_m: depth_m.min(0.04),
            sine_m: 0.0,
        },
    ];
    let only = std::env::var("NEEDLERS_BENCH_SCENES").ok();
    let selected = cases
        .iter()
        .zip(["default", "default-curved", "uniform-10mm", "fine"])
        .filter(|(_, key)| {
            only.as_deref()
                .is_none_or(|s| s.split(',').any(|k| k.trim() == *key))
        });
    let only_solvers = std::env::var("NEEDLERS_BENCH_SOLVERS").ok();
    let solvers: Vec<Solver> = SOLVERS
        .iter()
        .copied()
        .filter(|solver| {
            only_solvers
                .as_deref()
                .is_none_or(|s| s.split(',').any(|k| k.trim() == solver.key))
        })
        .collect();
    let mut json = String::from("[");
    for (i, (case, _)) in selected.enumerate() {
        let mut means = Vec::new();
        for (j, &solver) in solvers.iter().enumerate() {
            if i + j > 0 {
                json.push(',');
            }
            means.push(run(case, solver, &mut json)?);
        }
        let mut summary = format!("{}: mean step (wall)", case.name);
        for (solver, mean) in solvers.iter().zip(&means) {
            write!(
                summary,
                "; {} {mean:.3} ms ({:.2}x the first's time)",
                solver.label,
                mean / means[0]
            )
            .expect("writing to a String");
        }
        println!("{summary}");
    }
    json.push(']');
    if let Ok(path) = std::env::var("NEEDLERS_BENCH_JSON") {
        std::fs::write(&path, &json).map_err(|e| {
            needlers_core::NeedlersError::invalid("NEEDLERS_BENCH_JSON", path, &e.to_string())
        })?;
    }
    Ok(())
}
