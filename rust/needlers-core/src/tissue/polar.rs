//! Rotation of the polar decomposition `F = R S`, robust to reflections and near-inversion.

use nalgebra::{Matrix3, UnitQuaternion, Vector3, SVD};

/// The proper rotation `R` (det +1) closest to `f` in the Frobenius norm: for `det F > 0` the
/// rotation of the polar decomposition `F = R S`.
///
/// Computed from the SVD `F = U Sigma V^T` as `R = U V^T`; when that is a reflection (inverted or
/// flat element) the singular vector of the smallest singular value is flipped, which is the
/// closest rotation and stays continuous through inversion. Returns `None` only for non-finite
/// input (or input so large that the SVD overflows).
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
    // Entries near the overflow limit can make the SVD itself non-finite.
    r.iter().all(|v| v.is_finite()).then_some(r)
}

/// Angle (rad) of a Newton update below which the warm-started iteration stops after applying
/// it. The iteration converges quadratically (the error after an update of angle `a` is about
/// `a^2`), so the rotation it returns is within about 1e-14 rad of the fixed point. A rotation
/// error `e` changes `R^T F - I` by a skew part of size `e`, which cancels in the symmetric strain,
/// and a symmetric part of size `e x strain`: the stress changes by about `1e-14 E x strain` and
/// the forces and the rotated stiffness by a relative 1e-14, at the level of round-off.
/// In an insertion the first update is typically 1e-9..1e-6 rad, so one iteration usually suffices.
pub(super) const WARM_TOLERANCE_RAD: f64 = 1e-7;
/// Iterations of the warm-started method before falling back to the SVD.
const WARM_MAX_ITERATIONS: usize = 20;
/// Largest accepted Newton update (rad): a larger one means the guess is far from the polar
/// rotation (the linearisation does not hold), and the SVD decides.
pub(super) const WARM_MAX_UPDATE_RAD: f64 = 0.5;

/// The polar rotation of `f`, found from a nearby rotation `guess` (for example the element's
/// rotation at the previous step) by Newton's method on the symmetry of `F R^T`.
///
/// `R` is the polar rotation exactly when `M = F R^T = R S R^T` is symmetric (and positive
/// definite). Writing the update as `R <- exp([w]) R`, the skew part of `M` changes to first
/// order by `-(tr(M) I - sym(M)) w / 2` (as an axial vector), so the Newton step is
/// `w = (tr(M) I - sym(M))^-1 c` with `c = sum_i r_i x f_i` (`r_i`, `f_i` the columns of `R`
/// and `F`; `c` is twice the axial vector of `skew(M)`). This is the fixed-point iteration of
/// Mueller et al. (2016), `w = c / tr(M)`, with the exact Jacobian instead of `tr(M) I`: it
/// converges quadratically instead of by a factor of about 3 per iteration near `S = I`. The
/// update is applied as the unit quaternion `(1, w / 2)` normalised (a rotation by
/// `2 atan(|w| / 2)`, which agrees with `|w|` to third order, so convergence stays quadratic and
/// no trigonometric function is evaluated). Per-step changes are small, so it converges in one or
/// two cheap iterations instead of an SVD. Inverted or flat elements (`det F <= 0`), a large or
/// non-finite update, non-convergence or a stationary point that is not the polar rotation fall
/// back to [`polar_rotation`]. `guess` is updated to the result.
pub fn polar_rotation_near(
    f: &Matrix3<f64>,
    guess: &mut UnitQuaternion<f64>,
) -> Option<Matrix3<f64>> {
    if f.determinant() > 0.0 {
        let mut q = *guess;
        for _ in 0..WARM_MAX_ITERATIONS {
            let r = q.to_rotation_matrix().into_inner();
            let m = f * r.transpose();
            let c = Vector3::new(
                m[(2, 1)] - m[(1, 2)],
                m[(0, 2)] - m[(2, 0)],
                m[(1, 0)] - m[(0, 1)],
            );
            let p = (m + m.transpose()) * 0.5;
            let Some(w) = solve_symmetric(&(Matrix3::from_diagonal_element(m.trace()) - p), &c)
            else {
                break;
            };
            let angle = w.norm();
            if !angle.is_finite() || angle > WARM_MAX_UPDATE_RAD {
                break;
            }
            let half = 0.5 * w;
            let step = nalgebra::Quaternion::new(1.0, half.x, half.y, half.z);
            q = UnitQuaternion::new_normalize(step * q.into_inner());
            if angle < WARM_TOLERANCE_RAD {
                // A stationary point is the polar rotation only if S (similar to sym(F R^T)) is
                // positive definite (the others, half-turns away, are saddles): Sylvester's
                // criterion on the last (converged) iterate.
                let minor2 = p[(0, 0)] * p[(1, 1)] - p[(0, 1)] * p[(1, 0)];
                if p[(0, 0)] > 0.0 && minor2 > 0.0 && p.determinant() > 0.0 {
                    *guess = q;
                    return Some(q.to_rotation_matrix().into_inner());
                }
                break;
            }
        }
    }
    let r = polar_rotation(f)?;
    // Closed-form conversion (the iterative `from_matrix` can stall on half-turns).
    *guess = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(r));
    Some(r)
}

/// `J^-1 c` for a symmetric 3x3 `J` by its adjugate (`None` when singular or not finite).
#[inline]
fn solve_symmetric(j: &Matrix3<f64>, c: &Vector3<f64>) -> Option<Vector3<f64>> {
    let (a, b, cc) = (j[(0, 0)], j[(1, 1)], j[(2, 2)]);
    let (d, e, f) = (j[(0, 1)], j[(0, 2)], j[(1, 2)]);
    let c00 = b * cc - f * f;
    let c01 = e * f - d * cc;
    let c02 = d * f - b * e;
    let c11 = a * cc - e * e;
    let c12 = d * e - a * f;
    let c22 = a * b - d * d;
    let det = a * c00 + d * c01 + e * c02;
    if !(det.is_finite() && det != 0.0) {
        return None;
    }
    let w = Vector3::new(
        c00 * c.x + c01 * c.y + c02 * c.z,
        c01 * c.x + c11 * c.y + c12 * c.z,
        c02 * c.x + c12 * c.y + c22 * c.z,
    );
    Some(w / det)
}
