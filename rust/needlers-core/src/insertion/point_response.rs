//! The tissue's response at the constraint points, kept while its factorisation is.
//!
//! A block's tissue rows are `d^T E_p`, where `E_p` (3 x n) maps the reduced DOFs to the
//! displacement of the block's material point `p` (its barycentric weights on the free nodes of
//! its tetrahedron) and the direction `d` follows the needle from step to step. The point is
//! fixed in the material, so with `A = P^T L L^T P`
//!
//! ```text
//! Y_p = L^-1 P E_p^T   (n x 3)        G_pq = Y_p^T Y_q = E_p A^-1 E_q^T   (3 x 3)
//! ```
//!
//! depend only on the points and the factorisation, and a row pair's compliance is
//! `d_r^T G_pq d_c`. The factorisation is kept on most steps (`simulation.tangent_max_rotation_rad`),
//! so a step solves only for the points it has not met since the last factorisation: the tip's
//! (it moves through the material) and each new coupling point. Storing `Y_p` rather than the
//! rows' `Y` also serves the free motion and the correction: the point's free increment is
//! `E_p A^-1 b = Y_p^T L^-1 P b`, and `A^-1 H^T lambda = P^T L^-T sum_p Y_p f_p` with the point's
//! force `f_p = sum_r d_r lambda_r`, so the step needs one forward and one backward solve
//! (`Tissue::free_motion_forward`).
//!
//! A point that moves through the material, the tip's, is new at every step. Its displacement map
//! is its weights on its tetrahedron's nodes, `E_p = sum_i w_i E_i` (`E_i` node `i`'s three unit
//! rows), so `Y_p = sum_i w_i Y_i` and `G_pq = sum_i w_i G_iq`: the responses of the tetrahedron's
//! free nodes, solved once while the tip stays in it, give the tip's at every step without a solve
//! (and those of a new coupling point made where the tip is). Equal up to round-off to solving the
//! point itself.

use nalgebra::{Matrix3, Vector3};

use super::material::MaterialPoint;
use crate::error::Result;
use crate::tissue::Tissue;

/// What a slot holds the response of.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Key {
    /// A material point (`E_p`: its weights on its tetrahedron's free nodes).
    Point(MaterialPoint),
    /// A free node's unit displacement rows, reduced DOFs `dof..dof + 3`: what a moving point's
    /// responses are combined from.
    Node { dof: usize },
}

/// A stored response.
#[derive(Debug, Clone, Copy)]
struct Slot {
    key: Key,
    /// Holds the response of `key` for the current factorisation.
    live: bool,
    /// Asked for in the current update.
    used: bool,
    /// Allocated in the current update, to be combined from its nodes' responses (not valid yet).
    pending: bool,
}

/// `Y_p` and `G_pq` of the points of the last steps, for one tissue's current factorisation.
#[derive(Debug, Default)]
pub(crate) struct PointResponses {
    /// Solve for every point at every update (the reference path, for tests and benchmarks).
    pub(crate) solve_every_step: bool,
    /// [`Tissue::factor_generation`] the stored responses were solved with.
    generation: Option<u64>,
    /// Reduced DOFs: the height of each column of `y`.
    dim: usize,
    slots: Vec<Slot>,
    /// `Y_p`, three columns of `dim` per slot, column-major: slot `s` from `3 s dim`.
    y: Vec<f64>,
    /// `G_st` at `gram[s * capacity + t]`.
    gram: Vec<Matrix3<f64>>,
    capacity: usize,
    /// Slots solved in the current update.
    fresh: Vec<usize>,
    /// Point slots of the current update combined from their nodes' slots.
    combined: Vec<usize>,
    /// Scratch: the rows a combined slot reaches.
    reach: Vec<bool>,
    /// The fresh points' `E_p^T` in CSC form, their `Y` and Gram matrix.
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
    fresh_y: Vec<f64>,
    fresh_gram: Vec<f64>,
    /// Per slot, the rows where its columns are non-zero (its reach in the factor): the products
    /// with `Y_p` run over these only.
    supports: Vec<Vec<usize>>,
}

impl PointResponses {
    /// Makes the responses of `materials` available, solving for those not stored with the
    /// tissue's current factorisation, and writes each one's slot into `slot_of`. A point marked
    /// `moving` (new at every step: the tip's), or one whose tetrahedron's free nodes are all
    /// stored, is combined from its nodes' responses (solving the missing nodes); the others are
    /// solved directly. Points and nodes not asked for are dropped (their slots are reused).
    pub(crate) fn update(
        &mut self,
        tissue: &mut Tissue,
        materials: impl Iterator<Item = (MaterialPoint, bool)>,
        slot_of: &mut Vec<usize>,
    ) -> Result<()> {
        let generation = tissue.factor_generation();
        let dim = tissue.dof_count();
        if self.solve_every_step || self.generation != Some(generation) || self.dim != dim {
            self.slots.clear();
            self.generation = Some(generation);
            self.dim = dim;
        }
        for slot in &mut self.slots {
            slot.used = false;
        }
        slot_of.clear();
        self.fresh.clear();
        self.combined.clear();
        for (material, moving) in materials {
            let s = match self.find(Key::Point(material)) {
                Some(s) => s,
                None => {
                    let s = self.allocate(Key::Point(material));
                    let tet = tissue.mesh().tets()[material.tet];
                    let node_dofs = tet.map(|n| tissue.dof_of_node(n));
                    let nodes_stored = node_dofs
                        .iter()
                        .flatten()
                        .all(|&dof| self.find(Key::Node { dof }).is_some());
                    if !self.solve_every_step && (moving || nodes_stored) {
                        for &dof in node_dofs.iter().flatten() {
                            let t = match self.find(Key::Node { dof }) {
                                Some(t) => t,
                                None => {
                                    let t = self.allocate(Key::Node { dof });
                                    self.fresh.push(t);
                                    t
                                }
                            };
                            self.slots[t].used = true;
                        }
                        self.slots[s].pending = true;
                        self.combined.push(s);
                    } else {
                        self.fresh.push(s);
                    }
                    s
                }
            };
            self.slots[s].used = true;
            slot_of.push(s);
        }
        for slot in &mut self.slots {
            slot.live &= slot.used;
        }
        self.reserve();
        let solved = self.solve_fresh(tissue).map(|()| {
            for k in 0..self.combined.len() {
                self.combine(tissue, self.combined[k]);
            }
        });
        if solved.is_err() {
            // The fresh slots hold nothing valid: start over at the next update.
            self.generation = None;
        }
        solved
    }

    /// The live slot holding `key`.
    fn find(&self, key: Key) -> Option<usize> {
        self.slots.iter().position(|s| s.live && s.key == key)
    }

    /// A slot for `key` (live, not yet used): a dropped one, or a new one.
    fn allocate(&mut self, key: Key) -> usize {
        let slot = Slot {
            key,
            live: true,
            used: false,
            pending: false,
        };
        match self.slots.iter().position(|s| !s.live) {
            Some(s) => {
                self.slots[s] = slot;
                s
            }
            None => {
                self.slots.push(slot);
                self.slots.len() - 1
            }
        }
    }

    /// Grows the storage to the slot count (the Gram blocks keep their places).
    fn reserve(&mut self) {
        let n = self.slots.len();
        if self.y.len() < 3 * n * self.dim {
            self.y.resize(3 * n * self.dim, 0.0);
        }
        if self.supports.len() < n {
            self.supports.resize_with(n, Vec::new);
        }
        if n > self.capacity {
            let capacity = n.max(2 * self.capacity).max(16);
            let mut gram = vec![Matrix3::zeros(); capacity * capacity];
            for s in 0..self.capacity {
                for t in 0..self.capacity {
                    gram[s * capacity + t] = self.gram[s * self.capacity + t];
                }
            }
            self.gram = gram;
            self.capacity = capacity;
        }
    }

    /// Solves for the fresh slots: their `Y` by a sparse forward solve, their Gram blocks among
    /// themselves from it and against the stored slots over the rows they reach.
    fn solve_fresh(&mut self, tissue: &mut Tissue) -> Result<()> {
        let q = self.fresh.len();
        if q == 0 {
            return Ok(());
        }
        let n = self.dim;
        self.col_ptr.clear();
        self.row_idx.clear();
        self.values.clear();
        self.col_ptr.push(0);
        let tets = tissue.mesh().tets();
        for &s in &self.fresh {
            for axis in 0..3 {
                match self.slots[s].key {
                    Key::Point(material) => {
                        for (node, &weight) in tets[material.tet].iter().zip(&material.weights) {
                            if let Some(d) = tissue.dof_of_node(*node) {
                                self.row_idx.push(d + axis);
                                self.values.push(weight);
                            }
                        }
                    }
                    Key::Node { dof } => {
                        self.row_idx.push(dof + axis);
                        self.values.push(1.0);
                    }
                }
                self.col_ptr.push(self.row_idx.len());
            }
        }
        self.fresh_y.resize(3 * q * n, 0.0);
        self.fresh_gram.resize(9 * q * q, 0.0);
        tissue.forward_gram_with_factor(
            &self.col_ptr,
            &self.row_idx,
            &self.values,
            &mut self.fresh_y,
            &mut self.fresh_gram,
        )?;
        let m = 3 * q;
        for (a, &s) in self.fresh.iter().enumerate() {
            self.y[3 * s * n..3 * (s + 1) * n]
                .copy_from_slice(&self.fresh_y[3 * a * n..3 * (a + 1) * n]);
            for (b, &t) in self.fresh.iter().enumerate() {
                self.gram[s * self.capacity + t] =
                    Matrix3::from_fn(|i, j| self.fresh_gram[(3 * b + j) * m + 3 * a + i]);
            }
        }
        for &s in &self.fresh {
            let ys = &self.y[3 * s * n..3 * (s + 1) * n];
            let support = &mut self.supports[s];
            support.clear();
            support.extend(
                (0..n).filter(|&r| ys[r] != 0.0 || ys[n + r] != 0.0 || ys[2 * n + r] != 0.0),
            );
        }
        for &s in &self.fresh {
            let ys = &self.y[3 * s * n..3 * (s + 1) * n];
            let support = &self.supports[s];
            for t in 0..self.slots.len() {
                if !self.slots[t].live || self.slots[t].pending || self.fresh.contains(&t) {
                    continue;
                }
                let yt = &self.y[3 * t * n..3 * (t + 1) * n];
                let block = Matrix3::from_fn(|i, j| {
                    let (a, b) = (&ys[i * n..(i + 1) * n], &yt[j * n..(j + 1) * n]);
                    support.iter().map(|&r| a[r] * b[r]).sum()
                });
                self.gram[s * self.capacity + t] = block;
                self.gram[t * self.capacity + s] = block.transpose();
            }
        }
        Ok(())
    }

    /// The responses of the pending point slot `s` from its tetrahedron's node slots (all live
    /// and solved): `Y_s = sum_i w_i Y_i`, `G_st = sum_i w_i G_it` against every valid slot `t`.
    fn combine(&mut self, tissue: &Tissue, s: usize) {
        let Key::Point(material) = self.slots[s].key else {
            unreachable!("only point slots are combined");
        };
        let tet = tissue.mesh().tets()[material.tet];
        let mut parts = [(0, 0.0); 4];
        let mut count = 0;
        for (node, &weight) in tet.iter().zip(&material.weights) {
            if let Some(dof) = tissue.dof_of_node(*node) {
                let t = self
                    .find(Key::Node { dof })
                    .expect("a combined point's nodes are stored");
                parts[count] = (t, weight);
                count += 1;
            }
        }
        let parts = &parts[..count];
        let n = self.dim;
        self.reach.clear();
        self.reach.resize(n, false);
        let (head, tail) = self.y.split_at_mut(3 * s * n);
        let (ys, tail) = tail.split_at_mut(3 * n);
        ys.fill(0.0);
        for &(t, w) in parts {
            // A node slot is never the point's own: `t < s` lies in `head`, `t > s` in `tail`.
            let yt = if t < s {
                &head[3 * t * n..3 * (t + 1) * n]
            } else {
                &tail[3 * (t - s - 1) * n..3 * (t - s) * n]
            };
            for &r in &self.supports[t] {
                self.reach[r] = true;
                for axis in 0..3 {
                    ys[axis * n + r] += w * yt[axis * n + r];
                }
            }
        }
        let support = &mut self.supports[s];
        support.clear();
        support.extend((0..n).filter(|&r| self.reach[r]));
        let capacity = self.capacity;
        for t in 0..self.slots.len() {
            if t == s || !self.slots[t].live || self.slots[t].pending {
                continue;
            }
            let block: Matrix3<f64> = parts
                .iter()
                .map(|&(i, w)| self.gram[i * capacity + t] * w)
                .sum();
            self.gram[s * capacity + t] = block;
            self.gram[t * capacity + s] = block.transpose();
        }
        self.gram[s * capacity + s] = parts
            .iter()
            .map(|&(i, w)| self.gram[i * capacity + s] * w)
            .sum();
        self.slots[s].pending = false;
    }

    /// `G_st = E_s A^-1 E_t^T` of two slots of the last update (m/(N s) per unit impulse).
    pub(crate) fn gram(&self, s: usize, t: usize) -> &Matrix3<f64> {
        &self.gram[s * self.capacity + t]
    }

    /// `out += Y_s f` for slot `s` of the last update and a point force `f`.
    pub(crate) fn add_response(&self, s: usize, f: &Vector3<f64>, out: &mut [f64]) {
        let (yx, yy, yz) = self.columns(s);
        for &r in &self.supports[s] {
            out[r] += f.x * yx[r] + f.y * yy[r] + f.z * yz[r];
        }
    }

    /// `Y_s^T z` for slot `s` of the last update: with `z = L^-1 P b`, the displacement map's
    /// product `E_s A^-1 b`.
    pub(crate) fn project(&self, s: usize, z: &[f64]) -> Vector3<f64> {
        let (yx, yy, yz) = self.columns(s);
        let mut p = Vector3::zeros();
        for &r in &self.supports[s] {
            p += Vector3::new(yx[r], yy[r], yz[r]) * z[r];
        }
        p
    }

    fn columns(&self, s: usize) -> (&[f64], &[f64], &[f64]) {
        let n = self.dim;
        let y = &self.y[3 * s * n..3 * (s + 1) * n];
        let (yx, rest) = y.split_at(n);
        let (yy, yz) = rest.split_at(n);
        (yx, yy, yz)
    }
}
