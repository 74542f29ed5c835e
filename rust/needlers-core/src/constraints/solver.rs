//! The constraint solver: input checks, the direct fast path and the Gauss-Seidel loop, with
//! every buffer kept between calls.

use nalgebra::DMatrix;

use super::active_set::ActiveSetWork;
use super::block::Block;
use super::direct::solve_cholesky;
use super::gauss_seidel::sweep_until_converged;
use super::law::Law;
use super::report::{SolveMethod, SolveReport};
use super::settings::SolverSettings;
use crate::error::{NeedlersError, Result};

/// Relative asymmetry of `W` tolerated (round-off of `H A^-1 H^T`).
const SYMMETRY_TOLERANCE: f64 = 1e-9;
/// Active-set iterations before falling back to Gauss-Seidel.
const ACTIVE_SET_MAX_ITERATIONS: usize = 50;

/// Solves `delta = delta_free + W lambda` under per-block [`Law`]s.
///
/// Holds its work buffers, so repeated solves of problems of the same or smaller size do not
/// allocate. See the module documentation for units.
#[derive(Debug, Clone)]
pub struct ConstraintSolver {
    settings: SolverSettings,
    blocks: Vec<Block>,
    delta: Vec<f64>,
    factor: Vec<f64>,
    scratch: Vec<f64>,
    dropped: Vec<bool>,
    active_set: ActiveSetWork,
}

impl ConstraintSolver {
    /// A solver with the given (validated) settings.
    pub fn new(settings: SolverSettings) -> Result<Self> {
        settings.validate()?;
        Ok(Self {
            settings,
            blocks: Vec::new(),
            delta: Vec::new(),
            factor: Vec::new(),
            scratch: Vec::new(),
            dropped: Vec::new(),
            active_set: ActiveSetWork::default(),
        })
    }

    /// The solver's settings.
    pub fn settings(&self) -> &SolverSettings {
        &self.settings
    }

    /// Replaces the settings after validating them.
    pub fn set_settings(&mut self, settings: SolverSettings) -> Result<()> {
        settings.validate()?;
        self.settings = settings;
        Ok(())
    }

    /// The violations `delta = delta_free + W lambda` (m, length m) of the last solve.
    pub fn delta(&self) -> &[f64] {
        &self.delta
    }

    /// Finds forces `lambda` (N, length m) with which `delta = delta_free + W lambda` obeys `laws`.
    ///
    /// * `w`: compliance, m x m (m/N), symmetric positive semi-definite with positive definite
    ///   diagonal blocks (every row must have compliance of its own).
    /// * `delta_free`: violations after the free motion (m), length m.
    /// * `laws`: one per block, in row order; their [`Law::rows`] must add up to m.
    /// * `lambda`: on entry the warm start (for example the previous step's forces, or zeros), on
    ///   exit the solution. The direct path ignores the warm start.
    ///
    /// Returns the [`SolveReport`]; a run that hit the iteration limit is *not* an error here
    /// (`converged == false`, see [`SolveReport::ensure_converged`]). Errors: sizes that do not
    /// match, non-finite inputs, an asymmetric `W`, invalid law parameters, or a diagonal block
    /// that is not positive definite.
    pub fn solve(
        &mut self,
        w: &DMatrix<f64>,
        delta_free: &[f64],
        laws: &[Law],
        lambda: &mut [f64],
    ) -> Result<SolveReport> {
        let m = check_inputs(w, delta_free, laws, lambda)?;
        self.blocks.clear();
        let mut offset = 0;
        for (index, law) in laws.iter().enumerate() {
            self.blocks.push(Block::prepare(index, offset, *law, w)?);
            offset += law.rows();
        }
        self.delta.clear();
        self.delta.resize(m, 0.0);

        let all_bilateral = laws.iter().all(|l| matches!(l, Law::Bilateral));
        if self.settings.exact_where_possible
            && all_bilateral
            && solve_cholesky(
                w,
                delta_free,
                &mut self.factor,
                lambda,
                &mut self.scratch,
                &mut self.dropped,
            )
        {
            self.evaluate_delta(w, delta_free, lambda);
            let residual = self.max_bilateral_residual();
            return Ok(SolveReport {
                method: SolveMethod::DirectCholesky,
                iterations: 0,
                converged: true,
                residual_m: residual,
                max_bilateral_residual_m: residual,
            });
        }

        if self.settings.exact_where_possible {
            if let Some(iterations) = self.active_set.solve(
                w,
                delta_free,
                laws,
                lambda,
                self.settings.tolerance_m,
                ACTIVE_SET_MAX_ITERATIONS,
            ) {
                self.evaluate_delta(w, delta_free, lambda);
                let residual = self.max_bilateral_residual();
                return Ok(SolveReport {
                    method: SolveMethod::ActiveSet,
                    iterations,
                    converged: true,
                    residual_m: residual,
                    max_bilateral_residual_m: residual,
                });
            }
        }

        self.evaluate_delta(w, delta_free, lambda);
        let outcome = sweep_until_converged(
            w,
            &self.blocks,
            lambda,
            &mut self.delta,
            self.settings.tolerance_m,
            self.settings.max_iterations,
        );
        // Recompute from scratch so the report does not carry the incremental round-off.
        self.evaluate_delta(w, delta_free, lambda);
        Ok(SolveReport {
            method: SolveMethod::GaussSeidel,
            iterations: outcome.iterations,
            converged: outcome.converged,
            residual_m: outcome.residual_m,
            max_bilateral_residual_m: self.max_bilateral_residual(),
        })
    }

    /// `delta = delta_free + W lambda`, accumulated by columns (contiguous in `DMatrix`).
    fn evaluate_delta(&mut self, w: &DMatrix<f64>, delta_free: &[f64], lambda: &[f64]) {
        self.delta.copy_from_slice(delta_free);
        for (j, &lj) in lambda.iter().enumerate() {
            if lj != 0.0 {
                for (d, wij) in self.delta.iter_mut().zip(w.column(j).iter()) {
                    *d += wij * lj;
                }
            }
        }
    }

    fn max_bilateral_residual(&self) -> f64 {
        let mut worst = 0.0_f64;
        for block in &self.blocks {
            for k in 0..block.law.rows() {
                if block.law.is_bilateral_row(k) {
                    worst = worst.max(self.delta[block.offset + k].abs());
                }
            }
        }
        worst
    }
}

/// Checks shapes, finiteness, symmetry and law parameters; returns the row count m.
fn check_inputs(
    w: &DMatrix<f64>,
    delta_free: &[f64],
    laws: &[Law],
    lambda: &[f64],
) -> Result<usize> {
    for (index, law) in laws.iter().enumerate() {
        law.validate(index)?;
    }
    let m: usize = laws.iter().map(Law::rows).sum();
    if w.nrows() != m || w.ncols() != m {
        return Err(NeedlersError::invalid(
            "w",
            format!("a {}x{} matrix", w.nrows(), w.ncols()),
            &format!("a {m}x{m} matrix (m = rows of the laws)"),
        ));
    }
    for (name, v) in [("delta_free", delta_free), ("lambda", lambda)] {
        if v.len() != m {
            return Err(NeedlersError::invalid(
                name,
                format!("length {}", v.len()),
                &format!("length {m} (rows of the laws)"),
            ));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(NeedlersError::invalid(
                &format!("{name}[{i}]"),
                v[i],
                "a finite value",
            ));
        }
    }
    let mut scale = 0.0_f64;
    for (k, x) in w.iter().enumerate() {
        if !x.is_finite() {
            return Err(NeedlersError::invalid(
                &format!("w[({}, {})]", k % m, k / m),
                x,
                "a finite compliance (m/N)",
            ));
        }
        scale = scale.max(x.abs());
    }
    for j in 0..m {
        for i in (j + 1)..m {
            if (w[(i, j)] - w[(j, i)]).abs() > SYMMETRY_TOLERANCE * scale {
                return Err(NeedlersError::invalid(
                    &format!("w[({i}, {j})]"),
                    format!("{} while w[({j}, {i})] = {}", w[(i, j)], w[(j, i)]),
                    "a symmetric compliance matrix",
                ));
            }
        }
    }
    Ok(m)
}
