//! Exact solve of problems whose laws are all bounds on the forces (bilateral, unilateral,
//! threshold slide, axial threshold): they are the optimality conditions of the convex QP
//!
//! ```text
//! min 1/2 lambda^T W lambda + delta_free^T lambda   s.t.  lo <= lambda <= hi
//! ```
//!
//! (the gradient is `delta`: zero on free rows, `>= 0` at a lower bound, `<= 0` at an upper one).
//! A primal-dual active-set iteration fixes the rows at a bound, solves the free rows exactly by
//! Cholesky and updates the sets until they repeat; warm-started from the previous step's
//! forces it usually takes one to three iterations. Far more robust than Gauss-Seidel when rows
//! are strongly coupled (neighbouring coupling points on a stiff needle).

use nalgebra::DMatrix;

use super::dense::{cholesky_solve, REDUNDANT_PIVOT};
use super::law::Law;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    Free,
    Lower,
    Upper,
}

/// Buffers of the active-set solve, kept by the solver so repeated solves do not allocate.
#[derive(Debug, Clone, Default)]
pub(crate) struct ActiveSetWork {
    lo: Vec<f64>,
    hi: Vec<f64>,
    side: Vec<Side>,
    free: Vec<usize>,
    matrix: Vec<f64>,
    rhs: Vec<f64>,
    trial: Vec<f64>,
    target: Vec<f64>,
    dropped: Vec<bool>,
}

impl ActiveSetWork {
    /// Fills the force bounds per row; `false` if a law is not a pure bound (Coulomb friction).
    fn set_bounds(&mut self, laws: &[Law]) -> bool {
        self.lo.clear();
        self.hi.clear();
        for law in laws {
            match *law {
                Law::Bilateral => {
                    self.lo.push(f64::NEG_INFINITY);
                    self.hi.push(f64::INFINITY);
                }
                Law::Unilateral => {
                    self.lo.push(0.0);
                    self.hi.push(f64::INFINITY);
                }
                Law::ThresholdSlide { limit } => {
                    self.lo.push(-limit);
                    self.hi.push(limit);
                }
                Law::AxialThreshold { limit } => {
                    self.lo
                        .extend([-limit, f64::NEG_INFINITY, f64::NEG_INFINITY]);
                    self.hi.extend([limit, f64::INFINITY, f64::INFINITY]);
                }
                Law::AxialRange { lower, upper } => {
                    self.lo
                        .extend([lower, f64::NEG_INFINITY, f64::NEG_INFINITY]);
                    self.hi.extend([upper, f64::INFINITY, f64::INFINITY]);
                }
                Law::CoulombFriction { .. } => return false,
            }
        }
        true
    }

    /// Solves the bounded problem of `laws`; on success copies the forces into `lambda` (which
    /// holds the warm start on entry) and returns the iterations used. `None` (with `lambda`
    /// untouched) if a law is not a bound, the sets did not settle within `max_iterations`, or
    /// a free block was singular: the caller then iterates instead. `tolerance_m` is the
    /// violation slack allowed before a row at a bound is freed.
    pub(crate) fn solve(
        &mut self,
        w: &DMatrix<f64>,
        delta_free: &[f64],
        laws: &[Law],
        lambda: &mut [f64],
        tolerance_m: f64,
        max_iterations: usize,
    ) -> Option<usize> {
        if !self.set_bounds(laws) {
            return None;
        }
        let m = delta_free.len();
        self.trial.clear();
        self.trial.extend_from_slice(lambda);
        self.classify_trial();
        for iteration in 1..=max_iterations {
            for i in 0..m {
                match self.side[i] {
                    Side::Lower => self.trial[i] = self.lo[i],
                    Side::Upper => self.trial[i] = self.hi[i],
                    Side::Free => {}
                }
            }
            if !self.solve_free_rows(w, delta_free) {
                return None;
            }
            for (r, &i) in self.free.iter().enumerate() {
                self.trial[i] = self.rhs[r];
            }
            let (lo, hi, x) = (&self.lo, &self.hi, &self.trial);
            let mut changed = false;
            for i in 0..m {
                let next = match self.side[i] {
                    Side::Free if x[i] < lo[i] => Side::Lower,
                    Side::Free if x[i] > hi[i] => Side::Upper,
                    Side::Free => Side::Free,
                    at_bound => {
                        let g = gradient(w, delta_free, x, i);
                        let release = lo[i] < hi[i]
                            && match at_bound {
                                Side::Lower => g < -tolerance_m,
                                _ => g > tolerance_m,
                            };
                        if release {
                            Side::Free
                        } else {
                            at_bound
                        }
                    }
                };
                if next != self.side[i] {
                    self.side[i] = next;
                    changed = true;
                }
            }
            if !changed {
                lambda.copy_from_slice(x);
                return Some(iteration);
            }
        }
        // The primal-dual sets can cycle on strongly coupled rows: finish with the primal
        // active-set method, which changes one row per iteration and cannot cycle on a strictly
        // convex problem.
        self.primal(w, delta_free, lambda, tolerance_m, 20 * m + 50)
    }

    /// Primal active-set method from the current `trial` clamped into the bounds: every
    /// iterate is feasible; a free solve that leaves the bounds is cut at the first bound hit
    /// (that row joins its bound), otherwise the bound row whose gradient has the wrong sign
    /// the most is released; it ends when none has.
    fn primal(
        &mut self,
        w: &DMatrix<f64>,
        delta_free: &[f64],
        lambda: &mut [f64],
        tolerance_m: f64,
        max_iterations: usize,
    ) -> Option<usize> {
        let m = delta_free.len();
        for i in 0..m {
            self.trial[i] = self.trial[i].clamp(self.lo[i], self.hi[i]);
        }
        self.classify_trial();
        self.target.resize(m, 0.0);
        for iteration in 1..=max_iterations {
            if !self.solve_free_rows(w, delta_free) {
                return None;
            }
            let (lo, hi, x, y) = (&self.lo, &self.hi, &mut self.trial, &mut self.target);
            y.copy_from_slice(x);
            for (r, &i) in self.free.iter().enumerate() {
                y[i] = self.rhs[r];
            }
            // Ratio test: the largest step toward y that stays within the bounds.
            let mut alpha = 1.0;
            let mut blocking = None;
            for &i in &self.free {
                let d = y[i] - x[i];
                let limit = if d < 0.0 { lo[i] } else { hi[i] };
                if limit.is_finite() && d != 0.0 {
                    let a = (limit - x[i]) / d;
                    if a < alpha {
                        alpha = a.max(0.0);
                        blocking = Some((i, if d < 0.0 { Side::Lower } else { Side::Upper }));
                    }
                }
            }
            for &i in &self.free {
                x[i] += alpha * (y[i] - x[i]);
            }
            if let Some((i, bound)) = blocking {
                x[i] = if bound == Side::Lower { lo[i] } else { hi[i] };
                self.side[i] = bound;
                continue;
            }
            // At the free optimum: release the worst bound row with a wrong-signed gradient.
            let mut worst = None;
            let mut worst_violation = tolerance_m;
            for i in 0..m {
                if self.side[i] == Side::Free || lo[i] >= hi[i] {
                    continue;
                }
                let g = gradient(w, delta_free, x, i);
                let violation = if self.side[i] == Side::Lower { -g } else { g };
                if violation > worst_violation {
                    worst_violation = violation;
                    worst = Some(i);
                }
            }
            match worst {
                Some(i) => self.side[i] = Side::Free,
                None => {
                    lambda.copy_from_slice(x);
                    return Some(iteration);
                }
            }
        }
        None
    }

    /// Each row's side from where `trial` lies against its bounds.
    fn classify_trial(&mut self) {
        let (lo, hi) = (&self.lo, &self.hi);
        self.side.clear();
        self.side
            .extend(self.trial.iter().enumerate().map(|(i, &x)| {
                if x <= lo[i] {
                    Side::Lower
                } else if x >= hi[i] {
                    Side::Upper
                } else {
                    Side::Free
                }
            }));
    }

    /// Collects the free rows and solves them with the bound rows fixed at their `trial`
    /// values, into `rhs` (free order).
    fn solve_free_rows(&mut self, w: &DMatrix<f64>, delta_free: &[f64]) -> bool {
        self.free.clear();
        self.free
            .extend((0..self.side.len()).filter(|&i| self.side[i] == Side::Free));
        solve_free_block(
            w,
            delta_free,
            &self.side,
            &self.trial,
            &self.free,
            &mut self.matrix,
            &mut self.rhs,
            &mut self.dropped,
        )
    }
}

/// Row `i` of the gradient `delta_free + W x` (the row's violation at forces `x`).
fn gradient(w: &DMatrix<f64>, delta_free: &[f64], x: &[f64], i: usize) -> f64 {
    delta_free[i] + (0..x.len()).map(|j| w[(i, j)] * x[j]).sum::<f64>()
}

/// Solves the free rows of `W x = -delta_free` with the bound rows fixed at their values in `x`,
/// into `rhs` (free order); redundant rows are dropped (see [`super::dense`]).
fn solve_free_block(
    w: &DMatrix<f64>,
    delta_free: &[f64],
    side: &[Side],
    x: &[f64],
    free: &[usize],
    matrix: &mut Vec<f64>,
    rhs: &mut Vec<f64>,
    dropped: &mut Vec<bool>,
) -> bool {
    let (m, k) = (delta_free.len(), free.len());
    matrix.clear();
    matrix.extend((0..k * k).map(|rc| w[(free[rc / k], free[rc % k])]));
    rhs.clear();
    rhs.extend(free.iter().map(|&i| {
        let mut s = -delta_free[i];
        for j in 0..m {
            if side[j] != Side::Free {
                s -= w[(i, j)] * x[j];
            }
        }
        s
    }));
    cholesky_solve(matrix, rhs, k, REDUNDANT_PIVOT, dropped)
}
