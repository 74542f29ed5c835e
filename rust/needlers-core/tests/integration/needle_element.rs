//! Element-level checks: the local stiffness, the internal force as the exact gradient of the
//! strain energy, and the tangent against central finite differences of the force.

use nalgebra::{UnitQuaternion, Vector3};
use needlers_core::needle::{Needle, NeedleParams};

/// Deterministic pseudo-random numbers in [-1, 1) (SplitMix64).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn vec(&mut self, scale: f64) -> Vector3<f64> {
        Vector3::new(self.next(), self.next(), self.next()) * scale
    }
}

fn small_needle(elements: usize) -> Needle {
    Needle::new(NeedleParams {
        elements,
        length_m: 0.03,
        ..NeedleParams::default()
    })
    .unwrap()
}

/// Perturb node `node` DOF `k` (0..3 translation, 3..6 spatial rotation) by `eps`.
fn perturb(n: &mut Needle, node: usize, k: usize, eps: f64) {
    let mut x = n.positions()[node];
    let mut q = n.orientations()[node];
    if k < 3 {
        x[k] += eps;
    } else {
        let mut w = Vector3::zeros();
        w[k - 3] = eps;
        q = UnitQuaternion::from_scaled_axis(w) * q;
    }
    n.set_node_pose(node, x, q).unwrap();
}

fn deform(n: &mut Needle, rng: &mut Rng, dx: f64, dw: f64) {
    for i in 1..n.node_count() {
        let x = n.positions()[i] + rng.vec(dx);
        let q = UnitQuaternion::from_scaled_axis(rng.vec(dw)) * n.orientations()[i];
        n.set_node_pose(i, x, q).unwrap();
    }
}

#[test]
fn force_is_minus_energy_gradient() {
    let mut n = small_needle(3);
    let mut rng = Rng(7);
    deform(&mut n, &mut rng, 1e-4, 0.05);
    let f = n.internal_forces().unwrap().to_vec();
    let eps = 1e-7;
    let mut worst: f64 = 0.0;
    let scale = f.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    for node in 0..n.node_count() {
        for k in 0..6 {
            let mut p = n.clone();
            perturb(&mut p, node, k, eps);
            let ep = p.strain_energy().unwrap();
            let mut m = n.clone();
            perturb(&mut m, node, k, -eps);
            let em = m.strain_energy().unwrap();
            let fd = -(ep - em) / (2.0 * eps);
            worst = worst.max((fd - f[6 * node + k]).abs());
        }
    }
    println!("worst {worst} scale {scale}");
    assert!(worst < 1e-5 * scale, "worst {worst} scale {scale}");
}

#[test]
fn tangent_matches_finite_differences_at_rest() {
    let mut n = small_needle(3);
    let s = n.stiffness_matrix().unwrap().clone();
    let nf = n.free_dofs();
    let eps = 1e-7;
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for j in 0..nf {
        let node = 1 + j / 6;
        let mut p = n.clone();
        perturb(&mut p, node, j % 6, eps);
        let fp = p.internal_forces().unwrap()[6..].to_vec();
        let mut m = n.clone();
        perturb(&mut m, node, j % 6, -eps);
        let fm = m.internal_forces().unwrap()[6..].to_vec();
        for i in 0..nf {
            let fd = -(fp[i] - fm[i]) / (2.0 * eps);
            scale = scale.max(s.get(i, j).abs());
            worst = worst.max((fd - s.get(i, j)).abs());
        }
    }
    println!("worst {worst} scale {scale}");
    assert!(worst < 1e-6 * scale, "worst {worst} scale {scale}");
}

#[test]
fn local_stiffness_is_symmetric_with_rigid_kernel() {
    let n = small_needle(2);
    let k = n.element_stiffness().local_matrix();
    let l = n.element_stiffness().rest_length_m;
    assert!((k - k.transpose()).amax() == 0.0);
    // Six rigid modes in local coordinates (node a at 0, node b at (L, 0, 0)).
    let mut modes = Vec::new();
    for t in 0..3 {
        let mut u = nalgebra::SVector::<f64, 12>::zeros();
        u[t] = 1.0;
        u[6 + t] = 1.0;
        modes.push(u);
    }
    for r in 0..3 {
        let mut w = Vector3::zeros();
        w[r] = 1.0;
        let ub = w.cross(&Vector3::new(l, 0.0, 0.0));
        let mut u = nalgebra::SVector::<f64, 12>::zeros();
        for c in 0..3 {
            u[3 + c] = w[c];
            u[6 + c] = ub[c];
            u[9 + c] = w[c];
        }
        modes.push(u);
    }
    for u in modes {
        assert!((k * u).amax() < 1e-9 * k.amax() * l, "{}", (k * u).amax());
    }
}

#[test]
fn rigid_motions_give_zero_force() {
    let quarter = std::f64::consts::FRAC_PI_2;
    let turns = [
        Vector3::new(quarter, 0.0, 0.0),
        Vector3::new(0.0, quarter, 0.0),
        Vector3::new(0.0, 0.0, quarter),
        Vector3::new(0.0, 0.0, std::f64::consts::PI),
        Vector3::new(1.1, -2.3, 0.7),
    ];
    for w in turns {
        let mut n = small_needle(4);
        let r = UnitQuaternion::from_scaled_axis(w);
        let c = Vector3::new(0.3, -0.2, 0.1);
        for i in 0..n.node_count() {
            let x = r * n.positions()[i] + c;
            n.set_node_pose(i, x, r).unwrap();
        }
        let f = n.internal_forces().unwrap();
        let worst = f.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        // Round-off floor: axial stiffness (~1e8 N/m) times ~1e-17 m position ulps.
        assert!(worst < 1e-7, "rotation {w:?}: max force {worst} N");
    }
}

#[test]
fn tangent_close_to_finite_differences_when_loaded() {
    // Away from rest the material tangent misses the geometric stiffness, which scales with the
    // stress level; at a tip load of 0.05 E I / L^2 it is a few 1e-6 of |S| (bound 1e-4).
    let mut n = small_needle(3);
    let (l, ei) = (0.03, 200e9 * n.section().inertia_m4);
    n.solve_static_tip(Vector3::new(0.05 * ei / (l * l), 0.0, 0.0), 50, 1e-9)
        .unwrap();
    let s = n.stiffness_matrix().unwrap().clone();
    let nf = n.free_dofs();
    let eps = 1e-7;
    let (mut worst, mut scale) = (0.0_f64, 0.0_f64);
    for j in 0..nf {
        let node = 1 + j / 6;
        let mut p = n.clone();
        perturb(&mut p, node, j % 6, eps);
        let fp = p.internal_forces().unwrap()[6..].to_vec();
        let mut m = n.clone();
        perturb(&mut m, node, j % 6, -eps);
        let fm = m.internal_forces().unwrap()[6..].to_vec();
        for i in 0..nf {
            let fd = -(fp[i] - fm[i]) / (2.0 * eps);
            scale = scale.max(s.get(i, j).abs());
            worst = worst.max((fd - s.get(i, j)).abs());
        }
    }
    println!(
        "loaded tangent: worst {worst:e} relative {:e}",
        worst / scale
    );
    assert!(worst < 1e-4 * scale);
}
