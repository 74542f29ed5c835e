//! The step's two element passes, polar rotations and co-rotational forces, computed for
//! [`LANES`] elements at a time.
//!
//! The per-element arithmetic of both passes is the same for every element, so it is written on
//! lanes ([`simd::Simd4`]): plain arrays on any CPU, one AVX2 register each where the CPU has AVX2
//! and FMA (chosen at run time: `crate::cpu`). Only the node gathers and the force scatter stay
//! per element. The rest data are packed once, lane-major, into [`ElementLanes`].
//!
//! The results are the scalar passes' up to round-off: the rotation is the same warm-started
//! Newton iteration ([`polar_rotation_near`]) with the same tolerance and the same checks, run on
//! all lanes of a block until each has converged; a lane that takes more than
//! [`kernels::LANE_ITERATIONS`] updates, or that any check sends to the SVD, is finished by the scalar
//! routine from its starting guess. The force uses `sum_j (R^T x_j - X_j) b_j^T = R^T F - I`
//! (the shape-function gradients sum to zero and `sum_j X_j b_j^T = I`), so it needs the rest edge
//! inverse only.

mod kernels;
mod simd;

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use super::element::TetElement;
use super::inversion::InversionStats;
use super::polar::polar_rotation_near;
use crate::error::{NeedlersError, Result};
use kernels::{
    array4, array9, determinant, load9, mat_mul, newton_polar, quaternion_mul, rotation_matrix,
    transposed_mul, LaneQuaternion,
};
use simd::Simd4;

/// Elements per block: one AVX2 register of `f64`.
pub(super) const LANES: usize = 4;

type Lane = [f64; LANES];

/// Rest data of [`LANES`] elements. A last, partial block repeats its last element in the
/// unused lanes (their results are discarded), so every lane computes on a valid tetrahedron.
#[derive(Debug, Clone)]
struct Block {
    /// Global node indices, `nodes[j][lane]`.
    nodes: [[u32; LANES]; 4],
    /// `[X1-X0, X2-X0, X3-X0]^-1` row-major (`inv[3 r + c]`): its rows are the gradients
    /// `b_1, b_2, b_3` (1/m).
    inv: [Lane; 9],
    /// `(lambda V, mu V)` (N m).
    lame: [Lane; 2],
    /// `1 / (6 V)` (1/m^3): the signed volume over the rest volume is `det(E) / (6 V)`.
    inverse_six_volume: Lane,
}

/// The elements' rest data in blocks of [`LANES`], in element order.
#[derive(Debug, Clone, Default)]
pub(super) struct ElementLanes {
    blocks: Vec<Block>,
    len: usize,
}

impl ElementLanes {
    /// Packs `elements`. Errors when a node index does not fit 32 bits.
    pub(super) fn new(elements: &[TetElement]) -> Result<ElementLanes> {
        let mut blocks = Vec::with_capacity(elements.len().div_ceil(LANES));
        for chunk in elements.chunks(LANES) {
            let mut block = Block {
                nodes: [[0; LANES]; 4],
                inv: [[0.0; LANES]; 9],
                lame: [[0.0; LANES]; 2],
                inverse_six_volume: [0.0; LANES],
            };
            for lane in 0..LANES {
                let e = &chunk[lane.min(chunk.len() - 1)];
                for (j, &n) in e.nodes.iter().enumerate() {
                    block.nodes[j][lane] = u32::try_from(n).map_err(|_| {
                        NeedlersError::InvalidMesh(format!(
                            "node index {n} does not fit the element passes' 32-bit indices"
                        ))
                    })?;
                }
                for r in 0..3 {
                    for c in 0..3 {
                        block.inv[3 * r + c][lane] = e.rest_edges_inv[(r, c)];
                    }
                }
                block.lame[0][lane] = e.lame_volume.0;
                block.lame[1][lane] = e.lame_volume.1;
                block.inverse_six_volume[lane] = 1.0 / (6.0 * e.volume);
            }
            blocks.push(block);
        }
        Ok(ElementLanes {
            blocks,
            len: elements.len(),
        })
    }

    /// Number of elements.
    pub(super) fn len(&self) -> usize {
        self.len
    }

    /// The blocks holding elements `first..first + count` (`first` a multiple of [`LANES`]).
    fn blocks_of(&self, first: usize, count: usize) -> &[Block] {
        debug_assert!(first % LANES == 0 && first + count <= self.len);
        &self.blocks[first / LANES..(first + count).div_ceil(LANES)]
    }

    /// The step's rotations of elements `first..first + out.len()` (`first` a multiple of
    /// [`LANES`]; the slices are those elements' entries): each warm start is extrapolated from
    /// the last two rotations (`q_last q_before^-1 q_last`, `before` becomes the last), then the
    /// polar rotation of `F` is found from it. Returns the elements' [`InversionStats`] at `x`
    /// too (as [`ElementLanes::inversion`], from the same edge matrices). [`NeedlersError::Diverged`]
    /// names the first element without a finite rotation.
    pub(super) fn step_rotations(
        &self,
        first: usize,
        x: &[Vector3<f64>],
        out: &mut [Matrix3<f64>],
        guesses: &mut [UnitQuaternion<f64>],
        before: &mut [UnitQuaternion<f64>],
    ) -> Result<InversionStats> {
        let blocks = self.blocks_of(first, out.len());
        #[cfg(target_arch = "x86_64")]
        if crate::cpu::has_avx2_fma() {
            // SAFETY: the CPU has AVX2 and FMA (checked at run time).
            return unsafe { rotations_avx2(blocks, first, x, out, guesses, before) };
        }
        rotations::<Lane>(blocks, first, x, out, guesses, before)
    }

    /// Adds `-R K_e (R^T (x_e + c v_e) - X_e)` (N) of elements `first..first + rotations.len()`
    /// (`first` a multiple of [`LANES`]) to `out` (per node): [`TetElement::add_force`] for each.
    pub(super) fn add_forces(
        &self,
        first: usize,
        rotations: &[Matrix3<f64>],
        x: &[Vector3<f64>],
        c: f64,
        v: &[Vector3<f64>],
        out: &mut [Vector3<f64>],
    ) {
        let blocks = self.blocks_of(first, rotations.len());
        #[cfg(target_arch = "x86_64")]
        if crate::cpu::has_avx2_fma() {
            // SAFETY: the CPU has AVX2 and FMA (checked at run time).
            return unsafe { forces_avx2(blocks, rotations, x, c, v, out) };
        }
        forces::<Lane>(blocks, rotations, x, c, v, out)
    }

    /// [`InversionStats::of`] for elements `first..first + count` (`first` a multiple of
    /// [`LANES`]; the element it names is counted from `first`): the same counts, the ratios up to
    /// round-off, ties of the smallest ratio to the lowest element.
    pub(super) fn inversion(
        &self,
        first: usize,
        count: usize,
        x: &[Vector3<f64>],
    ) -> InversionStats {
        let blocks = self.blocks_of(first, count);
        #[cfg(target_arch = "x86_64")]
        if crate::cpu::has_avx2_fma() {
            // SAFETY: the CPU has AVX2 and FMA (checked at run time).
            return unsafe { inversion_avx2(blocks, count, x) };
        }
        inversion::<Lane>(blocks, count, x)
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn rotations_avx2(
    blocks: &[Block],
    first: usize,
    x: &[Vector3<f64>],
    out: &mut [Matrix3<f64>],
    guesses: &mut [UnitQuaternion<f64>],
    before: &mut [UnitQuaternion<f64>],
) -> Result<InversionStats> {
    rotations::<std::arch::x86_64::__m256d>(blocks, first, x, out, guesses, before)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn forces_avx2(
    blocks: &[Block],
    rotations: &[Matrix3<f64>],
    x: &[Vector3<f64>],
    c: f64,
    v: &[Vector3<f64>],
    out: &mut [Vector3<f64>],
) {
    forces::<std::arch::x86_64::__m256d>(blocks, rotations, x, c, v, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn inversion_avx2(blocks: &[Block], count: usize, x: &[Vector3<f64>]) -> InversionStats {
    inversion::<std::arch::x86_64::__m256d>(blocks, count, x)
}

/// `F = [x1-x0, x2-x0, x3-x0] [X1-X0, X2-X0, X3-X0]^-1` (row-major) of a block, with the node
/// positions `x_j + c v_j` (`v` unread when `c == 0`).
#[inline(always)]
fn deformation_gradient<V: Simd4>(
    block: &Block,
    x: &[Vector3<f64>],
    c: f64,
    v: &[Vector3<f64>],
) -> [V; 9] {
    let edges: [V; 9] = load9(&edge_matrix(block, x, c, v));
    mat_mul(&edges, &load9(&block.inv))
}

/// The edge matrix `E = [x1-x0, x2-x0, x3-x0]` (row-major, `E[3 r + k] = (x_{k+1} - x_0)[r]`)
/// of a block at the node positions `x_j + c v_j` (`v` unread when `c == 0`).
#[inline(always)]
fn edge_matrix(block: &Block, x: &[Vector3<f64>], c: f64, v: &[Vector3<f64>]) -> [Lane; 9] {
    let mut edges = [[0.0; LANES]; 9];
    for l in 0..LANES {
        let at = |j: usize| {
            let n = block.nodes[j][l] as usize;
            if c == 0.0 {
                x[n]
            } else {
                x[n] + c * v[n]
            }
        };
        let p0 = at(0);
        for k in 0..3 {
            let e = at(k + 1) - p0;
            for r in 0..3 {
                edges[3 * r + k][l] = e[r];
            }
        }
    }
    edges
}

#[inline(always)]
fn inversion<V: Simd4>(blocks: &[Block], count: usize, x: &[Vector3<f64>]) -> InversionStats {
    let mut stats = InversionStats::none();
    for (b, block) in blocks.iter().enumerate() {
        let edges: [V; 9] = load9(&edge_matrix(block, x, 0.0, x));
        tally(&mut stats, block, &edges, b * LANES, count - b * LANES);
    }
    stats
}

/// Adds the volume ratios of the first `valid` lanes of a block, whose first element is `base`
/// and edge matrices `edges`, to `stats`.
#[inline(always)]
fn tally<V: Simd4>(
    stats: &mut InversionStats,
    block: &Block,
    edges: &[V; 9],
    base: usize,
    valid: usize,
) {
    let ratio = determinant(edges)
        .mul(V::from_array(block.inverse_six_volume))
        .to_array();
    for (l, &r) in ratio.iter().enumerate().take(valid) {
        if r <= 0.0 {
            stats.inverted_elements += 1;
        }
        if r < stats.smallest_volume_ratio {
            stats.smallest_volume_ratio = r;
            stats.most_compressed_element = Some(base + l);
        }
    }
}

#[inline(always)]
fn rotations<V: Simd4>(
    blocks: &[Block],
    first: usize,
    x: &[Vector3<f64>],
    out: &mut [Matrix3<f64>],
    guesses: &mut [UnitQuaternion<f64>],
    before: &mut [UnitQuaternion<f64>],
) -> Result<InversionStats> {
    let count = out.len();
    let mut stats = InversionStats::none();
    for (b, block) in blocks.iter().enumerate() {
        let base = b * LANES;
        let valid = LANES.min(count - base);
        // The extrapolated warm start, from the element's last two rotations.
        let mut last: [Lane; 4] = [[1.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]];
        let mut earlier_inverse = last;
        for l in 0..valid {
            let (q, p) = (guesses[base + l], before[base + l]);
            for (m, value) in [q.w, q.i, q.j, q.k].into_iter().enumerate() {
                last[m][l] = value;
            }
            for (m, value) in [p.w, -p.i, -p.j, -p.k].into_iter().enumerate() {
                earlier_inverse[m][l] = value;
            }
            before[base + l] = q;
        }
        let last: LaneQuaternion<V> = array4(|m| V::from_array(last[m]));
        let earlier_inverse: LaneQuaternion<V> = array4(|m| V::from_array(earlier_inverse[m]));
        let start = quaternion_mul(&quaternion_mul(&last, &earlier_inverse), &last);
        let edges: [V; 9] = load9(&edge_matrix(block, x, 0.0, x));
        tally(&mut stats, block, &edges, base, valid);
        let f = mat_mul(&edges, &load9(&block.inv));
        let (q, converged) = newton_polar(&f, start);
        let r = rotation_matrix(&q);
        let r = array9(|k| r[k].to_array());
        let q = array4(|m| q[m].to_array());
        for l in 0..valid {
            let e = base + l;
            if converged[l] {
                out[e] = Matrix3::from_fn(|i, j| r[3 * i + j][l]);
                guesses[e] = UnitQuaternion::new_unchecked(Quaternion::new(
                    q[0][l], q[1][l], q[2][l], q[3][l],
                ));
            } else {
                let start = array4(|m| start[m].to_array());
                let mut guess = UnitQuaternion::new_unchecked(Quaternion::new(
                    start[0][l],
                    start[1][l],
                    start[2][l],
                    start[3][l],
                ));
                let f = array9(|k| f[k].to_array());
                let fl = Matrix3::from_fn(|i, j| f[3 * i + j][l]);
                out[e] = polar_rotation_near(&fl, &mut guess).ok_or_else(|| {
                    NeedlersError::Diverged(format!(
                        "element {} has no finite rotation: its node positions are not finite or \
                         overflow",
                        first + e
                    ))
                })?;
                guesses[e] = guess;
            }
        }
    }
    Ok(stats)
}

#[inline(always)]
fn forces<V: Simd4>(
    blocks: &[Block],
    rotations: &[Matrix3<f64>],
    x: &[Vector3<f64>],
    c: f64,
    v: &[Vector3<f64>],
    out: &mut [Vector3<f64>],
) {
    let count = rotations.len();
    let one = V::splat(1.0);
    for (b, block) in blocks.iter().enumerate() {
        let base = b * LANES;
        let valid = LANES.min(count - base);
        let mut r = [[0.0; LANES]; 9];
        for l in 0..LANES {
            let rot = &rotations[base + l.min(valid - 1)];
            for (k, rk) in r.iter_mut().enumerate() {
                rk[l] = rot[(k / 3, k % 3)];
            }
        }
        let r: [V; 9] = load9(&r);
        let f = deformation_gradient::<V>(block, x, c, v);
        // The local displacement gradient G = R^T F - I and the stress
        // sigma = lambda tr(G) I + mu (G + G^T), turned back: R V sigma.
        let mut g = transposed_mul(&r, &f);
        for d in [0, 4, 8] {
            g[d] = g[d].sub(one);
        }
        let (lv, mv) = (V::from_array(block.lame[0]), V::from_array(block.lame[1]));
        let t = lv.mul(g[0].add(g[4]).add(g[8]));
        let mut stress = [t; 9];
        for i in 0..3 {
            for j in 0..3 {
                let s = mv.mul(g[3 * i + j].add(g[3 * j + i]));
                stress[3 * i + j] = if i == j { s.add(t) } else { s };
            }
        }
        let rs = mat_mul(&r, &stress);
        // Node i >= 1 gets -rs b_i (b_i the row i - 1 of the rest edge inverse); node 0 the
        // opposite of their sum, since b_0 = -(b_1 + b_2 + b_3). Loops, not closures: a closure
        // is compiled apart, without AVX2.
        let inv: [V; 9] = load9(&block.inv);
        let mut force = [[[0.0; LANES]; 3]; 3];
        for i in 0..3 {
            let bi = [inv[3 * i], inv[3 * i + 1], inv[3 * i + 2]];
            for row in 0..3 {
                force[i][row] =
                    kernels::dot3([rs[3 * row], rs[3 * row + 1], rs[3 * row + 2]], bi).to_array();
            }
        }
        for l in 0..valid {
            let fi = |i: usize| Vector3::new(force[i][0][l], force[i][1][l], force[i][2][l]);
            let (f1, f2, f3) = (fi(0), fi(1), fi(2));
            let nodes = block.nodes.map(|n| n[l] as usize);
            out[nodes[0]] += f1 + f2 + f3;
            out[nodes[1]] -= f1;
            out[nodes[2]] -= f2;
            out[nodes[3]] -= f3;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tissue::material::Material;
    use nalgebra::Rotation3;

    /// A few tetrahedra with random rest shapes, deformed by a rotation and a stretch each, and
    /// one inverted.
    fn scene(count: usize) -> (Vec<TetElement>, Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
        let material = Material {
            young_pa: 1e4,
            poisson: 0.3,
            density_kg_m3: 40.0,
        };
        let mut seed = 7_u64;
        let mut uniform = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let (mut elements, mut x, mut v) = (Vec::new(), Vec::new(), Vec::new());
        for e in 0..count {
            let corner = Vector3::new(uniform(), uniform(), uniform()) * 0.1;
            let rest = [
                corner,
                corner + Vector3::new(0.01, 0.001 * uniform(), 0.0),
                corner + Vector3::new(0.002 * uniform(), 0.01, 0.0),
                corner + Vector3::new(0.001, 0.002 * uniform(), 0.01),
            ];
            let nodes = [4 * e, 4 * e + 1, 4 * e + 2, 4 * e + 3];
            elements.push(TetElement::new(nodes, rest, &material).unwrap());
            let turn = Rotation3::new(Vector3::new(uniform(), uniform(), uniform()) * 2.0);
            let stretch = Matrix3::identity() + Matrix3::from_fn(|_, _| 0.05 * uniform());
            let mut map = turn.into_inner() * stretch;
            if e == 3 {
                // Inverted: its rotation comes from the SVD fallback.
                map.column_mut(2).neg_mut();
            }
            for p in rest {
                x.push(map * (p - corner) + corner + Vector3::new(0.0, 0.0, 0.003));
                v.push(Vector3::new(uniform(), uniform(), uniform()) * 0.01);
            }
        }
        (elements, x, v)
    }

    #[test]
    fn lane_passes_match_the_scalar_element_passes() {
        // 11 elements: two full blocks and a partial one.
        let (elements, x, v) = scene(11);
        let lanes_of = ElementLanes::new(&elements).unwrap();
        let n = elements.len();
        // Warm starts near the answer for some elements, far (identity) for others, and last
        // rotations that differ from the ones before (the extrapolation is exercised).
        let mut guesses = vec![UnitQuaternion::identity(); n];
        let mut before = vec![UnitQuaternion::identity(); n];
        for (e, element) in elements.iter().enumerate() {
            let exact = crate::tissue::polar_rotation(&element.deformation_gradient(&x)).unwrap();
            let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(exact));
            if e % 3 != 0 {
                let nudge = UnitQuaternion::from_scaled_axis(Vector3::new(1e-4, -2e-4, 1e-4));
                guesses[e] = nudge * q;
                before[e] = nudge * nudge * q;
            }
        }
        let (mut scalar_g, mut scalar_b) = (guesses.clone(), before.clone());
        let mut scalar_r = vec![Matrix3::zeros(); n];
        super::super::model::compute_step_rotations(
            0,
            &elements,
            &x,
            &mut scalar_r,
            &mut scalar_g,
            &mut scalar_b,
        )
        .unwrap();
        // The first block: a far guess (identity: the SVD decides), two near ones that the
        // lanes finish, and the inverted element (the SVD again).
        let start: LaneQuaternion<Lane> = quaternion_mul(
            &std::array::from_fn(|m| std::array::from_fn(|l| guesses[l].coords[(m + 3) % 4])),
            &[[1.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]],
        );
        let block = &lanes_of.blocks[0];
        let (_, converged) = newton_polar(&deformation_gradient::<Lane>(block, &x, 0.0, &x), start);
        assert_eq!(converged, [false, true, true, false]);
        // The dispatched pass (AVX2 where the CPU has it) and the portable one.
        for dispatched in [true, false] {
            let (mut g, mut b) = (guesses.clone(), before.clone());
            let mut r = vec![Matrix3::zeros(); n];
            if dispatched {
                lanes_of.step_rotations(0, &x, &mut r, &mut g, &mut b)
            } else {
                rotations::<Lane>(&lanes_of.blocks, 0, &x, &mut r, &mut g, &mut b)
            }
            .unwrap();
            for e in 0..n {
                assert!(
                    (r[e] - scalar_r[e]).amax() < 1e-12,
                    "element {e}: {}",
                    r[e] - scalar_r[e]
                );
                assert!(g[e].angle_to(&scalar_g[e]) < 1e-12, "element {e}");
                assert_eq!(b[e], scalar_b[e], "element {e}");
            }
            for c in [0.0, 0.02] {
                let mut scalar = vec![Vector3::zeros(); x.len()];
                for (element, rotation) in elements.iter().zip(&scalar_r) {
                    element.add_force(rotation, &x, c, &v, &mut scalar);
                }
                let mut f = vec![Vector3::zeros(); x.len()];
                if dispatched {
                    lanes_of.add_forces(0, &r, &x, c, &v, &mut f);
                } else {
                    forces::<Lane>(&lanes_of.blocks, &r, &x, c, &v, &mut f);
                }
                let largest = scalar.iter().map(|f| f.amax()).fold(0.0, f64::max);
                assert!(
                    largest > 1e-3,
                    "the deformation loads the elements: {largest} N"
                );
                for (node, (a, b)) in f.iter().zip(&scalar).enumerate() {
                    assert!(
                        (a - b).amax() < 1e-12 * largest,
                        "node {node}, c {c}: {a} vs {b}"
                    );
                }
            }
        }
        // A range that starts at the second block covers the same elements.
        let mut part = vec![Matrix3::zeros(); n - LANES];
        let (mut g, mut b) = (scalar_b[LANES..].to_vec(), scalar_b[LANES..].to_vec());
        lanes_of
            .step_rotations(LANES, &x, &mut part, &mut g, &mut b)
            .unwrap();
        for (e, rotation) in part.iter().enumerate() {
            assert!(
                (rotation - scalar_r[LANES + e]).amax() < 1e-10,
                "element {}",
                LANES + e
            );
        }
    }

    #[test]
    fn lane_inversion_statistics_match_the_scalar_ones() {
        let (elements, mut x, _) = scene(11);
        // Element 9 pushed through its opposite face: a second inverted element, less inverted
        // than element 3 (mirrored), which stays the most compressed.
        let (o, apex) = (x[4 * 9], x[4 * 9 + 3]);
        x[4 * 9 + 3] = o + (x[4 * 9 + 1] - o) * 0.3 + (x[4 * 9 + 2] - o) * 0.2 - (apex - o) * 0.1;
        let lanes_of = ElementLanes::new(&elements).unwrap();
        let scalar = InversionStats::of(&elements, &x);
        assert_eq!(scalar.inverted_elements, 2);
        assert_eq!(scalar.most_compressed_element, Some(3));
        for dispatched in [true, false] {
            let lane = if dispatched {
                lanes_of.inversion(0, elements.len(), &x)
            } else {
                inversion::<Lane>(&lanes_of.blocks, elements.len(), &x)
            };
            assert_eq!(lane.inverted_elements, scalar.inverted_elements);
            assert_eq!(lane.most_compressed_element, scalar.most_compressed_element);
            assert!((lane.smallest_volume_ratio - scalar.smallest_volume_ratio).abs() < 1e-12);
            // The rotation pass tallies the same statistics from the same edge matrices.
            let n = elements.len();
            let mut out = vec![Matrix3::zeros(); n];
            let (mut guesses, mut before) = (
                vec![UnitQuaternion::identity(); n],
                vec![UnitQuaternion::identity(); n],
            );
            let from_rotations = if dispatched {
                lanes_of.step_rotations(0, &x, &mut out, &mut guesses, &mut before)
            } else {
                rotations::<Lane>(&lanes_of.blocks, 0, &x, &mut out, &mut guesses, &mut before)
            };
            assert_eq!(from_rotations.unwrap(), lane);
        }
        // From the second block: element indices count from its first.
        let part = lanes_of.inversion(LANES, elements.len() - LANES, &x);
        let expected = InversionStats::of(&elements[LANES..], &x);
        assert_eq!(part.inverted_elements, expected.inverted_elements);
        assert_eq!(
            part.most_compressed_element,
            expected.most_compressed_element
        );
    }

    #[test]
    fn a_non_finite_position_is_named_by_element() {
        let (elements, mut x, _) = scene(6);
        x[4 * 5 + 2].y = f64::NAN;
        let lanes = ElementLanes::new(&elements).unwrap();
        let mut r = vec![Matrix3::zeros(); 6];
        let (mut g, mut b) = (
            vec![UnitQuaternion::identity(); 6],
            vec![UnitQuaternion::identity(); 6],
        );
        let err = lanes
            .step_rotations(0, &x, &mut r, &mut g, &mut b)
            .unwrap_err()
            .to_string();
        assert!(err.contains("element 5"), "{err}");
    }
}
