//! The inverse controller's QP (objective and terms: docs/controller.md), solved with Clarabel.
//!
//! ```text
//! min_dq  1/2 |J_tip dq - e|^2 + 1/2 w_ent |g_ent + J_ent dq|^2 + 1/2 eps |dq|^2
//!         + 1/2 w_la |J_la dq - e_la|^2
//! s.t.    |dq_i| <= v_max dt
//! ```
//!
//! `dq` is the base translation over one step [m]. The last term is an optional look-ahead
//! effector: the point `P_tip + L t_tip` a distance `L` ahead of the tip along its direction,
//! with error `e_la` to the trajectory's point `L` further on and Jacobian
//! `J_la = J_tip + L J_dir`. It lets the controller see the tip's heading, which a symmetric
//! needle in tissue changes far more readily than the tip's position (see
//! `docs/controller.md` in the repository). Expanding the objective gives `1/2 dq^T P dq + c^T dq` with
//! `P = J_tip^T J_tip + w_ent J_ent^T J_ent + eps I + w_la J_la^T J_la` and
//! `c = -J_tip^T e + w_ent J_ent^T g_ent - w_la J_la^T e_la`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use nalgebra::{Matrix2x3, Matrix3, Vector2, Vector3};

use crate::error::{NeedlersError, Result};

/// Weights of the objective; see the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpWeights {
    /// Weight of the entry-point lateral gap term (dimensionless, >= 0).
    pub entry_weight: f64,
    /// Regularisation of the command magnitude (dimensionless, > 0 keeps `P` positive definite).
    pub regularisation: f64,
    /// Weight of the look-ahead term (dimensionless, >= 0; 0 disables it).
    pub lookahead_weight: f64,
    /// Largest base translation per step and axis [m] (`v_max dt`, > 0).
    pub step_limit_m: f64,
}

impl QpWeights {
    /// Checks every weight, naming the offending one.
    pub fn validate(&self) -> Result<()> {
        let checks = [
            (
                "controller.entry_weight",
                self.entry_weight,
                self.entry_weight >= 0.0,
                ">= 0",
            ),
            (
                "controller.regularisation",
                self.regularisation,
                self.regularisation > 0.0,
                "> 0",
            ),
            (
                "controller.lookahead_weight",
                self.lookahead_weight,
                self.lookahead_weight >= 0.0,
                ">= 0",
            ),
            (
                "controller.step_limit_m",
                self.step_limit_m,
                self.step_limit_m > 0.0,
                "> 0",
            ),
        ];
        for (name, value, ok, expected) in checks {
            if !value.is_finite() || !ok {
                return Err(NeedlersError::invalid(
                    name,
                    value,
                    &format!("a finite value {expected}"),
                ));
            }
        }
        Ok(())
    }
}

/// The linearised system at the current state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpInput {
    /// `dP_tip / dq` (3x3, dimensionless).
    pub tip_jacobian: Matrix3<f64>,
    /// Tip-to-target error `e = P_target - P_tip` [m].
    pub tip_error_m: Vector3<f64>,
    /// `d g_ent / dq` (2x3, dimensionless).
    pub entry_jacobian: Matrix2x3<f64>,
    /// Current entry-point lateral gap `g_ent` [m].
    pub entry_gap_m: Vector2<f64>,
    /// `J_la = d(P_tip + L t_tip) / dq` (3x3, dimensionless); zero without a look-ahead target.
    pub lookahead_jacobian: Matrix3<f64>,
    /// Look-ahead error `e_la` [m]; zero without a look-ahead target.
    pub lookahead_error_m: Vector3<f64>,
}

/// How a command was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpStatus {
    /// Clarabel reported an optimal (or almost optimal) solution.
    Solved,
    /// Clarabel failed; the command is the unconstrained minimiser scaled into the speed-limit box.
    FallbackScaled,
    /// Neither worked (non-finite data): the base holds still.
    FallbackHold,
}

/// A command and how it was obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpOutcome {
    /// Base translation for this step [m], within the speed-limit box.
    pub command_m: Vector3<f64>,
    /// Solver outcome.
    pub status: QpStatus,
    /// Interior-point iterations (0 for a fallback).
    pub iterations: u32,
}

/// Builds and solves the command QP; reusable across steps.
#[derive(Debug, Clone)]
pub struct CommandQp {
    weights: QpWeights,
    /// Counts of each outcome since construction: solved, scaled fallback, hold.
    pub status_counts: [u64; 3],
}

impl CommandQp {
    /// A QP with validated weights.
    pub fn new(weights: QpWeights) -> Result<Self> {
        weights.validate()?;
        Ok(Self {
            weights,
            status_counts: [0; 3],
        })
    }

    /// The weights in use.
    pub fn weights(&self) -> &QpWeights {
        &self.weights
    }

    /// Hessian `P` and linear term `c` of the objective.
    pub fn objective(&self, input: &QpInput) -> (Matrix3<f64>, Vector3<f64>) {
        let w = &self.weights;
        let jt = &input.tip_jacobian;
        let je = &input.entry_jacobian;
        let jl = &input.lookahead_jacobian;
        let p = jt.transpose() * jt
            + w.entry_weight * je.transpose() * je
            + w.regularisation * Matrix3::identity()
            + w.lookahead_weight * jl.transpose() * jl;
        let c = -jt.transpose() * input.tip_error_m
            + w.entry_weight * je.transpose() * input.entry_gap_m
            - w.lookahead_weight * jl.transpose() * input.lookahead_error_m;
        (p, c)
    }

    /// Solves for the command; never fails: a solver failure falls back (see [`QpStatus`]).
    pub fn solve(&mut self, input: &QpInput) -> QpOutcome {
        let (p, c) = self.objective(input);
        let outcome = match self.solve_clarabel(&p, &c) {
            Some((command_m, iterations)) => QpOutcome {
                command_m,
                status: QpStatus::Solved,
                iterations,
            },
            None => self.fallback(&p, &c),
        };
        let slot = match outcome.status {
            QpStatus::Solved => 0,
            QpStatus::FallbackScaled => 1,
            QpStatus::FallbackHold => 2,
        };
        self.status_counts[slot] += 1;
        outcome
    }

    fn solve_clarabel(&self, p: &Matrix3<f64>, c: &Vector3<f64>) -> Option<(Vector3<f64>, u32)> {
        if !p.iter().chain(c.iter()).all(|v| v.is_finite()) {
            return None;
        }
        // Upper triangle of P, column by column.
        let p_upper = CscMatrix::new(
            3,
            3,
            vec![0, 1, 3, 6],
            vec![0, 0, 1, 0, 1, 2],
            vec![
                p[(0, 0)],
                p[(0, 1)],
                p[(1, 1)],
                p[(0, 2)],
                p[(1, 2)],
                p[(2, 2)],
            ],
        );
        // Solve for x = dq / limit so the box is [-1, 1] and the data are O(1): commands of 1e-4 m would
        // otherwise sit below Clarabel's absolute tolerances. Dividing the objective by limit^2 keeps P.
        let limit = self.weights.step_limit_m;
        let c_scaled = c / limit;
        // Box |x_i| <= 1 as [I; -I] x + s = 1, s >= 0.
        let a = CscMatrix::new(
            6,
            3,
            vec![0, 2, 4, 6],
            vec![0, 3, 1, 4, 2, 5],
            vec![1., -1., 1., -1., 1., -1.],
        );
        let b = vec![1.0; 6];
        let cones = [NonnegativeConeT(6)];
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .build()
            .ok()?;
        let mut solver =
            DefaultSolver::new(&p_upper, c_scaled.as_slice(), &a, &b, &cones, settings).ok()?;
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                let x = &solver.solution.x;
                // Interior-point iterates sit a hair inside the box; clamp so the limit holds exactly.
                let command = Vector3::new(x[0], x[1], x[2]).map(|v| v.clamp(-1.0, 1.0) * limit);
                command
                    .iter()
                    .all(|v| v.is_finite())
                    .then_some((command, solver.solution.iterations))
            }
            _ => None,
        }
    }

    fn fallback(&self, p: &Matrix3<f64>, c: &Vector3<f64>) -> QpOutcome {
        let limit = self.weights.step_limit_m;
        let unconstrained = p.cholesky().map(|chol| chol.solve(&(-c)));
        match unconstrained {
            Some(x) if x.iter().all(|v| v.is_finite()) => {
                let largest = x.amax();
                let scale = if largest > limit {
                    limit / largest
                } else {
                    1.0
                };
                QpOutcome {
                    command_m: x * scale,
                    status: QpStatus::FallbackScaled,
                    iterations: 0,
                }
            }
            _ => QpOutcome {
                command_m: Vector3::zeros(),
                status: QpStatus::FallbackHold,
                iterations: 0,
            },
        }
    }

    /// Largest violation of the box-QP optimality conditions at `command` [objective units per m]:
    /// the gradient `P dq + c` must vanish on free components, and push outward on components at a bound.
    pub fn kkt_residual(&self, input: &QpInput, command: &Vector3<f64>) -> f64 {
        let (p, c) = self.objective(input);
        let gradient = p * command + c;
        let limit = self.weights.step_limit_m;
        // Interior-point solutions stop about 1e-8 of the box width inside an active bound.
        let at_bound = 1e-6 * limit.max(1e-12);
        (0..3)
            .map(|i| {
                let (x, g) = (command[i], gradient[i]);
                let primal = (x.abs() - limit).max(0.0);
                let dual = if x >= limit - at_bound {
                    g.max(0.0) // at the upper bound the gradient must be <= 0
                } else if x <= -limit + at_bound {
                    (-g).max(0.0)
                } else {
                    g.abs()
                };
                primal.max(dual)
            })
            .fold(0.0, f64::max)
    }
}
