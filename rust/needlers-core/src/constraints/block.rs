//! One block's local problem: given the violation its rows would have without their own forces,
//! find the block's forces that satisfy its law exactly (the "projection" of Gauss-Seidel).

use nalgebra::{DMatrix, Matrix2, Matrix3, Vector2, Vector3};

use super::law::Law;
use crate::error::{NeedlersError, Result};

/// Inner sweeps of the Coulomb slip solve; each is a contraction, so a few dozen reach round-off
/// on well-conditioned blocks and the outer loop finishes the rest.
const COULOMB_INNER_SWEEPS: usize = 50;

/// A block's law with its diagonal compliance block factorised once per solve.
#[derive(Debug, Clone)]
pub(crate) struct Block {
    /// First row of the block in the global system.
    pub offset: usize,
    /// The block's law.
    pub law: Law,
    /// Diagonal block `W_bb` (m/N); only `[(0, 0)]` is used for one-row blocks.
    w: Matrix3<f64>,
    /// `W_bb^-1` (N/m) for three-row blocks.
    w_inv: Matrix3<f64>,
    /// Inverse of the lateral 2x2 block `W_bb[1..3, 1..3]` (N/m) for three-row blocks.
    lat_inv: Matrix2<f64>,
    /// Largest eigenvalue of the lateral 2x2 block (m/N): the Coulomb tangential step length.
    lat_max_eig: f64,
}

impl Block {
    /// Reads and factorises the diagonal block of `w` starting at `offset`; `index` names the block
    /// in errors. Fails when the block is not positive definite (a row with no compliance).
    pub fn prepare(index: usize, offset: usize, law: Law, w: &DMatrix<f64>) -> Result<Self> {
        let n = law.rows();
        let mut wb = Matrix3::zeros();
        for i in 0..n {
            for j in 0..n {
                wb[(i, j)] = w[(offset + i, offset + j)];
            }
        }
        let not_pd = || {
            let rows: Vec<Vec<f64>> = (0..n)
                .map(|i| (0..n).map(|j| wb[(i, j)]).collect())
                .collect();
            NeedlersError::Solver(format!(
                "constraint block {index} (rows {offset}..{}) has a diagonal compliance block that \
                 is not positive definite (every row needs compliance of its own): {rows:?} m/N",
                offset + n
            ))
        };
        let mut block = Self {
            offset,
            law,
            w: wb,
            w_inv: Matrix3::zeros(),
            lat_inv: Matrix2::zeros(),
            lat_max_eig: 0.0,
        };
        if n == 1 {
            if wb[(0, 0)] <= 0.0 {
                return Err(not_pd());
            }
            return Ok(block);
        }
        // A relative pivot floor rejects blocks that are singular up to round-off.
        let scale = wb.trace() / 3.0;
        let chol = wb.cholesky().ok_or_else(not_pd)?;
        let l = chol.l();
        if (0..3).any(|i| l[(i, i)] * l[(i, i)] <= 1e-12 * scale) {
            return Err(not_pd());
        }
        block.w_inv = chol.inverse();
        let lat: Matrix2<f64> = wb.fixed_view::<2, 2>(1, 1).into_owned();
        block.lat_inv = lat.try_inverse().ok_or_else(not_pd)?;
        let half_tr = 0.5 * (lat[(0, 0)] + lat[(1, 1)]);
        let half_diff = 0.5 * (lat[(0, 0)] - lat[(1, 1)]);
        block.lat_max_eig = half_tr + (half_diff * half_diff + lat[(0, 1)] * lat[(1, 0)]).sqrt();
        Ok(block)
    }

    /// Solves the block's law for its forces `lambda` (N, length `rows`), given `r` (m), the
    /// block's violation with its own forces removed (`delta_b = r + W_bb lambda_b`). `lambda` holds
    /// the previous forces on entry (used as the start of the Coulomb slip iteration).
    pub fn project(&self, r: &Vector3<f64>, lambda: &mut [f64]) {
        match self.law {
            Law::Bilateral => lambda[0] = -r[0] / self.w[(0, 0)],
            Law::Unilateral => lambda[0] = (-r[0] / self.w[(0, 0)]).max(0.0),
            Law::ThresholdSlide { limit } => {
                lambda[0] = (-r[0] / self.w[(0, 0)]).clamp(-limit, limit);
            }
            Law::AxialThreshold { limit } => self.project_axial_range(r, -limit, limit, lambda),
            Law::AxialRange { lower, upper } => self.project_axial_range(r, lower, upper, lambda),
            Law::CoulombFriction { mu } => self.project_coulomb(r, mu, lambda),
        }
    }

    /// Exact local solve of "axial row thresholded, lateral rows held". The lateral forces are
    /// free, so eliminating them leaves a one-dimensional convex problem in the axial force whose
    /// solution is the clamp of the all-held axial force; the lateral forces then follow.
    fn project_axial_range(&self, r: &Vector3<f64>, lower: f64, upper: f64, lambda: &mut [f64]) {
        let held = -(self.w_inv * r);
        if held[0] >= lower && held[0] <= upper {
            lambda.copy_from_slice(held.as_slice());
            return;
        }
        let axial = held[0].clamp(lower, upper);
        let rhs = Vector2::new(r[1] + self.w[(1, 0)] * axial, r[2] + self.w[(2, 0)] * axial);
        let lat = -(self.lat_inv * rhs);
        lambda[0] = axial;
        lambda[1] = lat[0];
        lambda[2] = lat[1];
    }

    /// Local Coulomb solve: separation if the normal row opens by itself, sticking if the all-held
    /// forces lie in the cone, otherwise slip found by an inner projected iteration whose fixed
    /// points satisfy the normal complementarity and put the tangential force on the cone boundary
    /// anti-parallel to the slip (a scalar tangential step keeps that direction exact).
    fn project_coulomb(&self, r: &Vector3<f64>, mu: f64, lambda: &mut [f64]) {
        if r[0] >= 0.0 {
            lambda.fill(0.0);
            return;
        }
        let held = -(self.w_inv * r);
        let tangential = held[1].hypot(held[2]);
        if held[0] > 0.0 && tangential <= mu * held[0] {
            lambda.copy_from_slice(held.as_slice());
            return;
        }
        // Start from the previous forces when they are usable, else from the held forces
        // projected onto the cone.
        let mut l = Vector3::new(lambda[0], lambda[1], lambda[2]);
        if l[0] <= 0.0 {
            l = held;
            l[0] = l[0].max(-r[0] / self.w[(0, 0)]);
        }
        project_disk(&mut l, mu);
        for _ in 0..COULOMB_INNER_SWEEPS {
            let before = l;
            let dn = r[0] + (self.w.row(0) * l)[0];
            l[0] = (l[0] - dn / self.w[(0, 0)]).max(0.0);
            let d1 = r[1] + (self.w.row(1) * l)[0];
            let d2 = r[2] + (self.w.row(2) * l)[0];
            l[1] -= d1 / self.lat_max_eig;
            l[2] -= d2 / self.lat_max_eig;
            project_disk(&mut l, mu);
            if (l - before).amax() <= 1e-14 * l.amax() {
                break;
            }
        }
        lambda.copy_from_slice(l.as_slice());
    }
}

/// Projects the tangential part `l[1..3]` onto the disk of radius `mu l[0]` (Euclidean).
fn project_disk(l: &mut Vector3<f64>, mu: f64) {
    let radius = mu * l[0].max(0.0);
    let norm = l[1].hypot(l[2]);
    if norm > radius {
        let s = if norm > 0.0 { radius / norm } else { 0.0 };
        l[1] *= s;
        l[2] *= s;
    }
}
