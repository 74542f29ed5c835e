//! External nodal loads on the needle.

use nalgebra::Vector3;

use super::rotation::check_finite_vector;
use crate::error::{NeedlersError, Result};

/// Fixed-direction (world-frame) forces (N) and moments (N m) applied at the needle's nodes.
///
/// Both vectors have one entry per node (`elements + 1`), node 0 being the base. Loads on the
/// base are carried by the prescribed base pose (they only change the reaction) and are ignored.
#[derive(Debug, Clone, PartialEq)]
pub struct NodalLoads {
    /// Force on each node (N, world).
    pub forces: Vec<Vector3<f64>>,
    /// Moment on each node (N m, world).
    pub moments: Vec<Vector3<f64>>,
}

impl NodalLoads {
    /// No load on any of `nodes` nodes.
    pub fn zeros(nodes: usize) -> Self {
        Self {
            forces: vec![Vector3::zeros(); nodes],
            moments: vec![Vector3::zeros(); nodes],
        }
    }

    /// A single force `force_n` (N, world) on the tip (last of `nodes` nodes).
    pub fn tip_force(nodes: usize, force_n: Vector3<f64>) -> Self {
        let mut l = Self::zeros(nodes);
        if let Some(f) = l.forces.last_mut() {
            *f = force_n;
        }
        l
    }

    /// Check the shape (`nodes` entries each) and that every component is finite.
    pub fn check(&self, nodes: usize) -> Result<()> {
        for (name, v) in [("forces", &self.forces), ("moments", &self.moments)] {
            if v.len() != nodes {
                return Err(NeedlersError::invalid(
                    name,
                    format!("{} entries", v.len()),
                    &format!("one entry per node ({nodes})"),
                ));
            }
            for (i, x) in v.iter().enumerate() {
                check_finite_vector(&format!("{name}[{i}]"), x)?;
            }
        }
        Ok(())
    }

    /// Add the free-node loads, scaled by `scale`, into the free-DOF vector `out` (6 per free node).
    pub(crate) fn add_free(&self, scale: f64, out: &mut [f64]) {
        for (i, (f, m)) in self.forces.iter().zip(&self.moments).enumerate().skip(1) {
            let o = 6 * (i - 1);
            for k in 0..3 {
                out[o + k] += scale * f[k];
                out[o + 3 + k] += scale * m[k];
            }
        }
    }

    /// Euclidean norm of all free-node loads (N and N m mixed; used only as a scale).
    pub(crate) fn free_norm(&self) -> f64 {
        self.forces
            .iter()
            .zip(&self.moments)
            .skip(1)
            .map(|(f, m)| f.norm_squared() + m.norm_squared())
            .sum::<f64>()
            .sqrt()
    }
}
