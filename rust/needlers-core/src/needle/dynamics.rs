//! Backward-Euler dynamics with one linearisation per step (SOFA `EulerImplicitSolver`), split
//! into phases for constraint-based coupling (SOFA `FreeMotionAnimationLoop`):
//!
//! 1. [`Needle::assemble_step`]: internal force `f`, stiffness `S = -K`, lumped mass `M`, then
//!    `A = (1 + h r_M) M + h (h + r_K) S` (SPD) is factorised and
//!    `b = h (f + f_ext - (h + r_K) S v - r_M M v)` formed;
//! 2. [`Needle::free_motion`]: `dv_free = A^-1 b`;
//! 3. [`Needle::solve_with_factor`]: `A^-1 r` for any right-hand side (compliance `A^-1 H^T`);
//! 4. [`Needle::apply_correction`]: `dv += dv_c` (e.g. `A^-1 H^T lambda`);
//! 5. [`Needle::commit`]: `v += dv`, `x += h v`, `q <- exp(h omega) q`.
//!
//! The base pose set before the step acts through the internal forces at assembly; the base
//! velocity set by [`Needle::set_base_motion`] enters the stiffness-proportional damping. Gyroscopic terms `omega x I omega` are omitted
//! (rotary inertia of a thin rod is tiny and the scheme is first order anyway).

use nalgebra::{SVector, UnitQuaternion, Vector3};

use super::loads::NodalLoads;
use super::model::{Needle, Tangent};
use crate::error::{NeedlersError, Result};

/// Which phase of a step the needle is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepPhase {
    /// No step in progress (state committed).
    Idle,
    /// `A` factorised and `b` formed; waiting for the free motion.
    Assembled,
    /// Free motion computed; corrections may be added before committing.
    Free,
}

/// Preallocated per-step buffers (free-DOF length each).
#[derive(Debug, Clone)]
pub(crate) struct StepBuffers {
    pub(crate) dt: f64,
    pub(crate) phase: StepPhase,
    pub(crate) rhs: Vec<f64>,
    pub(crate) dv_free: Vec<f64>,
    pub(crate) dv: Vec<f64>,
    pub(crate) scratch: Vec<f64>,
}

impl StepBuffers {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            dt: 0.0,
            phase: StepPhase::Idle,
            rhs: vec![0.0; n],
            dv_free: vec![0.0; n],
            dv: vec![0.0; n],
            scratch: vec![0.0; n],
        }
    }
}

impl Needle {
    /// Current step phase.
    pub fn step_phase(&self) -> StepPhase {
        self.step.phase
    }

    /// Phase 1: assemble and factorise `A` for a step of `dt` (s) under `loads`.
    pub fn assemble_step(&mut self, dt: f64, loads: &NodalLoads) -> Result<()> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(NeedlersError::invalid("dt", dt, "finite value > 0 s"));
        }
        loads.check(self.node_count())?;
        self.step.phase = StepPhase::Idle;
        self.assemble(Tangent::Material)?;
        let (h, rm, rk) = (
            dt,
            self.params.rayleigh_mass,
            self.params.rayleigh_stiffness,
        );
        // b = h (f + f_ext - (h + r_K) S v - r_M M v)
        self.stiff.mul_vec(&self.velocities, &mut self.step.rhs);
        for (i, b) in self.step.rhs.iter_mut().enumerate() {
            *b = -(h + rk) * *b + self.forces[6 + i];
        }
        // Damping acts on the deformation rate: include the base's own velocity (S_fb v_b). Its
        // position part is already in f, since the base pose was moved before this assembly.
        let base_damping = self.base_coupling * self.base_velocity;
        for k in 0..6 {
            self.step.rhs[k] -= rk * base_damping[k];
        }
        loads.add_free(1.0, &mut self.step.rhs);
        self.system
            .set_combination(h * (h + rk), &self.stiff, 0.0, &self.stiff);
        for n in 1..self.node_count() {
            let o = 6 * (n - 1);
            let m = self.node_mass[n];
            let inertia = self.world_inertia(n);
            let v = &self.velocities[o..o + 6];
            let iw = inertia * Vector3::new(v[3], v[4], v[5]);
            for k in 0..3 {
                self.step.rhs[o + k] -= rm * m * v[k];
                self.step.rhs[o + 3 + k] -= rm * iw[k];
                self.system.add(o + k, o + k, (1.0 + h * rm) * m)?;
                for j in 0..=k {
                    self.system
                        .add(o + 3 + k, o + 3 + j, (1.0 + h * rm) * inertia[(k, j)])?;
                }
            }
        }
        self.step.rhs.iter_mut().for_each(|b| *b *= h);
        self.system.factorize()?;
        self.step.dt = dt;
        self.step.dv.iter_mut().for_each(|v| *v = 0.0);
        self.step.phase = StepPhase::Assembled;
        Ok(())
    }

    /// Phase 2: unconstrained velocity change `dv_free = A^-1 b` (6 per free node); it also
    /// becomes the step's accumulated `dv`.
    pub fn free_motion(&mut self) -> Result<&[f64]> {
        if self.step.phase != StepPhase::Assembled {
            return Err(NeedlersError::Solver(format!(
                "free_motion needs an assembled step (phase {:?})",
                self.step.phase
            )));
        }
        self.step.dv_free.copy_from_slice(&self.step.rhs);
        self.system.solve_in_place(&mut self.step.dv_free)?;
        self.step.dv.copy_from_slice(&self.step.dv_free);
        self.step.phase = StepPhase::Free;
        Ok(&self.step.dv_free)
    }

    /// Phase 3: `out = A^-1 rhs` with the factorisation of the current step (free-DOF vectors).
    pub fn solve_with_factor(&self, rhs: &[f64], out: &mut [f64]) -> Result<()> {
        if self.step.phase == StepPhase::Idle {
            return Err(NeedlersError::Solver(
                "solve_with_factor needs an assembled step".into(),
            ));
        }
        check_len("out", out.len(), self.free_dofs())?;
        check_len("rhs", rhs.len(), self.free_dofs())?;
        out.copy_from_slice(rhs);
        self.system.solve_in_place(out)
    }

    /// Phase 3 for many right-hand sides: `rhs` holds `columns` free-DOF vectors row-major
    /// (`rhs[i * columns + c]`) and is overwritten with `A^-1 rhs`, column by column identical to
    /// [`Needle::solve_with_factor`].
    pub fn solve_rows_with_factor(&self, rhs: &mut [f64], columns: usize) -> Result<()> {
        if self.step.phase == StepPhase::Idle {
            return Err(NeedlersError::Solver(
                "solve_rows_with_factor needs an assembled step".into(),
            ));
        }
        self.system.solve_rows_in_place(rhs, columns)
    }

    /// Phase 4: add a velocity correction `dv_c` (6 per free node) to the step's `dv`.
    pub fn apply_correction(&mut self, dv_c: &[f64]) -> Result<()> {
        if self.step.phase != StepPhase::Free {
            return Err(NeedlersError::Solver(
                "apply_correction needs the free motion first".into(),
            ));
        }
        check_len("dv", dv_c.len(), self.free_dofs())?;
        for (d, c) in self.step.dv.iter_mut().zip(dv_c) {
            *d += c;
        }
        Ok(())
    }

    /// Impulse (free-DOF rows of node 1, N s and N m s) that a base displacement `d_b` over the
    /// assembled step (translation m, then rotation vector rad, world) adds to the right-hand
    /// side: `-(h + r_K) S_fb d_b` (elastic pull plus the damping of the base velocity `d_b / h`).
    /// Linear in `d_b`: the step's response to a base motion decided after assembly (the robot
    /// command) is `dv = A^-1` of it.
    pub fn base_motion_impulse(&self, d_b: &SVector<f64, 6>) -> Result<SVector<f64, 6>> {
        if self.step.phase == StepPhase::Idle {
            return Err(NeedlersError::Solver(
                "base_motion_impulse needs an assembled step".into(),
            ));
        }
        Ok(-(self.step.dt + self.params.rayleigh_stiffness) * (self.base_coupling * d_b))
    }

    /// The step's accumulated velocity change `dv` (free motion plus corrections).
    pub fn step_velocity_change(&self) -> &[f64] {
        &self.step.dv
    }

    /// Configuration the needle would have if the step were committed now (free motion plus
    /// corrections so far), written into `positions` and `orientations` (resized to the nodes).
    pub fn predicted_configuration(
        &self,
        positions: &mut Vec<Vector3<f64>>,
        orientations: &mut Vec<UnitQuaternion<f64>>,
    ) {
        positions.clone_from(&self.positions);
        orientations.clone_from(&self.orientations);
        if self.step.phase != StepPhase::Free {
            return;
        }
        let h = self.step.dt;
        for n in 1..self.node_count() {
            let o = 6 * (n - 1);
            let v = |k: usize| self.velocities[o + k] + self.step.dv[o + k];
            positions[n] += h * Vector3::new(v(0), v(1), v(2));
            orientations[n] = UnitQuaternion::from_scaled_axis(h * Vector3::new(v(3), v(4), v(5)))
                * orientations[n];
        }
    }

    /// Phase 5: `v += dv`, then `x += h v` and `q <- exp(h omega) q`; ends the step.
    pub fn commit(&mut self) -> Result<()> {
        if self.step.phase != StepPhase::Free {
            return Err(NeedlersError::Solver(
                "commit needs the free motion first".into(),
            ));
        }
        for (v, d) in self.velocities.iter_mut().zip(&self.step.dv) {
            *v += d;
        }
        if self.velocities.iter().any(|v| !v.is_finite()) {
            return Err(NeedlersError::Diverged("non-finite needle velocity".into()));
        }
        let h = self.step.dt;
        let v = std::mem::take(&mut self.velocities);
        self.apply_increment(&v, h);
        self.velocities = v;
        self.step.phase = StepPhase::Idle;
        Ok(())
    }

    /// One unconstrained backward-Euler step of `dt` (s) under `loads`: all phases in order.
    pub fn step(&mut self, dt: f64, loads: &NodalLoads) -> Result<()> {
        self.assemble_step(dt, loads)?;
        self.free_motion()?;
        self.commit()
    }
}

fn check_len(name: &str, got: usize, expected: usize) -> Result<()> {
    if got == expected {
        Ok(())
    } else {
        Err(NeedlersError::invalid(
            name,
            format!("length {got}"),
            &format!("length {expected} (6 per free node)"),
        ))
    }
}
