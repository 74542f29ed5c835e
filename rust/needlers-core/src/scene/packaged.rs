//! Scenes shipped with the crate, by name: TOML documents of keys over the built-in default scene.

use super::config::SceneConfig;
use super::error::ConfigError;

/// Every packaged scene as `(name, TOML over the default scene)`.
pub const PACKAGED_SCENES: &[(&str, &str)] = &[
    ("thin-needle", include_str!("packaged/thin_needle.toml")),
    ("steerable", include_str!("packaged/steerable.toml")),
    ("uniform-10mm", include_str!("packaged/uniform_10mm.toml")),
];

/// The TOML text of the packaged scene `name`, or `None` if there is no such scene.
pub fn packaged_scene_toml(name: &str) -> Option<&'static str> {
    PACKAGED_SCENES
        .iter()
        .find(|(known, _)| *known == name)
        .map(|(_, text)| *text)
}

/// The packaged scenes' names, comma-separated (for messages).
pub fn packaged_scene_names() -> String {
    let names: Vec<&str> = PACKAGED_SCENES.iter().map(|(name, _)| *name).collect();
    names.join(", ")
}

impl SceneConfig {
    /// The packaged scene `name` merged over the default scene and validated.
    ///
    /// Errors: [`ConfigError::UnknownScene`] for a name that is not packaged.
    pub fn packaged(name: &str) -> Result<Self, ConfigError> {
        let text = packaged_scene_toml(name).ok_or_else(|| ConfigError::UnknownScene {
            name: name.to_string(),
            expected: packaged_scene_names(),
        })?;
        Self::from_toml_with_defaults(text)
    }

    /// The scene file `name_or_path` merged over the default scene or, when no such file exists and
    /// it names a packaged scene, that scene (a file wins over a packaged scene of the same name).
    pub fn from_name_or_path(name_or_path: &str) -> Result<Self, ConfigError> {
        let path = std::path::Path::new(name_or_path);
        if !path.exists() && packaged_scene_toml(name_or_path).is_some() {
            return Self::packaged(name_or_path);
        }
        Self::from_path_with_defaults(path)
    }
}
