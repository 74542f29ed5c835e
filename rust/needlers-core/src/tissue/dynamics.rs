//! Time stepping in phases, as SOFA's `FreeMotionAnimationLoop` needs them.
//!
//! Backward Euler with one linearisation per step (SOFA `EulerImplicitSolver`), `h = dt`, `K` the
//! tangent `df/dx = -sum R K_e R^T`:
//!
//! ```text
//! A dv = b,  A = (1 + h r_M) M - h (h + r_K) K,
//!            b = h (f(x_t) + f_ext + (h + r_K) K v_t - r_M M v_t)
//! v_{t+h} = v_t + dv,   x_{t+h} = x_t + h v_{t+h}
//! ```
//!
//! `A` has units of mass (kg) and `b` of impulse (N s), so the unknown `dv` is a velocity change
//! (m/s). A constraint impulse `H^T lambda` (N s, i.e. force times `dt`, as SOFA's `lambda`) gives
//! the velocity correction `A^-1 H^T lambda` and the position correction `h A^-1 H^T lambda`.
//!
//! Quasi-static mode (`M = 0`): `A = -K`, `b = f(x_t) + f_ext` (N), and the unknown is a
//! displacement `dx` (m); `x_{t+1} = x_t + dx`, velocities stay zero.
//!
//! Fixed nodes moved by [`Tissue::move_supports`] add their coupling to `b` (see `supports`).
//!
//! Phases: [`Tissue::assemble_step`] (or [`Tissue::assemble_quasi_static`]) → [`Tissue::free_motion`]
//! → any number of [`Tissue::solve_with_factor`] / [`Tissue::apply_correction`] →
//! [`Tissue::commit`]. [`Tissue::step`] runs them without corrections. A caller that reads the
//! free motion only at a few points may split it instead ([`Tissue::free_motion_forward`], then
//! [`Tissue::finish_half_solved`] with the correction's forward half): one backward solve per
//! step instead of two.

use std::time::Instant;

use nalgebra::Vector3;

use super::inversion::InversionStats;
use super::model::{check_finite_positions, check_node_vectors, Tissue};
use crate::error::{NeedlersError, Result};

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Idle,
    Assembled,
    /// The increment holds the forward half `L^-1 P b` ([`Tissue::free_motion_forward`]).
    HalfSolved,
    Solved,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Dynamic { dt: f64 },
    QuasiStatic,
}

/// Wall-clock durations (s) of the phases of the last step, for profiling.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepTimings {
    /// Polar rotations of every element, when the step does them (0 after a committed step, whose
    /// commit did them).
    pub rotations_s: f64,
    /// Writing the system matrix values.
    pub assembly_s: f64,
    /// Numeric Cholesky factorisation.
    pub factorization_s: f64,
    /// Element forces and right-hand side.
    pub rhs_s: f64,
    /// Triangular solves of the free motion.
    pub solve_s: f64,
    /// Divergence check, state update and the element rotations at the new state (the next step's,
    /// done at the commit; `rotations_s` is then 0).
    pub commit_s: f64,
    /// Whether the step assembled and factorised its matrix (false: it reused the last
    /// factorisation, see [`TangentRefresh`](super::TangentRefresh)).
    pub refactorized: bool,
}

impl StepTimings {
    /// Sum of all phases (s).
    pub fn total_s(&self) -> f64 {
        self.rotations_s
            + self.assembly_s
            + self.factorization_s
            + self.rhs_s
            + self.solve_s
            + self.commit_s
    }
}

/// Buffers of the step in progress.
#[derive(Debug)]
pub(crate) struct StepState {
    phase: Phase,
    mode: Mode,
    rhs: Vec<f64>,
    increment: Vec<f64>,
    next_x: Vec<Vector3<f64>>,
    next_v: Vec<Vector3<f64>>,
    /// End-of-step velocities of the fixed nodes (m/s; zero elsewhere), see `supports`.
    pub(super) support_velocity: Vec<Vector3<f64>>,
    /// The fixed nodes' coupling increment (zero elsewhere), see `supports`.
    pub(super) support_shift: Vec<Vector3<f64>>,
    timings: StepTimings,
}

impl StepState {
    pub(crate) fn new(nodes: usize, dofs: usize) -> StepState {
        StepState {
            phase: Phase::Idle,
            mode: Mode::QuasiStatic,
            rhs: vec![0.0; dofs],
            increment: vec![0.0; dofs],
            next_x: vec![Vector3::zeros(); nodes],
            next_v: vec![Vector3::zeros(); nodes],
            support_velocity: vec![Vector3::zeros(); nodes],
            support_shift: vec![Vector3::zeros(); nodes],
            timings: StepTimings::default(),
        }
    }

    /// Forgets the step in progress (its factorisation or state is no longer current).
    pub(crate) fn cancel(&mut self) {
        self.phase = Phase::Idle;
    }
}

impl Tissue {
    /// Phase (a) of a dynamic step of `dt` seconds: assembles and factorises
    /// `A = (1 + h r_M) M + h (h + r_K) sum R K_e R^T` at the current positions and builds the
    /// right-hand side `b` (N s, reduced DOFs) with the external forces `external_forces_n` (N, one
    /// per node; entries on fixed nodes are ignored).
    pub fn assemble_step(&mut self, dt: f64, external_forces_n: &[Vector3<f64>]) -> Result<()> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(NeedlersError::invalid(
                "dt",
                dt,
                "a finite time step > 0 (s)",
            ));
        }
        self.assemble_phase(Mode::Dynamic { dt }, external_forces_n)
    }

    /// Phase (a) in quasi-static mode: factorises `-K = sum R K_e R^T` and builds
    /// `b = f(x_t) + f_ext` (N). The increment solved by [`Tissue::free_motion`] is a displacement.
    pub fn assemble_quasi_static(&mut self, external_forces_n: &[Vector3<f64>]) -> Result<()> {
        self.assemble_phase(Mode::QuasiStatic, external_forces_n)
    }

    fn assemble_phase(&mut self, mode: Mode, f_ext: &[Vector3<f64>]) -> Result<()> {
        check_node_vectors("external_forces_n", f_ext, self.x.len())?;
        self.step.cancel();
        let t0 = Instant::now();
        // The pass at the current positions, unless the last commit did it.
        if self.prepared.take().is_none() {
            self.rotation_pass(false)?;
        }
        let t1 = Instant::now();
        let (r_m, r_k) = (self.rayleigh.mass, self.rayleigh.stiffness);
        let (c_m, c_k, c_v, scale) = match mode {
            Mode::Dynamic { dt: h } => (1.0 + h * r_m, h * (h + r_k), h + r_k, h),
            Mode::QuasiStatic => (0.0, 1.0, 0.0, 1.0),
        };
        // The rotation pass leaves each element's rotation in `rotations` and, as a quaternion, in
        // `rotation_guess` (its next warm start).
        let refactorized = !self.tangent.reusable(c_m, c_k, &self.rotation_guess);
        let t2 = if refactorized {
            let (elements, rotations, dofs) = (&self.elements, &self.rotations, &self.dofs);
            self.system
                .assemble(elements, rotations, dofs, &self.masses, c_m, c_k);
            let t2 = Instant::now();
            self.tangent.invalidate();
            self.system.cholesky.factorize(&self.system.values)?;
            self.tangent.factorised(c_m, c_k, &self.rotation_guess);
            t2
        } else {
            self.tangent.reused();
            Instant::now()
        };
        let t3 = Instant::now();
        // f(x_t) + (h + r_K) K v_t in one element pass.
        self.force.copy_from_slice(f_ext);
        super::parallel::add_forces(
            self.threads,
            &self.lanes,
            &self.rotations,
            &self.x,
            c_v,
            &self.v,
            &mut self.force,
            &mut self.force_scratch,
        );
        let dt = match mode {
            Mode::Dynamic { dt } => Some(dt),
            Mode::QuasiStatic => None,
        };
        if self.support_increments(dt, c_v) {
            self.add_support_coupling();
        }
        let damping_m = if matches!(mode, Mode::Dynamic { .. }) {
            r_m
        } else {
            0.0
        };
        for (k, &n) in self.dofs.free_nodes().iter().enumerate() {
            let b = scale * (self.force[n] - damping_m * self.masses[n] * self.v[n]);
            self.step.rhs[3 * k..3 * k + 3].copy_from_slice(b.as_slice());
        }
        self.step.timings = StepTimings {
            rotations_s: (t1 - t0).as_secs_f64(),
            assembly_s: (t2 - t1).as_secs_f64(),
            factorization_s: (t3 - t2).as_secs_f64(),
            rhs_s: t3.elapsed().as_secs_f64(),
            refactorized,
            ..StepTimings::default()
        };
        self.step.mode = mode;
        self.step.phase = Phase::Assembled;
        Ok(())
    }

    /// Phase (b): solves `A dv_free = b` with the current factorisation and fills the predicted
    /// (free) positions and velocities.
    pub fn free_motion(&mut self) -> Result<()> {
        if self.step.phase == Phase::Idle {
            return Err(NeedlersError::Solver(
                "free_motion called before assemble_step".into(),
            ));
        }
        let t0 = Instant::now();
        self.step.increment.copy_from_slice(&self.step.rhs);
        self.system
            .cholesky
            .solve_in_place(&mut self.step.increment)?;
        self.update_prediction(true);
        self.step.timings.solve_s = t0.elapsed().as_secs_f64();
        self.step.phase = Phase::Solved;
        Ok(())
    }

    /// Phase (b), forward half only: keeps `y = L^-1 P b` as the step's increment, in factor space
    /// ([`Tissue::half_solved_free_motion`]); the predicted state is the one without increment
    /// (`x + h v`, or `x` quasi-static, the fixed nodes moved) until [`Tissue::finish_half_solved`].
    /// The free increment at a point with displacement map `E` is `E A^-1 b = (L^-1 P E^T)^T y`
    /// (see [`Tissue::forward_gram_with_factor`]), a position change of
    /// [`Tissue::increment_position_scale`] times that.
    pub fn free_motion_forward(&mut self) -> Result<()> {
        if self.step.phase == Phase::Idle {
            return Err(NeedlersError::Solver(
                "free_motion_forward called before assemble_step".into(),
            ));
        }
        let t0 = Instant::now();
        self.step.increment.copy_from_slice(&self.step.rhs);
        self.system
            .cholesky
            .forward_columns_in_place(&mut self.step.increment, 1)?;
        self.update_prediction(false);
        self.step.timings.solve_s = t0.elapsed().as_secs_f64();
        self.step.phase = Phase::HalfSolved;
        Ok(())
    }

    /// `y = L^-1 P b` of [`Tissue::free_motion_forward`] (factor space).
    pub fn half_solved_free_motion(&self) -> Result<&[f64]> {
        if self.step.phase != Phase::HalfSolved {
            return Err(NeedlersError::Solver(
                "half_solved_free_motion needs free_motion_forward first".into(),
            ));
        }
        Ok(&self.step.increment)
    }

    /// Position change (m) per unit of the step's increment: `h` (s) in a dynamic step, where the
    /// increment is a velocity change, 1 in a quasi-static one.
    pub fn increment_position_scale(&self) -> f64 {
        match self.step.mode {
            Mode::Dynamic { dt } => dt,
            Mode::QuasiStatic => 1.0,
        }
    }

    /// Ends a split phase (b) with a correction given by its forward half `y_correction` (factor
    /// space, e.g. `L^-1 P H^T lambda`): the increment becomes
    /// `P^T L^-T (L^-1 P b + y_correction)` and the predicted state follows; then
    /// [`Tissue::commit`].
    pub fn finish_half_solved(&mut self, y_correction: &[f64]) -> Result<()> {
        if self.step.phase != Phase::HalfSolved {
            return Err(NeedlersError::Solver(
                "finish_half_solved needs free_motion_forward first".into(),
            ));
        }
        if y_correction.len() != self.step.increment.len() {
            return Err(NeedlersError::invalid(
                "y_correction.len()",
                y_correction.len(),
                &format!("the reduced DOF count {}", self.step.increment.len()),
            ));
        }
        let t0 = Instant::now();
        for (d, c) in self.step.increment.iter_mut().zip(y_correction) {
            *d += c;
        }
        self.system
            .cholesky
            .backward_in_place(&mut self.step.increment)?;
        self.update_prediction(true);
        self.step.timings.solve_s += t0.elapsed().as_secs_f64();
        self.step.phase = Phase::Solved;
        Ok(())
    }

    /// Phase (c): `out = A^-1 rhs` (reduced DOFs) with the factorisation of the current step,
    /// e.g. for the constraint compliance `A^-1 H^T`. `rhs` is an impulse (N s) in dynamic mode,
    /// a force (N) in quasi-static mode.
    pub fn solve_with_factor(&mut self, rhs: &[f64], out: &mut [f64]) -> Result<()> {
        self.require_factor("solve_with_factor")?;
        if rhs.len() != out.len() {
            return Err(NeedlersError::invalid(
                "out.len()",
                out.len(),
                &format!("rhs.len() = {}", rhs.len()),
            ));
        }
        out.copy_from_slice(rhs);
        self.system.cholesky.solve_in_place(out)
    }

    /// Phase (c) for many right-hand sides at once: `rhs` holds `columns` reduced-DOF vectors
    /// column-major and is overwritten with `A^-1 rhs` (one blocked solve).
    pub fn solve_columns_with_factor(&mut self, rhs: &mut [f64], columns: usize) -> Result<()> {
        self.require_factor("solve_columns_with_factor")?;
        self.system.cholesky.solve_columns_in_place(rhs, columns)
    }

    /// Phase (c), first half of a solve for many right-hand sides: `rhs` (`columns` reduced-DOF
    /// vectors, column-major) is overwritten with `Y = L^-1 P rhs`, where `A = P^T L L^T P` is the
    /// current factorisation. Then `rhs^T A^-1 rhs = Y^T Y` (for the constraint compliance, without
    /// the backward solve) and `A^-1 rhs z = ` [`Tissue::backward_with_factor`]`(Y z)`.
    pub fn forward_columns_with_factor(&mut self, rhs: &mut [f64], columns: usize) -> Result<()> {
        self.require_factor("forward_columns_with_factor")?;
        self.system.cholesky.forward_columns_in_place(rhs, columns)
    }

    /// Phase (c) for sparse right-hand sides: `y = L^-1 P B` (`dim x m`, column-major, as
    /// [`Tissue::forward_columns_with_factor`]) and `gram = B^T A^-1 B = Y^T Y` (`m x m`) for the
    /// `m` sparse columns of `B` in CSC form (`col_ptr`, `row_idx`, `values`; reduced DOFs),
    /// visiting only the parts of the factor each column reaches.
    pub fn forward_gram_with_factor(
        &mut self,
        col_ptr: &[usize],
        row_idx: &[usize],
        values: &[f64],
        y: &mut [f64],
        gram: &mut [f64],
    ) -> Result<()> {
        self.require_factor("forward_gram_with_factor")?;
        self.system
            .cholesky
            .forward_gram_sparse(col_ptr, row_idx, values, y, gram)
    }

    /// Phase (c), second half of a solve: `y <- P^T L^-T y` for one vector `y` in the factor space
    /// of [`Tissue::forward_columns_with_factor`], giving `A^-1 b` for `y = L^-1 P b`.
    pub fn backward_with_factor(&mut self, y: &mut [f64]) -> Result<()> {
        self.require_factor("backward_with_factor")?;
        self.system.cholesky.backward_in_place(y)
    }

    /// Identifies the factorisation the solves of phase (c) use: it changes whenever the system
    /// matrix is factorised again, so a solve's result may be kept while it does not.
    pub fn factor_generation(&self) -> u64 {
        self.system.cholesky.generation()
    }

    /// The solves of phase (c) need the factorisation of a step in progress.
    fn require_factor(&self, caller: &str) -> Result<()> {
        if self.step.phase == Phase::Idle {
            return Err(NeedlersError::Solver(format!(
                "{caller} needs the factorisation of a step: call assemble_step first"
            )));
        }
        Ok(())
    }

    /// Phase (d): adds `correction` (reduced DOFs; a velocity change in m/s in dynamic mode, a
    /// displacement in m in quasi-static mode) to the solved increment and updates the predicted
    /// state. May be called several times before [`Tissue::commit`].
    pub fn apply_correction(&mut self, correction: &[f64]) -> Result<()> {
        if self.step.phase != Phase::Solved {
            return Err(NeedlersError::Solver(
                "apply_correction needs a solved free motion: call free_motion, or \
                 finish_half_solved after free_motion_forward"
                    .into(),
            ));
        }
        if correction.len() != self.step.increment.len() {
            return Err(NeedlersError::invalid(
                "correction.len()",
                correction.len(),
                &format!("the reduced DOF count {}", self.step.increment.len()),
            ));
        }
        for (d, c) in self.step.increment.iter_mut().zip(correction) {
            *d += c;
        }
        self.update_prediction(true);
        Ok(())
    }

    /// Ends the step: the predicted state becomes the state. On a non-finite position or velocity
    /// returns [`NeedlersError::Diverged`] naming the node and leaves the state unchanged. Inverted
    /// elements are committed (their forces stay finite and restoring); see [`Tissue::inversion`].
    pub fn commit(&mut self) -> Result<()> {
        if self.step.phase != Phase::Solved {
            return Err(NeedlersError::Solver(
                "commit needs a solved free motion: call free_motion, or finish_half_solved \
                 after free_motion_forward"
                    .into(),
            ));
        }
        let t0 = Instant::now();
        check_finite_positions(&self.step.next_x)?;
        if let Some(n) = self
            .step
            .next_v
            .iter()
            .position(|v| !v.iter().all(|c| c.is_finite()))
        {
            return Err(NeedlersError::Diverged(format!(
                "node {n} has a non-finite velocity"
            )));
        }
        // The next step's rotation pass, done now on the new positions (the same pass on the same
        // positions), which also gives the new state's inversion statistics
        // ([`Tissue::inversion`]) without a pass of its own over the elements. A failure keeps the
        // state.
        self.prepared = None;
        let stats = self.rotation_pass(true)?;
        self.x.copy_from_slice(&self.step.next_x);
        self.v.copy_from_slice(&self.step.next_v);
        self.step.phase = Phase::Idle;
        self.prepared = Some(stats);
        self.step.timings.commit_s = t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// The element rotations at the current positions (the step's next ones when `next`), with
    /// the warm starts advanced (one pass per step), and the inversion statistics there.
    fn rotation_pass(&mut self, next: bool) -> Result<InversionStats> {
        let x = if next { &self.step.next_x } else { &self.x };
        super::parallel::step_rotations(
            self.threads,
            &self.lanes,
            x,
            &mut self.rotations,
            &mut self.rotation_guess,
            &mut self.rotation_before,
        )
    }

    /// One backward-Euler step of `dt` seconds under `external_forces_n` (N, per node).
    pub fn step(&mut self, dt: f64, external_forces_n: &[Vector3<f64>]) -> Result<()> {
        self.assemble_step(dt, external_forces_n)?;
        self.free_motion()?;
        self.commit()
    }

    /// One quasi-static step (`M = 0`, one Newton iteration of `f(x) + f_ext = 0`).
    pub fn quasi_static_step(&mut self, external_forces_n: &[Vector3<f64>]) -> Result<()> {
        self.assemble_quasi_static(external_forces_n)?;
        self.free_motion()?;
        self.commit()
    }

    /// Durations of the phases of the last (or current) step.
    pub fn last_step_timings(&self) -> StepTimings {
        self.step.timings
    }

    /// Right-hand side `b` of the current step (reduced DOFs; N s dynamic, N quasi-static).
    pub fn step_rhs(&self) -> &[f64] {
        &self.step.rhs
    }

    /// The current increment (reduced DOFs): `dv` (m/s) dynamic or `dx` (m) quasi-static,
    /// including corrections applied so far; between [`Tissue::free_motion_forward`] and
    /// [`Tissue::finish_half_solved`], the forward half `L^-1 P b` (factor order).
    pub fn step_increment(&self) -> &[f64] {
        &self.step.increment
    }

    /// Positions (m, per node) at the end of the step in progress: the free motion after
    /// [`Tissue::free_motion`], corrected after [`Tissue::apply_correction`]; after
    /// [`Tissue::free_motion_forward`] the state without increment, until
    /// [`Tissue::finish_half_solved`].
    pub fn predicted_positions(&self) -> &[Vector3<f64>] {
        &self.step.next_x
    }

    /// Velocities (m/s, per node) at the end of the step in progress (zero in quasi-static mode).
    pub fn predicted_velocities(&self) -> &[Vector3<f64>] {
        &self.step.next_v
    }

    /// The end-of-step state from the increment (`with_increment == false`: as if it were zero).
    fn update_prediction(&mut self, with_increment: bool) {
        let step = &mut self.step;
        step.next_x.copy_from_slice(&self.x);
        step.next_v.fill(Vector3::zeros());
        for (k, &n) in self.dofs.free_nodes().iter().enumerate() {
            let d = if with_increment {
                Vector3::new(
                    step.increment[3 * k],
                    step.increment[3 * k + 1],
                    step.increment[3 * k + 2],
                )
            } else {
                Vector3::zeros()
            };
            match step.mode {
                Mode::Dynamic { dt } => {
                    step.next_v[n] = self.v[n] + d;
                    step.next_x[n] = self.x[n] + dt * step.next_v[n];
                }
                Mode::QuasiStatic => step.next_x[n] = self.x[n] + d,
            }
        }
        for (n, _) in self.fixed.iter().enumerate().filter(|(_, &fixed)| fixed) {
            step.next_x[n] = self.support_end[n];
            if let Mode::Dynamic { .. } = step.mode {
                step.next_v[n] = step.support_velocity[n];
            }
        }
    }
}
