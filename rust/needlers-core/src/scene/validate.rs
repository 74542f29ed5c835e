//! Range checks of every scene value, including the few that relate two sections.

use super::error::ConfigError;
use super::sections::{
    ControllerConfig, InteractionConfig, NeedleConfig, SimulationConfig, TissueConfig,
    TrajectoryConfig,
};
use super::SceneConfig;
use crate::error::NeedlersError;
use crate::needle::MAX_NEEDLE_ELEMENTS;

/// Most trajectories of a grid (`trajectory.grid_counts`, `trajectory.curved_grid_counts`, the
/// count of Python's `training_grid` and `curved_set`): 100 times the default training grid's 105.
pub const MAX_GRID_TRAJECTORIES: usize = 10_000;

/// Largest `interaction.solver_max_iterations`: 100 times the default, so a constraint solve that
/// does not settle ends in seconds with an error instead of running for hours.
pub const MAX_CONSTRAINT_ITERATIONS: usize = 100_000;

type Check = Result<(), ConfigError>;

fn fail(key: &str, value: impl std::fmt::Display, expected: &str) -> Check {
    Err(ConfigError::OutOfRange {
        key: key.to_string(),
        value: value.to_string(),
        expected: expected.to_string(),
    })
}

/// `v` finite and `> 0`.
fn positive(key: &str, v: f64) -> Check {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        fail(key, v, "a finite value > 0")
    }
}

/// `v` finite and `>= 0`.
fn non_negative(key: &str, v: f64) -> Check {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        fail(key, v, "a finite value >= 0")
    }
}

fn at_least_one(key: &str, v: usize) -> Check {
    if v >= 1 {
        Ok(())
    } else {
        fail(key, v, "an integer >= 1")
    }
}

/// Poisson's ratio of an isotropic, stable material: `-1 < nu < 0.5`.
fn poisson(key: &str, v: f64) -> Check {
    if v > -1.0 && v < 0.5 {
        Ok(())
    } else {
        fail(key, v, "a Poisson ratio in (-1, 0.5)")
    }
}

fn tissue(t: &TissueConfig) -> Check {
    for (axis, &s) in t.size_m.iter().enumerate() {
        positive(&format!("tissue.size_m[{axis}]"), s)?;
    }
    for (axis, &c) in t.cells.iter().enumerate() {
        at_least_one(&format!("tissue.cells[{axis}]"), c)?;
    }
    // Only the grid in use is checked: a disabled grading may hold values unfit for this box.
    t.grid().map_err(|e| match e {
        NeedlersError::InvalidParameter {
            name,
            got,
            expected,
        } => ConfigError::OutOfRange {
            // The grading names its own fields, or `grading` for the grid as a whole; the box's
            // size is the tissue's key whichever grid is in use.
            key: match name.as_str() {
                "grading" => "tissue.grading".to_string(),
                _ if t.grading.enabled && !name.starts_with("size_m") => {
                    format!("tissue.grading.{name}")
                }
                _ => format!("tissue.{name}"),
            },
            value: got,
            expected,
        },
        other => ConfigError::OutOfRange {
            key: "tissue".into(),
            value: other.to_string(),
            expected: "a valid foam grid".into(),
        },
    })?;
    positive("tissue.young_pa", t.young_pa)?;
    poisson("tissue.poisson", t.poisson)?;
    positive("tissue.density_kg_m3", t.density_kg_m3)?;
    non_negative("tissue.rayleigh_mass", t.rayleigh_mass)?;
    non_negative("tissue.rayleigh_stiffness", t.rayleigh_stiffness)?;
    if t.fixed_faces.is_empty() {
        return fail(
            "tissue.fixed_faces",
            "[]",
            "at least one fixed face (the foam must rest on something)",
        );
    }
    for (i, face) in t.fixed_faces.iter().enumerate() {
        if t.fixed_faces[..i].contains(face) {
            return fail(
                &format!("tissue.fixed_faces[{i}]"),
                format!("{face:?}"),
                "each face listed once",
            );
        }
    }
    if let Some(motion) = &t.motion {
        motion.support_motion()?;
    }
    Ok(())
}

fn needle(n: &NeedleConfig) -> Check {
    positive("needle.length_m", n.length_m)?;
    positive("needle.radius_m", n.radius_m)?;
    non_negative("needle.inner_radius_m", n.inner_radius_m)?;
    if n.inner_radius_m >= n.radius_m {
        return fail(
            "needle.inner_radius_m",
            n.inner_radius_m,
            &format!("less than needle.radius_m = {}", n.radius_m),
        );
    }
    positive("needle.young_pa", n.young_pa)?;
    poisson("needle.poisson", n.poisson)?;
    positive("needle.density_kg_m3", n.density_kg_m3)?;
    if !(1..=MAX_NEEDLE_ELEMENTS).contains(&n.elements) {
        return fail(
            "needle.elements",
            n.elements,
            &format!("an integer in [1, {MAX_NEEDLE_ELEMENTS}]"),
        );
    }
    non_negative("needle.rayleigh_mass", n.rayleigh_mass)?;
    non_negative("needle.rayleigh_stiffness", n.rayleigh_stiffness)
}

fn interaction(i: &InteractionConfig, needle_length_m: f64) -> Check {
    positive("interaction.puncture_force_n", i.puncture_force_n)?;
    positive("interaction.cutting_force_n", i.cutting_force_n)?;
    positive(
        "interaction.shaft_friction_force_n",
        i.shaft_friction_force_n,
    )?;
    positive("interaction.coupling_spacing_m", i.coupling_spacing_m)?;
    if i.coupling_spacing_m >= needle_length_m {
        return fail(
            "interaction.coupling_spacing_m",
            i.coupling_spacing_m,
            &format!("less than needle.length_m = {needle_length_m}"),
        );
    }
    positive("interaction.solver_tolerance_m", i.solver_tolerance_m)?;
    if !(1..=MAX_CONSTRAINT_ITERATIONS).contains(&i.solver_max_iterations) {
        return fail(
            "interaction.solver_max_iterations",
            i.solver_max_iterations,
            &format!("an integer in [1, {MAX_CONSTRAINT_ITERATIONS}]"),
        );
    }
    Ok(())
}

fn simulation(s: &SimulationConfig) -> Check {
    positive("simulation.dt_s", s.dt_s)?;
    non_negative("simulation.tip_start_height_m", s.tip_start_height_m)?;
    non_negative(
        "simulation.tangent_max_rotation_rad",
        s.tangent_max_rotation_rad,
    )?;
    for (axis, &g) in s.gravity_m_s2.iter().enumerate() {
        if !g.is_finite() {
            return fail(
                &format!("simulation.gravity_m_s2[{axis}]"),
                g,
                "a finite value",
            );
        }
    }
    Ok(())
}

fn controller(c: &ControllerConfig) -> Check {
    positive("controller.insertion_speed_m_s", c.insertion_speed_m_s)?;
    positive("controller.robot_speed_limit_m_s", c.robot_speed_limit_m_s)?;
    non_negative("controller.entry_weight", c.entry_weight)?;
    non_negative("controller.regularisation", c.regularisation)?;
    non_negative("controller.lookahead_m", c.lookahead_m)?;
    non_negative("controller.lookahead_weight", c.lookahead_weight)
}

/// Trajectories must end inside the foam, curved overlays included.
fn trajectory(t: &TrajectoryConfig, size_m: [f64; 3]) -> Check {
    positive("trajectory.depth_m", t.depth_m)?;
    if t.depth_m >= size_m[2] {
        return fail(
            "trajectory.depth_m",
            t.depth_m,
            &format!(
                "less than the foam thickness tissue.size_m[2] = {}",
                size_m[2]
            ),
        );
    }
    non_negative("trajectory.target_noise_m", t.target_noise_m)?;
    non_negative("trajectory.curve_amplitude_m", t.curve_amplitude_m)?;
    for (name, range, half) in [
        ("trajectory.grid_x_m", t.grid_x_m, 0.5 * size_m[0]),
        ("trajectory.grid_y_m", t.grid_y_m, 0.5 * size_m[1]),
    ] {
        if !(range[0].is_finite() && range[1].is_finite() && range[0] <= range[1]) {
            return fail(
                name,
                format!("{range:?}"),
                "finite [min, max] with min <= max",
            );
        }
        let reach = range[0].abs().max(range[1].abs()) + t.curve_amplitude_m;
        if reach >= half {
            return fail(
                name,
                format!("{range:?}"),
                &format!(
                    "endpoints plus trajectory.curve_amplitude_m within the foam half-width {half}"
                ),
            );
        }
    }
    for (name, counts) in [
        ("trajectory.grid_counts", t.grid_counts),
        ("trajectory.curved_grid_counts", t.curved_grid_counts),
    ] {
        for (axis, &c) in counts.iter().enumerate() {
            at_least_one(&format!("{name}[{axis}]"), c)?;
        }
        let total = counts[0].checked_mul(counts[1]);
        if total.is_none_or(|n| n > MAX_GRID_TRAJECTORIES) {
            return fail(
                name,
                format!("{counts:?}"),
                &format!("at most {MAX_GRID_TRAJECTORIES} trajectories in all"),
            );
        }
    }
    Ok(())
}

/// Checks every value of `c`; the first violation is returned.
pub(crate) fn validate(c: &SceneConfig) -> Check {
    tissue(&c.tissue)?;
    needle(&c.needle)?;
    interaction(&c.interaction, c.needle.length_m)?;
    simulation(&c.simulation)?;
    controller(&c.controller)?;
    trajectory(&c.trajectory, c.tissue.size_m)
}
