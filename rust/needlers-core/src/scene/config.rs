//! The whole scene: parsing (strict or over the defaults), validation and writing back.

use std::path::Path;

use serde::{Deserialize, Serialize};
use toml::Table;

use super::error::ConfigError;
use super::schema::{
    check_complete, check_known, coerce_integers, deep_merge, wrong_type, OPTIONAL_KEYS_TOML,
};
use super::sections::{
    ControllerConfig, InteractionConfig, NeedleConfig, SimulationConfig, TissueConfig,
    TrajectoryConfig,
};
use super::validate::validate;
use crate::constraints::SolverSettings;

/// The built-in default scene, shipped with the crate.
pub const DEFAULT_SCENE_TOML: &str = include_str!("default_scene.toml");

const DEFAULT_NAME: &str = "built-in default scene";

/// A complete needle-insertion scene (SI units; see `default_scene.toml` for every default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// The foam block.
    pub tissue: TissueConfig,
    /// The needle.
    pub needle: NeedleConfig,
    /// Needle-tissue constraints.
    pub interaction: InteractionConfig,
    /// Time stepping.
    pub simulation: SimulationConfig,
    /// Inverse controller.
    pub controller: ControllerConfig,
    /// Target trajectories.
    pub trajectory: TrajectoryConfig,
}

/// Parses TOML text into a table, reporting syntax errors with their location.
fn parse_table(text: &str, source_name: &str) -> Result<Table, ConfigError> {
    text.parse::<Table>().map_err(|e| ConfigError::Syntax {
        source_name: source_name.to_string(),
        message: e.to_string(),
    })
}

/// Whether a user document sets `tissue.cells` without saying whether the grid is graded: it then
/// asks for that uniform grid, although the default scene's foam is graded (which ignores `cells`).
fn sets_cells_not_grading(user: &Table) -> bool {
    let Some(tissue) = user.get("tissue").and_then(|t| t.as_table()) else {
        return false;
    };
    let sets_enabled = tissue
        .get("grading")
        .and_then(|g| g.as_table())
        .is_some_and(|g| g.contains_key("enabled"));
    tissue.contains_key("cells") && !sets_enabled
}

fn turn_grading_off(doc: &mut Table) {
    if let Some(grading) = doc
        .get_mut("tissue")
        .and_then(|t| t.as_table_mut())
        .and_then(|t| t.get_mut("grading"))
        .and_then(|g| g.as_table_mut())
    {
        grading.insert("enabled".to_string(), toml::Value::Boolean(false));
    }
}

impl SceneConfig {
    /// The built-in default scene (parsed from [`DEFAULT_SCENE_TOML`] and validated).
    pub fn default_scene() -> Result<Self, ConfigError> {
        Self::from_table(parse_table(DEFAULT_SCENE_TOML, DEFAULT_NAME)?)
    }

    /// Parses a *complete* scene: every key of the default scene must be present (a missing one
    /// is [`ConfigError::MissingKey`]), none other may be, and every value must be in range.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        Self::parse(text, "configuration", false)
    }

    /// Parses a user document and deep-merges it over the default scene, so it may set only the
    /// keys it changes (for example just `[tissue] young_pa = 50000`), then validates the result.
    /// A document that sets `tissue.cells` and not `tissue.grading.enabled` gets that uniform grid
    /// (the default's graded grid would ignore `cells`).
    pub fn from_toml_with_defaults(user_toml: &str) -> Result<Self, ConfigError> {
        Self::parse(user_toml, "user configuration", true)
    }

    /// Reads `path` and applies [`SceneConfig::from_toml_with_defaults`]; errors name the file.
    pub fn from_path_with_defaults(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::parse(&text, &path.display().to_string(), true)
    }

    fn parse(text: &str, source_name: &str, over_defaults: bool) -> Result<Self, ConfigError> {
        let defaults = parse_table(DEFAULT_SCENE_TOML, DEFAULT_NAME)?;
        let mut known = defaults.clone();
        deep_merge(&mut known, parse_table(OPTIONAL_KEYS_TOML, DEFAULT_NAME)?);
        let user = parse_table(text, source_name)?;
        check_known(&user, &known, "")?;
        let mut doc = if over_defaults {
            let asks_uniform_grid = sets_cells_not_grading(&user);
            let mut merged = defaults;
            deep_merge(&mut merged, user);
            if asks_uniform_grid {
                turn_grading_off(&mut merged);
            }
            merged
        } else {
            check_complete(&user, &defaults, "")?;
            user
        };
        coerce_integers(&mut doc, &known);
        Self::from_table(doc)
    }

    fn from_table(doc: Table) -> Result<Self, ConfigError> {
        let config: SceneConfig = toml::Value::Table(doc)
            .try_into()
            .map_err(|e| wrong_type(&e))?;
        config.validate()?;
        Ok(config)
    }

    /// Largest base translation per step and axis (m): the robot's speed limit over one step.
    pub fn step_limit_m(&self) -> f64 {
        self.controller.robot_speed_limit_m_s * self.simulation.dt_s
    }

    /// Checks every value's range (and the few cross-section relations: inner radius below the
    /// outer, target depth inside the foam, trajectories within the foam's width).
    pub fn validate(&self) -> Result<(), ConfigError> {
        validate(self)
    }

    /// The exact configuration as a complete TOML document, which [`SceneConfig::from_toml`]
    /// reads back to an equal value.
    pub fn to_toml(&self) -> Result<String, ConfigError> {
        toml::to_string(self).map_err(|e| ConfigError::Serialize(e.to_string()))
    }

    /// Constraint-solver settings from `[interaction]` (the direct bilateral path enabled).
    pub fn solver_settings(&self) -> SolverSettings {
        SolverSettings {
            tolerance_m: self.interaction.solver_tolerance_m,
            max_iterations: self.interaction.solver_max_iterations,
            exact_where_possible: true,
        }
    }
}
