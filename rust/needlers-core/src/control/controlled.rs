//! A controlled insertion: the insertion, its inverse controller and the one record of where the
//! next step is linearised (the base translation of the last step), for every way a step can be
//! commanded: by the inverse controller, by a given translation, or by a learned policy.
//!
//! A step may also be split in two: [`ControlledInsertion::inverse_command`] begins it and returns
//! the inverse controller's command without stepping (a teacher's label, or a command to inspect),
//! and the next [`ControlledInsertion::step_command`] or [`ControlledInsertion::step_elm`] finishes
//! it with whatever translation is applied.

use std::time::Instant;

use nalgebra::Vector3;

use super::elm::ElmPolicy;
use super::inverse::{InverseCommand, InverseController};
use crate::error::Result;
use crate::insertion::{Insertion, StepReport};
use crate::scene::SceneConfig;

/// One step commanded by a learned policy: the step's report, the translation applied (m) and
/// the command's time (s: inputs, network and clip).
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyStep {
    pub report: StepReport,
    pub displacement_m: Vector3<f64>,
    pub command_s: f64,
}

/// An [`Insertion`] with its [`InverseController`].
pub struct ControlledInsertion {
    insertion: Insertion,
    inverse: InverseController,
    /// The base translation of the last step (m): the linearisation point of the next one.
    last_command_m: Vector3<f64>,
    /// A step begun by `inverse_command` and not finished yet.
    pending: bool,
}

impl ControlledInsertion {
    /// The scene `config` in its initial state.
    pub fn new(config: &SceneConfig) -> Result<Self> {
        Ok(Self {
            insertion: Insertion::new(config.clone())?,
            inverse: InverseController::new(config)?,
            last_command_m: Vector3::zeros(),
            pending: false,
        })
    }

    /// The insertion (state, geometry, forces).
    pub fn insertion(&self) -> &Insertion {
        &self.insertion
    }

    /// The insertion, for changes before the first step ([`Insertion::align_needle`]).
    pub fn insertion_mut(&mut self) -> &mut Insertion {
        &mut self.insertion
    }

    /// The inverse controller (weights, look-ahead distance, QP status counts).
    pub fn inverse(&self) -> &InverseController {
        &self.inverse
    }

    /// The translation the next step is linearised about: the last step's (m).
    pub fn last_command_m(&self) -> Vector3<f64> {
        self.last_command_m
    }

    /// Begins the next step, linearised about the last command, and returns the inverse
    /// controller's command toward `target_m` (look-ahead target `ahead_m`) without stepping.
    pub fn inverse_command(
        &mut self,
        target_m: &Vector3<f64>,
        ahead_m: Option<&Vector3<f64>>,
    ) -> Result<InverseCommand> {
        self.pending = false;
        self.insertion.begin_step_with(&self.last_command_m)?;
        let command = self
            .inverse
            .command_along(&mut self.insertion, target_m, ahead_m)?;
        self.pending = true;
        Ok(command)
    }

    /// One step with the base translated by `dq_m` (m): finishes a step begun by
    /// [`ControlledInsertion::inverse_command`], or makes a whole step linearised about `dq_m`.
    pub fn step_command(&mut self, dq_m: &Vector3<f64>) -> Result<StepReport> {
        let report = if std::mem::replace(&mut self.pending, false) {
            self.insertion.finish_step(dq_m)?
        } else {
            self.insertion.step(dq_m)?
        };
        self.last_command_m = *dq_m;
        Ok(report)
    }

    /// The inverse controller's command toward `target_m` and the step it commands. The report's
    /// timings include the command's sensitivities and QP.
    pub fn step_inverse(
        &mut self,
        target_m: &Vector3<f64>,
        ahead_m: Option<&Vector3<f64>>,
    ) -> Result<(StepReport, InverseCommand)> {
        let command = self.inverse_command(target_m, ahead_m)?;
        let mut report = self.step_command(&command.displacement_m)?;
        report.timings.sensitivity_s = command.sensitivities.time_s;
        report.timings.qp_s = command.qp_s;
        Ok((report, command))
    }

    /// One step commanded by the learned `policy` toward `target_m` (m): the network's
    /// translation for (base position, target minus tip), clipped to the speed limit per axis
    /// (the paper's rollout rule). Finishes a step begun by
    /// [`ControlledInsertion::inverse_command`].
    pub fn step_elm(&mut self, policy: &ElmPolicy, target_m: &Vector3<f64>) -> Result<PolicyStep> {
        let started = Instant::now();
        let limit = self.insertion.step_limit_m();
        let error = target_m - self.insertion.tip_position_m();
        let command = policy.command_m(&self.insertion.base_position_m(), &error)?;
        let dq = command.map(|v| v.clamp(-limit, limit));
        let command_s = started.elapsed().as_secs_f64();
        let report = self.step_command(&dq)?;
        Ok(PolicyStep {
            report,
            displacement_m: dq,
            command_s,
        })
    }
}
