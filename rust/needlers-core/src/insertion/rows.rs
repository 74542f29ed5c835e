//! Constraint blocks and their sparse Jacobian rows on the needle's free DOFs (the tissue side of a
//! row is its direction at the block's material point, see `point_response`).

use nalgebra::{SMatrix, Vector3};

use super::material::MaterialPoint;
use crate::constraints::Law;

/// What a block of constraint rows models.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BlockKind {
    /// Unilateral contact of the tip with the top surface before puncture (1 row).
    TipContact,
    /// Cutting at the tip: axial row held up to the cutting force, lateral rows bilateral.
    TipCutting,
    /// The coupling point made at puncture (the entry point): friction axially, lateral held.
    Entry,
    /// A shaft coupling point: friction axially, lateral held.
    Shaft,
}

/// One block: a needle centreline point (element, local coordinate) tied to a tissue material
/// point along the rows of `frame` (`frame[0]` is the normal or axial direction).
#[derive(Debug, Clone, Copy)]
pub struct Block {
    /// What it models.
    pub kind: BlockKind,
    /// Its law (1 or 3 rows).
    pub law: Law,
    /// Needle element of the needle point.
    pub element: usize,
    /// Local coordinate of the needle point in `[0, 1]`.
    pub s: f64,
    /// The tissue point.
    pub material: MaterialPoint,
    /// Row directions (unit, world).
    pub frame: [Vector3<f64>; 3],
    /// Tip path length (m, from the entry point) of the needle point.
    pub path_m: f64,
    /// Length of needle (m) the block stands for: its share of the inserted length, split at the
    /// midpoints between neighbouring blocks (0 before puncture).
    pub length_m: f64,
}

/// Up to 12 non-zeros of one Jacobian row.
#[derive(Debug, Clone, Copy)]
pub struct SparseRow {
    len: usize,
    index: [usize; 12],
    value: [f64; 12],
}

impl SparseRow {
    /// An empty row.
    pub const fn new() -> Self {
        Self {
            len: 0,
            index: [0; 12],
            value: [0.0; 12],
        }
    }

    fn push(&mut self, index: usize, value: f64) {
        self.index[self.len] = index;
        self.value[self.len] = value;
        self.len += 1;
    }

    /// `(index, value)` pairs.
    pub fn entries(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.index[..self.len]
            .iter()
            .copied()
            .zip(self.value[..self.len].iter().copied())
    }

    /// Row times a column-major matrix column `column` of height `height`.
    pub fn dot_column(&self, matrix: &[f64], height: usize, column: usize) -> f64 {
        let col = &matrix[column * height..(column + 1) * height];
        self.entries().map(|(i, v)| v * col[i]).sum()
    }
}

impl Default for SparseRow {
    fn default() -> Self {
        Self::new()
    }
}

/// Needle row `dir^T J` on the free DOFs (6 per node after the base; the base node is
/// prescribed and drops out). `jacobian` maps `(v_a, omega_a, v_b, omega_b)` of element
/// `element` to the point's velocity.
pub fn needle_row(element: usize, jacobian: &SMatrix<f64, 3, 12>, dir: &Vector3<f64>) -> SparseRow {
    let mut row = SparseRow::new();
    let g = dir.transpose() * jacobian;
    for (local, node) in [element, element + 1].into_iter().enumerate() {
        if node == 0 {
            continue;
        }
        for k in 0..6 {
            row.push(6 * (node - 1) + k, g[6 * local + k]);
        }
    }
    row
}
