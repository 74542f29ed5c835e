//! The tissue model: mesh, material, fixed nodes, per-element data, lumped masses and state.

use nalgebra::{Matrix3, Vector3};

use super::dynamics::StepState;
use super::element::TetElement;
use super::inversion::InversionStats;
use super::lanes::ElementLanes;
use super::material::{Material, Rayleigh};
use super::system::{DofMap, ReducedSystem};
use super::tangent::{TangentRefresh, TangentState};
use crate::error::{NeedlersError, Result};
use crate::mesh::TetMesh;
use crate::sparse::{FactorKind, FactorOrdering, FactorPrecision};

/// A deformable body of co-rotational linear tetrahedra (SOFA `TetrahedronFEMForceField`, method
/// "polar") with lumped mass and Rayleigh damping.
///
/// Fixed nodes are eliminated from the system (no penalty): they stay put during a static solve
/// and move during a step only as [`Tissue::move_supports`] prescribes. State: node positions `x` (m) and velocities `v` (m/s), world frame, one per mesh node.
#[derive(Debug)]
pub struct Tissue {
    pub(super) mesh: TetMesh,
    pub(super) material: Material,
    pub(super) rayleigh: Rayleigh,
    pub(super) elements: Vec<TetElement>,
    /// The elements' rest data packed for the step's element passes, several at a time.
    pub(super) lanes: ElementLanes,
    pub(super) masses: Vec<f64>,
    pub(super) fixed: Vec<bool>,
    pub(super) dofs: DofMap,
    pub(super) system: ReducedSystem,
    pub(super) x: Vec<Vector3<f64>>,
    pub(super) v: Vec<Vector3<f64>>,
    /// Where each fixed node is at the end of the next step (m; free nodes' entries unused):
    /// where it is, unless [`Tissue::move_supports`] prescribed a motion.
    pub(super) support_end: Vec<Vector3<f64>>,
    /// Scratch: one rotation per element, the node force buffer and a reduced vector.
    pub(super) rotations: Vec<Matrix3<f64>>,
    /// The same rotations as unit quaternions: warm starts of the next polar decomposition.
    pub(super) rotation_guess: Vec<nalgebra::UnitQuaternion<f64>>,
    /// Each element's rotation when the step before the last was assembled: with the last, it
    /// extrapolates the next step's warm start ([`ElementLanes::step_rotations`]).
    pub(super) rotation_before: Vec<nalgebra::UnitQuaternion<f64>>,
    /// `Some` while `rotations` and the warm starts are those of the rotation pass at the current
    /// positions, done when the last step was committed (the next step's own pass, done early so
    /// that it also gives the committed state's inversion statistics, held here); `None` after
    /// anything else has moved the nodes or rewritten the rotations.
    pub(super) prepared: Option<InversionStats>,
    pub(super) force: Vec<Vector3<f64>>,
    /// Threads the step's element passes may use ([`Tissue::set_threads`]), and their force buffers.
    pub(super) threads: usize,
    pub(super) force_scratch: Vec<Vec<Vector3<f64>>>,
    pub(super) rhs: Vec<f64>,
    pub(super) step: StepState,
    /// What the current factorisation was built with, and when to rebuild it.
    pub(super) tangent: TangentState,
}

impl Tissue {
    /// Builds the model with faer's automatic choice of Cholesky kernel.
    ///
    /// `fixed`: indices of nodes held in place (duplicates allowed). Errors: invalid material or
    /// damping ([`NeedlersError::InvalidParameter`]), a fixed index out of range, every node fixed,
    /// or no fixed node at all ([`NeedlersError::Solver`]: rigid motions make the static system
    /// singular).
    pub fn new(
        mesh: TetMesh,
        material: Material,
        fixed: &[usize],
        rayleigh: Rayleigh,
    ) -> Result<Tissue> {
        Tissue::with_factor_kind(mesh, material, fixed, rayleigh, FactorKind::Auto)
    }

    /// As [`Tissue::new`], choosing the sparse Cholesky kernel.
    pub fn with_factor_kind(
        mesh: TetMesh,
        material: Material,
        fixed: &[usize],
        rayleigh: Rayleigh,
        kind: FactorKind,
    ) -> Result<Tissue> {
        Tissue::with_factorization(
            mesh,
            material,
            fixed,
            rayleigh,
            kind,
            FactorOrdering::default(),
        )
    }

    /// As [`Tissue::new`], choosing the sparse Cholesky kernel and its fill-reducing ordering.
    pub fn with_factorization(
        mesh: TetMesh,
        material: Material,
        fixed: &[usize],
        rayleigh: Rayleigh,
        kind: FactorKind,
        ordering: FactorOrdering,
    ) -> Result<Tissue> {
        material.validate()?;
        rayleigh.validate()?;
        let n = mesh.node_count();
        if fixed.is_empty() {
            return Err(NeedlersError::Solver(
                "no fixed nodes: the stiffness matrix is singular (rigid-body motions); fix at least \
                 one node set"
                    .into(),
            ));
        }
        let mut is_fixed = vec![false; n];
        for &f in fixed {
            if f >= n {
                return Err(NeedlersError::invalid(
                    "fixed",
                    f,
                    &format!("node indices < {n} (the mesh's node count)"),
                ));
            }
            is_fixed[f] = true;
        }
        if is_fixed.iter().all(|&f| f) {
            return Err(NeedlersError::invalid(
                "fixed",
                format!("all {n} nodes"),
                "at least one free node",
            ));
        }
        let mut elements = Vec::with_capacity(mesh.tet_count());
        let mut masses = vec![0.0; n];
        for (e, tet) in mesh.tets().iter().enumerate() {
            let element = TetElement::new(*tet, tet.map(|i| mesh.nodes()[i]), &material)
                .ok_or_else(|| {
                    NeedlersError::InvalidMesh(format!("tetrahedron {e} is singular"))
                })?;
            for &i in tet {
                masses[i] += 0.25 * material.density_kg_m3 * element.volume;
            }
            elements.push(element);
        }
        let dofs = DofMap::new(&is_fixed);
        let lanes = ElementLanes::new(&elements)?;
        let system = ReducedSystem::new(&elements, &dofs, kind, ordering)?;
        let x = mesh.nodes().to_vec();
        Ok(Tissue {
            rotations: vec![Matrix3::identity(); elements.len()],
            rotation_guess: vec![nalgebra::UnitQuaternion::identity(); elements.len()],
            rotation_before: vec![nalgebra::UnitQuaternion::identity(); elements.len()],
            prepared: None,
            force: vec![Vector3::zeros(); n],
            threads: 1,
            force_scratch: Vec::new(),
            rhs: vec![0.0; dofs.dim()],
            step: StepState::new(n, dofs.dim()),
            tangent: TangentState::default(),
            v: vec![Vector3::zeros(); n],
            support_end: x.clone(),
            x,
            mesh,
            material,
            rayleigh,
            elements,
            lanes,
            masses,
            fixed: is_fixed,
            dofs,
            system,
        })
    }

    /// Sets when the dynamic step refactorises its matrix (default: every step), and the
    /// precision its factor is stored in with it: a kept factorisation
    /// ([`TangentRefresh::WhenRotated`]) is already a tangent of older rotations, so it is stored in
    /// single precision ([`FactorPrecision::Single`]: computed in single precision, a relative
    /// perturbation of about `1e-6` against the lag's up to the tolerance's angle); the exact
    /// every-step solver stays in double.
    /// [`Tissue::set_factor_precision`] afterwards overrides the precision.
    pub fn set_tangent_refresh(&mut self, refresh: TangentRefresh) -> Result<()> {
        if let TangentRefresh::WhenRotated { max_rotation_rad } = refresh {
            TangentRefresh::from_tolerance(max_rotation_rad)?;
        }
        self.tangent.refresh = refresh;
        self.tangent.invalidate();
        self.set_factor_precision(match refresh {
            TangentRefresh::EveryStep => FactorPrecision::Double,
            TangentRefresh::WhenRotated { .. } => FactorPrecision::Single,
        });
        Ok(())
    }

    /// Sets the precision the step's factor is stored in from the next factorisation on (which
    /// this forces).
    pub fn set_factor_precision(&mut self, precision: FactorPrecision) {
        self.system.cholesky.set_precision(precision);
        self.tangent.invalidate();
    }

    /// The precision the step's factor is stored in.
    pub fn factor_precision(&self) -> FactorPrecision {
        self.system.cholesky.precision()
    }

    /// The refactorisation policy of the dynamic step.
    pub fn tangent_refresh(&self) -> TangentRefresh {
        self.tangent.refresh
    }

    /// `(factorisations, reuses)`: dynamic steps that factorised their matrix and steps that
    /// reused the previous factorisation, since the tissue was built.
    pub fn factorization_counts(&self) -> (u64, u64) {
        self.tangent.counts()
    }

    /// The mesh (rest configuration).
    pub fn mesh(&self) -> &TetMesh {
        &self.mesh
    }

    /// The material.
    pub fn material(&self) -> &Material {
        &self.material
    }

    /// The Rayleigh damping coefficients.
    pub fn rayleigh(&self) -> Rayleigh {
        self.rayleigh
    }

    /// Per-element rest data (gradients, volumes, stiffness blocks), in mesh element order.
    pub fn elements(&self) -> &[TetElement] {
        &self.elements
    }

    /// Lumped node masses (kg), one per node: each element gives `rho V_e / 4` to each node.
    pub fn masses(&self) -> &[f64] {
        &self.masses
    }

    /// Whether `node` is fixed (`false` for out-of-range indices).
    pub fn is_fixed(&self, node: usize) -> bool {
        self.fixed.get(node).copied().unwrap_or(false)
    }

    /// Number of reduced (free) DOFs: 3 per free node.
    pub fn dof_count(&self) -> usize {
        self.dofs.dim()
    }

    /// First reduced DOF of `node` (then `+1`, `+2` for `y`, `z`), `None` for fixed nodes.
    pub fn dof_of_node(&self, node: usize) -> Option<usize> {
        self.dofs.dof_of_node(node)
    }

    /// Free nodes in reduced order: the node owning reduced DOFs `3 k..3 k + 3` is
    /// `free_nodes()[k]`.
    pub fn free_nodes(&self) -> &[usize] {
        self.dofs.free_nodes()
    }

    /// Stored entries of the lower triangle of the reduced system matrix, and of its Cholesky
    /// factor.
    pub fn matrix_nnz(&self) -> (usize, usize) {
        (
            self.system.pattern().nnz(),
            self.system.cholesky.factor_nnz(),
        )
    }

    /// Whether the factorisation uses faer's supernodal kernel.
    pub fn is_supernodal(&self) -> bool {
        self.system.cholesky.is_supernodal()
    }

    /// Current node positions (m, world frame).
    pub fn positions(&self) -> &[Vector3<f64>] {
        &self.x
    }

    /// Current node velocities (m/s, world frame).
    pub fn velocities(&self) -> &[Vector3<f64>] {
        &self.v
    }

    /// Replaces the node positions (m), fixed nodes included (they then stay at their new place).
    /// Cancels a step in progress.
    pub fn set_positions(&mut self, positions: &[Vector3<f64>]) -> Result<()> {
        check_node_vectors("positions", positions, self.x.len())?;
        self.prepared = None;
        self.x.copy_from_slice(positions);
        self.support_end.copy_from_slice(positions);
        self.step.cancel();
        Ok(())
    }

    /// Replaces the node velocities (m/s); fixed nodes' entries are ignored (kept at zero).
    /// Cancels a step in progress.
    pub fn set_velocities(&mut self, velocities: &[Vector3<f64>]) -> Result<()> {
        check_node_vectors("velocities", velocities, self.v.len())?;
        for (n, (v, new)) in self.v.iter_mut().zip(velocities).enumerate() {
            *v = if self.fixed[n] {
                Vector3::zeros()
            } else {
                *new
            };
        }
        self.step.cancel();
        Ok(())
    }

    /// Internal elastic forces (N, per node) at the current positions: co-rotational
    /// `-R K_e (R^T x - X)` summed over elements, or the linear `-K_e (x - X)` when
    /// `corotational` is false. Fixed nodes get their reaction share too.
    pub fn internal_forces(&mut self, corotational: bool) -> Result<Vec<Vector3<f64>>> {
        let mut out = vec![Vector3::zeros(); self.x.len()];
        self.internal_forces_into(corotational, &mut out)?;
        Ok(out)
    }

    /// As [`Tissue::internal_forces`], writing into `out` (one entry per node, overwritten).
    pub fn internal_forces_into(
        &mut self,
        corotational: bool,
        out: &mut [Vector3<f64>],
    ) -> Result<()> {
        if out.len() != self.x.len() {
            return Err(NeedlersError::invalid(
                "out.len()",
                out.len(),
                &format!("one entry per node ({})", self.x.len()),
            ));
        }
        self.prepared = None;
        if corotational {
            compute_rotations(
                &self.elements,
                &self.x,
                &mut self.rotations,
                &mut self.rotation_guess,
            )?;
        } else {
            self.rotations.fill(Matrix3::identity());
        }
        out.fill(Vector3::zeros());
        for (e, r) in self.elements.iter().zip(&self.rotations) {
            e.add_force(r, &self.x, 0.0, &self.v, out);
        }
        Ok(())
    }

    /// The co-rotational tangent applied to `dx` (m, per node): `out = -sum_e R_e K_e R_e^T dx_e`
    /// (N), rotations at the current positions (the `dR/dx` term dropped, as SOFA).
    pub fn tangent_product(&mut self, dx: &[Vector3<f64>], out: &mut [Vector3<f64>]) -> Result<()> {
        check_node_vectors("dx", dx, self.x.len())?;
        if out.len() != self.x.len() {
            return Err(NeedlersError::invalid(
                "out.len()",
                out.len(),
                &format!("one entry per node ({})", self.x.len()),
            ));
        }
        self.prepared = None;
        compute_rotations(
            &self.elements,
            &self.x,
            &mut self.rotations,
            &mut self.rotation_guess,
        )?;
        out.fill(Vector3::zeros());
        for (e, r) in self.elements.iter().zip(&self.rotations) {
            e.add_tangent_product(r, dx, out);
        }
        Ok(())
    }

    /// Strain energy (J) of the linear model at the current positions.
    pub fn linear_energy(&self) -> f64 {
        self.elements.iter().map(|e| e.linear_energy(&self.x)).sum()
    }

    /// Strain energy (J) of the co-rotational model at the current positions, whose negative
    /// gradient is [`Tissue::internal_forces`]`(true)`; finite for inverted elements too.
    pub fn corotational_energy(&mut self) -> Result<f64> {
        self.prepared = None;
        compute_rotations(
            &self.elements,
            &self.x,
            &mut self.rotations,
            &mut self.rotation_guess,
        )?;
        Ok(self
            .elements
            .iter()
            .zip(&self.rotations)
            .map(|(e, r)| e.corotational_energy(r, &self.x))
            .sum())
    }

    /// Inverted elements and the most compressed one at the current positions (after a committed
    /// step, from that commit's rotation pass).
    pub fn inversion(&self) -> InversionStats {
        self.prepared
            .unwrap_or_else(|| super::parallel::inversion(self.threads, &self.lanes, &self.x))
    }

    /// Lets the step's element passes (rotations, forces, inversion statistics) use up to
    /// `threads` threads (default 1), for an insertion that runs alone on a multi-core host (on
    /// busy cores it is slower: the passes wait for each other's threads). The rotations are the
    /// same; the forces differ by round-off (their summation order). A mesh of fewer than 2 048
    /// elements per thread uses fewer. The factorisation and solves stay on one thread. Errors
    /// outside 1..=64.
    pub fn set_threads(&mut self, threads: usize) -> Result<()> {
        self.threads = super::parallel::check_threads(threads)?;
        Ok(())
    }

    /// The threads the step's element passes may use ([`Tissue::set_threads`]).
    pub fn threads(&self) -> usize {
        self.threads
    }
}

/// [`compute_rotations`] for a time step: each element's warm start is its last rotation turned
/// on by the turn it made between the two steps before (`q_last q_before^-1 q_last`), so the
/// polar iteration starts a second-order distance from the answer and usually stops after one
/// update instead of two. `before` is updated to the last rotations. Only the starting point
/// changes: the iteration's fixed point and tolerance are those of [`compute_rotations`]. The
/// scalar reference of the step's pass, [`ElementLanes::step_rotations`].
#[cfg(test)]
pub(super) fn compute_step_rotations(
    first: usize,
    elements: &[TetElement],
    x: &[Vector3<f64>],
    out: &mut [Matrix3<f64>],
    guesses: &mut [nalgebra::UnitQuaternion<f64>],
    before: &mut [nalgebra::UnitQuaternion<f64>],
) -> Result<()> {
    for (g, b) in guesses.iter_mut().zip(before.iter_mut()) {
        let last = *g;
        *g = last * b.inverse() * last;
        *b = last;
    }
    compute_rotations_from(first, elements, x, out, guesses)
}

/// Polar rotations of every element at positions `x`; [`NeedlersError::Diverged`] naming the first
/// element whose positions are not finite (or overflow the decomposition).
pub(super) fn compute_rotations(
    elements: &[TetElement],
    x: &[Vector3<f64>],
    out: &mut [Matrix3<f64>],
    guesses: &mut [nalgebra::UnitQuaternion<f64>],
) -> Result<()> {
    compute_rotations_from(0, elements, x, out, guesses)
}

/// [`compute_rotations`] of a range of the mesh's elements whose first is element `first` (the
/// index errors name).
fn compute_rotations_from(
    first: usize,
    elements: &[TetElement],
    x: &[Vector3<f64>],
    out: &mut [Matrix3<f64>],
    guesses: &mut [nalgebra::UnitQuaternion<f64>],
) -> Result<()> {
    for (i, ((e, r), g)) in elements
        .iter()
        .zip(out.iter_mut())
        .zip(guesses.iter_mut())
        .enumerate()
    {
        *r = e.rotation_near(x, g).ok_or_else(|| {
            NeedlersError::Diverged(format!(
                "element {} has no finite rotation: its node positions are not finite or overflow",
                first + i
            ))
        })?;
    }
    Ok(())
}

/// [`NeedlersError::Diverged`] naming the first node of `x` with a non-finite position. Inverted
/// elements are not an error (see [`InversionStats`]).
pub(super) fn check_finite_positions(x: &[Vector3<f64>]) -> Result<()> {
    if let Some(n) = x.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(NeedlersError::Diverged(format!(
            "node {n} has a non-finite position {:?}",
            x[n].as_slice()
        )));
    }
    Ok(())
}

/// Checks a per-node vector input: length and finiteness.
pub(super) fn check_node_vectors(name: &str, values: &[Vector3<f64>], n: usize) -> Result<()> {
    if values.len() != n {
        return Err(NeedlersError::invalid(
            &format!("{name}.len()"),
            values.len(),
            &format!("one entry per node ({n})"),
        ));
    }
    if let Some(i) = values.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(NeedlersError::invalid(
            &format!("{name}[{i}]"),
            format!("{:?}", values[i].as_slice()),
            "finite values",
        ));
    }
    Ok(())
}
