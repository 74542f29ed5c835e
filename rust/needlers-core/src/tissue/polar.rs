//! Rotation of the polar decomposition `F = R S`, robust to reflections and near-inversion.

use nalgebra::{Matrix3, UnitQuaternion, Vector3, SVD};

/// The proper rotation `R` (det +1) closest to `f` in the Frobenius norm: for `det F > 0` the
/// rotation of the polar decomposition `F = R S`.
///
/// Computed from the SVD `F = U Sigma V^T` as `R = U V^T`; when that is a reflection (inverted or
/// flat element) the singular vector of the smallest singular value is flipped, which is the
/// closest rotation and stays continuous through inversion. Returns `None` only for non-finite
/// input.
pub fn polar_rotation(f: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    if !f.iter().all(|v| v.is_finite()) {
        return None;
    }
    let svd = SVD::new(*f, true, true);
    let (mut u, v_t) = (svd.u?, svd.v_t?);
    let mut r = u * v_t;
    if r.determinant() < 0.0 {
        let smallest = svd.singular_values.imin();
        let mut col = u.column_mut(smallest);
        col.neg_mut();
        r = u * v_t;
    }
    Some(r)
}

/// Angle (rad) of the last update below which the warm-started iteration has converged.
const WARM_TOLERANCE_RAD: f64 = 1e-14;
/// Iterations of the warm-started method before falling back to the SVD.
const WARM_MAX_ITERATIONS: usize = 40;

/// The polar rotation of `f`, found from a nearby rotation `guess` (for example the element's
/// rotation at the previous step) by the fixed-point iteration of Mueller et al. (2016),
/// `q <- exp(w) q` with `w = sum_i r_i x f_i / |sum_i r_i . f_i|` (`r_i`, `f_i` the columns of
/// `R(q)` and `F`), whose fixed point maximises `tr(R^T F)`: the polar rotation when
/// `det F > 0`. Per-step changes are small, so it converges in a few cheap iterations instead of
/// an SVD. Inverted or flat elements (`det F <= 0`), non-convergence and non-finite input fall
/// back to [`polar_rotation`]. `guess` is updated to the result.
pub fn polar_rotation_near(
    f: &Matrix3<f64>,
    guess: &mut UnitQuaternion<f64>,
) -> Option<Matrix3<f64>> {
    if f.determinant() > 0.0 {
        let cols = [
            f.column(0).into_owned(),
            f.column(1).into_owned(),
            f.column(2).into_owned(),
        ];
        let mut q = *guess;
        for _ in 0..WARM_MAX_ITERATIONS {
            let r = q.to_rotation_matrix().into_inner();
            let mut cross = Vector3::zeros();
            let mut dot = 0.0;
            for (i, fi) in cols.iter().enumerate() {
                let ri = r.column(i);
                cross += ri.cross(fi);
                dot += ri.dot(fi);
            }
            let omega = cross / (dot.abs() + 1e-300);
            let angle = omega.norm();
            if !angle.is_finite() {
                break;
            }
            if angle < WARM_TOLERANCE_RAD {
                // A stationary point is the polar rotation only if S = R^T F is positive
                // definite (the others, half-turns away, are saddles): Sylvester's criterion.
                let st = r.tr_mul(f);
                let minor2 = st[(0, 0)] * st[(1, 1)] - st[(0, 1)] * st[(1, 0)];
                if st[(0, 0)] > 0.0 && minor2 > 0.0 && st.determinant() > 0.0 {
                    *guess = q;
                    return Some(r);
                }
                break;
            }
            q = UnitQuaternion::from_scaled_axis(omega) * q;
            q.renormalize();
        }
    }
    let r = polar_rotation(f)?;
    // Closed-form conversion (the iterative `from_matrix` can stall on half-turns).
    *guess = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(r));
    Some(r)
}
