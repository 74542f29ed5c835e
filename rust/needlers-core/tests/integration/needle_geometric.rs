//! Geometric stiffness and consistent tangent against central finite differences of the
//! internal force: one stressed element in a random state, and the assembled needle at a
//! large-deflection equilibrium. Each check also measures how far the material tangent alone
//! is off, so that a missing or wrong geometric term fails.

use nalgebra::{SMatrix, SVector, UnitQuaternion, Vector3};
use needlers_core::needle::{element_kinematics, skew, Needle, NeedleParams};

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

/// End poses of one element: positions (m) and orientations.
type Ends = ([Vector3<f64>; 2], [UnitQuaternion<f64>; 2]);

/// A stressed element state: a rigid motion of the rest element plus a stretch of ~1e-3 and
/// relative end rotations of ~0.3 rad (the geometric part is then ~10 % of the tangent).
fn stressed_element(rng: &mut Rng, le: f64) -> Ends {
    let r = UnitQuaternion::from_scaled_axis(rng.vec(2.0));
    let c = rng.vec(0.01);
    let xa = c;
    let xb = c + r * Vector3::new(0.0, 0.0, le) + rng.vec(1e-3 * le);
    let qa = UnitQuaternion::from_scaled_axis(rng.vec(0.3)) * r;
    let qb = UnitQuaternion::from_scaled_axis(rng.vec(0.3)) * r;
    ([xa, xb], [qa, qb])
}

/// Internal force (12, world) of the element with ends `ends`, one DOF `k` perturbed by `eps`
/// (translation in m, spatial rotation in rad).
fn element_force(n: &Needle, ends: &Ends, k: usize, eps: f64) -> SVector<f64, 12> {
    let (mut x, mut q) = *ends;
    let (node, dof) = (k / 6, k % 6);
    if dof < 3 {
        x[node][dof] += eps;
    } else {
        let mut w = Vector3::zeros();
        w[dof - 3] = eps;
        q[node] = UnitQuaternion::from_scaled_axis(w) * q[node];
    }
    let stiffness = n.element_stiffness();
    let kin = element_kinematics(0, &x[0], &x[1], &q[0], &q[1], stiffness.rest_length_m).unwrap();
    let mut f = SVector::<f64, 12>::zeros();
    stiffness.force_and_stiffness(&kin, &mut f, None);
    f
}

#[test]
fn element_consistent_tangent_matches_finite_differences() {
    let n = Needle::new(NeedleParams::default()).unwrap();
    let stiffness = n.element_stiffness();
    let le = stiffness.rest_length_m;
    let mut rng = Rng(11);
    let eps = 1e-7;
    for trial in 0..5 {
        let ends = stressed_element(&mut rng, le);
        let kin =
            element_kinematics(0, &ends.0[0], &ends.0[1], &ends.1[0], &ends.1[1], le).unwrap();
        let full = stiffness.consistent_tangent(&kin);
        let mut material = SMatrix::<f64, 12, 12>::zeros();
        let mut f = SVector::<f64, 12>::zeros();
        stiffness.force_and_stiffness(&kin, &mut f, Some(&mut material));
        let mut fd = SMatrix::<f64, 12, 12>::zeros();
        for k in 0..12 {
            let col = -(element_force(&n, &ends, k, eps) - element_force(&n, &ends, k, -eps))
                / (2.0 * eps);
            fd.set_column(k, &col);
        }
        let scale = full.amax();
        let (err, without) = ((full - fd).amax(), (material - fd).amax());
        println!(
            "trial {trial}: consistent {:.1e}, material only {:.1e} (relative to max |K|)",
            err / scale,
            without / scale
        );
        assert!(
            err < 1e-7 * scale,
            "consistent tangent off by {err:e} (scale {scale:e})"
        );
        assert!(
            without > 1e-4 * scale,
            "state too weakly stressed to test G"
        );
        // The skew part is exactly half the cross-product matrix of each end's moment.
        let mut skew_part = (full - full.transpose()) * 0.5;
        for c in [3, 9] {
            let m = f.fixed_rows::<3>(c).into_owned();
            let mut blk = skew_part.fixed_view_mut::<3, 3>(c, c);
            blk -= skew(&m) * 0.5;
        }
        assert!(
            skew_part.amax() < 1e-7 * scale,
            "skew part {:e}",
            skew_part.amax()
        );
    }
}

#[test]
fn element_geometric_stiffness_vanishes_without_stress() {
    let n = Needle::new(NeedleParams::default()).unwrap();
    let stiffness = n.element_stiffness();
    let le = stiffness.rest_length_m;
    let r = UnitQuaternion::from_scaled_axis(Vector3::new(0.4, -1.1, 2.0));
    let (xa, xb) = (Vector3::new(0.1, 0.2, 0.3), r * Vector3::new(0.0, 0.0, le));
    let kin = element_kinematics(0, &xa, &(xa + xb), &r, &r, le).unwrap();
    let g = stiffness.geometric_stiffness(&kin);
    assert!(g.amax() < 1e-6, "{}", g.amax());
}

/// `-df/dq` of the free internal forces by central differences.
fn finite_difference_tangent(n: &Needle, eps: f64) -> Vec<Vec<f64>> {
    let nf = n.free_dofs();
    let mut cols = Vec::with_capacity(nf);
    for j in 0..nf {
        let node = 1 + j / 6;
        let force = |sign: f64| {
            let mut p = n.clone();
            let (mut x, mut q) = (p.positions()[node], p.orientations()[node]);
            if j % 6 < 3 {
                x[j % 6] += sign * eps;
            } else {
                let mut w = Vector3::zeros();
                w[j % 6 - 3] = sign * eps;
                q = UnitQuaternion::from_scaled_axis(w) * q;
            }
            p.set_node_pose(node, x, q).unwrap();
            p.internal_forces().unwrap()[6..].to_vec()
        };
        let (fp, fm) = (force(1.0), force(-1.0));
        cols.push((0..nf).map(|i| -(fp[i] - fm[i]) / (2.0 * eps)).collect());
    }
    cols
}

#[test]
fn needle_consistent_tangent_matches_finite_differences_at_large_deflection() {
    // At equilibrium under a tip force only, every free node's internal moment vanishes, so the
    // symmetric consistent tangent is the full derivative of the internal force.
    let mut n = Needle::new(NeedleParams {
        elements: 6,
        length_m: 0.03,
        ..NeedleParams::default()
    })
    .unwrap();
    let (l, ei) = (0.03, 200e9 * n.section().inertia_m4);
    n.solve_static_tip(
        Vector3::new(3.0 * ei / (l * l), 0.0, 0.5 * ei / (l * l)),
        50,
        1e-12,
    )
    .unwrap();
    let fd = finite_difference_tangent(&n, 1e-7);
    let consistent = n.consistent_stiffness_matrix().unwrap().clone();
    let material = n.stiffness_matrix().unwrap().clone();
    let (mut err, mut without, mut scale) = (0.0_f64, 0.0_f64, 0.0_f64);
    for (j, col) in fd.iter().enumerate() {
        for (i, v) in col.iter().enumerate() {
            scale = scale.max(consistent.get(i, j).abs());
            err = err.max((v - consistent.get(i, j)).abs());
            without = without.max((v - material.get(i, j)).abs());
        }
    }
    println!(
        "needle tangent: consistent {:.1e}, material only {:.1e} (relative to max |K|)",
        err / scale,
        without / scale
    );
    assert!(err < 1e-7 * scale, "consistent tangent off by {err:e}");
    assert!(
        without > 1e-5 * scale,
        "state too weakly stressed to test G"
    );
}
