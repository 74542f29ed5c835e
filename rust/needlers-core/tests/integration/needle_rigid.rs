//! Rigid motions of the base: after any rigid base motion (including 90-degree turns about
//! several axes) the needle relaxes to a straight, stress-free configuration along the new axis.

use nalgebra::{UnitQuaternion, Vector3};
use needlers_core::needle::{Needle, NeedleParams, NodalLoads};

fn check_straight(n: &mut Needle, r: &UnitQuaternion<f64>, c: &Vector3<f64>) {
    let le = n.params().element_length_m();
    for i in 0..n.node_count() {
        let expect = c + r * Vector3::new(0.0, 0.0, i as f64 * le);
        let err = (n.positions()[i] - expect).norm();
        assert!(err < 1e-9, "node {i} off by {err} m");
        assert!(n.orientations()[i].angle_to(r) < 1e-9);
    }
    let f = n.internal_forces().unwrap();
    assert!(f.iter().all(|v| v.abs() < 1e-6), "residual force");
}

#[test]
fn static_relaxation_after_rigid_base_motion() {
    let quarter = std::f64::consts::FRAC_PI_2;
    for w in [
        Vector3::new(quarter, 0.0, 0.0),
        Vector3::new(0.0, -quarter, 0.0),
        Vector3::new(0.0, 0.0, quarter),
        Vector3::new(0.6, 0.9, -0.4),
    ] {
        let mut n = Needle::new(NeedleParams {
            elements: 12,
            ..NeedleParams::default()
        })
        .unwrap();
        let r = UnitQuaternion::from_scaled_axis(w);
        let c = Vector3::new(0.01, 0.02, -0.03);
        // The robot turns the base in 10 increments; the shaft follows quasi-statically.
        let zero = NodalLoads::zeros(n.node_count());
        for k in 1..=10 {
            let rk = UnitQuaternion::from_scaled_axis(w * (k as f64 / 10.0));
            n.set_base_pose(c * (k as f64 / 10.0), rk).unwrap();
            n.solve_static(&zero, 60, 1e-10).unwrap();
        }
        check_straight(&mut n, &r, &c);
    }
}

#[test]
fn dynamic_relaxation_after_rigid_base_motion() {
    let mut n = Needle::new(NeedleParams {
        elements: 10,
        ..NeedleParams::default()
    })
    .unwrap();
    let zero = NodalLoads::zeros(n.node_count());
    let w = Vector3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0);
    let c = Vector3::new(0.0, 0.0, 0.01);
    for k in 1..=20 {
        let f = k as f64 / 20.0;
        n.set_base_pose(c * f, UnitQuaternion::from_scaled_axis(w * f))
            .unwrap();
        n.step(0.01, &zero).unwrap();
    }
    for _ in 0..400 {
        n.step(0.01, &zero).unwrap();
    }
    check_straight(&mut n, &UnitQuaternion::from_scaled_axis(w), &c);
}
