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

/// Checks that every key of `doc` exists in `schema` (recursively, with tables where the schema has
/// tables) and, if `require_all`, that every schema key is present in `doc`.
pub(crate) fn check_keys(
    doc: &Table,
    schema: &Table,
    prefix: &str,
    require_all: bool,
) -> Result<(), ConfigError> {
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
                check_keys(sub, sub_schema, &key_path, require_all)?;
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
    if require_all {
        if let Some(key) = schema.keys().find(|k| !doc.contains_key(*k)) {
            return Err(ConfigError::MissingKey {
                key: full_key(prefix, key),
            });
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
