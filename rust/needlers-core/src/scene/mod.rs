//! Scene configuration: the foam, the needle, their interaction, time stepping, the controller
//! and the trajectories, read from TOML.
//!
//! The built-in default scene is `default_scene.toml` (shipped in the crate as
//! [`DEFAULT_SCENE_TOML`]). A user file is deep-merged over it
//! ([`SceneConfig::from_toml_with_defaults`]), so it names only what it changes; a complete file
//! can be read strictly ([`SceneConfig::from_toml`]). Unknown keys, missing keys (strict mode),
//! wrong types and out-of-range values are errors that name the full key (`tissue.poisson`).
//! All values are SI with the unit in the key name. Named variants ship with the crate
//! ([`PACKAGED_SCENES`], [`SceneConfig::packaged`]): `thin-needle`, and `steerable` (the default
//! scene's former name).

mod config;
mod error;
mod motion;
mod packaged;
mod schema;
mod sections;
mod validate;

pub use config::{SceneConfig, DEFAULT_SCENE_TOML};
pub use error::ConfigError;
pub use motion::{SupportMotion, TissueMotionConfig, RECORDING_HEADER};
pub use packaged::{packaged_scene_names, packaged_scene_toml, PACKAGED_SCENES};
pub use sections::{
    ControllerConfig, FoamFace, GradingConfig, InteractionConfig, NeedleConfig, SimulationConfig,
    TissueConfig, TrajectoryConfig,
};
pub use validate::{MAX_CONSTRAINT_ITERATIONS, MAX_GRID_TRAJECTORIES};
