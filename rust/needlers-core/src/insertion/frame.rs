//! Orthonormal constraint frames built around the needle's local axis.

use nalgebra::Vector3;

/// Rows `(axis, lateral 1, lateral 2)`: the unit `axis` and two unit vectors orthogonal to it and
/// to each other (right-handed). The first lateral is built from the world axis least aligned
/// with `axis`, so the frame is a smooth function of `axis` away from the switch points; both
/// lateral rows are held alike, so which pair is chosen does not matter physically.
pub fn frame_around(axis: &Vector3<f64>) -> [Vector3<f64>; 3] {
    let t = axis.normalize();
    let a = t.abs();
    let helper = if a.x <= a.y && a.x <= a.z {
        Vector3::x()
    } else if a.y <= a.z {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let n1 = t.cross(&helper).normalize();
    let n2 = t.cross(&n1);
    [t, n1, n2]
}
