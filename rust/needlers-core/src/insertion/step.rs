//! The coupled step (SOFA `FreeMotionAnimationLoop`): free motion of both bodies, constraint
//! rows, compliance `W = h^2 (H_n A_n^-1 H_n^T + H_t A_t^-1 H_t^T) + C` (`C`: the diagonal
//! interface compliance, see `interface`), constraint solve, corrections, commit.
//!
//! Both bodies step in velocities with backward Euler, `A dv = b`, so a constraint force
//! `lambda` (N) acting over the step is the impulse `h lambda` and moves a point by
//! `h^2 A^-1 H^T lambda`: `W` is in m/N and `lambda` compares directly with force thresholds.
//!
//! The robot's base translation `dq` enters after assembly, linearly: the needle's free motion
//! gains `A_n^-1 (-(h + r_K) S_fb d_b)`, where `d_b` is the base motion (translation `dq` and
//! the rotation that keeps the needle's axis through the remote centre of motion).

use std::time::Instant;

use nalgebra::{DMatrix, SVector, Vector3};

use super::frame::frame_around;
use super::material::MaterialPoint;
use super::report::StageTimings;
use super::rows::{needle_row, Block, BlockKind};
use super::system::Insertion;
use crate::constraints::{Law, SolveReport};
use crate::error::{NeedlersError, Result};
use crate::needle::centreline_point_of;

/// Tip height above the surface (m) from which the contact row is included before puncture.
const CONTACT_MARGIN_M: f64 = 0.002;

impl Insertion {
    /// Phase 1 of a step: assembles and factorises both bodies, computes their free motion,
    /// builds the constraint blocks and the compliance, and solves the constraint problem with
    /// the base translated by `nominal_dq_m` (m): the point the sensitivities linearise about (a
    /// controller passes its previous command, so the active set — the tip cutting or not, the
    /// shaft sticking or sliding — is that of the motion actually commanded). Errors (a solver
    /// failure, divergence) name the step; the state is unchanged.
    pub fn begin_step_with(&mut self, nominal_dq_m: &Vector3<f64>) -> Result<()> {
        self.check_command(nominal_dq_m)?;
        self.begin_step_inner(nominal_dq_m)
            .map_err(|e| self.at_step(e))
    }

    fn begin_step_inner(&mut self, nominal_dq_m: &Vector3<f64>) -> Result<()> {
        let dt = self.dt_s();
        let mut timings = StageTimings::default();
        self.work.begun = false;
        // The base pose is the committed one: its velocity for this step comes with the command.
        let (b, q) = (self.needle.positions()[0], self.needle.orientations()[0]);
        self.needle.set_base_pose(b, q)?;

        self.move_supports_for_step()?;
        let t0 = Instant::now();
        self.needle.assemble_step(dt, &self.needle_loads)?;
        self.tissue.assemble_step(dt, &self.tissue_loads)?;
        let tissue_t = self.tissue.last_step_timings();
        timings.factorization_s = tissue_t.factorization_s;
        timings.assembly_s = t0.elapsed().as_secs_f64() - timings.factorization_s;

        let t1 = Instant::now();
        self.needle.free_motion()?;
        // The tissue's free motion is read only at the blocks' points (`build_compliance`).
        self.tissue.free_motion_forward()?;
        timings.free_motion_s = t1.elapsed().as_secs_f64();

        let t2 = Instant::now();
        self.build_blocks()?;
        self.build_compliance(dt)?;
        timings.compliance_s = t2.elapsed().as_secs_f64();

        let t3 = Instant::now();
        self.nominal_response(nominal_dq_m)?;
        let m = self.work.delta_free.len();
        self.work.lambda0.clear();
        self.work.lambda0.resize(m, 0.0);
        self.work.report0 = Some(self.solve_constraints(false)?);
        timings.constraint_solve_s = t3.elapsed().as_secs_f64();
        self.work.timings = timings;
        self.work.begun = true;
        Ok(())
    }

    /// Blocks of the current interaction state, at the start-of-step configuration.
    fn build_blocks(&mut self) -> Result<()> {
        let tets = self.tissue.mesh().tets();
        let x = self.tissue.positions();
        let last = self.needle.params().elements - 1;
        let tip = self.needle.tip_position();
        let tip_dir = self.needle.tip_direction().into_inner();
        let inter = &mut self.interaction;
        let blocks = &mut self.work.blocks;
        blocks.clear();
        if !inter.punctured {
            let (lo, hi) = self.tissue.mesh().bounding_box();
            let over_top = tip.x > lo.x && tip.x < hi.x && tip.y > lo.y && tip.y < hi.y;
            if over_top && tip.z > lo.z - CONTACT_MARGIN_M {
                if inter.contact.is_none() {
                    let surface = Vector3::new(tip.x, tip.y, lo.z + 1e-12);
                    inter.contact = self
                        .tissue
                        .mesh()
                        .locate(&surface)
                        .map(|(tet, weights)| MaterialPoint { tet, weights });
                }
                if let Some(material) = inter.contact {
                    // While pressing, the tip digs into the surface and cannot slide over it
                    // (lateral rows held); a separated tip meets a frictionless unilateral row.
                    let law = if inter.contact_pressing {
                        Law::AxialRange {
                            lower: 0.0,
                            upper: f64::MAX,
                        }
                    } else {
                        Law::Unilateral
                    };
                    blocks.push(Block {
                        kind: BlockKind::TipContact,
                        law,
                        element: last,
                        s: 1.0,
                        material,
                        frame: [-Vector3::z(), Vector3::x(), Vector3::y()],
                        path_m: 0.0,
                        length_m: 0.0,
                    });
                }
            }
            return Ok(());
        }
        let spacing = self.config.interaction.coupling_spacing_m;
        if let Some(material) = inter.tip_material {
            // Advancing must overcome the cutting force; retracting only the friction.
            let law = Law::AxialRange {
                lower: -self.config.interaction.cutting_force_n,
                upper: self.config.interaction.shaft_friction_force_n,
            };
            blocks.push(Block {
                kind: BlockKind::TipCutting,
                law,
                element: last,
                s: 1.0,
                material,
                frame: frame_around(&tip_dir),
                path_m: inter.tip_path_m,
                length_m: 0.0,
            });
        }
        for c in &inter.couplings {
            // Points close behind the tip would duplicate the tip's rows (singular W).
            if inter.tip_path_m - c.path_m < 0.5 * spacing {
                continue;
            }
            let p_t = c.material.position(tets, x);
            let proj = self.needle.project(&p_t)?;
            let point = self.needle.centreline_point(proj.element, proj.s)?;
            blocks.push(Block {
                kind: if c.entry {
                    BlockKind::Entry
                } else {
                    BlockKind::Shaft
                },
                law: Law::AxialThreshold {
                    limit: self.config.interaction.shaft_friction_force_n,
                },
                element: proj.element,
                s: proj.s,
                material: c.material,
                frame: frame_around(&point.tangent.into_inner()),
                path_m: c.path_m,
                length_m: 0.0,
            });
        }
        share_inserted_length(blocks, inter.tip_path_m);
        Ok(())
    }

    /// Rows, free violations, `X_n = A_n^-1 H_n^T`, the tissue points' responses (`point_response`),
    /// `G_t = H_t A_t^-1 H_t^T` and `W`.
    fn build_compliance(&mut self, dt: f64) -> Result<()> {
        let w = &mut self.work;
        w.laws.clear();
        w.needle_rows.clear();
        w.row_dirs.clear();
        w.row_blocks.clear();
        w.delta_free.clear();
        self.needle
            .predicted_configuration(&mut w.needle_positions, &mut w.needle_orientations);
        w.row_held_stretch.clear();
        w.responses.update(
            &mut self.tissue,
            // The tip's point is new at every step.
            w.blocks.iter().map(|b| {
                let moving = matches!(b.kind, BlockKind::TipContact | BlockKind::TipCutting);
                (b.material, moving)
            }),
            &mut w.block_slots,
        )?;
        let tets = self.tissue.mesh().tets();
        // Each point's free position: the state without increment plus its share of A^-1 b.
        let x_held = self.tissue.predicted_positions();
        let x_now = self.tissue.positions();
        let z = self.tissue.half_solved_free_motion()?;
        let scale = self.tissue.increment_position_scale();
        w.block_free_m.clear();
        for (block, &slot) in w.blocks.iter().zip(&w.block_slots) {
            let free = block.material.position(tets, x_held) + scale * w.responses.project(slot, z);
            w.block_free_m.push(free);
        }
        let relaxation = interface_relaxation(dt, self.tissue.rayleigh().stiffness);
        for (b, block) in w.blocks.iter().enumerate() {
            w.laws.push(block.law);
            let point = self.needle.centreline_point(block.element, block.s)?;
            let free_point = centreline_point_of(
                &w.needle_positions,
                &w.needle_orientations,
                block.element,
                block.s,
            )?;
            let gap = free_point.position - w.block_free_m[b];
            // The interface's stretch at the start of the step: the separation of the needle
            // from the tissue point now (its relaxation term, see `interface_compliance`).
            let stretch = point.position - block.material.position(tets, x_now);
            for (k, dir) in block.frame[..block.law.rows()].iter().enumerate() {
                w.needle_rows
                    .push(needle_row(block.element, &point.jacobian, dir));
                w.row_dirs.push(*dir);
                w.row_blocks.push(b);
                let held = if relaxed_row(block.kind, k) {
                    relaxation * dir.dot(&stretch)
                } else {
                    0.0
                };
                w.row_held_stretch.push(held);
                w.delta_free.push(dir.dot(&gap) - held);
            }
        }
        let m = w.delta_free.len();
        let nn = self.needle.free_dofs();
        // Needle: all rows in one banded pass, row-major so the inner loops run over the rows.
        w.xn_rows.clear();
        w.xn_rows.resize(nn * m, 0.0);
        for (r, row) in w.needle_rows.iter().enumerate() {
            for (i, v) in row.entries() {
                w.xn_rows[i * m + r] += v;
            }
        }
        self.needle.solve_rows_with_factor(&mut w.xn_rows, m)?;
        w.xn.clear();
        w.xn.resize(nn * m, 0.0);
        for (i, values) in w.xn_rows.chunks_exact(m.max(1)).enumerate().take(nn) {
            for (c, &v) in values.iter().enumerate() {
                w.xn[c * nn + i] = v;
            }
        }
        // Tissue: row pair (r, c) of H_t A_t^-1 H_t^T is d_r^T G_pq d_c for their blocks' points.
        w.gt = DMatrix::zeros(m, m);
        for c in 0..m {
            let (slot_c, dir_c) = (w.block_slots[w.row_blocks[c]], w.row_dirs[c]);
            for r in 0..=c {
                let slot_r = w.block_slots[w.row_blocks[r]];
                let v = w.row_dirs[r].dot(&(w.responses.gram(slot_r, slot_c) * dir_c));
                w.gt[(r, c)] = v;
                w.gt[(c, r)] = v;
            }
        }
        let h2 = dt * dt;
        w.w = DMatrix::zeros(m, m);
        for c in 0..m {
            for r in 0..m {
                let v = w.needle_rows[r].dot_column(&w.xn, nn, c) + w.gt[(r, c)];
                w.w[(r, c)] = h2 * v;
            }
        }
        let mut compliance = std::mem::take(&mut w.row_compliance);
        self.interface_compliance(dt, &mut compliance)?;
        let w = &mut self.work;
        w.row_compliance = compliance;
        for (i, c) in w.row_compliance.iter().enumerate() {
            w.w[(i, i)] += c;
        }
        // Exact symmetry (the two triangles differ by round-off only).
        for c in 0..m {
            for r in 0..c {
                let avg = 0.5 * (w.w[(r, c)] + w.w[(c, r)]);
                w.w[(r, c)] = avg;
                w.w[(c, r)] = avg;
            }
        }
        Ok(())
    }

    /// Interface compliance of every row (m/N) into `out`: the near field of the needle's wall,
    /// in series with every shaft row and the tip's lateral rows (see `interface`). The tip's
    /// axial (cutting) row and the surface contact press on the mesh directly (0).
    ///
    /// The near field is foam, damped like the rest of it (Rayleigh stiffness `r_K`): a
    /// Kelvin-Voigt interface, `lambda = k (g + r_K dg/dt)` with `k = 1 / c`. Backward Euler gives
    /// the stretch at the end of the step `g = c h / (h + r_K) lambda + r_K / (h + r_K) g_0`, the
    /// same `h / (h + r_K)` that scales the mesh's own compliance in the step, so that the mesh's
    /// `ln h` and the interface's still cancel in every step's response (the controller's
    /// sensitivities), not only at rest; `g_0`, the stretch at the start of the step, enters the
    /// free violations (`build_compliance`). The axial rows keep the static compliance: their
    /// points are re-projected on the needle every step, so no axial stretch is carried.
    fn interface_compliance(&self, dt: f64, out: &mut Vec<f64>) -> Result<()> {
        out.clear();
        let step_share = 1.0 - interface_relaxation(dt, self.tissue.rayleigh().stiffness);
        let mesh = self.tissue.mesh();
        // The near field is the undeformed tissue's: rest positions.
        let rest = mesh.nodes();
        for block in &self.work.blocks {
            if block.kind == BlockKind::TipContact {
                out.extend(std::iter::repeat_n(0.0, block.law.rows()));
                continue;
            }
            let corners = mesh.tets()[block.material.tet].map(|n| rest[n]);
            // Below a needle diameter the line-load picture no longer holds (just after puncture).
            let length = block.length_m.max(2.0 * self.interface.needle_radius_m);
            let tangent = block.frame[0];
            for (k, dir) in block.frame[..block.law.rows()].iter().enumerate() {
                let axial = k == 0;
                if axial && block.kind == BlockKind::TipCutting {
                    // The tip's end presses on the tissue ahead: a point load the mesh carries.
                    out.push(0.0);
                    continue;
                }
                let row = (!axial).then_some(dir);
                let weights = &block.material.weights;
                let r_eq = self
                    .interface
                    .equivalent_radius_m(&corners, weights, &tangent, row);
                let c = self.interface.row_compliance(r_eq, length, axial);
                out.push(if relaxed_row(block.kind, k) {
                    c * step_share
                } else {
                    c
                });
            }
        }
        Ok(())
    }

    /// Solves the constraint problem with the free violations without (`with_command == false`)
    /// or with the commanded base motion, warm-started from the held-base forces.
    pub(crate) fn solve_constraints(&mut self, with_command: bool) -> Result<SolveReport> {
        let w = &mut self.work;
        let (delta, lambda) = if with_command {
            w.lambda.clone_from(&w.lambda0);
            (&w.delta_command, &mut w.lambda)
        } else {
            (&w.delta_nominal, &mut w.lambda0)
        };
        if delta.is_empty() {
            return Ok(SolveReport {
                method: crate::constraints::SolveMethod::DirectCholesky,
                iterations: 0,
                converged: true,
                residual_m: 0.0,
                max_bilateral_residual_m: 0.0,
            });
        }
        let report = self.solver.solve(&w.w, delta, &w.laws, lambda)?;
        report.ensure_converged(&format!("step {}", self.step_index))?;
        Ok(report)
    }

    /// Needle response to the nominal base translation and the violations it gives.
    fn nominal_response(&mut self, nominal_dq_m: &Vector3<f64>) -> Result<()> {
        let dt = self.dt_s();
        let nn = self.needle.free_dofs();
        let d_b = self.base_motion(nominal_dq_m)?;
        let mut dv = std::mem::take(&mut self.work.dv_nominal);
        dv.clear();
        dv.resize(nn, 0.0);
        if d_b.iter().any(|v| *v != 0.0) {
            self.base_response(&d_b, &mut dv)?;
        }
        let w = &mut self.work;
        w.delta_nominal.clone_from(&w.delta_free);
        for (r, row) in w.needle_rows.iter().enumerate() {
            w.delta_nominal[r] += dt * row.dot_column(&dv, nn, 0);
        }
        w.dv_nominal = dv;
        w.nominal_dq = *nominal_dq_m;
        Ok(())
    }

    /// Base motion over the step for a translation `dq` (m): translation, then the rotation
    /// vector (rad) from the current base orientation to the RCM orientation at the new base.
    pub(crate) fn base_motion(&self, dq: &Vector3<f64>) -> Result<SVector<f64, 6>> {
        let b = self.needle.positions()[0];
        let q_now = self.needle.orientations()[0];
        let q_new = self.rcm_orientation_for(&(b + dq))?;
        let rot = (q_new * q_now.inverse()).scaled_axis();
        Ok(SVector::<f64, 6>::from_iterator(
            dq.iter().chain(rot.iter()).copied(),
        ))
    }

    /// Velocity change of the needle's free DOFs caused by the base motion `d_b` (into `out`).
    pub(crate) fn base_response(&mut self, d_b: &SVector<f64, 6>, out: &mut [f64]) -> Result<()> {
        let impulse = self.needle.base_motion_impulse(d_b)?;
        let rhs = &mut self.work.needle_scratch;
        rhs.clear();
        rhs.resize(self.needle.free_dofs(), 0.0);
        rhs[..6].copy_from_slice(impulse.as_slice());
        self.needle.solve_with_factor(rhs, out)
    }

    /// Adds a step context to an error.
    pub(crate) fn at_step(&self, e: NeedlersError) -> NeedlersError {
        let k = self.step_index;
        match e {
            NeedlersError::Diverged(m) => NeedlersError::Diverged(format!("step {k}: {m}")),
            NeedlersError::Solver(m) if !m.contains("step") => {
                NeedlersError::Solver(format!("step {k}: {m}"))
            }
            other => other,
        }
    }
}

/// Splits the inserted length `[0, tip_path_m]` among the blocks at the midpoints between
/// neighbours along the path: the entry point takes the needle down to halfway to the next
/// point, the tip the stretch back to halfway to the previous one.
fn share_inserted_length(blocks: &mut [Block], tip_path_m: f64) {
    let mut order: Vec<usize> = (0..blocks.len()).collect();
    order.sort_by(|&a, &b| blocks[a].path_m.total_cmp(&blocks[b].path_m));
    for (k, &i) in order.iter().enumerate() {
        let p = blocks[i].path_m;
        let lo = if k == 0 {
            0.0
        } else {
            0.5 * (p + blocks[order[k - 1]].path_m)
        };
        let hi = match order.get(k + 1) {
            Some(&next) => 0.5 * (p + blocks[next].path_m),
            None => tip_path_m.max(p),
        };
        blocks[i].length_m = hi - lo;
    }
}

/// Share `r_K / (h + r_K)` of the interface's stretch at the start of a step of `dt` (s) that the
/// backward-Euler Kelvin-Voigt interface carries into the step's end, for the tissue's Rayleigh
/// stiffness coefficient `rayleigh_stiffness_s` (s); 0 without damping.
pub(crate) fn interface_relaxation(dt: f64, rayleigh_stiffness_s: f64) -> f64 {
    if rayleigh_stiffness_s > 0.0 {
        rayleigh_stiffness_s / (dt + rayleigh_stiffness_s)
    } else {
        0.0
    }
}

/// Whether row `k` of a block of `kind` is a lateral row through the interface compliance (the
/// rows that carry the interface's stretch from step to step).
fn relaxed_row(kind: BlockKind, k: usize) -> bool {
    k > 0 && kind != BlockKind::TipContact
}
