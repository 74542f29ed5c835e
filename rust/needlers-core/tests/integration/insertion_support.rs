//! Small scenes for insertion tests (coarse foam, short needle) so debug builds stay fast.

#![allow(dead_code)]

use nalgebra::Vector3;
use needlers_core::insertion::{Insertion, StepReport};
use needlers_core::scene::{packaged_scene_toml, SceneConfig};

/// The packaged `thin-needle` scene (whose physics these tests' bounds were set on) on a coarse
/// 6 x 6 x 8 foam grid (even counts keep the mesh symmetric about the insertion axis) with an
/// 18-element needle, plus `extra` TOML overrides.
pub fn small_config(extra: &str) -> SceneConfig {
    let mut doc: toml::Table = packaged_scene_toml("thin-needle")
        .expect("packaged scene")
        .parse()
        .unwrap();
    merge(
        &mut doc,
        "[tissue]\ncells = [6, 6, 8]\n[needle]\nelements = 18\n",
    );
    merge(&mut doc, extra);
    SceneConfig::from_toml_with_defaults(&toml::to_string(&doc).unwrap()).expect("valid test scene")
}

/// Sets every key of the TOML document `extra` in `doc`, section by section.
fn merge(doc: &mut toml::Table, extra: &str) {
    let extra: toml::Table = extra.parse().expect("valid TOML override");
    for (section, values) in extra {
        let target = doc
            .entry(section)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let (Some(t), toml::Value::Table(v)) = (target.as_table_mut(), values) {
            t.extend(v);
        }
    }
}

pub fn small_scene(extra: &str) -> Insertion {
    Insertion::new(small_config(extra)).expect("scene builds")
}

/// Axial push at the insertion speed for `steps` steps; returns every report.
pub fn push(sim: &mut Insertion, steps: usize, dq: Vector3<f64>) -> Vec<StepReport> {
    (0..steps).map(|_| sim.step(&dq).expect("step")).collect()
}

/// The default insertion step along +z (m).
pub fn axial_step() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, 1.16e-4)
}
