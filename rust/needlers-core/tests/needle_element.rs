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
