//! The insertion system: tissue, needle, robot base and the interaction state between them (its
//! configuration is `crate::scene`).

use nalgebra::{DMatrix, UnitQuaternion, Vector3};

use super::build::{build_needle, build_tissue};
use super::interface::Interface;
use super::material::MaterialPoint;
use super::point_response::PointResponses;
use super::rows::{Block, SparseRow};
use crate::constraints::{ConstraintSolver, Law, SolveReport};
use crate::error::Result;
use crate::needle::{rcm_orientation, Needle, NodalLoads};
use crate::scene::{SceneConfig, SupportMotion};
use crate::tissue::Tissue;

/// A coupling point: a tissue material point the needle passes through.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CouplingPoint {
    /// The tissue point.
    pub material: MaterialPoint,
    /// Tip path length (m, along the needle, from the entry point) when it was made.
    pub path_m: f64,
    /// Whether it is the entry point (made at puncture).
    pub entry: bool,
}

/// Interaction state carried from step to step.
#[derive(Debug, Clone, Default)]
pub(crate) struct Interaction {
    /// The tip is inside the tissue.
    pub(crate) punctured: bool,
    /// Surface point the tip presses on before puncture.
    pub(crate) contact: Option<MaterialPoint>,
    /// The tip pressed on the surface in the last step (its lateral rows are then held too).
    pub(crate) contact_pressing: bool,
    /// Material point at the tip (inside the tissue).
    pub(crate) tip_material: Option<MaterialPoint>,
    /// Coupling points in path order (entry first).
    pub(crate) couplings: Vec<CouplingPoint>,
    /// Tip path length since the entry (m): advances and retreats with the tip's axial motion.
    pub(crate) tip_path_m: f64,
}

/// Work buffers of the step in progress (reused; sized by the largest constraint set so far).
#[derive(Debug, Default)]
pub(crate) struct StepWork {
    pub(crate) begun: bool,
    pub(crate) blocks: Vec<Block>,
    pub(crate) laws: Vec<Law>,
    pub(crate) needle_rows: Vec<SparseRow>,
    /// Direction and block of each row (the tissue side of row `r` is `d_r^T E_p` at its block's
    /// material point `p`).
    pub(crate) row_dirs: Vec<Vector3<f64>>,
    pub(crate) row_blocks: Vec<usize>,
    /// `A_n^-1 H_n^T`, needle free DOFs x rows, column-major.
    pub(crate) xn: Vec<f64>,
    /// The same, row-major (the layout of the multi-column banded solve).
    pub(crate) xn_rows: Vec<f64>,
    /// The tissue's responses at the blocks' material points, and each block's slot in it.
    pub(crate) responses: PointResponses,
    pub(crate) block_slots: Vec<usize>,
    /// Free (unconstrained) end-of-step position of each block's material point (m).
    pub(crate) block_free_m: Vec<Vector3<f64>>,
    /// `G_t = H_t A_t^-1 H_t^T` (m/(N s) per unit impulse, before the `h^2`), rows x rows.
    pub(crate) gt: DMatrix<f64>,
    /// Impulse of each block on the tissue in the correction (N s).
    pub(crate) block_impulses: Vec<Vector3<f64>>,
    /// Compliance (m/N), the interface compliance included.
    pub(crate) w: DMatrix<f64>,
    /// Interface compliance of each row (m/N), on the diagonal of `w` (0 for the tip's axial row
    /// and the contact rows, which the mesh alone resolves).
    pub(crate) row_compliance: Vec<f64>,
    /// Part of each row's interface stretch at the start of the step that its end still carries
    /// (m, `r_K / (h + r_K) g_0`; 0 for the rows without a damped interface): taken out of the
    /// free violations, so the stretch at the end is `c lambda + held`.
    pub(crate) row_held_stretch: Vec<f64>,
    /// Free violations without base motion (m).
    pub(crate) delta_free: Vec<f64>,
    /// Free violations with the nominal base motion of [`Insertion::begin_step_with`] (m).
    pub(crate) delta_nominal: Vec<f64>,
    /// Needle velocity change from the nominal base motion (free DOFs).
    pub(crate) dv_nominal: Vec<f64>,
    /// The nominal base translation the step was linearised at (m).
    pub(crate) nominal_dq: Vector3<f64>,
    /// Free violations including the commanded base motion (m).
    pub(crate) delta_command: Vec<f64>,
    /// Forces of the solve with the nominal base motion (N).
    pub(crate) lambda0: Vec<f64>,
    /// Final forces (N).
    pub(crate) lambda: Vec<f64>,
    pub(crate) report0: Option<SolveReport>,
    pub(crate) needle_positions: Vec<Vector3<f64>>,
    pub(crate) needle_orientations: Vec<UnitQuaternion<f64>>,
    pub(crate) needle_scratch: Vec<f64>,
    pub(crate) tissue_scratch: Vec<f64>,
    pub(crate) timings: super::report::StageTimings,
    /// The fixed faces' positions at the end of the step (m, per node), under `[tissue.motion]`.
    pub(crate) support_targets: Vec<Vector3<f64>>,
}

/// Tissue, needle, robot base and their constraint-based interaction, stepped in time.
///
/// A step is taken either at once ([`Insertion::step`], a given base translation) or in two
/// phases for control: [`Insertion::begin_step_with`] (free motion, constraints, compliance and the
/// constraint solve with the base held), then [`Insertion::sensitivities`] and
/// [`Insertion::finish_step`] with the chosen base translation. The base orientation always
/// follows the remote centre of motion (the entry point, the origin).
pub struct Insertion {
    pub(crate) config: SceneConfig,
    pub(crate) tissue: Tissue,
    pub(crate) needle: Needle,
    pub(crate) solver: ConstraintSolver,
    pub(crate) interface: Interface,
    pub(crate) rcm_m: Vector3<f64>,
    pub(crate) interaction: Interaction,
    pub(crate) work: StepWork,
    pub(crate) tissue_loads: Vec<Vector3<f64>>,
    pub(crate) needle_loads: NodalLoads,
    pub(crate) step_index: usize,
    pub(crate) time_s: f64,
    /// `[tissue.motion]`, evaluated (a recording read once, here).
    pub(crate) support_motion: Option<SupportMotion>,
    /// Height of the foam's top face at rest (m, world `z`; `z` points down into the foam): the
    /// robot holds the needle from above it.
    pub(crate) foam_top_z_m: f64,
}

impl std::fmt::Debug for Insertion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Insertion")
            .field("step", &self.step_index)
            .field("tissue_dofs", &self.tissue.dof_count())
            .field("needle_dofs", &self.needle.free_dofs())
            .field("punctured", &self.interaction.punctured)
            .field("coupling_points", &self.interaction.couplings.len())
            .finish()
    }
}

impl Insertion {
    /// Builds the scene of a validated configuration: meshed foam with its fixed faces, a straight
    /// needle along `+z` whose tip is `simulation.tip_start_height_m` above the entry point.
    pub fn new(config: SceneConfig) -> Result<Self> {
        config.validate()?;
        let tissue = build_tissue(&config)?;
        let needle = build_needle(&config)?;
        let g = Vector3::from(config.simulation.gravity_m_s2);
        let tissue_loads = tissue.masses().iter().map(|&m| g * m).collect();
        let mut needle_loads = NodalLoads::zeros(needle.node_count());
        let node_mass = config.needle.density_kg_m3
            * needle.section().area_m2
            * needle.params().element_length_m();
        for (i, f) in needle_loads.forces.iter_mut().enumerate() {
            let share = if i == 0 || i + 1 == needle.node_count() {
                0.5
            } else {
                1.0
            };
            *f = g * (share * node_mass);
        }
        let solver = ConstraintSolver::new(config.solver_settings())?;
        let interface = Interface::new(
            config.tissue.young_pa,
            config.tissue.poisson,
            config.needle.radius_m,
        )?;
        let smallest = (0..tissue.mesh().tet_count())
            .filter_map(|e| tissue.mesh().tet_volume(e))
            .map(|v| (6.0 * v).cbrt())
            .fold(f64::INFINITY, f64::min);
        interface.check_mesh(smallest)?;
        let support_motion = config
            .tissue
            .motion
            .as_ref()
            .map(|m| m.support_motion())
            .transpose()?;
        let foam_top_z_m = tissue.mesh().bounding_box().0.z;
        Ok(Self {
            config,
            tissue,
            needle,
            solver,
            interface,
            rcm_m: Vector3::zeros(),
            interaction: Interaction::default(),
            work: StepWork::default(),
            tissue_loads,
            needle_loads,
            step_index: 0,
            time_s: 0.0,
            support_motion,
            foam_top_z_m,
        })
    }

    /// Whether the tissue's responses at the constraint points are kept from step to step while
    /// its factorisation is (the default; `point_response`), or solved again for every point at
    /// every step, the reference the kept path is tested and benchmarked against. Both give the
    /// same steps up to round-off.
    pub fn set_keep_point_responses(&mut self, keep: bool) {
        self.work.responses.solve_every_step = !keep;
    }

    /// Sets the precision the tissue's step factor is stored in (default: the one its tangent
    /// policy chose, [`Tissue::set_tangent_refresh`]).
    pub fn set_factor_precision(&mut self, precision: crate::sparse::FactorPrecision) {
        self.tissue.set_factor_precision(precision);
    }

    /// Lets the tissue's per-step element passes use up to `threads` threads (default 1; see
    /// [`Tissue::set_threads`]): for an insertion that runs alone on a multi-core host. Errors
    /// outside 1..=64.
    pub fn set_threads(&mut self, threads: usize) -> Result<()> {
        self.tissue.set_threads(threads)
    }

    /// The configuration the scene was built from.
    pub fn config(&self) -> &SceneConfig {
        &self.config
    }

    /// The tissue.
    pub fn tissue(&self) -> &Tissue {
        &self.tissue
    }

    /// The needle.
    pub fn needle(&self) -> &Needle {
        &self.needle
    }

    /// The remote centre of motion (m, world): the entry point.
    pub fn rcm_m(&self) -> Vector3<f64> {
        self.rcm_m
    }

    /// Time step (s).
    pub fn dt_s(&self) -> f64 {
        self.config.simulation.dt_s
    }

    /// Largest base translation per step and axis (m).
    pub fn step_limit_m(&self) -> f64 {
        self.config.step_limit_m()
    }

    /// Steps taken.
    pub fn step_index(&self) -> usize {
        self.step_index
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Whether the tip is inside the tissue.
    pub fn punctured(&self) -> bool {
        self.interaction.punctured
    }

    /// Coupling points in path order (entry point first).
    pub fn coupling_points(&self) -> &[CouplingPoint] {
        &self.interaction.couplings
    }

    /// Tip path length since the entry point (m).
    pub fn tip_path_m(&self) -> f64 {
        self.interaction.tip_path_m
    }

    /// Base (effector) position (m, world).
    pub fn base_position_m(&self) -> Vector3<f64> {
        self.needle.positions()[0]
    }

    /// Tip position (m, world).
    pub fn tip_position_m(&self) -> Vector3<f64> {
        self.needle.tip_position()
    }

    /// Tissue position of the entry point (m, world), once punctured.
    pub fn entry_point_m(&self) -> Option<Vector3<f64>> {
        let c = self.interaction.couplings.first().filter(|c| c.entry)?;
        Some(
            c.material
                .position(self.tissue.mesh().tets(), self.tissue.positions()),
        )
    }

    /// Rest position of the entry point (m, world), once punctured.
    pub fn entry_rest_point_m(&self) -> Option<Vector3<f64>> {
        let c = self.interaction.couplings.first().filter(|c| c.entry)?;
        Some(
            c.material
                .position(self.tissue.mesh().tets(), self.tissue.mesh().nodes()),
        )
    }

    /// Places the straight needle at rest along `direction` (unit after normalising, pointing
    /// into the tissue, `z > 0`) through the entry point, its tip `simulation.tip_start_height_m`
    /// before the entry point: the robot aligns the needle with the planned path before
    /// inserting. Only before the first step.
    pub fn align_needle(&mut self, direction: &Vector3<f64>) -> Result<()> {
        if self.step_index != 0 {
            return Err(crate::error::NeedlersError::invalid(
                "align_needle",
                format!("a call at step {}", self.step_index),
                "a call before the first step (reset() starts over)",
            ));
        }
        let norm = direction.norm();
        if !(norm.is_finite() && norm > 0.0 && direction.z > 0.2 * norm) {
            return Err(crate::error::NeedlersError::invalid(
                "direction",
                format!("({}, {}, {})", direction.x, direction.y, direction.z),
                "a finite direction into the tissue within 78 degrees of +z",
            ));
        }
        let d = direction / norm;
        let n = &self.config.needle;
        let base = self.rcm_m - d * (n.length_m + self.config.simulation.tip_start_height_m);
        let q = rcm_orientation(&base, &self.rcm_m)?;
        let le = n.length_m / n.elements as f64;
        for i in 0..self.needle.node_count() {
            self.needle
                .set_node_pose(i, base + d * (i as f64 * le), q)?;
        }
        self.needle.zero_velocities();
        Ok(())
    }

    /// Total force (N, world) the constraints of the last step applied to the tissue.
    pub fn constraint_force_on_tissue_n(&self) -> Vector3<f64> {
        let mut total = Vector3::zeros();
        let mut r = 0;
        for b in &self.work.blocks {
            for k in 0..b.law.rows() {
                // The needle receives +n lambda, the tissue -n lambda.
                total -= b.frame[k] * self.work.lambda.get(r + k).copied().unwrap_or(0.0);
            }
            r += b.law.rows();
        }
        total
    }

    /// Co-rotational internal forces of the tissue at its current state (N, per node); at the
    /// fixed nodes they are what the supports must resist.
    pub fn tissue_internal_forces(&mut self) -> Result<Vec<Vector3<f64>>> {
        self.tissue.internal_forces(true)
    }

    /// Internal elastic forces of the needle at its current state, `6 * (elements + 1)` values:
    /// per node the force (N) then moment (N m), world frame, base first (see
    /// [`Needle::internal_forces`]).
    pub fn needle_internal_forces(&mut self) -> Result<Vec<f64>> {
        Ok(self.needle.internal_forces()?.to_vec())
    }

    /// Base orientation for a base at `base_m` under the remote centre of motion.
    pub fn rcm_orientation_for(&self, base_m: &Vector3<f64>) -> Result<UnitQuaternion<f64>> {
        rcm_orientation(base_m, &self.rcm_m)
    }
}
