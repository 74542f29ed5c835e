//! One co-rotational Timoshenko beam element: local stiffness, corotated frame, deformational
//! displacements and their variation, internal force and tangent.
//!
//! Frames. A node's orientation `R_i` maps its material frame to the world; at rest every node
//! frame is the world frame and the beam axis is the node's `+z`. The element's local frame (local x
//! along the beam, as in the stiffness matrix) relates to a node frame by the constant
//! `E0 = [e_z, e_x, e_y]` (local x = node z, local y = node x, local z = node y).
//!
//! Corotated frame `R_e = [e1, e2, e3]` (Battini and Pacoste, 2002): `e1` is the chord
//! `(x_b - x_a) / l`; the roll comes from the mean `q = (R_a e_x + R_b e_x) / 2` of the nodes'
//! local-y axes: `e3 = e1 x q / |e1 x q|`, `e2 = e3 x e1`. The frame is symmetric in the two nodes,
//! follows a rigid motion exactly, and is differentiable in closed form.
//!
//! Deformational displacements (local): axial stretch `l - L0` and the local rotation vectors
//! `theta_i = log(R_e^T R_i E0)` of each node relative to the frame; the lateral displacements are
//! zero by construction. The strain energy is `1/2 u^T k_r u` with `k_r` the 7x7 sub-matrix of the
//! local 12x12 Timoshenko stiffness on those components (exact, since `k` has the six rigid modes
//! in its kernel). The internal force is its exact gradient `f = -B^T k_r u`, with
//! `B = du/d(dx_a, dw_a, dx_b, dw_b)` for spatial spins `dw`.

use nalgebra::{Matrix3, RowVector3, SMatrix, SVector, UnitQuaternion, Vector3};

use super::params::{NeedleParams, Section};
use super::rotation::inverse_left_jacobian;
use crate::error::{NeedlersError, Result};

/// Indices of the deformational components (node b axial, node a and node b rotations) in the
/// local 12-DOF ordering `(u_x, u_y, u_z, th_x, th_y, th_z)` per node.
const REDUCED: [usize; 7] = [6, 3, 4, 5, 9, 10, 11];

/// The constant rotation `E0` from the element's local axes to a node's material axes.
pub fn local_to_node() -> UnitQuaternion<f64> {
    let m = Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0);
    UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(m))
}

/// Linear-elastic stiffness of one Timoshenko beam element in its local frame.
#[derive(Debug, Clone, PartialEq)]
pub struct BeamStiffness {
    /// Rest length `L` (m).
    pub rest_length_m: f64,
    /// Shear parameter `phi = 12 E I / (G A_s L^2)` (dimensionless).
    pub shear_parameter: f64,
    local: SMatrix<f64, 12, 12>,
    reduced: SMatrix<f64, 7, 7>,
}

impl BeamStiffness {
    /// Stiffness of an element of rest length `rest_length_m` (m) for the given material/section.
    pub fn new(params: &NeedleParams, section: &Section, rest_length_m: f64) -> Self {
        let e = params.young_pa;
        let g = params.shear_modulus_pa();
        let l = rest_length_m;
        let ei = e * section.inertia_m4;
        let phi = 12.0 * ei / (g * section.shear_area_m2 * l * l);
        let mut k = SMatrix::<f64, 12, 12>::zeros();
        let mut set = |i: usize, j: usize, v: f64| {
            k[(i, j)] = v;
            k[(j, i)] = v;
        };
        let ea = e * section.area_m2 / l;
        let gj = g * section.polar_m4 / l;
        let shear = 12.0 * ei / (l * l * l * (1.0 + phi));
        let couple = 6.0 * ei / (l * l * (1.0 + phi));
        let diag = (4.0 + phi) * ei / (l * (1.0 + phi));
        let off = (2.0 - phi) * ei / (l * (1.0 + phi));
        set(0, 0, ea);
        set(6, 6, ea);
        set(6, 0, -ea);
        for (a, b) in [(1, 7), (2, 8)] {
            set(a, a, shear);
            set(b, b, shear);
            set(b, a, -shear);
        }
        set(3, 3, gj);
        set(9, 9, gj);
        set(9, 3, -gj);
        for (a, b) in [(4, 10), (5, 11)] {
            set(a, a, diag);
            set(b, b, diag);
            set(b, a, off);
        }
        set(4, 2, -couple);
        set(10, 2, -couple);
        set(8, 4, couple);
        set(10, 8, couple);
        set(5, 1, couple);
        set(11, 1, couple);
        set(7, 5, -couple);
        set(11, 7, -couple);
        let reduced = SMatrix::<f64, 7, 7>::from_fn(|i, j| k[(REDUCED[i], REDUCED[j])]);
        Self {
            rest_length_m: l,
            shear_parameter: phi,
            local: k,
            reduced,
        }
    }

    /// The 7x7 stiffness `k_r` on the deformational displacements (N/m, N, N m blocks).
    pub(crate) fn reduced_matrix(&self) -> &SMatrix<f64, 7, 7> {
        &self.reduced
    }

    /// The full local 12x12 stiffness (N/m, N, N m blocks), DOF order `(u, th)` of node a then b.
    pub fn local_matrix(&self) -> &SMatrix<f64, 12, 12> {
        &self.local
    }
}

/// Current geometry of one element: corotated frame, deformational displacements and `B`.
#[derive(Debug, Clone)]
pub struct ElementKinematics {
    /// Corotated frame `[e1, e2, e3]` (columns, world).
    pub frame: Matrix3<f64>,
    /// Current chord length `l` (m).
    pub length_m: f64,
    /// Deformational displacements `(l - L0, theta_a, theta_b)` (m, rad; rotations in the local frame).
    pub deformation: SVector<f64, 7>,
    /// `B = d deformation / d (dx_a, dw_a, dx_b, dw_b)`, 7x12, world variations.
    pub b: SMatrix<f64, 7, 12>,
    /// `W`, 3x12: spin of the corotated frame (rad, local components) per unit
    /// `(dx_a, dw_a, dx_b, dw_b)`; the frame's world spin is `frame * W dq`.
    pub spin: SMatrix<f64, 3, 12>,
    /// The nodes' local-y axes `R_a e_x`, `R_b e_x` (world, unit) that fix the frame's roll.
    pub roll_axes: [Vector3<f64>; 2],
}

/// Kinematics of element `index` with end nodes at `xa`, `xb` (m) and orientations `qa`, `qb`.
pub fn element_kinematics(
    index: usize,
    xa: &Vector3<f64>,
    xb: &Vector3<f64>,
    qa: &UnitQuaternion<f64>,
    qb: &UnitQuaternion<f64>,
    rest_length_m: f64,
) -> Result<ElementKinematics> {
    let d = xb - xa;
    let l = d.norm();
    if !l.is_finite() || l < 1e-9 * rest_length_m {
        return Err(NeedlersError::Diverged(format!(
            "beam element {index} collapsed or non-finite (chord length {l} m, rest {rest_length_m} m)"
        )));
    }
    let e1 = d / l;
    let aux_a = qa * Vector3::x();
    let aux_b = qb * Vector3::x();
    let q = 0.5 * (aux_a + aux_b);
    let n = e1.cross(&q);
    let q2 = n.norm();
    if q2.is_nan() || q2 <= 1e-9 {
        return Err(NeedlersError::Diverged(format!(
            "beam element {index}: node frames twisted onto the chord (|e1 x q| = {q2})"
        )));
    }
    let e3 = n / q2;
    let e2 = e3.cross(&e1);
    let q1 = q.dot(&e1);
    let frame = Matrix3::from_columns(&[e1, e2, e3]);
    let frame_q =
        UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(frame));
    let e0 = local_to_node();
    let theta_a = (frame_q.inverse() * qa * e0).scaled_axis();
    let theta_b = (frame_q.inverse() * qb * e0).scaled_axis();
    let mut deformation = SVector::<f64, 7>::zeros();
    deformation[0] = l - rest_length_m;
    deformation.fixed_rows_mut::<3>(1).copy_from(&theta_a);
    deformation.fixed_rows_mut::<3>(4).copy_from(&theta_b);

    // Spin of the corotated frame in local components, omega = W (dx_a, dw_a, dx_b, dw_b).
    let mut w = SMatrix::<f64, 3, 12>::zeros();
    let put = |m: &mut SMatrix<f64, 3, 12>, r: usize, c: usize, v: RowVector3<f64>| {
        m.fixed_view_mut::<1, 3>(r, c).copy_from(&v);
    };
    let t = q1 / (q2 * l);
    put(&mut w, 0, 0, t * e3.transpose());
    put(&mut w, 0, 3, 0.5 / q2 * aux_a.cross(&e3).transpose());
    put(&mut w, 0, 6, -t * e3.transpose());
    put(&mut w, 0, 9, 0.5 / q2 * aux_b.cross(&e3).transpose());
    put(&mut w, 1, 0, e3.transpose() / l);
    put(&mut w, 1, 6, -e3.transpose() / l);
    put(&mut w, 2, 0, -e2.transpose() / l);
    put(&mut w, 2, 6, e2.transpose() / l);

    let mut b = SMatrix::<f64, 7, 12>::zeros();
    b.fixed_view_mut::<1, 3>(0, 0).copy_from(&(-e1.transpose()));
    b.fixed_view_mut::<1, 3>(0, 6).copy_from(&e1.transpose());
    let ft = frame.transpose();
    for (row, col, theta) in [(1, 3, &theta_a), (4, 9, &theta_b)] {
        let mut rel = -w;
        let mut blk = rel.fixed_view_mut::<3, 3>(0, col);
        blk += ft;
        b.fixed_view_mut::<3, 12>(row, 0)
            .copy_from(&(inverse_left_jacobian(theta) * rel));
    }
    Ok(ElementKinematics {
        frame,
        length_m: l,
        deformation,
        b,
        spin: w,
        roll_axes: [aux_a, aux_b],
    })
}

impl BeamStiffness {
    /// Internal force of the element (12, world: force a (N), moment a (N m), force b, moment b),
    /// written into `force`, and optionally the material tangent stiffness `B^T k_r B` (12x12,
    /// positive semi-definite; the tangent of the force is its negative) into `stiffness`.
    ///
    /// The geometric part `-(dB^T/dq) k_r u` is omitted here: it vanishes at rest and under
    /// rigid motion and keeps the implicit dynamics system symmetric positive definite. The
    /// static solve adds it ([`BeamStiffness::geometric_stiffness`]).
    pub fn force_and_stiffness(
        &self,
        kin: &ElementKinematics,
        force: &mut SVector<f64, 12>,
        stiffness: Option<&mut SMatrix<f64, 12, 12>>,
    ) {
        let s = self.stress_resultants(kin);
        force.gemv_tr(-1.0, &kin.b, &s, 0.0);
        if let Some(k) = stiffness {
            let kb = self.reduced * kin.b;
            k.gemm_tr(1.0, &kin.b, &kb, 0.0);
        }
    }

    /// Stress resultants `s = k_r u` conjugate to the deformational displacements: axial force
    /// (N), then the end moments of node a and node b (N m, local axes).
    pub fn stress_resultants(&self, kin: &ElementKinematics) -> SVector<f64, 7> {
        self.reduced * kin.deformation
    }

    /// Strain energy `1/2 u^T k_r u` (J) of the element in the state `kin`.
    pub fn energy(&self, kin: &ElementKinematics) -> f64 {
        0.5 * kin.deformation.dot(&(self.reduced * kin.deformation))
    }
}
