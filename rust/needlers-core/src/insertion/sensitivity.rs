//! Sensitivities of the tip and of the entry point to the base translation, from the
//! linearised constrained system of the step in progress (same factorisations, rows and `W`).
//!
//! With the nominal base translation `dq0` of [`Insertion::begin_step_with`], the step's solve
//! gives forces `lambda0` and an active set `a` (rows held exactly: lateral rows, sticking axial
//! rows, pressing contact). A change `dq` of the base translation moves the base by
//! `d_b = G dq` (translation plus the RCM rotation), which changes the needle's free
//! motion by `dv = A_n^-1 (-(h + r_K) S_fb) G dq` and the free violations by `D dq`,
//! `D = h H_n dv`. Holding the active rows, `W_aa d lambda_a = -D_a dq`, so
//!
//! ```text
//! J_tip = h dv_tip - h^2 X_n,tip,a W_aa^-1 D_a
//! J_ent = F_lat h^2 E X_t,a W_aa^-1 D_a + C_ent,lat W_aa^-1 D_a
//! ```
//!
//! with `X = A^-1 H^T`, `E` the entry material point's interpolation, `F_lat` the two lateral
//! directions there and `C_ent,lat` the entry block's lateral interface compliances: the gap is
//! that of the needle's wall, the tissue point's displacement plus the interface's stretch
//! `held - c lambda`, which does not depend on the mesh the way the point's own does. The tip's rotation over the step follows from the same formula on the tip
//! node's rotational rows, `J_rot = h dw_tip - h^2 X_n,tip_rot,a W_aa^-1 D_a`, and the tip
//! direction `t` turns by it: `J_dir = d t / d dq = -[t]_x J_rot`. Sliding rows keep their
//! force (`d lambda = 0`), separated contact rows stay
//! inactive.

use std::time::Instant;

use nalgebra::{DMatrix, Matrix2x3, Matrix3, SVector, UnitQuaternion, Vector2, Vector3};

use super::rows::BlockKind;
use super::system::Insertion;
use crate::constraints::{cholesky_factor, cholesky_substitute, Law};
use crate::error::{NeedlersError, Result};

/// Base translation step (m) of the central difference of the RCM orientation.
const RCM_DIFFERENCE_STEP_M: f64 = 1e-6;
/// Axial rows whose force is within this fraction of the threshold count as sliding.
const SLIDING_FRACTION: f64 = 1.0 - 1e-9;

/// First-order response of the step in progress to the base translation `dq`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensitivities {
    /// `d P_tip / d dq` (dimensionless).
    pub tip_jacobian: Matrix3<f64>,
    /// The nominal base translation they linearise about (m).
    pub nominal_dq_m: Vector3<f64>,
    /// Tip position at the end of the step with the nominal base translation (m).
    pub predicted_tip_m: Vector3<f64>,
    /// `d t_tip / d dq` of the unit tip direction (1/m).
    pub tip_direction_jacobian: Matrix3<f64>,
    /// Unit tip direction at the end of the step with the nominal base translation.
    pub predicted_tip_direction: Vector3<f64>,
    /// `d g_ent / d dq` (dimensionless); zero before the entry point is active.
    pub entry_jacobian: Matrix2x3<f64>,
    /// Lateral displacement of the needle's wall at the entry point from the entry point's rest
    /// position at the end of the step with the nominal base translation (m), in the two lateral
    /// directions of the needle there: the tissue point's displacement plus the interface's
    /// stretch (the near field the mesh does not carry).
    pub entry_gap_m: Vector2<f64>,
    /// Rows held in the linearisation.
    pub active_rows: usize,
    /// Time to compute them (s).
    pub time_s: f64,
}

impl Insertion {
    /// Sensitivities of the step begun by [`Insertion::begin_step_with`]; see the module docs.
    pub fn sensitivities(&mut self) -> Result<Sensitivities> {
        if !self.work.begun {
            return Err(NeedlersError::Solver(
                "sensitivities need begin_step_with first".into(),
            ));
        }
        let t0 = Instant::now();
        let dt = self.dt_s();
        let nn = self.needle.free_dofs();
        let tip = 6 * (self.needle.node_count() - 2);
        // G: base motion per unit translation (central difference of the RCM rotation).
        let mut dv = [vec![0.0; nn], vec![0.0; nn], vec![0.0; nn]];
        for (i, out) in dv.iter_mut().enumerate() {
            let e = Vector3::ith(i, RCM_DIFFERENCE_STEP_M);
            let g: SVector<f64, 6> =
                (self.base_motion(&e)? - self.base_motion(&-e)?) / (2.0 * RCM_DIFFERENCE_STEP_M);
            self.base_response(&g, out)?;
        }
        let mut tip_jacobian = Matrix3::from_fn(|r, c| dt * dv[c][tip + r]);
        let mut rotation_jacobian = Matrix3::from_fn(|r, c| dt * dv[c][tip + 3 + r]);
        let w = &self.work;
        let active = active_rows(&w.laws, &w.lambda0);
        let a = active.len();
        let mut predicted_tip_m = w.needle_positions[self.needle.node_count() - 1];
        for k in 0..3 {
            predicted_tip_m[k] += dt * w.dv_nominal[tip + k];
        }
        // The step turns the tip by h (omega + d omega): its current angular velocity plus the free,
        // base and constraint changes.
        let (omega, dv_free) = (self.needle.velocities(), self.needle.step_velocity_change());
        let mut tip_turn = Vector3::from_fn(|k, _| {
            let r = tip + 3 + k;
            dt * (omega[r] + dv_free[r] + w.dv_nominal[r])
        });
        for (c, &l) in w.lambda0.iter().enumerate() {
            for k in 0..3 {
                predicted_tip_m[k] += dt * dt * w.xn[c * nn + tip + k] * l;
                tip_turn[k] += dt * dt * w.xn[c * nn + tip + 3 + k] * l;
            }
        }
        let mut entry_jacobian = Matrix2x3::zeros();
        let mut entry_gap_m = Vector2::zeros();
        if a > 0 {
            let d = DMatrix::from_fn(a, 3, |r, c| {
                dt * w.needle_rows[active[r]].dot_column(&dv[c], nn, 0)
            });
            // Solve W_aa Y = D with the constraint solver's handling of redundant rows.
            let mut y = DMatrix::zeros(a, 3);
            let mut dropped = Vec::new();
            let mut factor: Vec<f64> = (0..a * a)
                .map(|rc| w.w[(active[rc / a], active[rc % a])])
                .collect();
            if !cholesky_factor(&mut factor, a, &mut dropped) {
                return Err(NeedlersError::Solver(
                    "the active constraint compliance is not positive semi-definite".into(),
                ));
            }
            for c in 0..3 {
                let mut col: Vec<f64> = (0..a).map(|r| d[(r, c)]).collect();
                cholesky_substitute(&factor, &mut col, a, &dropped);
                for r in 0..a {
                    y[(r, c)] = col[r];
                }
            }
            for r in 0..3 {
                for c in 0..3 {
                    let (corr, turn): (f64, f64) = (0..a)
                        .map(|j| {
                            let col = active[j] * nn + tip;
                            (w.xn[col + r] * y[(j, c)], w.xn[col + 3 + r] * y[(j, c)])
                        })
                        .fold((0.0, 0.0), |acc, v| (acc.0 + v.0, acc.1 + v.1));
                    tip_jacobian[(r, c)] -= dt * dt * corr;
                    rotation_jacobian[(r, c)] -= dt * dt * turn;
                }
            }
            if let Some(entry) = self.entry_block() {
                let tets = self.tissue.mesh().tets();
                let b = &w.blocks[entry];
                // E A_t^-1 H_t^T column c: the entry point's displacement per unit row impulse.
                // The entry block's rows are f_k^T E with the orthonormal frame f_k, so this is
                // sum_k f_k G_t[(r0 + k, c)].
                let r0: usize = w.blocks[..entry].iter().map(|b| b.law.rows()).sum();
                let ex = |c: usize| -> Vector3<f64> {
                    b.frame
                        .iter()
                        .enumerate()
                        .map(|(k, f)| f * w.gt[(r0 + k, c)])
                        .sum()
                };
                let mut final0 = w.block_free_m[entry];
                for (c, &l) in w.lambda0.iter().enumerate() {
                    if l != 0.0 {
                        final0 -= dt * dt * l * ex(c);
                    }
                }
                let rest = b.material.position(tets, self.tissue.mesh().nodes());
                let lateral = [b.frame[1], b.frame[2]];
                for (i, n) in lateral.iter().enumerate() {
                    entry_gap_m[i] = n.dot(&(final0 - rest));
                }
                let ex_active: Vec<Vector3<f64>> = active.iter().map(|&c| ex(c)).collect();
                for c in 0..3 {
                    let mut v = Vector3::zeros();
                    for (j, e) in ex_active.iter().enumerate() {
                        v += e * y[(j, c)];
                    }
                    for (i, n) in lateral.iter().enumerate() {
                        entry_jacobian[(i, c)] = dt * dt * n.dot(&v);
                    }
                }
                // The needle's wall sits the interface's stretch beyond the mesh point: a held
                // lateral row ends at `n . (x_needle - x_tissue) = held - c lambda` (step.rs).
                // The mesh point alone moves as the continuum does at `r_eq ~ h`, so its gap
                // grows as the mesh is refined; the wall's is the mesh-independent one.
                for i in 0..2 {
                    let r = r0 + 1 + i;
                    let c_row = w.row_compliance[r];
                    entry_gap_m[i] += w.row_held_stretch[r] - c_row * w.lambda0[r];
                    if let Some(j) = active.iter().position(|&row| row == r) {
                        for c in 0..3 {
                            entry_jacobian[(i, c)] += c_row * y[(j, c)];
                        }
                    }
                }
            }
        }
        let tip_orientation = self.needle.orientations()[self.needle.node_count() - 1];
        let predicted_tip_direction =
            (UnitQuaternion::from_scaled_axis(tip_turn) * tip_orientation) * Vector3::z();
        let tip_direction_jacobian = -predicted_tip_direction.cross_matrix() * rotation_jacobian;
        Ok(Sensitivities {
            nominal_dq_m: w.nominal_dq,
            tip_jacobian,
            predicted_tip_m,
            tip_direction_jacobian,
            predicted_tip_direction,
            entry_jacobian,
            entry_gap_m,
            active_rows: a,
            time_s: t0.elapsed().as_secs_f64(),
        })
    }

    /// Index of the entry point's block among the step's blocks.
    fn entry_block(&self) -> Option<usize> {
        self.work
            .blocks
            .iter()
            .position(|b| b.kind == BlockKind::Entry)
    }
}

/// Rows held exactly by the solution `lambda` of `laws`.
fn active_rows(laws: &[Law], lambda: &[f64]) -> Vec<usize> {
    let mut active = Vec::new();
    let mut r = 0;
    for law in laws {
        match *law {
            Law::Bilateral => active.push(r),
            Law::Unilateral => {
                if lambda[r] > 0.0 {
                    active.push(r);
                }
            }
            Law::ThresholdSlide { limit } => {
                if lambda[r].abs() < SLIDING_FRACTION * limit {
                    active.push(r);
                }
            }
            Law::AxialThreshold { limit } => {
                if lambda[r].abs() < SLIDING_FRACTION * limit {
                    active.push(r);
                }
                active.push(r + 1);
                active.push(r + 2);
            }
            Law::AxialRange { lower, upper } => {
                let l = lambda[r];
                if l > SLIDING_FRACTION * lower && l < SLIDING_FRACTION * upper {
                    active.push(r);
                }
                active.push(r + 1);
                active.push(r + 2);
            }
            Law::CoulombFriction { .. } => {
                // Not used by the insertion; treat its rows as held when pressing.
                if lambda[r] > 0.0 {
                    active.extend([r, r + 1, r + 2]);
                }
            }
        }
        r += law.rows();
    }
    active
}
