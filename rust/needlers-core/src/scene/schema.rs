//! Key-level checks and the deep merge of TOML documents. The built-in default scene sets every
//! key, so it doubles as the schema: a key it lacks is unknown, a key a full file lacks is missing.

use toml::{Table, Value};

use super::error::ConfigError;

/// Full key of `key` under `prefix` (`""` at the top level).
fn full_key(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

/// Keys a scene may set that the built-in default scene leaves out, so that the default scene's
/// content (and the hash that models and results record) stays what it was before they existed.
/// Their meaning, units and defaults are documented in `default_scene.toml` beside the others;
/// here only their names and types, for the unknown-key check and integer coercion. Which keys
/// each `tissue.motion.kind` takes is the deserialiser's check (`TissueMotionConfig`).
pub(crate) const OPTIONAL_KEYS_TOML: &str = r#"
[tissue.motion]
kind = "sine"
amplitude_m = [0.0, 0.0, 0.0]
frequency_hz = 0.0
phase_rad = 0.0
recording_csv = ""

[trajectory]
targets_follow_tissue = false
"#;

/// Checks that every key of `doc` exists in `schema` (recursively, with tables where the schema has
/// tables).
pub(crate) fn check_known(doc: &Table, schema: &Table, prefix: &str) -> Result<(), ConfigError> {
    for (key, value) in doc {
        let key_path = full_key(prefix, key);
        let Some(expected) = schema.get(key) else {
            return Err(ConfigError::UnknownKey {
                key: key_path,
                expected: schema.keys().cloned().collect::<Vec<_>>().join(", "),
            });
        };
        match (value, expected) {
            (Value::Table(sub), Value::Table(sub_schema)) => {
                check_known(sub, sub_schema, &key_path)?;
            }
            (other, Value::Table(_)) => {
                return Err(ConfigError::WrongType {
                    key: key_path,
                    message: format!("expected a table (section), found {}", other.type_str()),
                });
            }
            (Value::Table(_), _) => {
                return Err(ConfigError::WrongType {
                    key: key_path,
                    message: format!("expected {}, found a table", expected.type_str()),
                });
            }
            _ => {}
        }
    }
    Ok(())
}

/// Checks that every key of `required` is present in `doc` (recursively).
pub(crate) fn check_complete(
    doc: &Table,
    required: &Table,
    prefix: &str,
) -> Result<(), ConfigError> {
    for (key, expected) in required {
        let key_path = full_key(prefix, key);
        match (doc.get(key), expected) {
            (None, _) => return Err(ConfigError::MissingKey { key: key_path }),
            (Some(Value::Table(sub)), Value::Table(sub_required)) => {
                check_complete(sub, sub_required, &key_path)?;
            }
            _ => {}
        }
    }
    Ok(())
}

/// Writes `over` into `base`: tables merge key by key, any other value replaces the base's.
pub(crate) fn deep_merge(base: &mut Table, over: Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(Value::Table(base_sub)), Value::Table(over_sub)) => {
                deep_merge(base_sub, over_sub)
            }
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// Turns integers into floats wherever the schema holds a float (also inside arrays), so that
/// `young_pa = 50000` reads as 50000.0.
pub(crate) fn coerce_integers(doc: &mut Table, schema: &Table) {
    for (key, value) in doc.iter_mut() {
        if let Some(expected) = schema.get(key) {
            coerce_value(value, expected);
        }
    }
}

fn coerce_value(value: &mut Value, expected: &Value) {
    match (value, expected) {
        (Value::Table(sub), Value::Table(sub_schema)) => coerce_integers(sub, sub_schema),
        (v @ Value::Integer(_), Value::Float(_)) => {
            if let Value::Integer(i) = *v {
                *v = Value::Float(i as f64);
            }
        }
        (Value::Array(items), Value::Array(schema_items)) => {
            if let Some(first) = schema_items.first() {
                for item in items.iter_mut() {
                    coerce_value(item, first);
                }
            }
        }
        _ => {}
    }
}

/// Maps a deserialisation error to [`ConfigError::WrongType`], recovering the key path that the
/// TOML deserialiser appends as "in `section.key`".
pub(crate) fn wrong_type(error: &toml::de::Error) -> ConfigError {
    let text = error.to_string();
    let (message, key) = match text.rsplit_once("\nin `") {
        Some((message, key)) => (message.trim(), key.trim().trim_end_matches('`')),
        None => (text.trim(), "(document)"),
    };
    ConfigError::WrongType {
        key: key.to_string(),
        message: message.to_string(),
    }
}
