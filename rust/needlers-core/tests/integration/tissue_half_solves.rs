//! The two halves of a tissue solve: the Gram matrix of the forward half equals `B^T A^-1 B`
//! from full solves, the sparse forward solve with its per-supernode Gram product agrees with the
//! dense one, and backward(forward(b)) is the full solve, for both Cholesky kernels and orderings.

use nalgebra::{DMatrix, Vector3};
use needlers_core::mesh::{box_mesh, BoxFace};
use needlers_core::sparse::{FactorKind, FactorOrdering};
use needlers_core::tissue::{Rayleigh, Tissue};

use crate::random_support::Rng;
use crate::tissue_support::TEST_FOAM;

/// A container-fixed foam block, deformed a little and assembled for one dynamic step.
fn assembled(kind: FactorKind) -> Tissue {
    assembled_with(kind, FactorOrdering::default())
}

fn assembled_with(kind: FactorKind, ordering: FactorOrdering) -> Tissue {
    let mesh = box_mesh([0.1, 0.1, 0.14], [4, 4, 5]).unwrap();
    let mut fixed = Vec::new();
    for face in [BoxFace::ZMax, BoxFace::XMin, BoxFace::XMax] {
        fixed.extend(mesh.nodes_on_face(face, 1e-9));
    }
    let mut tissue =
        Tissue::with_factorization(mesh, TEST_FOAM, &fixed, Rayleigh::default(), kind, ordering)
            .unwrap();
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
