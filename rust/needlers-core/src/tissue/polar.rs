//! Rotation of the polar decomposition `F = R S`, robust to reflections and near-inversion.

use nalgebra::{Matrix3, SVD};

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
