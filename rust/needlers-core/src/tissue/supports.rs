//! Prescribed motion of the fixed nodes (the supports): they stay eliminated DOFs, but their
//! positions at the end of a step are given, and the step couples the free DOFs to that motion.
//!
//! Partition the DOFs into free `f` and prescribed `p`. The backward-Euler step of `dynamics`,
//! `A dv = b`, restricted to the free rows with `dv_p` known, is
//!
//! ```text
//! A_ff dv_f = b_f - A_fp dv_p,   A_fp = -h (h + r_K) K_fp   (lumped mass: M_fp = 0)
//! dv_p = v_p(t+h) - v_p(t),      v_p(t+h) = (x_p(t+h) - x_p(t)) / h
//! ```
//!
//! so `b_f` gains `h (h + r_K) K_fp dv_p`: with it, `b_f = h (f_f(x_t) + f_ext + (h + r_K)
//! (K_ff v_f + K_fp v_p(t+h)) - r_M M_f v_f)`, the stiffness term of the linearised elastic force
//! `f(x_t + h v(t+h))` and the Rayleigh stiffness damping both seeing the supports' end-of-step
//! velocity. The supports' velocity is the one that lands them exactly on their prescribed
//! positions, so the linearisation sees the same displacement `h v_p(t+h)` that they make. The
//! mass-proportional damping `-r_M M v` acts on the free nodes' own (lumped) mass only and stays
//! relative to the world frame. Quasi-static mode (`M = 0`): `-K_ff dx_f = f_f(x_t) + f_ext +
//! K_fp dx_p`.

use nalgebra::Vector3;

use super::model::{check_node_vectors, Tissue};
use crate::error::Result;

impl Tissue {
    /// Prescribes where the fixed nodes are at the end of the next step (m, one entry per node;
    /// free nodes' entries are ignored). They stay there until moved again. Cancels a step in
    /// progress (its right-hand side depends on the supports' motion).
    pub fn move_supports(&mut self, end_positions_m: &[Vector3<f64>]) -> Result<()> {
        check_node_vectors("end_positions_m", end_positions_m, self.x.len())?;
        for (n, (end, new)) in self.support_end.iter_mut().zip(end_positions_m).enumerate() {
            if self.fixed[n] {
                *end = *new;
            }
        }
        self.step.cancel();
        Ok(())
    }

    /// Where the fixed nodes will be at the end of the next step (m, per node; free nodes' entries
    /// unused): their current positions unless [`Tissue::move_supports`] moved them.
    pub fn support_end_positions(&self) -> &[Vector3<f64>] {
        &self.support_end
    }

    /// The supports' end-of-step velocities (dynamic step of `dt` s) into
    /// `self.step.support_velocity` and their coupling increment `scale * dv_p` (dynamic, `scale`
    /// = `h + r_K`) or `dx_p` (quasi-static, `dt` None) into `self.step.support_shift`; `true`
    /// when some support moves or stops (the coupling is then needed).
    pub(super) fn support_increments(&mut self, dt: Option<f64>, scale: f64) -> bool {
        let step = &mut self.step;
        let mut moving = false;
        for n in 0..self.x.len() {
            if !self.fixed[n] {
                continue;
            }
            let dx = self.support_end[n] - self.x[n];
            let (v_end, shift) = match dt {
                Some(h) => {
                    let v_end = dx / h;
                    (v_end, scale * (v_end - self.v[n]))
                }
                None => (Vector3::zeros(), dx),
            };
            moving |= shift != Vector3::zeros();
            step.support_velocity[n] = v_end;
            step.support_shift[n] = shift;
        }
        moving
    }

    /// Adds the free DOFs' coupling to the supports' motion, `K_fp shift_p` (N), to the force
    /// buffer, with the element rotations of the step.
    pub(super) fn add_support_coupling(&mut self) {
        for (e, r) in self.elements.iter().zip(&self.rotations) {
            e.add_tangent_product(r, &self.step.support_shift, &mut self.force);
        }
    }
}
