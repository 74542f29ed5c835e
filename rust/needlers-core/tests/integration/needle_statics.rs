//! Static needle tests against beam theory: small-load cantilever (Timoshenko, and how far
//! Euler-Bernoulli is off for a short thick beam), large-deflection elastica under a
//! fixed-direction tip load up to `P L^2 / (E I) = 10` (shooting reference, Bisshopp-Drucker),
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

/// Tip of the elastica of a cantilever under a fixed-direction transverse tip load, as
/// `(drop, inward)` in units of `L`, for `alpha = P L^2 / (E I)`.
///
/// With `theta(s)` the tangent's angle from the rest axis towards the load (arc length
/// `s` in units of `L`), moment balance gives `theta'' = -alpha cos(theta)`, `theta(0) = 0`
/// (clamp) and `theta'(1) = 0` (free end). Shooting on `theta'(0)` in `[0, alpha]` (the root
/// is bracketed: `theta'(1) = theta'(0) - alpha z(1)`), RK4 with 4000 steps (error ~1e-13)
/// and bisection to 1e-14; the tip is `(int sin(theta), 1 - int cos(theta))`.
fn elastica_tip(alpha: f64) -> (f64, f64) {
    let shoot = |kappa0: f64| -> [f64; 4] {
        // y = (theta, theta', x, z)
        let rhs = |y: [f64; 4]| [y[1], -alpha * y[0].cos(), y[0].sin(), y[0].cos()];
        let steps = 4000;
        let h = 1.0 / steps as f64;
        let mut y = [0.0, kappa0, 0.0, 0.0];
        let add = |y: [f64; 4], k: [f64; 4], c: f64| std::array::from_fn(|i| y[i] + c * k[i]);
        for _ in 0..steps {
            let k1 = rhs(y);
            let k2 = rhs(add(y, k1, 0.5 * h));
            let k3 = rhs(add(y, k2, 0.5 * h));
            let k4 = rhs(add(y, k3, h));
            y = std::array::from_fn(|i| {
                y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        y
    };
    let (mut lo, mut hi) = (0.0, alpha);
    while hi - lo > 1e-14 * alpha {
        let mid = 0.5 * (lo + hi);
        if shoot(mid)[1] < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let tip = shoot(0.5 * (lo + hi));
    (tip[2], 1.0 - tip[3])
}

/// Solve the cantilever (default needle, `elements` elements) under the fixed-direction tip
/// load `alpha E I / L^2` along `+x`; returns `(drop, inward, iterations, load steps)` with the
/// tip displacement in units of `L`.
fn cantilever_tip(alpha: f64, elements: usize) -> (f64, f64, usize, usize) {
    let mut n = needle(NeedleParams {
        elements,
        ..NeedleParams::default()
    });
    let (l, ei) = (n.params().length_m, bending_stiffness(&n));
    // The Python binding's defaults (50 iterations per load level, tol 1e-10).
    let sol = n
        .solve_static_tip(Vector3::new(alpha * ei / (l * l), 0.0, 0.0), 50, 1e-10)
        .unwrap_or_else(|e| panic!("alpha {alpha}, {elements} elements: {e}"));
    let tip = n.tip_position() / l;
    assert!(tip.y.abs() < 1e-12, "out-of-plane tip {}", tip.y);
    (tip.x, 1.0 - tip.z, sol.iterations, sol.load_steps)
}

#[test]
fn elastica_reference_matches_bisshopp_drucker() {
    // Bisshopp and Drucker (1945), P L^2 / (E I) = 1: tip drops 0.3017 L and moves in 0.0564 L
    // (four digits, so agreement to the last digit's rounding, 5e-5 L).
    let (drop, inward) = elastica_tip(1.0);
    println!("elastica reference at 1: drop {drop:.6} L, inward {inward:.6} L");
    assert!((drop - 0.3017).abs() < 5e-5 && (inward - 0.0564).abs() < 5e-5);
    // Small loads: linear beam theory, drop alpha / 3, and inward the arc-length excess of the
    // cubic deflection curve w = alpha (s^2 / 2 - s^3 / 6), int (w')^2 / 2 = alpha^2 / 15.
    let a = 1e-3;
    let (drop, inward) = elastica_tip(a);
    assert!((drop / (a / 3.0) - 1.0).abs() < 1e-5, "{drop}");
    assert!((inward / (a * a / 15.0) - 1.0).abs() < 1e-4, "{inward}");
}

#[test]
fn elastica_fixed_direction_tip_load() {
    // P L^2 / (E I) = 1 against the published value, 30 elements, 1 % (the discretisation
    // error is ~0.01 %).
    let (drop, inward, iterations, _) = cantilever_tip(1.0, 30);
    println!("elastica: drop {drop:.5} L, inward {inward:.5} L, {iterations} iterations");
    assert!((drop - 0.3017).abs() < 0.01 * 0.3017);
    assert!((inward - 0.0564).abs() < 0.01 * 0.0564);
}

#[test]
fn large_deflection_elastica_up_to_ten() {
    // Fixed-direction tip load up to P L^2 / (E I) = 10 (tip rotated by 1.43 rad); 40 elements
    // match the shooting reference within 0.5 % in both tip components (measured: below
    // 0.013 %; the error falls as 1/elements^2 to ~3e-5 from shear and axial flexibility).
    println!("alpha  elements  iterations  steps  drop (ref)  inward (ref)  errors");
    for alpha in [1.0, 2.0, 5.0, 7.5, 10.0] {
        let (drop_ref, inward_ref) = elastica_tip(alpha);
        let (drop, inward, iterations, steps) = cantilever_tip(alpha, 40);
        let (e_drop, e_in) = (drop / drop_ref - 1.0, inward / inward_ref - 1.0);
        println!(
            "{alpha:5}  40  {iterations:3}  {steps:2}  {drop:.5} ({drop_ref:.5})  \
             {inward:.5} ({inward_ref:.5})  {e_drop:+.2e} {e_in:+.2e}"
        );
        assert!(e_drop.abs() < 5e-3 && e_in.abs() < 5e-3);
    }
}

#[test]
fn large_deflection_error_is_second_order_in_element_length() {
    // At P L^2 / (E I) = 10 the drop error is c / N^2 + e_inf with c ~ 0.14: halving the element
    // length divides the change of the error by ~4. The remainder e_inf (~3e-5) is physical,
    // the shear and axial flexibility (strains ~5e-5) that the inextensible elastica lacks.
    let alpha = 10.0;
    let (drop_ref, inward_ref) = elastica_tip(alpha);
    let mut drop_errors = Vec::new();
    for elements in [10, 20, 40] {
        let (drop, inward, iterations, steps) = cantilever_tip(alpha, elements);
        let (e_drop, e_in) = (drop / drop_ref - 1.0, inward / inward_ref - 1.0);
        println!(
            "{elements} elements: drop error {e_drop:+.3e}, inward error {e_in:+.3e} \
             ({iterations} iterations, {steps} load steps)"
        );
        assert!(e_in.abs() < 1e-4, "inward error {e_in}");
        drop_errors.push(e_drop);
    }
    let ratio = (drop_errors[0] - drop_errors[1]) / (drop_errors[1] - drop_errors[2]);
    let e_inf = drop_errors[2] - (drop_errors[1] - drop_errors[2]) / 3.0;
    println!("drop error: convergence ratio {ratio:.2}, extrapolated to N -> inf {e_inf:+.1e}");
    assert!((3.5..4.5).contains(&ratio), "convergence ratio {ratio}");
    assert!(e_inf.abs() < 1e-4, "extrapolated error {e_inf}");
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
