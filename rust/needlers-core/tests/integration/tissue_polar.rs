//! The warm-started polar decomposition agrees with the SVD one to round-off, from near and far
//! guesses, and falls back correctly on inverted elements.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use needlers_core::tissue::{polar_rotation, polar_rotation_near};

use crate::random_support::Rng;

impl Rng {
    /// A rotation by up to `max_angle` rad about a random axis.
    fn rotation(&mut self, max_angle: f64) -> Rotation3<f64> {
        let axis = self.vector().normalize();
        Rotation3::from_scaled_axis(axis * (max_angle * self.next().abs()))
    }
    /// `R S` with `S` symmetric positive definite, principal stretches in `1 +- strain`.
    fn deformation(&mut self, strain: f64) -> (Matrix3<f64>, Rotation3<f64>) {
        let q = self.rotation(std::f64::consts::PI).into_inner();
        let stretch = Matrix3::from_diagonal(&(Vector3::repeat(1.0) + strain * self.vector()));
        let s = q * stretch * q.transpose();
        let r = self.rotation(std::f64::consts::PI);
        (r.into_inner() * s, r)
    }
}

fn max_abs(m: &Matrix3<f64>) -> f64 {
    m.iter().fold(0.0, |a, v| a.max(v.abs()))
}

#[test]
fn warm_start_matches_the_svd_polar_rotation_to_round_off() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut worst: f64 = 0.0;
    for strain in [1e-4, 1e-2, 0.1, 0.4] {
        for guess_angle in [1e-6, 1e-3, 0.05, 0.3] {
            for _ in 0..200 {
                let (f, r) = rng.deformation(strain);
                let mut guess =
                    UnitQuaternion::from_rotation_matrix(&(rng.rotation(guess_angle) * r));
                let near = polar_rotation_near(&f, &mut guess).unwrap();
                let exact = polar_rotation(&f).unwrap();
                worst = worst.max(max_abs(&(near - exact)));
                // The guess is updated to the returned rotation.
                let stored = guess.to_rotation_matrix().into_inner();
                assert!(max_abs(&(stored - near)) < 1e-15);
            }
        }
    }
    assert!(
        worst < 1e-12,
        "largest entry difference to the SVD rotation {worst:e}"
    );
}

#[test]
fn far_guesses_and_inverted_elements_give_the_svd_rotation() {
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    for _ in 0..200 {
        let (f, r) = rng.deformation(0.2);
        // Half a turn away: a saddle of tr(R^T F), or a step too large to trust.
        let flip = Rotation3::from_scaled_axis(rng.vector().normalize() * std::f64::consts::PI);
        let mut guess = UnitQuaternion::from_rotation_matrix(&(flip * r));
        let near = polar_rotation_near(&f, &mut guess).unwrap();
        assert!(max_abs(&(near - polar_rotation(&f).unwrap())) < 1e-12);
        // An inverted element (det F < 0) takes the SVD's closest proper rotation.
        let mirror = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -0.3));
        let inverted = f * mirror;
        let mut guess = UnitQuaternion::from_rotation_matrix(&r);
        let near = polar_rotation_near(&inverted, &mut guess).unwrap();
        let exact = polar_rotation(&inverted).unwrap();
        assert!(max_abs(&(near - exact)) < 1e-12);
        assert!((near.determinant() - 1.0).abs() < 1e-12);
    }
}
