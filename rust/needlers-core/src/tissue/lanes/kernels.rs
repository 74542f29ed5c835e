//! The per-lane mathematics of the element passes, generic over the lane type ([`Simd4`]): 3x3
//! products, quaternions, determinants and the warm-started Newton iteration of the polar rotation.
//! Matrices are row-major arrays of nine lanes, quaternions `(w, i, j, k)`.

use super::simd::Simd4;
use crate::tissue::polar::{WARM_MAX_UPDATE_RAD, WARM_TOLERANCE_RAD};

/// Newton updates run on a whole block before the lanes still iterating go to the scalar
/// routine. With the extrapolated warm start almost every element stops after one.
pub(super) const LANE_ITERATIONS: usize = 3;

/// A quaternion per lane, `(w, i, j, k)`.
pub(super) type LaneQuaternion<V> = [V; 4];

/// `[f(0), .., f(8)]`, spelled out: `std::array::from_fn` and `map` stay calls that are not
/// compiled for AVX2, so the kernels build their arrays with these.
#[inline(always)]
pub(super) fn array9<T>(f: impl Fn(usize) -> T) -> [T; 9] {
    [f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7), f(8)]
}

/// `[f(0), .., f(3)]`, spelled out (see [`array9`]).
#[inline(always)]
pub(super) fn array4<T>(f: impl Fn(usize) -> T) -> [T; 4] {
    [f(0), f(1), f(2), f(3)]
}

/// `a0 b0 + a1 b1 + a2 b2` per lane.
#[inline(always)]
pub(super) fn dot3<V: Simd4>(a: [V; 3], b: [V; 3]) -> V {
    a[2].mul_add(b[2], a[1].mul_add(b[1], a[0].mul(b[0])))
}

/// Row-major 3x3 product `a b` per lane.
#[inline(always)]
pub(super) fn mat_mul<V: Simd4>(a: &[V; 9], b: &[V; 9]) -> [V; 9] {
    array9(|k| {
        let (r, c) = (k / 3, k % 3);
        dot3(
            [a[3 * r], a[3 * r + 1], a[3 * r + 2]],
            [b[c], b[3 + c], b[6 + c]],
        )
    })
}

/// Row-major 3x3 product `a b^T` per lane.
#[inline(always)]
pub(super) fn mat_mul_transposed<V: Simd4>(a: &[V; 9], b: &[V; 9]) -> [V; 9] {
    array9(|k| {
        let (r, c) = (k / 3, k % 3);
        dot3(
            [a[3 * r], a[3 * r + 1], a[3 * r + 2]],
            [b[3 * c], b[3 * c + 1], b[3 * c + 2]],
        )
    })
}

/// Row-major 3x3 product `a^T b` per lane.
#[inline(always)]
pub(super) fn transposed_mul<V: Simd4>(a: &[V; 9], b: &[V; 9]) -> [V; 9] {
    array9(|k| {
        let (r, c) = (k / 3, k % 3);
        dot3([a[r], a[3 + r], a[6 + r]], [b[c], b[3 + c], b[6 + c]])
    })
}

/// Hamilton product `a b` per lane.
#[inline(always)]
pub(super) fn quaternion_mul<V: Simd4>(
    a: &LaneQuaternion<V>,
    b: &LaneQuaternion<V>,
) -> LaneQuaternion<V> {
    let [aw, ai, aj, ak] = *a;
    let [bw, bi, bj, bk] = *b;
    [
        aw.mul(bw).sub(ai.mul(bi)).sub(aj.mul(bj)).sub(ak.mul(bk)),
        aw.mul(bi).add(ai.mul(bw)).add(aj.mul(bk)).sub(ak.mul(bj)),
        aw.mul(bj).sub(ai.mul(bk)).add(aj.mul(bw)).add(ak.mul(bi)),
        aw.mul(bk).add(ai.mul(bj)).sub(aj.mul(bi)).add(ak.mul(bw)),
    ]
}

/// The rotation matrix (row-major) of a unit quaternion per lane.
#[inline(always)]
pub(super) fn rotation_matrix<V: Simd4>(q: &LaneQuaternion<V>) -> [V; 9] {
    let [w, i, j, k] = *q;
    let (ww, ii, jj, kk) = (w.mul(w), i.mul(i), j.mul(j), k.mul(k));
    let two = V::splat(2.0);
    let twice_sum = |a: V, b: V| two.mul(a.add(b));
    let twice_difference = |a: V, b: V| two.mul(a.sub(b));
    let (ij, wk, ik, wj, jk, wi) = (i.mul(j), w.mul(k), i.mul(k), w.mul(j), j.mul(k), w.mul(i));
    [
        ww.add(ii).sub(jj).sub(kk),
        twice_difference(ij, wk),
        twice_sum(ik, wj),
        twice_sum(ij, wk),
        ww.sub(ii).add(jj).sub(kk),
        twice_difference(jk, wi),
        twice_difference(ik, wj),
        twice_sum(jk, wi),
        ww.sub(ii).sub(jj).add(kk),
    ]
}

/// The determinant of a row-major 3x3 matrix per lane.
#[inline(always)]
pub(super) fn determinant<V: Simd4>(m: &[V; 9]) -> V {
    let minor0 = m[4].mul(m[8]).sub(m[5].mul(m[7]));
    let minor1 = m[3].mul(m[8]).sub(m[5].mul(m[6]));
    let minor2 = m[3].mul(m[7]).sub(m[4].mul(m[6]));
    m[0].mul(minor0).sub(m[1].mul(minor1)).add(m[2].mul(minor2))
}

/// Nine lanes from nine arrays.
#[inline(always)]
pub(super) fn load9<V: Simd4>(values: &[[f64; 4]; 9]) -> [V; 9] {
    array9(|k| V::from_array(values[k]))
}

/// The warm-started Newton iteration of `polar_rotation_near` on every lane of a block, from
/// `start`: the final quaternions and which lanes converged (the others go to the scalar routine).
#[inline(always)]
pub(super) fn newton_polar<V: Simd4>(
    f: &[V; 9],
    start: LaneQuaternion<V>,
) -> (LaneQuaternion<V>, [bool; 4]) {
    let zero = V::splat(0.0);
    let half = V::splat(0.5);
    let det = determinant(f);
    let mut q = start;
    // Lanes still iterating; the converged ones keep their quaternion.
    let mut active = det.gt(zero);
    let mut converged = V::mask_from([false; 4]);
    for _ in 0..LANE_ITERATIONS {
        if !V::any(active) {
            break;
        }
        let r = rotation_matrix(&q);
        let m = mat_mul_transposed(f, &r);
        let axial = [m[7].sub(m[5]), m[2].sub(m[6]), m[3].sub(m[1])];
        let trace = m[0].add(m[4]).add(m[8]);
        // p = sym(m), J = tr(m) I - p; the adjugate solve of J w = axial.
        let (p00, p11, p22) = (m[0], m[4], m[8]);
        let p01 = half.mul(m[1].add(m[3]));
        let p02 = half.mul(m[2].add(m[6]));
        let p12 = half.mul(m[5].add(m[7]));
        let (ja, jb, jc) = (trace.sub(p00), trace.sub(p11), trace.sub(p22));
        let (jd, je, jf) = (zero.sub(p01), zero.sub(p02), zero.sub(p12));
        let c00 = jb.mul(jc).sub(jf.mul(jf));
        let c01 = je.mul(jf).sub(jd.mul(jc));
        let c02 = jd.mul(jf).sub(jb.mul(je));
        let c11 = ja.mul(jc).sub(je.mul(je));
        let c12 = jd.mul(je).sub(ja.mul(jf));
        let c22 = ja.mul(jb).sub(jd.mul(jd));
        let jdet = ja.mul(c00).add(jd.mul(c01)).add(je.mul(c02));
        let w = [
            dot3([c00, c01, c02], axial).div(jdet),
            dot3([c01, c11, c12], axial).div(jdet),
            dot3([c02, c12, c22], axial).div(jdet),
        ];
        let angle = dot3(w, w).sqrt();
        let step = [
            V::splat(1.0),
            half.mul(w[0]),
            half.mul(w[1]),
            half.mul(w[2]),
        ];
        let stepped = quaternion_mul(&step, &q);
        let norm = dot3(
            [stepped[1], stepped[2], stepped[3]],
            [stepped[1], stepped[2], stepped[3]],
        );
        let inverse_norm = V::splat(1.0).div(stepped[0].mul_add(stepped[0], norm).sqrt());
        let minor2 = p00.mul(p11).sub(p01.mul(p01));
        let pdet = determinant(&[p00, p01, p02, p01, p11, p12, p02, p12, p22]);
        // A comparison with NaN is false, so a NaN fails each test.
        let accepted = V::and(
            V::and(active, jdet.abs().lt(V::splat(f64::INFINITY))),
            V::and(jdet.ne(zero), angle.le(V::splat(WARM_MAX_UPDATE_RAD))),
        );
        for (qm, sm) in q.iter_mut().zip(&stepped) {
            *qm = V::select(accepted, sm.mul(inverse_norm), *qm);
        }
        // Sylvester's criterion on sym(F R^T): a stationary point half a turn away is a saddle,
        // not the polar rotation, and the scalar routine's SVD decides.
        let finished = V::and(accepted, angle.lt(V::splat(WARM_TOLERANCE_RAD)));
        let positive = V::and(V::and(p00.gt(zero), minor2.gt(zero)), pdet.gt(zero));
        converged = V::or(converged, V::and(finished, positive));
        active = V::and_not(accepted, finished);
    }
    (q, V::bools(converged))
}
