//! Centreline interpolation, its velocity Jacobian (finite differences) and projection.

use nalgebra::{UnitQuaternion, Vector3};
use needlers_core::needle::{Needle, NeedleParams};

fn bent_needle() -> Needle {
    let mut n = Needle::new(NeedleParams {
        elements: 8,
        ..NeedleParams::default()
    })
    .unwrap();
    let (l, ei) = (0.18, 200e9 * n.section().inertia_m4);
    n.solve_static_tip(
        Vector3::new(0.8 * ei / (l * l), 0.3 * ei / (l * l), 0.0),
        100,
        1e-9,
    )
    .unwrap();
    n
}

#[test]
fn straight_needle_interpolates_linearly() {
    let n = Needle::new(NeedleParams::default()).unwrap();
    let le = n.params().element_length_m();
    let p = n.centreline_point(5, 0.25).unwrap();
    assert!((p.position - Vector3::new(0.0, 0.0, 5.25 * le)).norm() < 1e-15);
    assert!((p.tangent.into_inner() - Vector3::z()).norm() < 1e-15);
    assert!((n.tip_position() - Vector3::new(0.0, 0.0, 0.18)).norm() < 1e-15);
    assert!(n.centreline_point(36, 0.0).is_err());
    assert!(n.centreline_point(0, 1.5).is_err());
}

#[test]
fn jacobian_matches_finite_differences() {
    let n = bent_needle();
    let (e, s) = (3, 0.37);
    let p = n.centreline_point(e, s).unwrap();
    let eps = 1e-7;
    let mut worst = 0.0_f64;
    for c in 0..12 {
        let node = e + c / 6;
        let k = c % 6;
        let eval = |sign: f64| {
            let mut m = n.clone();
            let mut x = m.positions()[node];
            let mut q = m.orientations()[node];
            if k < 3 {
                x[k] += sign * eps;
            } else {
                let mut w = Vector3::zeros();
                w[k - 3] = sign * eps;
                q = UnitQuaternion::from_scaled_axis(w) * q;
            }
            m.set_node_pose(node, x, q).unwrap();
            m.centreline_point(e, s).unwrap().position
        };
        let fd = (eval(1.0) - eval(-1.0)) / (2.0 * eps);
        worst = worst.max((fd - p.jacobian.column(c)).norm());
    }
    assert!(worst < 1e-7, "Jacobian error {worst}");
    // The tangent is the normalised derivative along s.
    let h = 1e-6;
    let d = n.centreline_point(e, s + h).unwrap().position
        - n.centreline_point(e, s - h).unwrap().position;
    assert!((d.normalize() - p.tangent.into_inner()).norm() < 1e-8);
}

#[test]
fn projection_recovers_offset_points() {
    let n = bent_needle();
    for (e, s) in [(0, 0.5), (2, 0.1), (5, 0.77), (7, 0.99)] {
        let p = n.centreline_point(e, s).unwrap();
        // Offset perpendicular to the tangent by 0.3 mm.
        let normal = p.tangent.cross(&Vector3::new(0.3, -0.5, 0.8)).normalize();
        let q = p.position + 3e-4 * normal;
        let proj = n.project(&q).unwrap();
        assert_eq!(proj.element, e);
        assert!((proj.s - s).abs() < 1e-6, "s {} vs {s}", proj.s);
        assert!((proj.distance_m - 3e-4).abs() < 1e-9);
    }
    // Beyond the tip the closest point is the tip itself.
    let beyond = n.tip_position() + 0.01 * n.tip_direction().into_inner();
    let proj = n.project(&beyond).unwrap();
    assert_eq!((proj.element, proj.s), (7, 1.0));
}
