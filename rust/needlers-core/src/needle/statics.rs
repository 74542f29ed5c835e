//! Static equilibrium of the needle under fixed-direction nodal loads: Newton iterations with
//! the consistent co-rotational tangent (`geometric`) and adaptive load stepping.

use nalgebra::{UnitQuaternion, Vector3};

use super::loads::NodalLoads;
use super::model::{Needle, Tangent};
use crate::error::{NeedlersError, Result};

/// Outcome of [`Needle::solve_static`].
#[derive(Debug, Clone, PartialEq)]
pub struct StaticSolution {
    /// Node positions at equilibrium (m, world), base first.
    pub positions: Vec<Vector3<f64>>,
    /// Newton iterations over all load steps.
    pub iterations: usize,
    /// Load steps used (1 when the full load converged directly).
    pub load_steps: usize,
    /// Final residual norm (N and N m mixed), `|f_int + f_ext|` on the free DOF.
    pub residual: f64,
}

/// Smallest load increment (fraction of the full load) before the solve gives up.
const MIN_LOAD_INCREMENT: f64 = 1.0 / 1024.0;

impl Needle {
    /// Static equilibrium under `loads` (fixed direction, world frame), starting from the current
    /// state (velocities are zeroed; the base pose stays prescribed).
    ///
    /// Each Newton iteration solves `S dq = f_int + f_ext` with the consistent tangent `S`
    /// (material part plus the symmetric part of the geometric stiffness, banded Cholesky) and
    /// updates positions additively and orientations by `q <- exp(dw) q`. For fixed-direction
    /// forces `S` is the Hessian of the total potential in exponential coordinates, so the
    /// iteration converges quadratically near the solution (the elastica at `P L^2 / E I = 1`
    /// takes 8 iterations with 30 elements, at 10 about 33 over 4 load steps with 40). A dead
    /// moment is not conservative in 3D: its skew part is left out and convergence under applied
    /// moments is linear, still fast. Where `S` is indefinite (far from equilibrium) the
    /// iteration uses the material tangent (positive definite) instead. If a load level fails
    /// (no convergence in `max_iter` iterations, a non-finite state, a collapsed element or a
    /// non-positive pivot of the material tangent) the load increment is halved, down to 1/1024;
    /// a level converging in `max_iter / 4` iterations or fewer doubles the next increment.
    /// Converged when `|r| <= max(tol * max(|f_ext|, E I / L^2), f_round)`, where `f_round` is
    /// the floating-point resolution of the internal force (about 1e-9 N for the default needle,
    /// set by the axial stiffness times one ulp of a position).
    pub fn solve_static(
        &mut self,
        loads: &NodalLoads,
        max_iter: usize,
        tol: f64,
    ) -> Result<StaticSolution> {
        loads.check(self.node_count())?;
        if max_iter == 0 {
            return Err(NeedlersError::invalid("max_iter", max_iter, "integer >= 1"));
        }
        if !(tol.is_finite() && tol > 0.0) {
            return Err(NeedlersError::invalid("tol", tol, "finite value > 0"));
        }
        self.zero_velocities();
        let scale = {
            let l = self.params.length_m;
            (self.params.young_pa * self.section.inertia_m4 / (l * l)).max(loads.free_norm())
        };
        let (mut lambda, mut increment) = (0.0_f64, 1.0_f64);
        let (mut iterations, mut load_steps) = (0, 0);
        let mut residual = f64::INFINITY;
        while lambda < 1.0 {
            let target = (lambda + increment).min(1.0);
            let saved: (Vec<Vector3<f64>>, Vec<UnitQuaternion<f64>>) =
                (self.positions.clone(), self.orientations.clone());
            match self.newton(
                loads,
                target,
                max_iter,
                (tol * scale).max(self.round_off_force()),
            ) {
                Ok((iters, r)) => {
                    lambda = target;
                    iterations += iters;
                    load_steps += 1;
                    residual = r;
                    if iters <= max_iter / 4 {
                        increment *= 2.0;
                    }
                }
                Err(err) => {
                    self.positions = saved.0;
                    self.orientations = saved.1;
                    increment *= 0.5;
                    if increment < MIN_LOAD_INCREMENT {
                        return Err(NeedlersError::Diverged(format!(
                            "static solve stalled at load fraction {lambda} ({err})"
                        )));
                    }
                }
            }
        }
        Ok(StaticSolution {
            positions: self.positions.clone(),
            iterations,
            load_steps,
            residual,
        })
    }

    /// Static equilibrium under a single fixed-direction force `tip_force_n` (N, world) on the tip.
    pub fn solve_static_tip(
        &mut self,
        tip_force_n: Vector3<f64>,
        max_iter: usize,
        tol: f64,
    ) -> Result<StaticSolution> {
        let loads = NodalLoads::tip_force(self.node_count(), tip_force_n);
        self.solve_static(&loads, max_iter, tol)
    }

    /// Force resolution (N) of the internal force in floating point: one ulp of a node position
    /// times the axial element stiffness `E A / L_e`, with a safety factor of 8. Residuals below
    /// it carry no information (they move nodes by less than one ulp).
    fn round_off_force(&self) -> f64 {
        let extent = self
            .positions
            .iter()
            .fold(self.params.length_m, |m, x| m.max(x.amax()));
        let axial = self.params.young_pa * self.section.area_m2 / self.stiffness.rest_length_m;
        8.0 * f64::EPSILON * axial * extent
    }

    /// Newton iterations at load fraction `lambda`; returns (iterations, residual norm).
    fn newton(
        &mut self,
        loads: &NodalLoads,
        lambda: f64,
        max_iter: usize,
        abs_tol: f64,
    ) -> Result<(usize, f64)> {
        let n = self.free_dofs();
        let mut r = std::mem::take(&mut self.step.scratch);
        let outcome = (|| {
            for it in 0..=max_iter {
                self.assemble(Tangent::Consistent)?;
                r.copy_from_slice(&self.forces[6..]);
                loads.add_free(lambda, &mut r);
                let norm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
                if !norm.is_finite() {
                    return Err(NeedlersError::Diverged(
                        "non-finite residual in the static solve".into(),
                    ));
                }
                if norm <= abs_tol {
                    return Ok((it, norm));
                }
                if it == max_iter {
                    break;
                }
                self.system.clone_from(&self.stiff);
                if self.system.factorize().is_err() {
                    // Far from equilibrium the consistent tangent can be indefinite; the
                    // material tangent is positive definite and still points downhill.
                    self.assemble(Tangent::Material)?;
                    self.system.clone_from(&self.stiff);
                    self.system.factorize()?;
                }
                self.system.solve_in_place(&mut r)?;
                self.apply_increment(&r, 1.0);
            }
            Err(NeedlersError::Diverged(format!(
                "no static convergence in {max_iter} iterations at load fraction {lambda}"
            )))
        })();
        debug_assert_eq!(r.len(), n);
        self.step.scratch = r;
        outcome
    }
}
