//! Scene configuration: defaults, overrides, rejection of bad files, and writing back.

use needlers_core::scene::{
    packaged_scene_toml, ConfigError, FoamFace, SceneConfig, DEFAULT_SCENE_TOML, PACKAGED_SCENES,
};
use needlers_core::NeedlersError;

fn default() -> SceneConfig {
    SceneConfig::default_scene().expect("the built-in scene is valid")
}

#[test]
fn default_scene_parses_validates_and_holds_the_documented_values() {
    let c = default();
    assert_eq!(c.tissue.size_m, [0.1, 0.1, 0.14]);
    assert!(c.tissue.grading.enabled);
    assert_eq!(c.tissue.node_count(), 3549);
    assert_eq!(c.tissue.young_pa, 10_000.0);
    assert_eq!(
        c.tissue.fixed_faces,
        vec![FoamFace::Bottom, FoamFace::Sides]
    );
    assert_eq!(c.needle.young_pa, 2e11);
    assert_eq!(c.needle.elements, 28);
    assert_eq!(c.needle.radius_m, 0.001);
    assert_eq!(c.interaction.puncture_force_n, 0.3);
    assert_eq!(c.simulation.dt_s, 0.01);
    assert_eq!(c.simulation.gravity_m_s2, [0.0; 3]);
    assert_eq!(c.controller.insertion_speed_m_s, 0.0116);
    assert_eq!(
        c.trajectory.grid_counts[0] * c.trajectory.grid_counts[1],
        105
    );
    let s = c.solver_settings();
    assert_eq!((s.tolerance_m, s.max_iterations), (1e-9, 1000));
    // The shipped file is itself a complete configuration.
    assert_eq!(SceneConfig::from_toml(DEFAULT_SCENE_TOML).unwrap(), c);
}

#[test]
fn one_override_keeps_every_other_value() {
    let c = SceneConfig::from_toml_with_defaults("[tissue]\nyoung_pa = 50000\n").unwrap();
    let mut expected = default();
    expected.tissue.young_pa = 50_000.0;
    assert_eq!(c, expected);
    // Several sections, an array and a list at once.
    let user = "[needle]\nelements = 20\n[tissue]\ncells = [4, 4, 6]\nfixed_faces = [\"bottom\"]\n";
    let c = SceneConfig::from_toml_with_defaults(user).unwrap();
    assert_eq!(c.needle.elements, 20);
    assert_eq!(c.tissue.cells, [4, 4, 6]);
    assert_eq!(c.tissue.fixed_faces, vec![FoamFace::Bottom]);
    assert_eq!(c.tissue.poisson, 0.3);
    assert_eq!(c.needle.radius_m, 0.001);
    // An empty user file is the default scene.
    assert_eq!(SceneConfig::from_toml_with_defaults("").unwrap(), default());
}

#[test]
fn unknown_keys_are_rejected_by_name() {
    let e = SceneConfig::from_toml_with_defaults("[tissue]\nyoungs_modulus = 1.0\n").unwrap_err();
    assert!(matches!(&e, ConfigError::UnknownKey { key, .. } if key == "tissue.youngs_modulus"));
    assert!(e.to_string().contains("tissue.youngs_modulus"), "{e}");
    assert!(
        e.to_string().contains("young_pa"),
        "lists the allowed keys: {e}"
    );
    let e = SceneConfig::from_toml_with_defaults("[robot]\nspeed = 1.0\n").unwrap_err();
    assert!(
        matches!(&e, ConfigError::UnknownKey { key, .. } if key == "robot"),
        "{e}"
    );
    let e = SceneConfig::from_toml_with_defaults("dt_s = 0.01\n").unwrap_err();
    assert!(e.to_string().contains("`dt_s`"), "{e}");
}

#[test]
fn out_of_range_values_are_rejected_with_key_and_value() {
    let e = SceneConfig::from_toml_with_defaults("[tissue]\npoisson = 0.5\n").unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("tissue.poisson") && msg.contains("0.5"),
        "{msg}"
    );
    assert!(matches!(e, ConfigError::OutOfRange { .. }));
    for (user, key) in [
        ("[tissue]\nyoung_pa = -3.0", "tissue.young_pa"),
        ("[tissue]\ncells = [8, 0, 12]", "tissue.cells[1]"),
        ("[tissue]\nsize_m = [0.1, 0.1, 0.0]", "tissue.size_m[2]"),
        ("[tissue]\nfixed_faces = []", "tissue.fixed_faces"),
        (
            "[tissue]\nfixed_faces = [\"bottom\", \"bottom\"]",
            "tissue.fixed_faces[1]",
        ),
        ("[needle]\ninner_radius_m = 0.001", "needle.inner_radius_m"),
        ("[needle]\npoisson = -1.0", "needle.poisson"),
        ("[needle]\nelements = 0", "needle.elements"),
        ("[needle]\nelements = 2147483648", "needle.elements"),
        ("[tissue]\nsize_m = [1e150, 0.1, 0.14]", "tissue.size_m[0]"),
        (
            "[interaction]\ncutting_force_n = 0.0",
            "interaction.cutting_force_n",
        ),
        (
            "[interaction]\ncoupling_spacing_m = 0.2",
            "interaction.coupling_spacing_m",
        ),
        (
            "[interaction]\nsolver_max_iterations = 0",
            "interaction.solver_max_iterations",
        ),
        (
            "[interaction]\nsolver_max_iterations = 2147483648",
            "interaction.solver_max_iterations",
        ),
        (
            "[trajectory]\ngrid_counts = [100000, 100000]",
            "trajectory.grid_counts",
        ),
        ("[simulation]\ndt_s = 0.0", "simulation.dt_s"),
        (
            "[simulation]\ntip_start_height_m = -0.001",
            "simulation.tip_start_height_m",
        ),
        (
            "[simulation]\ntangent_max_rotation_rad = -0.001",
            "simulation.tangent_max_rotation_rad",
        ),
        (
            "[simulation]\ngravity_m_s2 = [0.0, 0.0, nan]",
            "simulation.gravity_m_s2[2]",
        ),
        (
            "[controller]\nrobot_speed_limit_m_s = 0.0",
            "controller.robot_speed_limit_m_s",
        ),
        (
            "[controller]\nregularisation = -1e-3",
            "controller.regularisation",
        ),
        ("[trajectory]\ndepth_m = 0.14", "trajectory.depth_m"),
        (
            "[trajectory]\ngrid_x_m = [0.01, -0.01]",
            "trajectory.grid_x_m",
        ),
        (
            "[trajectory]\ncurve_amplitude_m = 0.04",
            "trajectory.grid_x_m",
        ),
    ] {
        match SceneConfig::from_toml_with_defaults(user) {
            Err(ConfigError::OutOfRange { key: k, .. }) => assert_eq!(k, key, "for {user:?}"),
            other => panic!("{user:?}: expected out of range `{key}`, got {other:?}"),
        }
    }
}

#[test]
fn type_mismatches_are_rejected_by_name() {
    for (user, key) in [
        ("[tissue]\nyoung_pa = \"soft\"", "tissue.young_pa"),
        ("[tissue]\ncells = [8, 8]", "tissue.cells"),
        ("[tissue]\ncells = [8, -8, 12]", "tissue.cells"),
        ("[needle]\nelements = 36.5", "needle.elements"),
        ("[tissue]\nfixed_faces = [\"floor\"]", "tissue.fixed_faces"),
        ("tissue = 3", "tissue"),
        ("[tissue.young_pa]\nvalue = 1.0", "tissue.young_pa"),
    ] {
        match SceneConfig::from_toml_with_defaults(user) {
            Err(e @ ConfigError::WrongType { .. }) => {
                let ConfigError::WrongType { key: k, .. } = &e else {
                    unreachable!()
                };
                assert_eq!(k, key, "for {user:?}: {e}");
                assert!(e.to_string().contains(key));
            }
            other => panic!("{user:?}: expected wrong type for `{key}`, got {other:?}"),
        }
    }
}

#[test]
fn a_complete_file_must_set_every_key() {
    let without: String = DEFAULT_SCENE_TOML
        .lines()
        .filter(|l| !l.starts_with("elements"))
        .map(|l| format!("{l}\n"))
        .collect();
    let e = SceneConfig::from_toml(&without).unwrap_err();
    assert_eq!(
        e,
        ConfigError::MissingKey {
            key: "needle.elements".into()
        }
    );
    // The same text is fine over the defaults.
    assert_eq!(
        SceneConfig::from_toml_with_defaults(&without).unwrap(),
        default()
    );
    let e = SceneConfig::from_toml("[tissue]\nyoung_pa = 1.0\n").unwrap_err();
    assert!(matches!(e, ConfigError::MissingKey { .. }), "{e}");
}

#[test]
fn syntax_errors_give_the_location() {
    let e = SceneConfig::from_toml_with_defaults("[tissue]\nyoung_pa = = 3\n").unwrap_err();
    assert!(matches!(e, ConfigError::Syntax { .. }));
    assert!(e.to_string().contains("line 2"), "{e}");
}

#[test]
fn to_toml_round_trips_exactly() {
    let mut c = default();
    assert_eq!(SceneConfig::from_toml(&c.to_toml().unwrap()).unwrap(), c);
    c.tissue.young_pa = 0.1 + 0.2; // not exactly representable in short decimal
    c.needle.inner_radius_m = 1.0 / 3.0 * 1e-3 * 0.3;
    c.tissue.fixed_faces = vec![FoamFace::XMin, FoamFace::YMax, FoamFace::Bottom];
    c.simulation.gravity_m_s2 = [0.0, 0.0, 9.81];
    let text = c.to_toml().unwrap();
    assert_eq!(SceneConfig::from_toml(&text).unwrap(), c, "{text}");
}

#[test]
fn config_errors_become_needlers_errors_and_files_are_read() {
    let e: NeedlersError = SceneConfig::from_toml_with_defaults("[tissue]\npoisson = 0.7")
        .unwrap_err()
        .into();
    assert!(
        matches!(&e, NeedlersError::Config(m) if m.contains("tissue.poisson")),
        "{e}"
    );

    let dir = std::env::temp_dir().join(format!("needlers-scene-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("scene.toml");
    std::fs::write(&path, "[controller]\nentry_weight = 4.0\n").unwrap();
    let c = SceneConfig::from_path_with_defaults(&path).unwrap();
    assert_eq!(c.controller.entry_weight, 4.0);
    std::fs::remove_dir_all(&dir).unwrap();
    let e = SceneConfig::from_path_with_defaults(&path).unwrap_err();
    assert!(matches!(e, ConfigError::Io { .. }), "{e}");
}

const GRADED: &str = "[tissue.grading]\nenabled = true\n";

#[test]
fn a_file_that_sets_cells_and_not_the_grading_gets_that_uniform_grid() {
    let c = SceneConfig::from_toml_with_defaults("[tissue]\ncells = [10, 10, 14]\n").unwrap();
    assert!(!c.tissue.grading.enabled);
    assert_eq!(c.tissue.grading.grading(), None);
    let mesh = c.tissue.mesh().unwrap();
    let uniform = needlers_core::mesh::box_mesh([0.1, 0.1, 0.14], [10, 10, 14]).unwrap();
    assert_eq!(mesh.nodes(), uniform.nodes());
    assert_eq!(mesh.tets(), uniform.tets());
    assert_eq!(c.tissue.node_count(), 1815);
    // Other tissue keys leave the default's grading on.
    let c = SceneConfig::from_toml_with_defaults("[tissue]\nyoung_pa = 20000.0\n").unwrap();
    assert!(c.tissue.grading.enabled);
    // Saying `enabled` wins over the rule either way.
    let both = "[tissue]\ncells = [4, 4, 6]\n[tissue.grading]\nenabled = true\n";
    let c = SceneConfig::from_toml_with_defaults(both).unwrap();
    assert_eq!(c.tissue.node_count(), 3549);
    // Disabled values are not checked: they may be kept for another box.
    let user = "[tissue.grading]\nenabled = false\ngrowth_ratio = 7.0\nfine_depth_m = 0.5\n";
    let c = SceneConfig::from_toml_with_defaults(user).unwrap();
    assert_eq!(c.tissue.grading.growth_ratio, 7.0);
    assert_eq!(c.tissue.node_count(), 1815);
    // A complete scene is read as written: the rule only fills in what a partial file leaves out.
    let mut complete = default();
    complete.tissue.grading.enabled = false;
    let text = complete.to_toml().unwrap();
    assert!(
        !SceneConfig::from_toml(&text)
            .unwrap()
            .tissue
            .grading
            .enabled
    );
}

#[test]
fn the_documented_grading_meshes_as_stated() {
    let c = SceneConfig::from_toml_with_defaults(GRADED).unwrap();
    let g = c.tissue.grading.grading().unwrap();
    assert_eq!(
        (g.fine_spacing_m, g.fine_half_width_m, g.fine_depth_m),
        (0.007, 0.021, 0.126)
    );
    assert_eq!((g.growth_ratio, g.coarse_spacing_m), (1.25, 0.012));
    let grid = c.tissue.grid().unwrap();
    assert_eq!(grid.cells(), [12, 12, 20]);
    assert_eq!(c.tissue.node_count(), 3549);
    assert_eq!(c.tissue.mesh().unwrap().tets().len(), 17_280);
    // `cells` is ignored by a graded grid.
    let c2 =
        SceneConfig::from_toml_with_defaults(&format!("{GRADED}[tissue]\ncells = [1, 1, 1]\n"));
    assert_eq!(c2.unwrap().tissue.grid().unwrap(), grid);
    // Written back and read again, the grading survives exactly.
    assert_eq!(SceneConfig::from_toml(&c.to_toml().unwrap()).unwrap(), c);
}

#[test]
fn bad_gradings_are_rejected_by_full_key() {
    for (user, key) in [
        ("growth_ratio = 1.0", "tissue.grading.growth_ratio"),
        ("growth_ratio = 2", "tissue.grading.growth_ratio"),
        ("fine_spacing_m = 0", "tissue.grading.fine_spacing_m"),
        ("fine_spacing_m = 0.08", "tissue.grading.fine_spacing_m"),
        (
            "fine_half_width_m = 0.06",
            "tissue.grading.fine_half_width_m",
        ),
        ("fine_depth_m = -0.01", "tissue.grading.fine_depth_m"),
        (
            "coarse_spacing_m = 0.002",
            "tissue.grading.coarse_spacing_m",
        ),
        (
            "fine_half_width_m = 0.0475",
            "tissue.grading.fine_half_width_m",
        ),
        (
            "fine_spacing_m = 0.001\nfine_depth_m = 0.02",
            "tissue.grading.coarse_spacing_m",
        ),
        (
            "fine_spacing_m = 0.0005\ncoarse_spacing_m = 0.001",
            "tissue.grading",
        ),
    ] {
        match SceneConfig::from_toml_with_defaults(&format!("{GRADED}{user}\n")) {
            Err(e @ ConfigError::OutOfRange { .. }) => {
                let ConfigError::OutOfRange { key: k, .. } = &e else {
                    unreachable!()
                };
                assert_eq!(k, key, "for {user:?}: {e}");
            }
            other => panic!("{user:?}: expected out of range `{key}`, got {other:?}"),
        }
    }
    let e = SceneConfig::from_toml_with_defaults(&format!("{GRADED}growth_ratio = 1.6\n"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("tissue.grading.growth_ratio") && e.contains("1.6") && e.contains("(1, 1.5]"),
        "{e}"
    );
    let e = SceneConfig::from_toml_with_defaults("[tissue.grading]\nratio = 1.2\n").unwrap_err();
    assert!(
        matches!(&e, ConfigError::UnknownKey { key, .. } if key == "tissue.grading.ratio"),
        "{e}"
    );
    let e = SceneConfig::from_toml_with_defaults("[tissue]\ncells = [100, 100, 100]\n");
    assert!(
        matches!(&e, Err(ConfigError::OutOfRange { key, .. }) if key == "tissue.cells"),
        "{e:?}"
    );
}

#[test]
fn packaged_scenes_resolve_by_name_and_an_unknown_name_is_refused() {
    for (name, _) in PACKAGED_SCENES {
        SceneConfig::packaged(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    assert_eq!(SceneConfig::packaged("steerable").unwrap(), default());
    let thin = SceneConfig::packaged("thin-needle").unwrap();
    assert_eq!(
        (
            thin.needle.radius_m,
            thin.tissue.young_pa,
            thin.tissue.cells
        ),
        (0.0005, 30_000.0, [8, 8, 12])
    );
    assert!(packaged_scene_toml("thin-needle").is_some());
    // `uniform-10mm`: the default scene on the uniform grid its header documents.
    let uniform = SceneConfig::packaged("uniform-10mm").unwrap();
    assert!(!uniform.tissue.grading.enabled);
    assert_eq!(uniform.tissue.grid().unwrap().cells(), [10, 10, 14]);
    assert_eq!(uniform.tissue.node_count(), 1815);
    assert_eq!(uniform.tissue.mesh().unwrap().tets().len(), 8400);
    assert_eq!(uniform.interaction.coupling_spacing_m, 0.003);
    assert_eq!(uniform.simulation.tangent_max_rotation_rad, 0.005);
    assert_eq!(uniform.needle, default().needle);
    assert_eq!(
        (uniform.tissue.young_pa, uniform.tissue.size_m),
        (default().tissue.young_pa, default().tissue.size_m)
    );
    let e = SceneConfig::packaged("thick-needle").unwrap_err();
    assert!(matches!(&e, ConfigError::UnknownScene { name, .. } if name == "thick-needle"));
    assert!(e.to_string().contains("thin-needle, steerable"), "{e}");
}
