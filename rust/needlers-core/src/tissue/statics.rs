//! Static equilibrium `f_int(x) + f_ext = 0` from the rest configuration, linear or co-rotational
//! (Newton with the tangent `sum R K_e R^T`), with prescribed displacements.

use nalgebra::{Matrix3, Vector3};

use super::model::{check_finite_positions, check_node_vectors, compute_rotations, Tissue};
use crate::error::{NeedlersError, Result};

/// A prescribed (Dirichlet) displacement of some components of one node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prescribed {
    /// Node index (must not be a fixed node).
    pub node: usize,
    /// Displacement from the rest position (m, world frame); only components with `axes` set are
    /// imposed.
    pub displacement_m: Vector3<f64>,
    /// Which components (`x`, `y`, `z`) are imposed; the others stay free.
    pub axes: [bool; 3],
}

impl Prescribed {
    /// Prescribes all three components of `node`'s displacement (m).
    pub fn node(node: usize, displacement_m: Vector3<f64>) -> Prescribed {
        Prescribed {
            node,
            displacement_m,
            axes: [true; 3],
        }
    }

    /// Prescribes one component (`axis` 0, 1, 2 for `x`, `y`, `z`; others ignored) to `value_m`.
    pub fn axis(node: usize, axis: usize, value_m: f64) -> Prescribed {
        let mut displacement_m = Vector3::zeros();
        let mut axes = [false; 3];
        if axis < 3 {
            displacement_m[axis] = value_m;
            axes[axis] = true;
        }
        Prescribed {
            node,
            displacement_m,
            axes,
        }
    }
}

/// Loading of a static solve.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StaticLoad {
    /// External nodal forces (N, world frame), one per node; entries on fixed or prescribed
    /// components are ignored (they become reactions).
    pub forces: Vec<Vector3<f64>>,
    /// Prescribed displacements.
    pub prescribed: Vec<Prescribed>,
}

impl StaticLoad {
    /// Forces only, nothing prescribed.
    pub fn forces(forces: Vec<Vector3<f64>>) -> StaticLoad {
        StaticLoad {
            forces,
            prescribed: Vec::new(),
        }
    }
}

/// Result of a static solve.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticSolution {
    /// Node displacements from the rest configuration (m), one per node.
    pub displacements: Vec<Vector3<f64>>,
    /// Newton iterations used (1 for the linear solve).
    pub iterations: usize,
    /// Last increment relative to the displacement, `max|dx| / max|u|` (0 when `u = 0`).
    pub relative_increment: f64,
}

impl Tissue {
    /// Linear static solve `K u = f_ext` about the rest configuration with the given prescribed
    /// displacements; returns the displacements (m, per node). Does not change the state (but
    /// cancels a step in progress, whose factorisation it overwrites).
    pub fn solve_static_linear(&mut self, load: &StaticLoad) -> Result<Vec<Vector3<f64>>> {
        Ok(self.solve_static(load, false, 0.0, 1)?.displacements)
    }

    /// Co-rotational static solve: Newton iterations on `f_int(x) + f_ext = 0` from the rest
    /// configuration with the tangent `sum R K_e R^T` (the `dR/dx` term dropped, as SOFA).
    /// Converged when `max|dx| <= tol max|u|` or `max|dx|` is below the round-off level of the
    /// positions (`64 eps max|X|`); [`NeedlersError::Solver`] after `max_iter`
    /// iterations without convergence, [`NeedlersError::Diverged`] on a non-finite position
    /// (inverted elements are allowed: their co-rotational force stays restoring).
    pub fn solve_static_corotational(
        &mut self,
        load: &StaticLoad,
        tol: f64,
        max_iter: usize,
    ) -> Result<StaticSolution> {
        if !(tol.is_finite() && tol > 0.0) {
            return Err(NeedlersError::invalid("tol", tol, "a finite tolerance > 0"));
        }
        if max_iter == 0 {
            return Err(NeedlersError::invalid(
                "max_iter",
                0,
                "at least 1 iteration",
            ));
        }
        self.solve_static(load, true, tol, max_iter)
    }

    fn solve_static(
        &mut self,
        load: &StaticLoad,
        corotational: bool,
        tol: f64,
        max_iter: usize,
    ) -> Result<StaticSolution> {
        let n = self.x.len();
        check_node_vectors("load.forces", &load.forces, n)?;
        // The iterations rewrite the rotations.
        self.prepared = None;
        let dim = self.dofs.dim();
        let mut mask = vec![false; dim];
        let mut target = vec![0.0; dim];
        for (i, p) in load.prescribed.iter().enumerate() {
            if p.node >= n {
                return Err(NeedlersError::invalid(
                    &format!("load.prescribed[{i}].node"),
                    p.node,
                    &format!("a node index < {n}"),
                ));
            }
            let Some(d) = self.dofs.dof_of_node(p.node) else {
                return Err(NeedlersError::invalid(
                    &format!("load.prescribed[{i}].node"),
                    p.node,
                    "a free node (this one is fixed)",
                ));
            };
            if !p.displacement_m.iter().all(|c| c.is_finite()) {
                return Err(NeedlersError::invalid(
                    &format!("load.prescribed[{i}].displacement_m"),
                    format!("{:?}", p.displacement_m.as_slice()),
                    "finite values (m)",
                ));
            }
            for c in 0..3 {
                if p.axes[c] {
                    mask[d + c] = true;
                    target[d + c] = p.displacement_m[c];
                }
            }
        }
        self.step.cancel();
        let rest = self.mesh.nodes();
        let mut y = rest.to_vec();
        let mut dirichlet = vec![0.0; dim];
        let mut relative_increment = f64::INFINITY;
        // Positions carry absolute round-off of about eps |X|: increments below it are noise.
        let roundoff = 64.0 * f64::EPSILON * rest.iter().map(|p| p.amax()).fold(0.0, f64::max);
        for iteration in 1..=max_iter {
            if corotational {
                compute_rotations(
                    &self.elements,
                    &y,
                    &mut self.rotations,
                    &mut self.rotation_guess,
                )?;
            } else {
                self.rotations.fill(Matrix3::identity());
            }
            self.system.assemble(
                &self.elements,
                &self.rotations,
                &self.dofs,
                &self.masses,
                0.0,
                1.0,
            );
            self.force.copy_from_slice(&load.forces);
            for (e, r) in self.elements.iter().zip(&self.rotations) {
                e.add_force(r, &y, 0.0, &self.v, &mut self.force);
            }
            for (k, &node) in self.dofs.free_nodes().iter().enumerate() {
                for c in 0..3 {
                    let d = 3 * k + c;
                    self.rhs[d] = self.force[node][c];
                    dirichlet[d] = rest[node][c] + target[d] - y[node][c];
                }
            }
            self.system
                .apply_dirichlet(&mask, &dirichlet, &mut self.rhs);
            self.tangent.invalidate();
            self.system.cholesky.factorize(&self.system.values)?;
            self.system.cholesky.solve_in_place(&mut self.rhs)?;
            let (mut dx_max, mut u_max) = (0.0_f64, 0.0_f64);
            for (k, &node) in self.dofs.free_nodes().iter().enumerate() {
                let dx = Vector3::new(self.rhs[3 * k], self.rhs[3 * k + 1], self.rhs[3 * k + 2]);
                y[node] += dx;
                dx_max = dx_max.max(dx.amax());
                u_max = u_max.max((y[node] - rest[node]).amax());
            }
            check_finite_positions(&y)?;
            relative_increment = if u_max > 0.0 { dx_max / u_max } else { 0.0 };
            if !corotational || dx_max <= tol * u_max || dx_max <= roundoff {
                let displacements = y.iter().zip(rest).map(|(a, b)| a - b).collect();
                return Ok(StaticSolution {
                    displacements,
                    iterations: iteration,
                    relative_increment,
                });
            }
        }
        Err(NeedlersError::Solver(format!(
            "co-rotational static solve did not converge in {max_iter} iterations (relative \
             increment {relative_increment:e}, tolerance {tol:e})"
        )))
    }
}
