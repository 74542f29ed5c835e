//! The sections of a scene file; defaults are those of `default_scene.toml`.

use serde::{Deserialize, Serialize};

use super::motion::TissueMotionConfig;
use crate::error::Result;
use crate::mesh::{BoxGrid, Grading, TetMesh};
use crate::tissue::{Material, Rayleigh};

/// A face of the foam block (axis-aligned box; `top` is `z = 0`, `bottom` is `z = size_m[2]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FoamFace {
    /// `z = 0`, where the needle enters.
    Top,
    /// `z = size_m[2]`.
    Bottom,
    /// All four side faces (`x_min`, `x_max`, `y_min`, `y_max`).
    Sides,
    /// `x = -size_m[0] / 2`.
    XMin,
    /// `x = +size_m[0] / 2`.
    XMax,
    /// `y = -size_m[1] / 2`.
    YMin,
    /// `y = +size_m[1] / 2`.
    YMax,
}

/// `[tissue]`: the foam block, meshed as a structured hexahedral grid split into tetrahedra.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TissueConfig {
    /// Block extent along x, y, z (m); centred on the entry point in x and y.
    pub size_m: [f64; 3],
    /// Hexahedral cells along x, y, z (6 tetrahedra each) of the uniform grid; not used when
    /// `grading.enabled`.
    pub cells: [usize; 3],
    /// Young's modulus (Pa).
    pub young_pa: f64,
    /// Poisson's ratio, in (-1, 0.5).
    pub poisson: f64,
    /// Density (kg/m^3).
    pub density_kg_m3: f64,
    /// Rayleigh mass coefficient (1/s), `>= 0`.
    pub rayleigh_mass: f64,
    /// Rayleigh stiffness coefficient (s), `>= 0`.
    pub rayleigh_stiffness: f64,
    /// Faces whose nodes are fixed (at least one).
    pub fixed_faces: Vec<FoamFace>,
    /// `[tissue.grading]`: a graded grid instead of the uniform `cells`.
    pub grading: GradingConfig,
    /// `[tissue.motion]`: the fixed faces' prescribed motion. Optional and absent by default (the
    /// faces stay put); left out of the written scene when absent, so that scenes without it keep
    /// their content hash.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<TissueMotionConfig>,
}

impl TissueConfig {
    /// The grid of the foam block: graded when `grading.enabled`, else uniform with `cells`.
    ///
    /// Errors: as [`BoxGrid::uniform`] and [`BoxGrid::graded`] (node limit, grading ranges, cell
    /// aspect ratio); never for a validated scene, since validation builds this same grid.
    pub fn grid(&self) -> Result<BoxGrid> {
        match self.grading.grading() {
            Some(g) => BoxGrid::graded(self.size_m, &g),
            None => BoxGrid::uniform(self.size_m, self.cells),
        }
    }

    /// The foam's elastic material.
    pub fn material(&self) -> Material {
        Material {
            young_pa: self.young_pa,
            poisson: self.poisson,
            density_kg_m3: self.density_kg_m3,
        }
    }

    /// The foam's Rayleigh damping.
    pub fn rayleigh(&self) -> Rayleigh {
        Rayleigh {
            mass: self.rayleigh_mass,
            stiffness: self.rayleigh_stiffness,
        }
    }

    /// The tetrahedral mesh of [`TissueConfig::grid`].
    pub fn mesh(&self) -> Result<TetMesh> {
        self.grid()?.mesh()
    }

    /// Number of mesh nodes: `(cx + 1)(cy + 1)(cz + 1)` for the uniform grid, the graded grid's
    /// count otherwise (0 if the grid is invalid; validated scenes always have one).
    pub fn node_count(&self) -> usize {
        if self.grading.enabled {
            self.grid().map_or(0, |g| g.node_count())
        } else {
            self.cells.iter().map(|c| c + 1).product()
        }
    }
}

/// `[tissue.grading]`: fine cells around the insertion axis, coarse toward the walls (see
/// [`Grading`] for the rule). The values are checked only when `enabled`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GradingConfig {
    /// Use the graded grid (and ignore `tissue.cells`).
    pub enabled: bool,
    /// Cell width in the fine band, along every axis (m).
    pub fine_spacing_m: f64,
    /// Half-width of the fine band around the z axis, in x and y (m).
    pub fine_half_width_m: f64,
    /// Depth of the fine band below the top face (m).
    pub fine_depth_m: f64,
    /// Largest width ratio of neighbouring cells outside the band, in (1, 1.5].
    pub growth_ratio: f64,
    /// Largest cell width, toward the walls (m).
    pub coarse_spacing_m: f64,
}

impl GradingConfig {
    /// The mesher's grading rule, or `None` when disabled.
    pub fn grading(&self) -> Option<Grading> {
        self.enabled.then_some(Grading {
            fine_spacing_m: self.fine_spacing_m,
            fine_half_width_m: self.fine_half_width_m,
            fine_depth_m: self.fine_depth_m,
            growth_ratio: self.growth_ratio,
            coarse_spacing_m: self.coarse_spacing_m,
        })
    }
}

/// `[needle]`: a straight rod of co-rotational Timoshenko beams (hollow if `inner_radius_m > 0`);
/// the needle model's own parameters, so the file maps onto the physics without a copy.
pub type NeedleConfig = crate::needle::NeedleParams;

/// `[interaction]`: needle-tissue constraint laws and their solver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InteractionConfig {
    /// Tip contact force at which the surface is punctured (N).
    pub puncture_force_n: f64,
    /// Axial tip force at which the tip cuts forward (N).
    pub cutting_force_n: f64,
    /// Axial force at which one shaft coupling point slips (N).
    pub shaft_friction_force_n: f64,
    /// Spacing of coupling points along the path (m).
    pub coupling_spacing_m: f64,
    /// Constraint solver tolerance (m), see `constraints::SolverSettings::tolerance_m`.
    pub solver_tolerance_m: f64,
    /// Constraint solver sweep limit (`>= 1`).
    pub solver_max_iterations: usize,
}

/// `[simulation]`: time stepping and initial state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationConfig {
    /// Time step (s).
    pub dt_s: f64,
    /// Height of the needle tip above the entry point at the start (m), `>= 0`.
    pub tip_start_height_m: f64,
    /// Gravitational acceleration in the world frame (m/s^2).
    pub gravity_m_s2: [f64; 3],
    /// Largest element rotation (rad) since the tissue's factorised step matrix before it is
    /// rebuilt; `0` refactorises every step (see `tissue::TangentRefresh`).
    pub tangent_max_rotation_rad: f64,
}

/// `[controller]`: the inverse QP controller of the robot base.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// Speed of the target along the trajectory (m/s).
    pub insertion_speed_m_s: f64,
    /// Limit on each component of the base translation speed (m/s).
    pub robot_speed_limit_m_s: f64,
    /// Weight `w_ent` of the entry-point lateral gap (dimensionless), `>= 0`.
    pub entry_weight: f64,
    /// Regularisation `eps` on `|dq|^2` (dimensionless), `>= 0`.
    pub regularisation: f64,
    /// Look-ahead distance `L` along the tip direction (m), `>= 0`; 0 disables the look-ahead
    /// term.
    pub lookahead_m: f64,
    /// Weight `w_la` of the look-ahead term (dimensionless), `>= 0`.
    pub lookahead_weight: f64,
}

/// `[trajectory]`: target trajectories for data generation and evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryConfig {
    /// Endpoint depth below the entry point (m), inside the foam.
    pub depth_m: f64,
    /// Endpoint grid x range `[min, max]` (m).
    pub grid_x_m: [f64; 2],
    /// Endpoint grid y range `[min, max]` (m).
    pub grid_y_m: [f64; 2],
    /// Endpoint grid point counts along x, y (`>= 1`).
    pub grid_counts: [usize; 2],
    /// Half-width of the uniform target noise per axis and step (m), `>= 0`.
    pub target_noise_m: f64,
    /// Sine-overlay amplitude of curved trajectories (m), `>= 0`.
    pub curve_amplitude_m: f64,
    /// Curved-trajectory endpoint grid counts along x, y (`>= 1`).
    pub curved_grid_counts: [usize; 2],
    /// Targets are material points of the foam (located in the rest mesh at the start of an
    /// insertion) and move with it. Optional, default `false`; left out of the written scene when
    /// false, as `tissue.motion` is when absent.
    #[serde(default, skip_serializing_if = "is_false")]
    pub targets_follow_tissue: bool,
}

fn is_false(value: &bool) -> bool {
    !value
}
