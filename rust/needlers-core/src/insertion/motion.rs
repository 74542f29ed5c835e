//! The foam's moving supports (`[tissue.motion]`) and targets carried by the foam
//! (`trajectory.targets_follow_tissue`): both treat the tissue as a moving frame of material
//! points.

use nalgebra::Vector3;

use super::material::MaterialPoint;
use super::system::Insertion;
use crate::error::{NeedlersError, Result};

impl Insertion {
    /// Displacement of the fixed faces from their rest place at time `t_s` (m): zero without
    /// `[tissue.motion]`.
    pub fn support_displacement_m(&self, t_s: f64) -> Vector3<f64> {
        self.support_motion
            .as_ref()
            .map_or_else(Vector3::zeros, |m| m.displacement_m(t_s))
    }

    /// Prescribes the fixed faces' place at the end of the step about to begin (rest place plus
    /// the motion's displacement at that time). Without a motion it does nothing, so the tissue's
    /// supports stay exactly where they are.
    pub(crate) fn move_supports_for_step(&mut self) -> Result<()> {
        if self.support_motion.is_none() {
            return Ok(());
        }
        let d = self.support_displacement_m(self.time_s + self.dt_s());
        let rest = self.tissue.mesh().nodes();
        self.work.support_targets.clear();
        self.work.support_targets.extend(rest.iter().map(|x| x + d));
        self.tissue.move_supports(&self.work.support_targets)
    }

    /// The tissue's material points at the rest positions `points_m` (m, world): the element of the
    /// undeformed mesh that holds each and its barycentric weights, `None` for a point outside the
    /// foam.
    pub fn locate_rest_points(&self, points_m: &[Vector3<f64>]) -> Vec<Option<MaterialPoint>> {
        let mesh = self.tissue.mesh();
        let mut hint = None;
        points_m
            .iter()
            .map(|p| {
                let found = MaterialPoint::locate(mesh, mesh.nodes(), p, hint);
                // Consecutive points of a path are usually in the same element.
                hint = found.map(|m| m.tet).or(hint);
                found
            })
            .collect()
    }

    /// Current positions (m, world) of material points, each moved on by `ahead_s` seconds at its
    /// current velocity (0: where they are now).
    pub fn material_positions_m(
        &self,
        points: &[MaterialPoint],
        ahead_s: f64,
    ) -> Result<Vec<Vector3<f64>>> {
        let (tets, x, v) = (
            self.tissue.mesh().tets(),
            self.tissue.positions(),
            self.tissue.velocities(),
        );
        points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let valid = p.tet < tets.len()
                    && p.weights.iter().all(|w| w.is_finite())
                    && (p.weights.iter().sum::<f64>() - 1.0).abs() < 1e-9;
                if !valid {
                    return Err(NeedlersError::invalid(
                        &format!("points[{i}]"),
                        format!("element {}, weights {:?}", p.tet, p.weights),
                        &format!(
                            "an element index < {} and finite weights summing to 1",
                            tets.len()
                        ),
                    ));
                }
                let now = p.position(tets, x);
                Ok(if ahead_s != 0.0 {
                    now + p.position(tets, v) * ahead_s
                } else {
                    now
                })
            })
            .collect()
    }
}
