//! Nested-dissection ordering: a valid permutation whose separators separate, and tissue solves
//! that agree with the AMD-ordered factorisation to round-off.

use nalgebra::Vector3;
use needlers_core::mesh::{box_mesh, BoxFace};
use needlers_core::sparse::{nested_dissection, FactorKind, FactorOrdering};
use needlers_core::tissue::{Rayleigh, Tissue};

use crate::tissue_support::TEST_FOAM;

fn adjacency(n: usize, tets: &[[usize; 4]]) -> Vec<Vec<usize>> {
    let mut nb = vec![Vec::new(); n];
    for t in tets {
        for &a in t {
            nb[a].extend(t.iter().copied().filter(|&b| b != a));
        }
    }
    for l in &mut nb {
        l.sort_unstable();
        l.dedup();
    }
    nb
}

/// Fill of the symbolic elimination in `order` (number of entries of L below the diagonal),
/// by eliminating on explicit node sets: small graphs only.
fn fill(order: &[usize], nb: &[Vec<usize>]) -> usize {
    let n = order.len();
    let mut pos = vec![0; n];
    for (k, &v) in order.iter().enumerate() {
        pos[v] = k;
    }
    let mut sets: Vec<std::collections::BTreeSet<usize>> = (0..n)
        .map(|v| nb[v].iter().map(|&u| pos[u]).collect())
        .collect();
    let mut total = 0;
    for k in 0..n {
        let v = order[k];
        let later: Vec<usize> = sets[pos[v]].iter().copied().filter(|&j| j > k).collect();
        total += later.len();
        for &a in &later {
            for &b in &later {
                if a != b {
                    sets[a].insert(b);
                }
            }
        }
    }
    total
}

#[test]
fn nested_dissection_is_a_permutation_and_reduces_fill_on_a_grid() {
    let mesh = box_mesh([0.1, 0.1, 0.14], [6, 6, 8]).unwrap();
    let n = mesh.node_count();
    let nb = adjacency(n, mesh.tets());
    let order = nested_dissection(mesh.nodes(), &nb);
    let mut seen = vec![false; n];
    for &v in &order {
        assert!(!seen[v], "node {v} ordered twice");
        seen[v] = true;
    }
    assert_eq!(order.len(), n);
    let natural: Vec<usize> = (0..n).collect();
    let (nd, nat) = (fill(&order, &nb), fill(&natural, &nb));
    assert!(
        nd < nat,
        "fill {nd} with nested dissection, {nat} in natural order"
    );
}

#[test]
fn irregular_coordinates_still_give_a_permutation() {
    let mesh = box_mesh([0.1, 0.1, 0.1], [4, 4, 4]).unwrap();
    let n = mesh.node_count();
    let nb = adjacency(n, mesh.tets());
    // Coincident and jittered coordinates: the bisection falls back instead of looping.
    let coords: Vec<Vector3<f64>> = mesh
        .nodes()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if i % 3 == 0 {
                Vector3::zeros()
            } else {
                p * (1.0 + 1e-3 * (i % 7) as f64)
            }
        })
        .collect();
    let mut order = nested_dissection(&coords, &nb);
    order.sort_unstable();
    assert_eq!(order, (0..n).collect::<Vec<_>>());
}

#[test]
fn nested_dissection_and_amd_solve_alike() {
    let mesh = box_mesh([0.1, 0.1, 0.14], [4, 4, 6]).unwrap();
    let mut fixed = mesh.nodes_on_face(BoxFace::ZMax, 1e-9);
    fixed.extend(mesh.nodes_on_face(BoxFace::XMin, 1e-9));
    let mut loads = vec![Vector3::zeros(); mesh.node_count()];
    let top = mesh.nodes_where(|p| p.norm() < 1e-9)[0];
    loads[top] = Vector3::new(0.05, -0.02, 0.3);
    let mut increments = Vec::new();
    for kind in [FactorKind::Supernodal, FactorKind::Simplicial] {
        for ordering in [FactorOrdering::Amd, FactorOrdering::NestedDissection] {
            let mut tissue = Tissue::with_factorization(
                mesh.clone(),
                TEST_FOAM,
                &fixed,
                Rayleigh {
                    mass: 0.0,
                    stiffness: 0.0,
                },
                kind,
                ordering,
            )
            .unwrap();
            // From the same (rest) state the increments agree to round-off times the
            // conditioning of A.
            tissue.assemble_step(0.01, &loads).unwrap();
            tissue.free_motion().unwrap();
            increments.push(tissue.step_increment().to_vec());
            // Later states differ by round-off amplified over the steps, so there the check is
            // the residual of each solve: A dv = c_m M dv - c_k (-K dv) against b.
            for _ in 0..3 {
                tissue.commit().unwrap();
                tissue.assemble_step(0.01, &loads).unwrap();
                tissue.free_motion().unwrap();
            }
            let residual = relative_residual(&mut tissue, 0.01);
            assert!(
                residual < 1e-13,
                "{kind:?} {ordering:?}: relative residual {residual:e}"
            );
        }
    }
    let reference = &increments[0];
    let scale = reference.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    assert!(scale > 0.0);
    for other in &increments[1..] {
        let diff = reference
            .iter()
            .zip(other)
            .fold(0.0_f64, |a, (x, y)| a.max((x - y).abs()));
        assert!(
            diff / scale < 1e-12,
            "relative difference {:e}",
            diff / scale
        );
    }
}

/// `|A dv - b| / |b|` for the solved increment of the step in progress (Rayleigh damping off).
fn relative_residual(tissue: &mut Tissue, h: f64) -> f64 {
    let n = tissue.positions().len();
    let dv_reduced = tissue.step_increment().to_vec();
    let b = tissue.step_rhs().to_vec();
    let free = tissue.free_nodes().to_vec();
    let mut dv = vec![Vector3::zeros(); n];
    for (k, &node) in free.iter().enumerate() {
        dv[node] = Vector3::new(
            dv_reduced[3 * k],
            dv_reduced[3 * k + 1],
            dv_reduced[3 * k + 2],
        );
    }
    let mut k_dv = vec![Vector3::zeros(); n];
    tissue.tangent_product(&dv, &mut k_dv).unwrap();
    let masses = tissue.masses().to_vec();
    let (mut num, mut den) = (0.0_f64, 0.0_f64);
    for (k, &node) in free.iter().enumerate() {
        // A dv = M dv + h^2 (sum R K R^T) dv, and tangent_product gives -(sum R K R^T) dv.
        let a_dv = masses[node] * dv[node] - h * h * k_dv[node];
        for c in 0..3 {
            num = num.max((a_dv[c] - b[3 * k + c]).abs());
            den = den.max(b[3 * k + c].abs());
        }
    }
    num / den
}
