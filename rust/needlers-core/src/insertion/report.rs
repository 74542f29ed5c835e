//! What one insertion step did: state, constraints, forces, residuals and stage timings.

use nalgebra::{UnitQuaternion, Vector3};

use crate::constraints::SolveMethod;

/// Wall-clock durations (s) of the stages of one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StageTimings {
    /// Element rotations, matrix assembly and right-hand sides (tissue and needle).
    pub assembly_s: f64,
    /// Numeric factorisation of the tissue's system matrix.
    pub factorization_s: f64,
    /// Unconstrained (free) motion solves: the needle's, and the tissue's forward half (its
    /// backward half is solved with the correction, in `correction_s`).
    pub free_motion_s: f64,
    /// Constraint rows and the compliance `W` (solves with the factorisations).
    pub compliance_s: f64,
    /// Constraint problem (the step's solve and, with a command, the re-solve).
    pub constraint_solve_s: f64,
    /// Sensitivities of the tip and entry point to the base translation (controlled steps).
    pub sensitivity_s: f64,
    /// Command QP (controlled steps).
    pub qp_s: f64,
    /// Corrections, commit and interaction update (puncture, coupling points).
    pub correction_s: f64,
}

impl StageTimings {
    /// Sum of all stages (s).
    pub fn total_s(&self) -> f64 {
        self.assembly_s
            + self.factorization_s
            + self.free_motion_s
            + self.compliance_s
            + self.constraint_solve_s
            + self.sensitivity_s
            + self.qp_s
            + self.correction_s
    }
}

/// Summary of one committed step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepReport {
    /// Index of the step just done (0-based).
    pub step: usize,
    /// Simulated time at the end of the step (s).
    pub time_s: f64,
    /// Tip position (m, world) at the end of the step.
    pub tip_position_m: Vector3<f64>,
    /// Tip direction (unit, world).
    pub tip_direction: Vector3<f64>,
    /// Base position (m, world).
    pub base_position_m: Vector3<f64>,
    /// Base orientation.
    pub base_orientation: UnitQuaternion<f64>,
    /// Base translation applied during the step (m).
    pub base_displacement_m: Vector3<f64>,
    /// Whether the tip is inside the tissue at the end of the step.
    pub punctured: bool,
    /// Whether the surface was punctured during this step.
    pub punctured_this_step: bool,
    /// Active tip-contact blocks (0 or 1).
    pub contact_blocks: usize,
    /// Active tip-cutting blocks (0 or 1).
    pub cutting_blocks: usize,
    /// Active shaft blocks, the entry point included.
    pub shaft_blocks: usize,
    /// Coupling points stored (active or not yet active), the entry point included.
    pub coupling_points: usize,
    /// Constraint rows solved.
    pub rows: usize,
    /// Normal force of the tip on the surface before puncture (N).
    pub contact_force_n: f64,
    /// Axial force of the tissue against the tip's advance (N; positive resists advancing).
    pub tip_axial_force_n: f64,
    /// Magnitude of the lateral force on the tip (N).
    pub tip_lateral_force_n: f64,
    /// Sum of the axial shaft forces against the advance (N; friction while inserting is positive).
    pub shaft_axial_force_n: f64,
    /// Sum of the magnitudes of the lateral shaft forces (N).
    pub shaft_lateral_force_n: f64,
    /// Vector sum of the lateral forces of every block, tip and entry included: the tissue's net
    /// sideways force on the needle (N, world; each row's `lambda` along its frame direction, the
    /// convention in which the contact row's `-z` pushes the tip out). The magnitudes above add
    /// forces that cancel along the shaft; this keeps their signs.
    pub lateral_force_n: Vector3<f64>,
    /// Largest residual of a row held exactly (m), from the constraint solve.
    pub max_bilateral_residual_m: f64,
    /// Largest lateral stretch of the needle-tissue interface at the end of the step (m; at rest
    /// `|c lambda|` over the lateral rows): how far a coupling point's mesh position sits from the needle's axis because the
    /// mesh does not resolve the tissue next to the needle's wall (see `insertion::Interface`).
    pub interface_gap_m: f64,
    /// Constraint solver method of the final solve.
    pub solve_method: Option<SolveMethod>,
    /// Gauss-Seidel sweeps of the final solve.
    pub solver_iterations: usize,
    /// Whether the tissue's step matrix was assembled and factorised this step (false: the
    /// previous factorisation was reused, see `simulation.tangent_max_rotation_rad`).
    pub tissue_refactorized: bool,
    /// Tissue elements inverted (signed volume `<= 0`) at the end of the step: the step goes on
    /// (their forces stay restoring), this reports it.
    pub tissue_inverted_elements: usize,
    /// Stage timings.
    pub timings: StageTimings,
}
