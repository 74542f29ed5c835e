//! The needle: state (node positions, orientations, velocities), construction, base pose and
//! assembly of internal forces, tangent stiffness and mass.

use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

use super::banded::BandedSym;
use super::element::{element_kinematics, BeamStiffness};
use super::params::{NeedleParams, Section};
use super::rotation::{check_finite_vector, check_unit_quaternion};
use crate::error::{NeedlersError, Result};

/// Half-bandwidth of the free system: an element couples 12 consecutive DOF.
pub(crate) const HALF_BANDWIDTH: usize = 11;

/// Which tangent stiffness an assembly builds alongside the internal forces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Tangent {
    /// Forces only.
    None,
    /// Material part `B^T k_r B` (symmetric positive definite; used by the dynamics).
    Material,
    /// Material plus the symmetric part of the geometric stiffness: the Hessian of the strain
    /// energy in exponential coordinates (used by the static solve; may be indefinite).
    Consistent,
}

/// Co-rotational Timoshenko needle clamped to a robot-driven base.
///
/// Node 0 is the base (pose prescribed on all 6 DOF by [`Needle::set_base_pose`]); the tip is the
/// last node. At rest the needle is straight along the base's `+z` axis. Generalised velocities
/// are per free node `(v, omega)`: linear velocity (m/s) and spatial angular velocity (rad/s),
/// both in the world frame; free DOF `6 (i - 1) .. 6 i` belong to node `i >= 1`.
#[derive(Debug, Clone)]
pub struct Needle {
    pub(crate) params: NeedleParams,
    pub(crate) section: Section,
    pub(crate) stiffness: BeamStiffness,
    pub(crate) positions: Vec<Vector3<f64>>,
    pub(crate) orientations: Vec<UnitQuaternion<f64>>,
    pub(crate) velocities: Vec<f64>,
    pub(crate) node_mass: Vec<f64>,
    pub(crate) node_inertia: Vec<Vector3<f64>>,
    pub(crate) forces: Vec<f64>,
    pub(crate) stiff: BandedSym,
    pub(crate) system: BandedSym,
    pub(crate) step: super::dynamics::StepBuffers,
    /// Base velocity (m/s, then rad/s, world) of the current step, set by [`Needle::set_base_motion`].
    pub(crate) base_velocity: SVector<f64, 6>,
    /// Stiffness block coupling node 1 to the base (`S_fb`, 6x6) from the last tangent assembly.
    pub(crate) base_coupling: SMatrix<f64, 6, 6>,
}

impl Needle {
    /// Straight needle at rest with its base at the origin and orientation identity.
    pub fn new(params: NeedleParams) -> Result<Self> {
        params.validate()?;
        let section = params.section()?;
        let le = params.element_length_m();
        let stiffness = BeamStiffness::new(&params, &section, le);
        let nodes = params.elements + 1;
        let nfree = 6 * params.elements;
        // Lumped mass: half of each element to each end node; rotary inertia rho I per unit length
        // about the transverse axes and rho J about the axis (node frame: beam axis = z).
        let rho = params.density_kg_m3;
        let mut node_mass = vec![0.0; nodes];
        let mut node_inertia = vec![Vector3::zeros(); nodes];
        for e in 0..params.elements {
            for n in [e, e + 1] {
                node_mass[n] += 0.5 * rho * section.area_m2 * le;
                node_inertia[n] += 0.5
                    * rho
                    * le
                    * Vector3::new(section.inertia_m4, section.inertia_m4, section.polar_m4);
            }
        }
        Ok(Self {
            params,
            section,
            stiffness,
            positions: (0..nodes)
                .map(|i| Vector3::new(0.0, 0.0, i as f64 * le))
                .collect(),
            orientations: vec![UnitQuaternion::identity(); nodes],
            velocities: vec![0.0; nfree],
            node_mass,
            node_inertia,
            forces: vec![0.0; 6 * nodes],
            stiff: BandedSym::zeros(nfree, HALF_BANDWIDTH),
            system: BandedSym::zeros(nfree, HALF_BANDWIDTH),
            step: super::dynamics::StepBuffers::new(nfree),
            base_velocity: SVector::zeros(),
            base_coupling: SMatrix::zeros(),
        })
    }

    /// Parameters the needle was built with.
    pub fn params(&self) -> &NeedleParams {
        &self.params
    }

    /// Cross-section properties.
    pub fn section(&self) -> &Section {
        &self.section
    }

    /// Element stiffness (identical for every element).
    pub fn element_stiffness(&self) -> &BeamStiffness {
        &self.stiffness
    }

    /// Number of nodes, `elements + 1`.
    pub fn node_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of free DOF, `6 * elements` (the base is eliminated).
    pub fn free_dofs(&self) -> usize {
        self.velocities.len()
    }

    /// Offset of node `node`'s 6 DOF in free-DOF vectors, `None` for the base.
    pub fn free_dof_offset(&self, node: usize) -> Option<usize> {
        (node >= 1 && node < self.node_count()).then(|| 6 * (node - 1))
    }

    /// Node positions (m, world), base first.
    pub fn positions(&self) -> &[Vector3<f64>] {
        &self.positions
    }

    /// Node orientations (material frame to world), base first.
    pub fn orientations(&self) -> &[UnitQuaternion<f64>] {
        &self.orientations
    }

    /// Free-node generalised velocities `(v, omega)` per node (m/s, rad/s; world), `6 * elements`.
    pub fn velocities(&self) -> &[f64] {
        &self.velocities
    }

    /// Prescribe the base pose: position (m, world) and orientation (rest axis `+z` maps to the
    /// shaft direction). Takes effect at the next assembly (static solve or step).
    pub fn set_base_pose(
        &mut self,
        position: Vector3<f64>,
        orientation: UnitQuaternion<f64>,
    ) -> Result<()> {
        check_finite_vector("base_position", &position)?;
        check_unit_quaternion("base_orientation", &orientation)?;
        self.positions[0] = position;
        self.orientations[0] = orientation;
        self.base_velocity = SVector::zeros();
        Ok(())
    }

    /// Move the base to a new pose over a step of `dt` (s): as [`Needle::set_base_pose`], and the
    /// base velocity implied by the move enters the next step's damping, so a rigid motion of
    /// the whole needle is not damped (Rayleigh damping acts on deformation rates only).
    pub fn set_base_motion(
        &mut self,
        position: Vector3<f64>,
        orientation: UnitQuaternion<f64>,
        dt: f64,
    ) -> Result<()> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(NeedlersError::invalid("dt", dt, "finite value > 0 s"));
        }
        let (old_x, old_q) = (self.positions[0], self.orientations[0]);
        self.set_base_pose(position, orientation)?;
        let linear = (position - old_x) / dt;
        let angular = (orientation * old_q.inverse()).scaled_axis() / dt;
        self.base_velocity =
            SVector::<f64, 6>::from_iterator(linear.iter().chain(angular.iter()).copied());
        Ok(())
    }

    /// Base velocity (m/s, then rad/s, world) used by the next step.
    pub fn base_velocity(&self) -> SVector<f64, 6> {
        self.base_velocity
    }

    /// Overwrite the pose of node `node` (the base too). Meant for tests, restarts and coupling.
    pub fn set_node_pose(
        &mut self,
        node: usize,
        position: Vector3<f64>,
        orientation: UnitQuaternion<f64>,
    ) -> Result<()> {
        if node >= self.node_count() {
            return Err(NeedlersError::invalid(
                "node",
                node,
                &format!("node index < {}", self.node_count()),
            ));
        }
        check_finite_vector("position", &position)?;
        check_unit_quaternion("orientation", &orientation)?;
        self.positions[node] = position;
        self.orientations[node] = orientation;
        Ok(())
    }

    /// Set every free-node velocity to zero.
    pub fn zero_velocities(&mut self) {
        self.velocities.iter_mut().for_each(|v| *v = 0.0);
    }

    /// Internal elastic forces at the current state, `6 * (elements + 1)` values: per node the
    /// force (N) then moment (N m), world frame, base first (the base entry is minus the reaction).
    pub fn internal_forces(&mut self) -> Result<&[f64]> {
        self.assemble(Tangent::None)?;
        Ok(&self.forces)
    }

    /// Total strain energy (J) at the current state.
    pub fn strain_energy(&self) -> Result<f64> {
        let mut e = 0.0;
        for i in 0..self.params.elements {
            let kin = self.kinematics(i)?;
            e += self.stiffness.energy(&kin);
        }
        Ok(e)
    }

    /// Tangent stiffness `S = -df/dq` on the free DOF at the current state (banded, symmetric
    /// positive definite; material part of the co-rotational tangent).
    pub fn stiffness_matrix(&mut self) -> Result<&BandedSym> {
        self.assemble(Tangent::Material)?;
        Ok(&self.stiff)
    }

    /// Consistent tangent on the free DOF at the current state: the material part plus the
    /// symmetric part of the geometric stiffness (banded, symmetric; indefinite when the
    /// compressive stress is high enough). It equals `-df/dq` up to the skew part `[m_i]x / 2`
    /// of each node's internal moment `m_i` (N m) in its rotation block, which vanishes at an
    /// equilibrium without applied moments.
    pub fn consistent_stiffness_matrix(&mut self) -> Result<&BandedSym> {
        self.assemble(Tangent::Consistent)?;
        Ok(&self.stiff)
    }

    pub(crate) fn kinematics(&self, e: usize) -> Result<super::element::ElementKinematics> {
        element_kinematics(
            e,
            &self.positions[e],
            &self.positions[e + 1],
            &self.orientations[e],
            &self.orientations[e + 1],
            self.stiffness.rest_length_m,
        )
    }

    /// Assemble the internal forces into `self.forces` and the free stiffness `tangent` asks for.
    pub(crate) fn assemble(&mut self, kind: Tangent) -> Result<()> {
        let tangent = kind != Tangent::None;
        self.forces.iter_mut().for_each(|v| *v = 0.0);
        if tangent {
            self.stiff.fill_zero();
        }
        let mut fe = SVector::<f64, 12>::zeros();
        let mut ke = SMatrix::<f64, 12, 12>::zeros();
        for e in 0..self.params.elements {
            let kin = self.kinematics(e)?;
            self.stiffness
                .force_and_stiffness(&kin, &mut fe, tangent.then_some(&mut ke));
            if kind == Tangent::Consistent {
                let g = self.stiffness.geometric_stiffness(&kin);
                ke += 0.5 * (g + g.transpose());
            }
            let base = 6 * e;
            for i in 0..12 {
                self.forces[base + i] += fe[i];
            }
            if tangent {
                for i in 0..12 {
                    if e == 0 && i >= 6 {
                        for j in 0..6 {
                            self.base_coupling[(i - 6, j)] = ke[(i, j)];
                        }
                    }
                    for j in 0..=i {
                        // Global DOF base+i, base+j; free index drops the base node's 6.
                        if base + j >= 6 {
                            self.stiff.add(base + i - 6, base + j - 6, ke[(i, j)])?;
                        }
                    }
                }
            }
        }
        if self.forces.iter().any(|v| !v.is_finite()) {
            return Err(NeedlersError::Diverged(
                "non-finite internal force in the needle".into(),
            ));
        }
        Ok(())
    }

    /// World rotary inertia tensor (kg m^2) of node `n`: `R D R^T` with `D` its principal inertia.
    pub(crate) fn world_inertia(&self, n: usize) -> Matrix3<f64> {
        let r = self.orientations[n].to_rotation_matrix().into_inner();
        r * Matrix3::from_diagonal(&self.node_inertia[n]) * r.transpose()
    }

    /// Apply a free-DOF increment `dq` (6 per free node: dx (m), spatial rotation vector (rad)).
    pub(crate) fn apply_increment(&mut self, dq: &[f64], scale: f64) {
        for n in 1..self.node_count() {
            let o = 6 * (n - 1);
            let dx = Vector3::new(dq[o], dq[o + 1], dq[o + 2]) * scale;
            let dw = Vector3::new(dq[o + 3], dq[o + 4], dq[o + 5]) * scale;
            self.positions[n] += dx;
            let mut q = UnitQuaternion::from_scaled_axis(dw) * self.orientations[n];
            // Keep |q| = 1 to machine precision over many steps.
            q.renormalize();
            self.orientations[n] = q;
        }
    }
}
