//! Static needle tests against beam theory: small-load cantilever (Timoshenko, and how far
//! Euler-Bernoulli is off for a short thick beam), large-deflection elastica (Bisshopp-Drucker),
//! pure bending into a circular arc, axial and torsional stiffness.

use nalgebra::{UnitQuaternion, Vector3};
use needlers_core::needle::{Needle, NeedleParams, NodalLoads};

fn needle(params: NeedleParams) -> Needle {
    Needle::new(params).unwrap()
}

fn bending_stiffness(n: &Needle) -> f64 {
    n.params().young_pa * n.section().inertia_m4
}

/// Tip deflection (m) and tip rotation (rad) of a cantilever under a small transverse tip load,
/// compared with Timoshenko theory; returns (relative deflection error, relative rotation error,
/// relative error of the Euler-Bernoulli deflection formula).
fn cantilever_errors(params: NeedleParams) -> (f64, f64, f64) {
    let mut n = needle(params);
    let (l, ei) = (params.length_m, bending_stiffness(&n));
    let s = *n.section();
    let g = params.shear_modulus_pa();
    // Small enough that geometric nonlinearity (~ (w/L)^2) is far below the tolerance.
    let p = 1e-5 * ei / (l * l);
    n.solve_static_tip(Vector3::new(p, 0.0, 0.0), 50, 1e-9)
        .unwrap();
    let w = n.tip_position().x;
    let rot = n.tip_direction().x.asin();
    let bending = p * l.powi(3) / (3.0 * ei);
    let timoshenko = bending + p * l / (s.shear_coefficient * g * s.area_m2);
    let rot_ref = p * l * l / (2.0 * ei);
    (
        (w - timoshenko).abs() / timoshenko,
        (rot - rot_ref).abs() / rot_ref,
        (w - bending).abs() / w,
    )
}

#[test]
fn slender_cantilever_matches_beam_theory() {
    let (dw, dr, _) = cantilever_errors(NeedleParams {
        elements: 20,
        ..NeedleParams::default()
    });
    println!("slender: deflection error {dw:e}, rotation error {dr:e}");
    assert!(dw < 0.01 && dr < 0.01);
}

#[test]
fn short_thick_cantilever_needs_shear() {
    // L / r = 5: shear adds ~9 % to the deflection.
    let (dw, dr, eb) = cantilever_errors(NeedleParams {
        length_m: 0.01,
        radius_m: 2e-3,
        elements: 4,
        ..NeedleParams::default()
    });
    println!(
        "thick: Timoshenko error {dw:e}, rotation error {dr:e}, Euler-Bernoulli off by {eb:e}"
    );
    assert!(dw < 0.01 && dr < 0.01);
    assert!(
        eb > 0.05,
        "shear should matter: Euler-Bernoulli off by only {eb}"
    );
}

#[test]
fn hollow_cantilever_matches_beam_theory() {
    let (dw, dr, _) = cantilever_errors(NeedleParams {
        length_m: 0.02,
        radius_m: 1e-3,
        inner_radius_m: 0.6e-3,
        elements: 6,
        ..NeedleParams::default()
    });
    assert!(dw < 0.01 && dr < 0.01, "{dw} {dr}");
}

#[test]
fn elastica_fixed_direction_tip_load() {
    // P L^2 / (E I) = 1 (Bisshopp and Drucker 1945): tip drops 0.3017 L and moves in 0.0564 L.
    let mut n = needle(NeedleParams {
        elements: 30,
        ..NeedleParams::default()
    });
    let (l, ei) = (n.params().length_m, bending_stiffness(&n));
    let sol = n
        .solve_static_tip(Vector3::new(ei / (l * l), 0.0, 0.0), 100, 1e-8)
        .unwrap();
    let tip = n.tip_position() / l;
    let (drop, shortening) = (tip.x, 1.0 - tip.z);
    println!(
        "elastica: drop {drop:.5} L, shortening {shortening:.5} L, {} iterations, residual {:e}",
        sol.iterations, sol.residual
    );
    assert!((drop - 0.3017).abs() < 0.01 * 0.3017);
    assert!((shortening - 0.0564).abs() < 0.01 * 0.0564);
    assert!(tip.y.abs() < 1e-12);
}

#[test]
fn pure_tip_moment_bends_into_circular_arc() {
    // M = E I / L gives a 1 rad arc of radius L: tip at (L (1 - cos 1), 0, L sin 1).
    let mut n = needle(NeedleParams {
        elements: 24,
        ..NeedleParams::default()
    });
    let (l, ei) = (n.params().length_m, bending_stiffness(&n));
    let mut loads = NodalLoads::zeros(n.node_count());
    // A moment about +y turns the +z axis towards +x.
    loads.moments[n.node_count() - 1] = Vector3::new(0.0, ei / l, 0.0);
    n.solve_static(&loads, 100, 1e-8).unwrap();
    let tip = n.tip_position();
    let expect = Vector3::new(l * (1.0 - 1f64.cos()), 0.0, l * 1f64.sin());
    let rot = n.tip_direction().x.atan2(n.tip_direction().z);
    println!(
        "arc: tip error {:e} L, rotation {rot}",
        (tip - expect).norm() / l
    );
    assert!((tip - expect).norm() < 1e-3 * l);
    assert!((rot - 1.0).abs() < 1e-6);
}

#[test]
fn axial_and_torsional_stiffness() {
    let params = NeedleParams {
        elements: 8,
        ..NeedleParams::default()
    };
    let mut n = needle(params);
    let s = *n.section();
    let (l, ea, gj) = (
        params.length_m,
        params.young_pa * s.area_m2,
        params.shear_modulus_pa() * s.polar_m4,
    );
    let p = 1.0;
    n.solve_static_tip(Vector3::new(0.0, 0.0, p), 20, 1e-10)
        .unwrap();
    let stretch = n.tip_position().z - l;
    let axial = p / stretch;
    println!("axial stiffness {axial} vs EA/L {}", ea / l);
    assert!((axial - ea / l).abs() < 1e-6 * ea / l);

    let mut n = needle(params);
    let m = 1e-4;
    let mut loads = NodalLoads::zeros(n.node_count());
    loads.moments[n.node_count() - 1] = Vector3::new(0.0, 0.0, m);
    n.solve_static(&loads, 20, 1e-10).unwrap();
    let twist = n.orientations()[n.node_count() - 1].angle();
    println!("torsional stiffness {} vs GJ/L {}", m / twist, gj / l);
    assert!((m / twist - gj / l).abs() < 1e-6 * gj / l);
}

#[test]
fn rotated_base_gives_rotated_solution() {
    let params = NeedleParams {
        elements: 10,
        ..NeedleParams::default()
    };
    let mut a = needle(params);
    let (l, ei) = (params.length_m, bending_stiffness(&a));
    let load = Vector3::new(0.5, -0.3, 0.1) * ei / (l * l);
    a.solve_static_tip(load, 100, 1e-9).unwrap();
    let r = UnitQuaternion::from_scaled_axis(Vector3::new(0.4, -1.2, 0.7));
    let c = Vector3::new(0.01, -0.02, 0.03);
    let mut b = needle(params);
    for i in 0..b.node_count() {
        let x = r * b.positions()[i] + c;
        b.set_node_pose(i, x, r).unwrap();
    }
    b.solve_static_tip(r * load, 100, 1e-9).unwrap();
    for i in 0..a.node_count() {
        let err = (b.positions()[i] - (r * a.positions()[i] + c)).norm();
        assert!(err < 1e-9 * l, "node {i}: {err}");
    }
}
