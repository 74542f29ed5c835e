//! The two halves of a tissue solve: the Gram matrix of the forward half equals `B^T A^-1 B`
//! from full solves, the sparse forward solve with its per-supernode Gram product agrees with the
//! dense one, and backward(forward(b)) is the full solve, for both Cholesky kernels and orderings.

use nalgebra::{DMatrix, Vector3};
use needlers_core::mesh::{box_mesh, BoxFace};
use needlers_core::sparse::{FactorKind, FactorOrdering, FactorPrecision};
use needlers_core::tissue::{Rayleigh, Tissue};

use crate::random_support::Rng;
use crate::tissue_support::TEST_FOAM;

/// A container-fixed foam block, deformed a little and assembled for one dynamic step.
fn assembled(kind: FactorKind) -> Tissue {
    assembled_with(kind, FactorOrdering::default())
}

fn assembled_with(kind: FactorKind, ordering: FactorOrdering) -> Tissue {
    assembled_in(kind, ordering, FactorPrecision::Double)
}

fn assembled_in(kind: FactorKind, ordering: FactorOrdering, precision: FactorPrecision) -> Tissue {
    let mesh = box_mesh([0.1, 0.1, 0.14], [4, 4, 5]).unwrap();
    let mut fixed = Vec::new();
    for face in [BoxFace::ZMax, BoxFace::XMin, BoxFace::XMax] {
        fixed.extend(mesh.nodes_on_face(face, 1e-9));
    }
    let mut tissue =
        Tissue::with_factorization(mesh, TEST_FOAM, &fixed, Rayleigh::default(), kind, ordering)
            .unwrap();
    tissue.set_factor_precision(precision);
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let x: Vec<Vector3<f64>> = tissue
        .positions()
        .iter()
        .map(|p| p + 1e-3 * Vector3::new(rng.next(), rng.next(), rng.next()))
        .collect();
    tissue.set_positions(&x).unwrap();
    let loads = vec![Vector3::zeros(); x.len()];
    tissue.assemble_step(0.01, &loads).unwrap();
    tissue
}

/// `columns` sparse columns like constraint rows: 12 random entries each.
fn sparse_columns(n: usize, columns: usize, rng: &mut Rng) -> Vec<f64> {
    let mut b = vec![0.0; n * columns];
    for c in 0..columns {
        for _ in 0..12 {
            let i = ((rng.next() + 1.0) * 0.5 * n as f64) as usize % n;
            b[c * n + i] += rng.next();
        }
    }
    b
}

fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, |a, x| a.max(x.abs()))
}

#[test]
fn gram_of_forward_half_equals_the_compliance_of_full_solves() {
    for kind in [FactorKind::Supernodal, FactorKind::Simplicial] {
        let mut tissue = assembled(kind);
        let n = tissue.dof_count();
        let m = 20;
        let mut rng = Rng(0x0f0f_1234_aaaa_5555);
        let b = sparse_columns(n, m, &mut rng);
        let mut x = b.clone();
        tissue.solve_columns_with_factor(&mut x, m).unwrap();
        let bm = DMatrix::from_column_slice(n, m, &b);
        let full = bm.transpose() * DMatrix::from_column_slice(n, m, &x);
        let mut y = b.clone();
        tissue.forward_columns_with_factor(&mut y, m).unwrap();
        let ym = DMatrix::from_column_slice(n, m, &y);
        let gram = ym.transpose() * &ym;
        let scale = max_abs(full.iter().copied());
        let err = max_abs((&gram - &full).iter().copied()) / scale;
        assert!(err < 1e-12, "{kind:?}: relative difference {err:e}");
    }
}

#[test]
fn backward_of_forward_is_the_full_solve() {
    for kind in [FactorKind::Supernodal, FactorKind::Simplicial] {
        let mut tissue = assembled(kind);
        let n = tissue.dof_count();
        let mut rng = Rng(0x7777_1111_3333_9999);
        let b: Vec<f64> = (0..n).map(|_| rng.next()).collect();
        let mut full = vec![0.0; n];
        tissue.solve_with_factor(&b, &mut full).unwrap();
        let mut half = b.clone();
        tissue.forward_columns_with_factor(&mut half, 1).unwrap();
        tissue.backward_with_factor(&mut half).unwrap();
        let scale = max_abs(full.iter().copied());
        let err = max_abs(half.iter().zip(&full).map(|(a, b)| a - b)) / scale;
        assert!(err < 1e-12, "{kind:?}: relative difference {err:e}");
        // Wrong lengths are reported, not panicked on.
        assert!(tissue.backward_with_factor(&mut half[..n - 1]).is_err());
        assert!(tissue.forward_columns_with_factor(&mut half, 2).is_err());
    }
}

#[test]
fn one_vector_half_solves_match_the_many_column_ones() {
    // A single vector goes through the one-vector supernodal sweeps, two columns through faer's
    // general kernels: the same forward half, and backward(forward(b)) the full solve, with the
    // factor in either precision (the sweeps read the single one's f32 copy, faer its rounded
    // f64 values).
    let cases = [
        (FactorOrdering::NestedDissection, FactorPrecision::Double),
        (FactorOrdering::Amd, FactorPrecision::Double),
        (FactorOrdering::NestedDissection, FactorPrecision::Single),
        (FactorOrdering::Amd, FactorPrecision::Single),
    ];
    for (ordering, precision) in cases {
        let mut tissue = assembled_in(FactorKind::Supernodal, ordering, precision);
        let n = tissue.dof_count();
        let mut rng = Rng(0x2718_2818_2845_9045);
        let pair: Vec<f64> = (0..2 * n).map(|_| rng.next()).collect();
        let mut both = pair.clone();
        tissue.forward_columns_with_factor(&mut both, 2).unwrap();
        for c in 0..2 {
            let mut one = pair[c * n..(c + 1) * n].to_vec();
            tissue.forward_columns_with_factor(&mut one, 1).unwrap();
            let reference = &both[c * n..(c + 1) * n];
            let scale = max_abs(reference.iter().copied());
            let err = max_abs(one.iter().zip(reference).map(|(a, b)| a - b)) / scale;
            assert!(
                err < 1e-12,
                "{ordering:?}, {precision:?}, column {c}: forward differs by {err:e}"
            );
            let mut full = vec![0.0; n];
            tissue
                .solve_with_factor(&pair[c * n..(c + 1) * n], &mut full)
                .unwrap();
            tissue.backward_with_factor(&mut one).unwrap();
            let scale = max_abs(full.iter().copied());
            let err = max_abs(one.iter().zip(&full).map(|(a, b)| a - b)) / scale;
            assert!(
                err < 1e-12,
                "{ordering:?}, {precision:?}, column {c}: solve differs by {err:e}"
            );
        }
    }
}

#[test]
fn a_factor_stored_in_single_precision_solves_a_matrix_within_its_rounding() {
    // The single factor is computed in single precision (24-bit significands, 2^-24 = 6e-8 per
    // operation; the supernodal one then moves the solves by 1.2e-6, measured), and by more than
    // the double solve's round-off, which shows single precision is used.
    let mut rng = Rng(0x1618_0339_8874_9894);
    for kind in [FactorKind::Supernodal, FactorKind::Simplicial] {
        let mut double = assembled_in(kind, FactorOrdering::default(), FactorPrecision::Double);
        let mut single = assembled_in(kind, FactorOrdering::default(), FactorPrecision::Single);
        assert_eq!(single.factor_precision(), FactorPrecision::Single);
        let n = double.dof_count();
        let b: Vec<f64> = (0..n).map(|_| rng.next()).collect();
        let (mut x_double, mut x_single) = (vec![0.0; n], vec![0.0; n]);
        double.solve_with_factor(&b, &mut x_double).unwrap();
        single.solve_with_factor(&b, &mut x_single).unwrap();
        let scale = max_abs(x_double.iter().copied());
        let diff = max_abs(x_double.iter().zip(&x_single).map(|(a, b)| a - b)) / scale;
        assert!(
            diff > 1e-12 && diff < 1e-5,
            "{kind:?}: single and double solves differ by {diff:e}"
        );
        // The one-vector halves read the same rounded factor.
        let mut halves = b.clone();
        single.forward_columns_with_factor(&mut halves, 1).unwrap();
        single.backward_with_factor(&mut halves).unwrap();
        let err = max_abs(halves.iter().zip(&x_single).map(|(a, b)| a - b)) / scale;
        assert!(
            err < 1e-12,
            "{kind:?}: single halves differ from its solve by {err:e}"
        );
    }
}

#[test]
fn sparse_forward_gram_matches_the_dense_forward_solve() {
    for kind in [FactorKind::Supernodal, FactorKind::Simplicial] {
        for ordering in [FactorOrdering::NestedDissection, FactorOrdering::Amd] {
            let mut tissue = assembled_with(kind, ordering);
            let n = tissue.dof_count();
            let m = 25;
            let mut rng = Rng(0x3141_5926_5358_9793);
            let b = sparse_columns(n, m, &mut rng);
            // CSC of b, one column with no entries at all.
            let (mut ptr, mut idx, mut val) = (vec![0], Vec::new(), Vec::new());
            for c in 0..m {
                if c != 7 {
                    for i in 0..n {
                        if b[c * n + i] != 0.0 {
                            idx.push(i);
                            val.push(b[c * n + i]);
                        }
                    }
                }
                ptr.push(idx.len());
            }
            let mut dense = b.clone();
            dense[7 * n..8 * n].fill(0.0);
            let mut x = dense.clone();
            tissue.solve_columns_with_factor(&mut x, m).unwrap();
            let full = DMatrix::from_column_slice(n, m, &dense).transpose()
                * DMatrix::from_column_slice(n, m, &x);
            let mut y_dense = dense.clone();
            tissue.forward_columns_with_factor(&mut y_dense, m).unwrap();
            let mut y = vec![1.0; n * m];
            let mut gram = vec![0.0; m * m];
            tissue
                .forward_gram_with_factor(&ptr, &idx, &val, &mut y, &mut gram)
                .unwrap();
            let y_scale = max_abs(y_dense.iter().copied());
            let y_err = max_abs(y.iter().zip(&y_dense).map(|(a, b)| a - b)) / y_scale;
            assert!(
                y_err < 1e-12,
                "{kind:?} {ordering:?}: Y differs by {y_err:e}"
            );
            let scale = max_abs(full.iter().copied());
            let g_err = max_abs(gram.iter().zip(full.iter()).map(|(a, b)| a - b)) / scale;
            assert!(
                g_err < 1e-12,
                "{kind:?} {ordering:?}: gram differs by {g_err:e}"
            );
            assert!(gram[7 * m..8 * m].iter().all(|&v| v == 0.0));
            // Malformed input is an error.
            let bad_ptr: Vec<usize> = ptr.iter().map(|&p| p + 1).collect();
            assert!(tissue
                .forward_gram_with_factor(&bad_ptr, &idx, &val, &mut y, &mut gram)
                .is_err());
        }
    }
}

/// The foam of [`assembled_with`] with random velocities and its fixed faces moved by up to
/// 0.5 mm, assembled for one step: dynamic, or quasi-static.
fn moving(kind: FactorKind, quasi_static: bool) -> Tissue {
    let mut tissue = assembled(kind);
    let mut rng = Rng(0x2468_ace0_1357_9bdf);
    let n = tissue.positions().len();
    let v: Vec<Vector3<f64>> = (0..n)
        .map(|_| 0.01 * Vector3::new(rng.next(), rng.next(), rng.next()))
        .collect();
    tissue.set_velocities(&v).unwrap();
    let ends: Vec<Vector3<f64>> = tissue
        .positions()
        .iter()
        .map(|p| p + 5e-4 * Vector3::new(rng.next(), rng.next(), rng.next()))
        .collect();
    tissue.move_supports(&ends).unwrap();
    let loads = vec![Vector3::zeros(); n];
    if quasi_static {
        tissue.assemble_quasi_static(&loads).unwrap();
    } else {
        tissue.assemble_step(0.01, &loads).unwrap();
    }
    tissue
}

#[test]
fn split_free_motion_with_a_correction_equals_the_full_solves() {
    for kind in [FactorKind::Supernodal, FactorKind::Simplicial] {
        for quasi_static in [false, true] {
            let case = format!("{kind:?}, quasi-static {quasi_static}");
            let mut rng = Rng(0x0fed_cba9_8765_4321);
            let mut full = moving(kind, quasi_static);
            let mut split = moving(kind, quasi_static);
            let n = full.dof_count();
            let b = sparse_columns(n, 1, &mut rng);
            // Full: A dv = rhs, its predicted state, then dv += A^-1 b.
            full.free_motion().unwrap();
            let free_positions = full.predicted_positions().to_vec();
            let mut correction = vec![0.0; n];
            full.solve_with_factor(&b, &mut correction).unwrap();
            full.apply_correction(&correction).unwrap();
            // Split: y = L^-1 P rhs; the correction's forward half L^-1 P b; one backward solve.
            split.free_motion_forward().unwrap();
            assert!(
                split.apply_correction(&correction).is_err() && split.commit().is_err(),
                "{case}: the step was used before its backward half"
            );
            // The free position of a few free nodes from the halves alone: the state without
            // increment plus scale (L^-1 P e)^T y for each axis e of the node.
            let scale = split.increment_position_scale();
            let y = split.half_solved_free_motion().unwrap().to_vec();
            let nodes = split.free_nodes().to_vec();
            for &node in nodes.iter().step_by(nodes.len() / 7 + 1) {
                let dof = split.dof_of_node(node).unwrap();
                let mut e = vec![0.0; 3 * n];
                for axis in 0..3 {
                    e[axis * n + dof + axis] = 1.0;
                }
                split.forward_columns_with_factor(&mut e, 3).unwrap();
                let shift = Vector3::from_fn(|axis, _| {
                    e[axis * n..(axis + 1) * n]
                        .iter()
                        .zip(&y)
                        .map(|(a, c)| a * c)
                        .sum::<f64>()
                });
                let p = split.predicted_positions()[node] + scale * shift;
                let d = (p - free_positions[node]).norm();
                assert!(
                    d <= 1e-12,
                    "{case}: node {node}'s free position off by {d:e} m"
                );
            }
            // The fixed nodes are already where the full solve puts them.
            for node in (0..free_positions.len()).filter(|&k| split.is_fixed(k)) {
                let d = (split.predicted_positions()[node] - free_positions[node]).norm();
                assert!(d == 0.0, "{case}: fixed node {node} off by {d:e} m");
            }
            let mut y_correction = b.clone();
            split
                .forward_columns_with_factor(&mut y_correction, 1)
                .unwrap();
            split.finish_half_solved(&y_correction).unwrap();
            let size = max_abs(full.step_increment().iter().copied());
            let diff = max_abs(
                full.step_increment()
                    .iter()
                    .zip(split.step_increment())
                    .map(|(a, c)| a - c),
            );
            assert!(
                diff <= 1e-10 * size,
                "{case}: increments differ by {diff:e} (size {size:e})"
            );
            let xd = full
                .predicted_positions()
                .iter()
                .zip(split.predicted_positions())
                .map(|(a, c)| (a - c).norm())
                .fold(0.0, f64::max);
            assert!(
                xd <= 1e-12,
                "{case}: predicted positions differ by {xd:e} m"
            );
            split.commit().unwrap();
        }
    }
}
