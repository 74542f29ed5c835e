//! Rotation helpers on SO(3): skew matrices, the log map's Jacobian, checked quaternions and the
//! remote-centre-of-motion (RCM) orientation.
//!
//! Orientations are always unit quaternions; angular variations are *spatial* (world-frame)
//! rotation vectors, applied by left multiplication `q <- exp(dw) q`.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use crate::error::{NeedlersError, Result};

/// Tolerance on `|q| - 1` accepted by [`quaternion_from_wxyz`].
pub const UNIT_NORM_TOLERANCE: f64 = 1e-9;

/// Below this distance (m) the base is considered to sit on the RCM point.
pub const RCM_MIN_DISTANCE_M: f64 = 1e-12;

/// The matrix `[v]x` with `[v]x w = v x w`.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Inverse of the left Jacobian of SO(3) at the rotation vector `theta` (rad).
///
/// If `R = exp([theta]x)` and `dR R^T = [dphi]x`, then `dtheta = J_l^{-1}(theta) dphi` with
/// `J_l^{-1} = I - [theta]x / 2 + (1/t^2 - (1 + cos t) / (2 t sin t)) [theta]x^2`, `t = |theta|`.
pub fn inverse_left_jacobian(theta: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = theta.norm_squared();
    let s = skew(theta);
    // The series 1/12 + t^2/720 avoids the 0/0 of the closed form near t = 0.
    let c = if t2 < 1e-8 {
        1.0 / 12.0 + t2 / 720.0
    } else {
        let t = t2.sqrt();
        1.0 / t2 - (1.0 + t.cos()) / (2.0 * t * t.sin())
    };
    Matrix3::identity() - 0.5 * s + c * s * s
}

/// Derivative `d(J_l^{-T}(theta) v) / d theta` (3x3) at the rotation vector `theta` (rad) for
/// a fixed vector `v`; it carries the change of the log map's Jacobian into the geometric
/// stiffness of the beam element.
///
/// With `J_l^{-T} v = v + theta x v / 2 + c(t) theta x (theta x v)` (the transpose of
/// [`inverse_left_jacobian`]) the derivative is
/// `-[v]x / 2 + c ((theta . v) I + theta v^T - 2 v theta^T) + (c'(t) / t) (theta x (theta x v)) theta^T`.
pub fn inverse_left_jacobian_transpose_derivative(
    theta: &Vector3<f64>,
    v: &Vector3<f64>,
) -> Matrix3<f64> {
    let t2 = theta.norm_squared();
    // c = 1/t^2 - cot(t/2) / (2 t) and c'/t. The closed form of c'/t loses ~eps / t^4 to
    // cancellation, so below t = 0.1 the Taylor series (truncation below 1e-16) is used.
    let (c, dc_over_t) = if t2 < 1e-2 {
        let t4 = t2 * t2;
        (
            1.0 / 12.0 + t2 / 720.0 + t4 / 30240.0 + t4 * t2 / 1209600.0,
            1.0 / 360.0 + t2 / 7560.0 + t4 / 201600.0 + t4 * t2 / 5987520.0,
        )
    } else {
        let t = t2.sqrt();
        let cot = 1.0 / (0.5 * t).tan();
        let csc2 = 1.0 + cot * cot;
        (
            1.0 / t2 - cot / (2.0 * t),
            -2.0 / (t2 * t2) + cot / (2.0 * t2 * t) + csc2 / (4.0 * t2),
        )
    };
    let tv = theta.dot(v);
    let ttv = theta * tv - v * t2;
    -0.5 * skew(v)
        + c * (Matrix3::identity() * tv + theta * v.transpose() - 2.0 * v * theta.transpose())
        + dc_over_t * ttv * theta.transpose()
}

/// Unit quaternion from raw components `[w, x, y, z]`.
///
/// Errors (naming `quaternion`) if a component is not finite or if the norm differs from 1 by more
/// than [`UNIT_NORM_TOLERANCE`]; accepted inputs are renormalised to full precision.
pub fn quaternion_from_wxyz(wxyz: [f64; 4]) -> Result<UnitQuaternion<f64>> {
    let [w, x, y, z] = wxyz;
    let q = Quaternion::new(w, x, y, z);
    let norm = q.norm();
    if !norm.is_finite() || (norm - 1.0).abs() > UNIT_NORM_TOLERANCE {
        return Err(NeedlersError::invalid(
            "quaternion",
            format!("[{w}, {x}, {y}, {z}] (norm {norm})"),
            "finite [w, x, y, z] with unit norm (within 1e-9)",
        ));
    }
    Ok(UnitQuaternion::new_normalize(q))
}

/// Check that an already-built unit quaternion is finite and of unit norm (within 1e-9).
pub fn check_unit_quaternion(name: &str, q: &UnitQuaternion<f64>) -> Result<()> {
    let c = q.quaternion().coords;
    let norm = c.norm();
    if norm.is_finite() && (norm - 1.0).abs() <= UNIT_NORM_TOLERANCE {
        Ok(())
    } else {
        Err(NeedlersError::invalid(
            name,
            format!("[{}, {}, {}, {}] (norm {norm})", c.w, c.x, c.y, c.z),
            "finite unit quaternion (norm within 1e-9 of 1)",
        ))
    }
}

/// Orientation of a needle whose base sits at `base_position` (m, world) and whose shaft passes
/// through `rcm_point` (m, world).
///
/// Returns the minimal rotation (no roll: its axis is perpendicular to the rest axis `+z`) taking
/// `+z` onto `d = (rcm_point - base_position) / |rcm_point - base_position|`. For `d = -z` the
/// minimal rotation is not unique; the half-turn about world `+x` is returned. Errors if a coordinate
/// is not finite or if the base is within [`RCM_MIN_DISTANCE_M`] of the RCM point.
pub fn rcm_orientation(
    base_position: &Vector3<f64>,
    rcm_point: &Vector3<f64>,
) -> Result<UnitQuaternion<f64>> {
    check_finite_vector("base_position", base_position)?;
    check_finite_vector("rcm_point", rcm_point)?;
    let offset = rcm_point - base_position;
    let dist = offset.norm();
    if dist < RCM_MIN_DISTANCE_M {
        return Err(NeedlersError::invalid(
            "base_position",
            format!("distance {dist} m from the RCM point"),
            "base at least 1e-12 m away from the RCM point",
        ));
    }
    let d = offset / dist;
    let c = d.z; // cos of the angle between +z and d
    if 1.0 + c < 1e-15 {
        return Ok(UnitQuaternion::from_axis_angle(
            &Vector3::x_axis(),
            std::f64::consts::PI,
        ));
    }
    // Half-angle form q = (cos(a/2), sin(a/2) axis) with sin(a) axis = z x d = (-d.y, d.x, 0):
    // the z component is exactly zero, so the rotation has no roll by construction.
    let w = (0.5 * (1.0 + c)).sqrt();
    let q = Quaternion::new(w, -d.y / (2.0 * w), d.x / (2.0 * w), 0.0);
    Ok(UnitQuaternion::new_normalize(q))
}

/// Check that every component of `v` is finite; the error names `name`.
pub fn check_finite_vector(name: &str, v: &Vector3<f64>) -> Result<()> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(NeedlersError::invalid(
            name,
            format!("[{}, {}, {}]", v.x, v.y, v.z),
            "three finite components",
        ))
    }
}
