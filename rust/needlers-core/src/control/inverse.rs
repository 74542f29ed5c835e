//! The inverse FE controller: each step, the sensitivities of the step in progress feed the
//! command QP, whose solution is the base translation of that same step.
//!
//! The step is linearised about the previous command `dq0` (the motion the robot is making), so
//! the QP's model of the tip is `P(dq) = P(dq0) + J_tip (dq - dq0)` and of the entry point
//! `g(dq) = g(dq0) + J_ent (dq - dq0)`: the objective's error and gap terms are
//! `e = P_target - P(dq0) + J_tip dq0` and `g_ent = g(dq0) - J_ent dq0`.
//!
//! Given also the trajectory's point `L` ahead of the target (`[controller] lookahead_m`), the
//! look-ahead effector `P_tip + L t_tip` is driven to it in the same way (see [`super::qp`]).

use std::time::Instant;

use nalgebra::{Matrix3, Vector3};

use super::qp::{CommandQp, QpInput, QpStatus, QpWeights};
use crate::error::Result;
use crate::insertion::{Insertion, Sensitivities};
use crate::scene::SceneConfig;

/// One command of the inverse controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InverseCommand {
    /// Base translation for the step (m), within the speed-limit box.
    pub displacement_m: Vector3<f64>,
    /// How the QP ended.
    pub status: QpStatus,
    /// The linearisation it used.
    pub sensitivities: Sensitivities,
    /// Target minus the tip predicted at the end of the step with the nominal command (m).
    pub tip_error_m: Vector3<f64>,
    /// QP time (s).
    pub qp_s: f64,
    /// Whole command time: sensitivities plus QP (s).
    pub time_s: f64,
}

/// The controller: a [`CommandQp`] with the scene's weights and speed limit. It keeps no state
/// between steps: the linearisation point is the step's (see
/// [`super::ControlledInsertion`], which steps an insertion with it).
#[derive(Debug, Clone)]
pub struct InverseController {
    qp: CommandQp,
    lookahead_m: f64,
}

impl InverseController {
    /// A controller with the `[controller]` weights of `config` and its speed limit per step.
    pub fn new(config: &SceneConfig) -> Result<Self> {
        let c = &config.controller;
        Ok(Self {
            qp: CommandQp::new(QpWeights {
                entry_weight: c.entry_weight,
                regularisation: c.regularisation,
                lookahead_weight: c.lookahead_weight,
                step_limit_m: config.step_limit_m(),
            })?,
            lookahead_m: c.lookahead_m,
        })
    }

    /// The QP (weights, status counts).
    pub fn qp(&self) -> &CommandQp {
        &self.qp
    }

    /// Look-ahead distance `L` (m); 0 when the look-ahead term is off.
    pub fn lookahead_m(&self) -> f64 {
        self.lookahead_m
    }

    /// Command toward `target_m` (m, world) for the step `sim` has begun
    /// ([`Insertion::begin_step_with`], ideally at the previous step's command), without a
    /// look-ahead target.
    pub fn command(
        &mut self,
        sim: &mut Insertion,
        target_m: &Vector3<f64>,
    ) -> Result<InverseCommand> {
        self.command_along(sim, target_m, None)
    }

    /// Command toward `target_m` with `ahead_m`, the trajectory's point
    /// [`InverseController::lookahead_m`] further along (m, world), for the look-ahead term.
    pub fn command_along(
        &mut self,
        sim: &mut Insertion,
        target_m: &Vector3<f64>,
        ahead_m: Option<&Vector3<f64>>,
    ) -> Result<InverseCommand> {
        let t0 = Instant::now();
        let sensitivities = sim.sensitivities()?;
        let input = self.qp_input(&sensitivities, target_m, ahead_m);
        let t1 = Instant::now();
        let outcome = self.qp.solve(&input);
        let qp_s = t1.elapsed().as_secs_f64();
        Ok(InverseCommand {
            displacement_m: outcome.command_m,
            status: outcome.status,
            sensitivities,
            tip_error_m: target_m - sensitivities.predicted_tip_m,
            qp_s,
            time_s: t0.elapsed().as_secs_f64(),
        })
    }

    /// The QP's data for `s`, linearised about its nominal command (see the module docs).
    pub fn qp_input(
        &self,
        s: &Sensitivities,
        target_m: &Vector3<f64>,
        ahead_m: Option<&Vector3<f64>>,
    ) -> QpInput {
        let dq0 = s.nominal_dq_m;
        let (lookahead_jacobian, lookahead_error_m) = match ahead_m {
            Some(ahead) if self.lookahead_m > 0.0 => {
                let l = self.lookahead_m;
                let j = s.tip_jacobian + l * s.tip_direction_jacobian;
                let predicted = s.predicted_tip_m + l * s.predicted_tip_direction;
                (j, ahead - predicted + j * dq0)
            }
            _ => (Matrix3::zeros(), Vector3::zeros()),
        };
        QpInput {
            tip_jacobian: s.tip_jacobian,
            tip_error_m: target_m - s.predicted_tip_m + s.tip_jacobian * dq0,
            entry_jacobian: s.entry_jacobian,
            entry_gap_m: s.entry_gap_m - s.entry_jacobian * dq0,
            lookahead_jacobian,
            lookahead_error_m,
        }
    }
}
