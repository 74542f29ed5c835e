//! Geometric (initial-stress) stiffness of the co-rotational beam element and the consistent
//! tangent of the needle used by the static solve.
//!
//! The element force is `f = -B^T s` with stress resultants `s = k_r u` (see `element`). Its
//! full derivative is `-df/dq = B^T k_r B + G` with the geometric part `G = d(B^T s)/dq` at fixed
//! `s`. `G` collects the change, under the variation `dq = (dx_a, dw_a, dx_b, dw_b)`, of
//!
//! * the chord direction `e1` carrying the axial force (`s_0 (I - e1 e1^T) / l`),
//! * the log map's Jacobian `J_l^{-1}(theta_i)` mapping the end moments `s_i` to `m_i`,
//! * the corotated frame that turns the local moments `m_i` into world moments,
//! * the frame-spin matrix `W` through which the moments load the chord and the roll axes.
//!
//! `G` vanishes with the stress and is not symmetric: with spatial spins the rotation-rotation
//! block of node `i` carries the skew part `[f_i]x / 2` of its internal moment `f_i`, while the
//! symmetric part of `B^T k_r B + G` is the Hessian of the strain energy in exponential
//! coordinates at the current state. That symmetric part is what Newton needs for a
//! conservative load, and the skew part vanishes at equilibrium when no moment is applied.

use nalgebra::{Matrix3, RowSVector, SMatrix, Vector3};

use super::element::{BeamStiffness, ElementKinematics};
use super::rotation::{inverse_left_jacobian, inverse_left_jacobian_transpose_derivative, skew};

/// `P` with `P dq` the 3 components of `dq` (12) starting at `col`.
fn selector(col: usize) -> SMatrix<f64, 3, 12> {
    let mut p = SMatrix::<f64, 3, 12>::zeros();
    p.fixed_view_mut::<3, 3>(0, col)
        .copy_from(&Matrix3::identity());
    p
}

impl BeamStiffness {
    /// Geometric stiffness `G = d(B^T s)/dq` at fixed stress resultants `s` (12x12, world; the
    /// blocks are N/m, N and N m per unit of `(dx_a, dw_a, dx_b, dw_b)`). Not symmetric (see the
    /// module documentation); zero when the element is unstressed.
    pub fn geometric_stiffness(&self, kin: &ElementKinematics) -> SMatrix<f64, 12, 12> {
        let s = self.stress_resultants(kin);
        let frame = &kin.frame;
        let (e1, e2, e3) = (
            frame.column(0).into_owned(),
            frame.column(1).into_owned(),
            frame.column(2).into_owned(),
        );
        let l = kin.length_m;
        let w = &kin.spin;
        let [aux_a, aux_b] = kin.roll_axes;
        // The mean roll axis lies in the (e1, e2) plane: q = q1 e1 + q2 e2, q2 = |e1 x q| > 0.
        let q = 0.5 * (aux_a + aux_b);
        let (q1, q2) = (q.dot(&e1), q.dot(&e2));
        let (pxa, pwa, pxb, pwb) = (selector(0), selector(3), selector(6), selector(9));

        // Variations (rows of d(.)/dq) of the quantities B depends on.
        let omega = frame * w; // world spin of the frame
        let proj = Matrix3::identity() - e1 * e1.transpose();
        let chord = pxb - pxa;
        let de1 = proj * chord / l;
        let dl: RowSVector<f64, 12> = e1.transpose() * chord;
        let de2 = -skew(&e2) * omega;
        let de3 = -skew(&e3) * omega;
        let daux_a = -skew(&aux_a) * pwa;
        let daux_b = -skew(&aux_b) * pwb;
        let dq = 0.5 * (daux_a + daux_b);
        let dq1 = e1.transpose() * dq + q.transpose() * de1;
        let dq2 = e3.transpose() * (-skew(&q) * de1 + skew(&e1) * dq);
        let t = q1 / (q2 * l);
        let dt = dq1 / (q2 * l) - dq2 * (q1 / (q2 * q2 * l)) - dl * (q1 / (q2 * l * l));

        let mut g = SMatrix::<f64, 12, 12>::zeros();
        // Axial force turning with the chord.
        let axial = proj * (s[0] / l);
        for (r, c, sign) in [(0, 0, 1.0), (0, 6, -1.0), (6, 0, -1.0), (6, 6, 1.0)] {
            let mut blk = g.fixed_view_mut::<3, 3>(r, c);
            blk += axial * sign;
        }
        // End moments: B_i^T s_i = (P_i^T F - W^T) m_i with m_i = J_l^{-T}(theta_i) s_i.
        let mut mu = Vector3::zeros();
        for (row, col) in [(1, 3), (4, 9)] {
            let theta = kin.deformation.fixed_rows::<3>(row).into_owned();
            let si = s.fixed_rows::<3>(row).into_owned();
            let m = inverse_left_jacobian(&theta).transpose() * si;
            let dm = inverse_left_jacobian_transpose_derivative(&theta, &si)
                * kin.b.fixed_rows::<3>(row);
            let world = frame * dm - skew(&(frame * m)) * omega;
            let mut rows = g.fixed_rows_mut::<3>(col);
            rows += world;
            g -= w.transpose() * dm;
            mu += m;
        }
        // -d(W^T) mu: W^T mu = mu_0 W_0^T + mu_1 W_1^T + mu_2 W_2^T, differentiated row by row.
        let (d_e3_l, d_e2_l) = (de3 / l - e3 * dl / (l * l), de2 / l - e2 * dl / (l * l));
        let chord_rows = d_e3_l * mu[1] - d_e2_l * mu[2] + (e3 * dt + de3 * t) * mu[0];
        let mut rows = g.fixed_rows_mut::<3>(0);
        rows -= chord_rows;
        let mut rows = g.fixed_rows_mut::<3>(6);
        rows += chord_rows;
        for (col, aux, daux) in [(3, aux_a, daux_a), (9, aux_b, daux_b)] {
            let a = aux.cross(&e3);
            let da = -skew(&e3) * daux + skew(&aux) * de3;
            let roll_rows = (da * (0.5 / q2) - a * dq2 * (0.5 / (q2 * q2))) * mu[0];
            let mut rows = g.fixed_rows_mut::<3>(col);
            rows -= roll_rows;
        }
        g
    }

    /// Consistent element stiffness `B^T k_r B + G = -df/dq` (12x12, world, not symmetric).
    pub fn consistent_tangent(&self, kin: &ElementKinematics) -> SMatrix<f64, 12, 12> {
        let kb = self.reduced_matrix() * kin.b;
        kin.b.transpose() * kb + self.geometric_stiffness(kin)
    }
}
