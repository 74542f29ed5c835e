//! Phase 2 of a step: apply the base translation, re-solve, correct both bodies, commit and
//! update the interaction (puncture, tip material point, coupling points).

use std::time::Instant;

use nalgebra::Vector3;

use super::material::MaterialPoint;
use super::report::StepReport;
use super::rows::BlockKind;
use super::system::{CouplingPoint, Insertion};
use crate::constraints::SolveReport;
use crate::error::{NeedlersError, Result};

impl Insertion {
    /// One full step with the base translated by `dq_m` (m, world); the orientation follows the
    /// RCM. `dq_m` must lie within the speed limit (`controller.robot_speed_limit_m_s * dt` per
    /// axis, with a 1e-12 m allowance).
    pub fn step(&mut self, dq_m: &Vector3<f64>) -> Result<StepReport> {
        self.begin_step_with(dq_m)?;
        self.finish_step(dq_m)
    }

    /// Checks that a base translation is finite and within the per-step speed limit.
    pub fn check_command(&self, dq_m: &Vector3<f64>) -> Result<()> {
        let limit = self.step_limit_m();
        for (axis, v) in dq_m.iter().enumerate() {
            if !v.is_finite() || v.abs() > limit + 1e-12 {
                return Err(NeedlersError::invalid(
                    &format!("base_displacement_m[{axis}]"),
                    v,
                    &format!(
                        "a finite value within the speed limit +/-{limit:e} m per step \
                         (controller.robot_speed_limit_m_s * simulation.dt_s)"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The robot holds the needle from above the foam: a base translation `dq_m` that would take
    /// the needle's base below the foam's top face is refused as a divergence of the closed loop
    /// (a controller driving the robot into the tissue), before the step changes any state. Past
    /// that face the base's motion would pass the needle's shaft through the foam, which meets it
    /// only at the coupling points of the inserted path.
    fn check_base_above_foam(&self, dq_m: &Vector3<f64>) -> Result<()> {
        let base = self.needle.positions()[0] + dq_m;
        if base.z > self.foam_top_z_m {
            return Err(NeedlersError::Diverged(format!(
                "the commanded base motion takes the needle's base to ({:.4e}, {:.4e}, {:.4e}) m, \
                 {:.4e} m below the foam's top face (z = {:.4e} m): the robot must hold the \
                 needle from above the foam",
                base.x,
                base.y,
                base.z,
                base.z - self.foam_top_z_m,
                self.foam_top_z_m
            )));
        }
        Ok(())
    }

    /// Phase 2: completes the step begun by [`Insertion::begin_step_with`] with the base translated
    /// by `dq_m`. On error (solver failure, divergence) the message names the step and the
    /// committed state is left as it was.
    pub fn finish_step(&mut self, dq_m: &Vector3<f64>) -> Result<StepReport> {
        if !self.work.begun {
            return Err(NeedlersError::Solver(
                "finish_step needs begin_step_with first".into(),
            ));
        }
        self.check_command(dq_m)?;
        let out = self
            .check_base_above_foam(dq_m)
            .and_then(|()| self.finish_inner(dq_m))
            .map_err(|e| self.at_step(e));
        self.work.begun = false;
        out
    }

    fn finish_inner(&mut self, dq_m: &Vector3<f64>) -> Result<StepReport> {
        let dt = self.dt_s();
        let t0 = Instant::now();
        let nn = self.needle.free_dofs();
        let mut dv_base = vec![0.0; nn];
        let report = if *dq_m == self.work.nominal_dq {
            let w = &mut self.work;
            dv_base.copy_from_slice(&w.dv_nominal);
            w.lambda.clone_from(&w.lambda0);
            w.delta_command.clone_from(&w.delta_nominal);
            self.work.report0.expect("begun step has a solve report")
        } else {
            let d_b = self.base_motion(dq_m)?;
            self.base_response(&d_b, &mut dv_base)?;
            let w = &mut self.work;
            w.delta_command.clone_from(&w.delta_free);
            for (r, row) in w.needle_rows.iter().enumerate() {
                w.delta_command[r] += dt * row.dot_column(&dv_base, nn, 0);
            }
            self.solve_constraints(true)?
        };
        let solve_s = t0.elapsed().as_secs_f64();

        let t1 = Instant::now();
        self.apply_corrections(dt, &dv_base)?;
        let tip_before = self.needle.tip_position();
        let new_base = self.needle.positions()[0] + dq_m;
        let new_orientation = self.rcm_orientation_for(&new_base)?;
        self.tissue.commit()?;
        self.needle.commit()?;
        self.needle.set_base_pose(new_base, new_orientation)?;
        let forces = self.block_forces();
        let punctured_now = self.update_interaction(tip_before, forces.contact)?;
        self.step_index += 1;
        self.time_s += dt;
        let mut timings = self.work.timings;
        timings.constraint_solve_s += solve_s;
        timings.correction_s = t1.elapsed().as_secs_f64();
        Ok(self.report(dq_m, &report, &forces, punctured_now, timings))
    }

    /// Needle `dv = dv_base + h X_n lambda`; the tissue's step completed with its correction
    /// `-h A_t^-1 H_t^T lambda` (the backward half of its free motion and correction together).
    fn apply_corrections(&mut self, dt: f64, dv_base: &[f64]) -> Result<()> {
        let w = &mut self.work;
        let (nn, nt) = (self.needle.free_dofs(), self.tissue.dof_count());
        let mut dv_n = dv_base.to_vec();
        w.block_impulses.clear();
        w.block_impulses.resize(w.blocks.len(), Vector3::zeros());
        for (c, &l) in w.lambda.iter().enumerate() {
            if l == 0.0 {
                continue;
            }
            for (d, x) in dv_n.iter_mut().zip(&w.xn[c * nn..(c + 1) * nn]) {
                *d += dt * l * x;
            }
            w.block_impulses[w.row_blocks[c]] -= dt * l * w.row_dirs[c];
        }
        // -h A_t^-1 H_t^T lambda = P^T L^-T sum_p Y_p f_p (f_p: each point's -h sum_r d_r lambda_r):
        // its forward half joins the free motion's before the step's one backward solve.
        w.tissue_scratch.clear();
        w.tissue_scratch.resize(nt, 0.0);
        for (b, f) in w.block_impulses.iter().enumerate() {
            if *f != Vector3::zeros() {
                w.responses
                    .add_response(w.block_slots[b], f, &mut w.tissue_scratch);
            }
        }
        self.needle.apply_correction(&dv_n)?;
        self.tissue.finish_half_solved(&w.tissue_scratch)
    }

    /// Forces per block kind from the final `lambda`.
    fn block_forces(&self) -> BlockForces {
        let mut f = BlockForces::default();
        let mut r = 0;
        for b in &self.work.blocks {
            let l = &self.work.lambda[r..r + b.law.rows()];
            match b.kind {
                BlockKind::TipContact => {
                    f.contact = l[0];
                    if l.len() == 3 {
                        f.tip_lateral = l[1].hypot(l[2]);
                        f.lateral += b.frame[1] * l[1] + b.frame[2] * l[2];
                    }
                    f.contact_blocks += 1;
                }
                BlockKind::TipCutting => {
                    f.tip_axial = -l[0];
                    f.tip_lateral = l[1].hypot(l[2]);
                    f.lateral += b.frame[1] * l[1] + b.frame[2] * l[2];
                    f.cutting_blocks += 1;
                }
                BlockKind::Entry | BlockKind::Shaft => {
                    f.shaft_axial -= l[0];
                    f.shaft_lateral += l[1].hypot(l[2]);
                    f.lateral += b.frame[1] * l[1] + b.frame[2] * l[2];
                    f.shaft_blocks += 1;
                }
            }
            r += b.law.rows();
        }
        f
    }

    /// Puncture, tip material point, coupling points made and removed. Returns whether the
    /// surface was punctured in this step.
    fn update_interaction(
        &mut self,
        tip_before: Vector3<f64>,
        contact_force_n: f64,
    ) -> Result<bool> {
        let tip = self.needle.tip_position();
        let dir = self.needle.tip_direction().into_inner();
        let spacing = self.config.interaction.coupling_spacing_m;
        let inter = &mut self.interaction;
        inter.contact_pressing = !inter.punctured && contact_force_n > 0.0;
        if !inter.punctured {
            if contact_force_n > self.config.interaction.puncture_force_n {
                let Some(contact) = inter.contact.take() else {
                    return Ok(false);
                };
                inter.punctured = true;
                inter.contact_pressing = false;
                inter.tip_material = Some(contact);
                inter.tip_path_m = 0.0;
                inter.couplings.clear();
                inter.couplings.push(CouplingPoint {
                    material: contact,
                    path_m: 0.0,
                    entry: true,
                });
                return Ok(true);
            }
            return Ok(false);
        }
        inter.tip_path_m += dir.dot(&(tip - tip_before));
        let path = inter.tip_path_m;
        inter.couplings.retain(|c| c.path_m <= path);
        if inter.couplings.is_empty() {
            // Retracted out through the entry point.
            inter.punctured = false;
            inter.tip_material = None;
            inter.contact = None;
            inter.tip_path_m = 0.0;
            return Ok(false);
        }
        let hint = inter.tip_material.map(|m| m.tet);
        let located =
            MaterialPoint::locate(self.tissue.mesh(), self.tissue.positions(), &tip, hint);
        let Some(material) = located else {
            return Err(NeedlersError::Diverged(format!(
                "the needle tip left the tissue at ({:.4e}, {:.4e}, {:.4e}) m",
                tip.x, tip.y, tip.z
            )));
        };
        inter.tip_material = Some(material);
        let last = inter.couplings.last().map_or(0.0, |c| c.path_m);
        if path - last >= spacing {
            inter.couplings.push(CouplingPoint {
                material,
                path_m: path,
                entry: false,
            });
        }
        Ok(false)
    }

    /// Largest lateral interface stretch at the end of the step, `|c lambda - held|` (m; see
    /// [`StepReport::interface_gap_m`] and `StepWork::row_held_stretch`).
    fn interface_gap_m(&self) -> f64 {
        let w = &self.work;
        let mut worst = 0.0_f64;
        let mut r = 0;
        for b in &w.blocks {
            for k in 1..b.law.rows() {
                let i = r + k;
                worst =
                    worst.max((w.row_compliance[i] * w.lambda[i] - w.row_held_stretch[i]).abs());
            }
            r += b.law.rows();
        }
        worst
    }

    fn report(
        &self,
        dq_m: &Vector3<f64>,
        solve: &SolveReport,
        f: &BlockForces,
        punctured_now: bool,
        timings: super::report::StageTimings,
    ) -> StepReport {
        StepReport {
            step: self.step_index - 1,
            time_s: self.time_s,
            tip_position_m: self.needle.tip_position(),
            tip_direction: self.needle.tip_direction().into_inner(),
            base_position_m: self.needle.positions()[0],
            base_orientation: self.needle.orientations()[0],
            base_displacement_m: *dq_m,
            punctured: self.interaction.punctured,
            punctured_this_step: punctured_now,
            contact_blocks: f.contact_blocks,
            cutting_blocks: f.cutting_blocks,
            shaft_blocks: f.shaft_blocks,
            coupling_points: self.interaction.couplings.len(),
            rows: self.work.lambda.len(),
            contact_force_n: f.contact,
            tip_axial_force_n: f.tip_axial,
            tip_lateral_force_n: f.tip_lateral,
            shaft_axial_force_n: f.shaft_axial,
            shaft_lateral_force_n: f.shaft_lateral,
            lateral_force_n: f.lateral,
            max_bilateral_residual_m: solve.max_bilateral_residual_m,
            interface_gap_m: self.interface_gap_m(),
            solve_method: (!self.work.lambda.is_empty()).then_some(solve.method),
            solver_iterations: solve.iterations,
            tissue_refactorized: self.tissue.last_step_timings().refactorized,
            tissue_inverted_elements: self.tissue.inversion().inverted_elements,
            timings,
        }
    }
}

/// Constraint forces summed per block kind (N).
#[derive(Debug, Default, Clone, Copy)]
struct BlockForces {
    contact: f64,
    tip_axial: f64,
    tip_lateral: f64,
    shaft_axial: f64,
    shaft_lateral: f64,
    lateral: Vector3<f64>,
    contact_blocks: usize,
    cutting_blocks: usize,
    shaft_blocks: usize,
}
