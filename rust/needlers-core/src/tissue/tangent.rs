//! When the step's system matrix is refactorised.
//!
//! The backward-Euler step needs `A = c_M M + c_K sum R_e K_e R_e^T` only as the tangent of one
//! linearisation: the internal forces are always evaluated with the current rotations, so the
//! equilibrium the step converges to does not depend on the rotations `A` was built with. A
//! factorisation built with slightly older rotations is therefore a (modified-Newton) tangent of the
//! same step; [`TangentRefresh::WhenRotated`] keeps it until some element has turned by more than a
//! tolerance since, which skips the assembly of `A` and its factorisation on most steps of a slow
//! insertion.

use nalgebra::UnitQuaternion;

use crate::error::{NeedlersError, Result};

/// Refactorisation policy of the tissue's step matrix.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum TangentRefresh {
    /// Assemble and factorise `A` at every step (the exact one-linearisation step).
    #[default]
    EveryStep,
    /// Keep the last factorisation while every element's rotation is within `max_rotation_rad`
    /// (rad) of the rotation it was assembled with, and the step coefficients are unchanged.
    WhenRotated {
        /// Largest element rotation (rad) since the factorised tangent before it is rebuilt.
        max_rotation_rad: f64,
    },
}

impl TangentRefresh {
    /// The policy for a tolerance (rad): `0` refactorises every step.
    pub fn from_tolerance(max_rotation_rad: f64) -> Result<TangentRefresh> {
        if !(max_rotation_rad.is_finite() && max_rotation_rad >= 0.0) {
            return Err(NeedlersError::invalid(
                "max_rotation_rad",
                max_rotation_rad,
                "a finite rotation tolerance >= 0 (rad; 0 refactorises every step)",
            ));
        }
        Ok(if max_rotation_rad == 0.0 {
            TangentRefresh::EveryStep
        } else {
            TangentRefresh::WhenRotated { max_rotation_rad }
        })
    }
}

/// The rotations and coefficients the current factorisation was built with.
#[derive(Debug, Default)]
pub(crate) struct TangentState {
    pub(crate) refresh: TangentRefresh,
    /// Element rotations of the factorised matrix, as unit quaternions (empty until the first
    /// factorisation): a third of the bytes of the matrices, which the check reads at every step.
    rotations: Vec<UnitQuaternion<f64>>,
    /// `(c_M, c_K)` of the factorised matrix; `None` when there is no reusable factorisation.
    coefficients: Option<(f64, f64)>,
    /// Factorisations done by the dynamic step since the tissue was built.
    factorizations: u64,
    /// Steps that reused a factorisation.
    reuses: u64,
}

impl TangentState {
    /// Whether the factorisation of `(c_m, c_k)` built with the stored rotations may serve a step at
    /// `current` rotations (unit quaternions).
    pub(crate) fn reusable(&self, c_m: f64, c_k: f64, current: &[UnitQuaternion<f64>]) -> bool {
        let TangentRefresh::WhenRotated { max_rotation_rad } = self.refresh else {
            return false;
        };
        if self.coefficients != Some((c_m, c_k)) || self.rotations.len() != current.len() {
            return false;
        }
        // The angle t between R0 and R has cos t = (tr(R0^T R) - 1) / 2 = 2 (q0 . q)^2 - 1 (the
        // quaternions' 4-vector dot product; its sign, q or -q, drops out).
        let min_cos = max_rotation_rad.cos();
        self.rotations.iter().zip(current).all(|(q0, q)| {
            let d = q0.coords.dot(&q.coords);
            2.0 * d * d - 1.0 >= min_cos
        })
    }

    /// Records a fresh factorisation of `(c_m, c_k)` at `rotations` (unit quaternions).
    pub(crate) fn factorised(&mut self, c_m: f64, c_k: f64, rotations: &[UnitQuaternion<f64>]) {
        self.factorizations += 1;
        self.coefficients = Some((c_m, c_k));
        if self.refresh != TangentRefresh::EveryStep {
            self.rotations.clear();
            self.rotations.extend_from_slice(rotations);
        }
    }

    /// Records a step that kept the factorisation.
    pub(crate) fn reused(&mut self) {
        self.reuses += 1;
    }

    /// `(factorisations, reuses)` since the tissue was built.
    pub(crate) fn counts(&self) -> (u64, u64) {
        (self.factorizations, self.reuses)
    }

    /// Forgets the factorisation (another matrix was factorised into the same buffers, or the
    /// state was replaced).
    pub(crate) fn invalidate(&mut self) {
        self.coefficients = None;
    }
}
