//! Parameter validation, section properties, checked quaternions and the RCM orientation.

use nalgebra::{UnitQuaternion, Vector3};
use needlers_core::needle::{quaternion_from_wxyz, rcm_orientation, Needle, NeedleParams, Section};
use needlers_core::NeedlersError;

fn rejected(p: NeedleParams, name: &str) {
    match Needle::new(p) {
        Err(NeedlersError::InvalidParameter { name: got, .. }) => assert_eq!(got, name),
        other => panic!("expected InvalidParameter({name}), got {other:?}"),
    }
}

#[test]
fn bad_parameters_are_named() {
    let d = NeedleParams::default();
    rejected(NeedleParams { length_m: 0.0, ..d }, "length_m");
    rejected(
        NeedleParams {
            length_m: f64::NAN,
            ..d
        },
        "length_m",
    );
    rejected(
        NeedleParams {
            radius_m: -1e-3,
            ..d
        },
        "radius_m",
    );
    rejected(
        NeedleParams {
            radius_m: f64::INFINITY,
            ..d
        },
        "radius_m",
    );
    rejected(
        NeedleParams {
            inner_radius_m: 0.5e-3,
            ..d
        },
        "inner_radius_m",
    );
    rejected(
        NeedleParams {
            inner_radius_m: -1e-4,
            ..d
        },
        "inner_radius_m",
    );
    rejected(NeedleParams { elements: 0, ..d }, "elements");
    // Refused before anything is allocated (`1 << 40` elements used to abort on allocation).
    rejected(
        NeedleParams {
            elements: needlers_core::needle::MAX_NEEDLE_ELEMENTS + 1,
            ..d
        },
        "elements",
    );
    rejected(
        NeedleParams {
            elements: 1 << 40,
            ..d
        },
        "elements",
    );
    rejected(NeedleParams { poisson: 0.5, ..d }, "poisson");
    rejected(NeedleParams { poisson: -1.0, ..d }, "poisson");
    rejected(NeedleParams { young_pa: 0.0, ..d }, "young_pa");
    rejected(
        NeedleParams {
            density_kg_m3: -1.0,
            ..d
        },
        "density_kg_m3",
    );
    rejected(
        NeedleParams {
            rayleigh_mass: -0.1,
            ..d
        },
        "rayleigh_mass",
    );
    rejected(
        NeedleParams {
            rayleigh_stiffness: f64::NAN,
            ..d
        },
        "rayleigh_stiffness",
    );
    let msg = Needle::new(NeedleParams { poisson: 0.7, ..d })
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("poisson") && msg.contains("0.7") && msg.contains("(-1, 0.5)"),
        "{msg}"
    );
}

#[test]
fn section_properties() {
    let s = Section::circular(0.5e-3, 0.0, 0.3).unwrap();
    let pi = std::f64::consts::PI;
    assert!((s.area_m2 - pi * 0.25e-6).abs() < 1e-20);
    assert!((s.inertia_m4 - pi * 0.0625e-12 / 4.0).abs() < 1e-28);
    assert_eq!(s.polar_m4, 2.0 * s.inertia_m4);
    assert!((s.shear_coefficient - 7.8 / 8.8).abs() < 1e-15);
    // Thin-walled limit of Cowper's tube coefficient: 2 (1 + nu) / (4 + 3 nu).
    let t = Section::circular(1e-3, 0.99999e-3, 0.3).unwrap();
    assert!((t.shear_coefficient - 2.6 / 4.9).abs() < 1e-4);
}

#[test]
fn quaternion_from_raw_components() {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let q = quaternion_from_wxyz([h, 0.0, h, 0.0]).unwrap();
    assert!((q * Vector3::z() - Vector3::x()).norm() < 1e-15);
    for bad in [
        [1.0, 1e-4, 0.0, 0.0],
        [0.0; 4],
        [f64::NAN, 0.0, 0.0, 0.0],
        [2.0, 0.0, 0.0, 0.0],
    ] {
        assert!(matches!(
            quaternion_from_wxyz(bad),
            Err(NeedlersError::InvalidParameter { ref name, .. }) if name == "quaternion"
        ));
    }
    let mut n = Needle::new(NeedleParams::default()).unwrap();
    let bad = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(2.0, 0.0, 0.0, 0.0));
    assert!(n.set_base_pose(Vector3::zeros(), bad).is_err());
    assert!(n
        .set_base_pose(Vector3::new(f64::NAN, 0.0, 0.0), UnitQuaternion::identity())
        .is_err());
}

#[test]
fn rcm_orientation_points_through_rcm_without_roll() {
    let mut state = 12345u64;
    let mut rnd = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let rcm = Vector3::new(0.001, -0.002, 0.0);
    for _ in 0..1000 {
        let base = Vector3::new(0.1 * rnd(), 0.1 * rnd(), -0.15 + 0.1 * rnd());
        let q = rcm_orientation(&base, &rcm).unwrap();
        let d = (rcm - base).normalize();
        assert!((q * Vector3::z() - d).norm() < 1e-12);
        // No roll: the rotation axis is perpendicular to the rest axis.
        assert!(q.quaternion().k.abs() < 1e-15);
    }
    // Anti-parallel: a half-turn about a fixed perpendicular axis.
    let q = rcm_orientation(&Vector3::new(0.0, 0.0, 0.1), &Vector3::zeros()).unwrap();
    assert!((q * Vector3::z() + Vector3::z()).norm() < 1e-15);
    assert!(q.quaternion().k.abs() < 1e-15);
    // Base on the RCM point, or non-finite input.
    assert!(rcm_orientation(&rcm, &(rcm + Vector3::new(1e-13, 0.0, 0.0))).is_err());
    assert!(rcm_orientation(&Vector3::new(f64::NAN, 0.0, 0.0), &rcm).is_err());
}
