//! The reduced global system: DOF numbering of the free nodes, the sparse pattern with each
//! element's slot map (computed once), assembly of `c_M M + c_K sum R K_e R^T`, Dirichlet
//! projection and the reused Cholesky factorisation.

use nalgebra::Matrix3;

use super::element::TetElement;
use crate::error::Result;
use crate::sparse::{nested_dissection, BlockPattern, FactorKind, FactorOrdering, SparseCholesky};

/// Marks a block of an element that is not stored (fixed node, or upper triangle).
const NO_SLOT: usize = usize::MAX;

/// Free-node DOF numbering: free node `k` (in increasing node order) owns reduced DOFs
/// `3 k .. 3 k + 3`; fixed nodes own none.
#[derive(Debug, Clone)]
pub struct DofMap {
    reduced_of_node: Vec<Option<usize>>,
    free_nodes: Vec<usize>,
}

impl DofMap {
    /// Numbers the nodes with `fixed[n] == false`.
    pub fn new(fixed: &[bool]) -> DofMap {
        let mut reduced_of_node = vec![None; fixed.len()];
        let mut free_nodes = Vec::new();
        for (n, &is_fixed) in fixed.iter().enumerate() {
            if !is_fixed {
                reduced_of_node[n] = Some(free_nodes.len());
                free_nodes.push(n);
            }
        }
        DofMap {
            reduced_of_node,
            free_nodes,
        }
    }

    /// First reduced DOF (`x`; then `y`, `z`) of `node`, or `None` for a fixed or unknown node.
    pub fn dof_of_node(&self, node: usize) -> Option<usize> {
        self.reduced_of_node
            .get(node)
            .copied()
            .flatten()
            .map(|k| 3 * k)
    }

    /// Free nodes in reduced order.
    pub fn free_nodes(&self) -> &[usize] {
        &self.free_nodes
    }

    /// Number of reduced DOFs (`3 x` free nodes).
    pub fn dim(&self) -> usize {
        3 * self.free_nodes.len()
    }
}

/// Assembled values of the reduced system matrix and its factorisation.
#[derive(Debug)]
pub struct ReducedSystem {
    pattern: BlockPattern,
    /// Per element and node pair `(a, b)`: the slot of the first stored entry of each of the
    /// block's three columns, or [`NO_SLOT`].
    block_slots: Vec<[[[usize; 3]; 4]; 4]>,
    /// Slot of each reduced DOF's diagonal entry.
    diag_slots: Vec<usize>,
    /// Reduced DOF of each row/column of the stored matrix when it is stored permuted (nested
    /// dissection), `None` when rows are the reduced DOFs.
    dof_of_index: Option<Vec<usize>>,
    /// Lower-triangle values, in pattern order (of the permuted matrix `P A P^T` when
    /// `dof_of_index` is set).
    pub values: Vec<f64>,
    pub cholesky: SparseCholesky,
}

impl ReducedSystem {
    /// Computes the pattern, slot maps and symbolic factorisation for `elements` over `dofs`, with
    /// the fill-reducing `ordering`. Nested dissection (from the elements' rest coordinates)
    /// renumbers the free nodes before the pattern is built, so the matrix is assembled already
    /// permuted and the factorisation does not permute it each step; AMD is left to faer.
    pub fn new(
        elements: &[TetElement],
        dofs: &DofMap,
        kind: FactorKind,
        ordering: FactorOrdering,
    ) -> Result<ReducedSystem> {
        let reduced = |n: usize| dofs.dof_of_node(n).map(|d| d / 3);
        let groups: Vec<Vec<usize>> = elements
            .iter()
            .map(|e| e.nodes.iter().filter_map(|&n| reduced(n)).collect())
            .collect();
        let free = dofs.free_nodes().len();
        let node_order = match ordering {
            FactorOrdering::Amd => None,
            FactorOrdering::NestedDissection => {
                Some(node_dissection_order(elements, dofs, &groups))
            }
        };
        // Block index of each reduced node in the stored (possibly permuted) matrix.
        let mut position: Vec<usize> = (0..free).collect();
        if let Some(order) = &node_order {
            for (k, &node) in order.iter().enumerate() {
                position[node] = k;
            }
        }
        let block = |n: usize| reduced(n).map(|k| position[k]);
        let permuted_groups: Vec<Vec<usize>> = groups
            .iter()
            .map(|g| g.iter().map(|&k| position[k]).collect())
            .collect();
        let pattern = BlockPattern::from_groups(free, permuted_groups.iter().map(Vec::as_slice));
        let mut block_slots = Vec::with_capacity(elements.len());
        for e in elements {
            let mut slots = [[[NO_SLOT; 3]; 4]; 4];
            for a in 0..4 {
                for b in 0..4 {
                    let (Some(ra), Some(rb)) = (block(e.nodes[a]), block(e.nodes[b])) else {
                        continue;
                    };
                    if ra < rb {
                        continue;
                    }
                    for c in 0..3 {
                        let row = 3 * ra + if a == b { c } else { 0 };
                        slots[a][b][c] = pattern.slot(row, 3 * rb + c).unwrap_or(NO_SLOT);
                    }
                }
            }
            block_slots.push(slots);
        }
        let diag_slots = (0..pattern.dim())
            .map(|d| {
                let i = 3 * position[d / 3] + d % 3;
                pattern.slot(i, i).unwrap_or(NO_SLOT)
            })
            .collect();
        let dof_of_index: Option<Vec<usize>> = node_order.map(|order| {
            order
                .iter()
                .flat_map(|&k| [3 * k, 3 * k + 1, 3 * k + 2])
                .collect()
        });
        let cholesky = match &dof_of_index {
            Some(fwd) => SparseCholesky::with_permuted_pattern(&pattern, kind, fwd)?,
            None => SparseCholesky::new(&pattern, kind)?,
        };
        Ok(ReducedSystem {
            values: vec![0.0; pattern.nnz()],
            pattern,
            block_slots,
            diag_slots,
            dof_of_index,
            cholesky,
        })
    }

    /// The lower-triangular pattern (of the stored, possibly permuted, matrix).
    pub fn pattern(&self) -> &BlockPattern {
        &self.pattern
    }

    /// Writes `c_m M + c_k sum_e R_e K_e R_e^T` into `values` (no allocation). `masses` are the
    /// lumped node masses (kg, per global node), `rotations` one per element.
    pub fn assemble(
        &mut self,
        elements: &[TetElement],
        rotations: &[Matrix3<f64>],
        dofs: &DofMap,
        masses: &[f64],
        c_m: f64,
        c_k: f64,
    ) {
        self.values.fill(0.0);
        for ((e, r), slots) in elements.iter().zip(rotations).zip(&self.block_slots) {
            let g = e.rotated_gradients(r);
            for a in 0..4 {
                for b in 0..4 {
                    if slots[a][b][0] == NO_SLOT {
                        continue;
                    }
                    let block = e.rotated_stiffness_block(&g, a, b, c_k);
                    for c in 0..3 {
                        let r0 = if a == b { c } else { 0 };
                        let s = slots[a][b][c];
                        for row in r0..3 {
                            self.values[s + row - r0] += block[(row, c)];
                        }
                    }
                }
            }
        }
        if c_m != 0.0 {
            for (k, &n) in dofs.free_nodes().iter().enumerate() {
                for c in 0..3 {
                    self.values[self.diag_slots[3 * k + c]] += c_m * masses[n];
                }
            }
        }
    }

    /// Imposes `x_d = value_d` on the reduced DOFs with `mask[d]` set, keeping the pattern: the
    /// known columns move to the right-hand side, rows and columns are zeroed and the diagonal
    /// keeps its value `a_dd` with `rhs_d = a_dd value_d`, so the solution has exactly `value_d`.
    pub fn apply_dirichlet(&mut self, mask: &[bool], value: &[f64], rhs: &mut [f64]) {
        let (col_ptr, row_idx) = (self.pattern.col_ptr(), self.pattern.row_idx());
        let dof = |i: usize| self.dof_of_index.as_ref().map_or(i, |f| f[i]);
        for jj in 0..self.pattern.dim() {
            let j = dof(jj);
            for s in col_ptr[jj]..col_ptr[jj + 1] {
                let i = dof(row_idx[s]);
                if i == j || !(mask[i] || mask[j]) {
                    continue;
                }
                let a = self.values[s];
                if mask[j] && !mask[i] {
                    rhs[i] -= a * value[j];
                }
                if mask[i] && !mask[j] {
                    rhs[j] -= a * value[i];
                }
                self.values[s] = 0.0;
            }
        }
        for d in 0..self.pattern.dim() {
            if mask[d] {
                rhs[d] = self.values[self.diag_slots[d]] * value[d];
            }
        }
    }
}

/// Elimination order of the free nodes (reduced node indices) from a nested dissection (rest
/// coordinates, element adjacency).
fn node_dissection_order(
    elements: &[TetElement],
    dofs: &DofMap,
    groups: &[Vec<usize>],
) -> Vec<usize> {
    let n = dofs.free_nodes().len();
    let mut coords = vec![nalgebra::Vector3::zeros(); n];
    for e in elements {
        for (k, &node) in e.nodes.iter().enumerate() {
            if let Some(d) = dofs.dof_of_node(node) {
                coords[d / 3] = e.rest[k];
            }
        }
    }
    let mut neighbours = vec![Vec::new(); n];
    for g in groups {
        for &a in g {
            neighbours[a].extend(g.iter().copied().filter(|&b| b != a));
        }
    }
    for list in &mut neighbours {
        list.sort_unstable();
        list.dedup();
    }
    nested_dissection(&coords, &neighbours)
}
