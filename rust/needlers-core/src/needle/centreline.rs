//! Needle centreline: cubic Hermite interpolation between nodes, its velocity Jacobian, tangent,
//! closest-point projection, and the tip.
//!
//! On element `e` (nodes `a = e`, `b = e + 1`) with current chord length `l` and node axes
//! `t_i = R_i e_z`, the point at `s in [0, 1]` is
//! `p(s) = h00 x_a + h10 l t_a + h01 x_b + h11 l t_b` (cubic Hermite basis). The node axes are
//! the cross-section normals, equal to the centreline tangents up to the shear angle, which is
//! negligible for a slender needle; the curve is C1 across nodes and exact for a straight needle.

use nalgebra::{Matrix3, SMatrix, Unit, UnitQuaternion, Vector3};

use super::model::Needle;
use super::rotation::{check_finite_vector, skew};
use crate::error::{NeedlersError, Result};

/// A point on the centreline with its derivatives.
#[derive(Debug, Clone, PartialEq)]
pub struct CentrelinePoint {
    /// Position (m, world).
    pub position: Vector3<f64>,
    /// Unit tangent, pointing from base to tip (world).
    pub tangent: Unit<Vector3<f64>>,
    /// 3x12 map from the element's node velocities `(v_a, omega_a, v_b, omega_b)` (world) to the
    /// point's velocity (m/s), at fixed `s`.
    pub jacobian: SMatrix<f64, 3, 12>,
}

/// Closest point of the centreline to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Element index (`0 .. elements`).
    pub element: usize,
    /// Local coordinate in `[0, 1]` (0 at the element's base-side node).
    pub s: f64,
    /// Distance from the query point to the centreline (m).
    pub distance_m: f64,
    /// The closest centreline point (m, world).
    pub position: Vector3<f64>,
}

fn hermite(s: f64) -> ([f64; 4], [f64; 4], [f64; 4]) {
    let (s2, s3) = (s * s, s * s * s);
    (
        [
            2.0 * s3 - 3.0 * s2 + 1.0,
            s3 - 2.0 * s2 + s,
            -2.0 * s3 + 3.0 * s2,
            s3 - s2,
        ],
        [
            6.0 * s2 - 6.0 * s,
            3.0 * s2 - 4.0 * s + 1.0,
            -6.0 * s2 + 6.0 * s,
            3.0 * s2 - 2.0 * s,
        ],
        [
            12.0 * s - 6.0,
            6.0 * s - 4.0,
            -12.0 * s + 6.0,
            6.0 * s - 2.0,
        ],
    )
}

/// Centreline point of element `element` at `s` for an arbitrary configuration (`positions`,
/// `orientations`: one per node, base first), e.g. a predicted one from
/// [`Needle::predicted_configuration`].
pub fn centreline_point_of(
    positions: &[Vector3<f64>],
    orientations: &[UnitQuaternion<f64>],
    element: usize,
    s: f64,
) -> Result<CentrelinePoint> {
    let elements = positions.len().saturating_sub(1);
    if element >= elements || orientations.len() != positions.len() {
        return Err(NeedlersError::invalid(
            "element",
            element,
            &format!("element index < {elements} (with one orientation per node)"),
        ));
    }
    if !(s.is_finite() && (0.0..=1.0).contains(&s)) {
        return Err(NeedlersError::invalid("s", s, "finite value in [0, 1]"));
    }
    let (xa, xb) = (positions[element], positions[element + 1]);
    let ta = orientations[element] * Vector3::z();
    let tb = orientations[element + 1] * Vector3::z();
    let d = xb - xa;
    let l = d.norm();
    if l.is_nan() || l <= 0.0 {
        return Err(NeedlersError::Diverged(format!(
            "beam element {element} has zero length"
        )));
    }
    let e1 = d / l;
    let (h, dh, _) = hermite(s);
    let position = h[0] * xa + h[1] * l * ta + h[2] * xb + h[3] * l * tb;
    let deriv = dh[0] * xa + dh[1] * l * ta + dh[2] * xb + dh[3] * l * tb;
    let tangent = Unit::try_new(deriv, 1e-15 * l).ok_or_else(|| {
        NeedlersError::Diverged(format!(
            "degenerate centreline tangent on element {element}"
        ))
    })?;
    // dp = h00 dx_a + h01 dx_b + (h10 t_a + h11 t_b) dl + l (h10 dw_a x t_a + h11 dw_b x t_b),
    // with dl = e1 . (dx_b - dx_a).
    let m = (h[1] * ta + h[3] * tb) * e1.transpose();
    let mut jacobian = SMatrix::<f64, 3, 12>::zeros();
    jacobian
        .fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(h[0] * Matrix3::identity() - m));
    jacobian
        .fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&(-h[1] * l * skew(&ta)));
    jacobian
        .fixed_view_mut::<3, 3>(0, 6)
        .copy_from(&(h[2] * Matrix3::identity() + m));
    jacobian
        .fixed_view_mut::<3, 3>(0, 9)
        .copy_from(&(-h[3] * l * skew(&tb)));
    Ok(CentrelinePoint {
        position,
        tangent,
        jacobian,
    })
}

/// Closest point on element `element`'s Hermite segment to `y`: Newton on `|p(s) - y|^2`
/// started from the chord projection, clamped to `[0, 1]`.
fn project_on_element(
    positions: &[Vector3<f64>],
    orientations: &[UnitQuaternion<f64>],
    element: usize,
    y: &Vector3<f64>,
) -> (f64, Vector3<f64>) {
    let (xa, xb) = (positions[element], positions[element + 1]);
    let (ta, tb) = (
        orientations[element] * Vector3::z(),
        orientations[element + 1] * Vector3::z(),
    );
    let d = xb - xa;
    let l = d.norm();
    let eval = |s: f64| {
        let (h, dh, ddh) = hermite(s);
        let comb = |c: [f64; 4]| c[0] * xa + c[1] * l * ta + c[2] * xb + c[3] * l * tb;
        (comb(h), comb(dh), comb(ddh))
    };
    let mut s = ((y - xa).dot(&d) / (l * l)).clamp(0.0, 1.0);
    for _ in 0..8 {
        let (p, dp, ddp) = eval(s);
        let g = (p - y).dot(&dp);
        let gg = dp.norm_squared() + (p - y).dot(&ddp);
        if gg.is_nan() || gg <= 0.0 {
            break;
        }
        let next = (s - g / gg).clamp(0.0, 1.0);
        let done = (next - s).abs() < 1e-14;
        s = next;
        if done {
            break;
        }
    }
    (s, eval(s).0)
}

/// Closest centreline point to `point` (m, world) for a configuration given by node slices.
pub fn project_onto(
    positions: &[Vector3<f64>],
    orientations: &[UnitQuaternion<f64>],
    point: &Vector3<f64>,
) -> Result<Projection> {
    check_finite_vector("point", point)?;
    let mut best: Option<Projection> = None;
    for e in 0..positions.len().saturating_sub(1) {
        let (s, p) = project_on_element(positions, orientations, e, point);
        let dist = (p - point).norm();
        if best.is_none_or(|b| dist < b.distance_m) {
            best = Some(Projection {
                element: e,
                s,
                distance_m: dist,
                position: p,
            });
        }
    }
    best.ok_or_else(|| NeedlersError::InvalidMesh("needle has no elements".into()))
}

impl Needle {
    /// Centreline point of element `element` at local coordinate `s in [0, 1]` (current state).
    pub fn centreline_point(&self, element: usize, s: f64) -> Result<CentrelinePoint> {
        centreline_point_of(&self.positions, &self.orientations, element, s)
    }

    /// Closest centreline point to `point` (m, world): element, `s`, distance (current state).
    pub fn project(&self, point: &Vector3<f64>) -> Result<Projection> {
        project_onto(&self.positions, &self.orientations, point)
    }

    /// Tip position (m, world): the last node.
    pub fn tip_position(&self) -> Vector3<f64> {
        self.positions[self.positions.len() - 1]
    }

    /// Tip direction: the tip node's rest axis `R_tip e_z` (unit, world), which is also the
    /// Hermite centreline tangent at the tip.
    pub fn tip_direction(&self) -> Unit<Vector3<f64>> {
        self.orientations[self.orientations.len() - 1] * Vector3::z_axis()
    }
}
