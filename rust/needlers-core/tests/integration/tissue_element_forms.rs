//! The closed forms used by the assembly agree with the stored element stiffness: the rotated
//! blocks `R K_ij R^T` and the force `-R K_e (R^T x - X)`.

use nalgebra::{Matrix3, Rotation3, Vector3};
use needlers_core::tissue::{Material, TetElement};

use crate::random_support::Rng;
use crate::tissue_support::TEST_FOAM;

fn max_abs(m: &Matrix3<f64>) -> f64 {
    m.iter().fold(0.0, |a, v| a.max(v.abs()))
}

/// A random positively oriented tetrahedron of about 1 cm.
fn element(rng: &mut Rng, material: &Material) -> TetElement {
    loop {
        let rest = [0, 1, 2, 3].map(|_| 0.01 * rng.vector() + Vector3::new(0.02, -0.01, 0.05));
        let e = [rest[1] - rest[0], rest[2] - rest[0], rest[3] - rest[0]];
        if Matrix3::from_columns(&e).determinant() > 1e-8 {
            return TetElement::new([0, 1, 2, 3], rest, material).unwrap();
        }
    }
}

#[test]
fn closed_form_rotated_blocks_match_the_stored_stiffness() {
    let mut rng = Rng(0x5eed_1234_abcd_0001);
    for poisson in [0.0, 0.3, 0.45] {
        let material = Material {
            poisson,
            ..TEST_FOAM
        };
        for _ in 0..50 {
            let e = element(&mut rng, &material);
            let r = Rotation3::from_scaled_axis(3.0 * rng.vector()).into_inner();
            let g = e.rotated_gradients(&r);
            let scale = 0.37;
            let size = e
                .stiffness
                .iter()
                .flatten()
                .map(max_abs)
                .fold(0.0, f64::max);
            for i in 0..4 {
                for j in 0..4 {
                    let direct = r * e.stiffness[i][j] * r.transpose() * scale;
                    let closed = e.rotated_stiffness_block(&g, i, j, scale);
                    let err = max_abs(&(closed - direct)) / (scale * size);
                    assert!(err < 1e-13, "block ({i}, {j}): relative difference {err:e}");
                }
            }
        }
    }
}

#[test]
fn stress_form_of_the_force_matches_the_stiffness_product() {
    let mut rng = Rng(0x0bad_cafe_1234_5678);
    let material = TEST_FOAM;
    for _ in 0..50 {
        let e = element(&mut rng, &material);
        let r = Rotation3::from_scaled_axis(3.0 * rng.vector()).into_inner();
        let x: Vec<Vector3<f64>> = e.rest.iter().map(|p| r * p + 1e-3 * rng.vector()).collect();
        let v: Vec<Vector3<f64>> = (0..4).map(|_| 0.1 * rng.vector()).collect();
        let c = 0.011;
        let mut out = vec![Vector3::zeros(); 4];
        e.add_force(&r, &x, c, &v, &mut out);
        // -R sum_j K_ij (R^T (x_j + c v_j) - X_j), term by term.
        let local: Vec<Vector3<f64>> = (0..4)
            .map(|j| r.transpose() * (x[j] + c * v[j]) - e.rest[j])
            .collect();
        let size = out.iter().map(|f| f.norm()).fold(0.0, f64::max);
        assert!(size > 0.0);
        for i in 0..4 {
            let f: Vector3<f64> = (0..4).map(|j| e.stiffness[i][j] * local[j]).sum();
            let err = (out[i] + r * f).norm() / size;
            assert!(err < 1e-12, "node {i}: relative difference {err:e}");
        }
    }
}
