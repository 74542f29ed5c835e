//! Tissue step cost versus mesh size: symbolic analysis, assembly, numeric factorisation, solve
//! and a full backward-Euler step on the default foam block (100 x 100 x 140 mm, bottom and sides
//! fixed, 0.3 N at the top centre, dt = 0.01 s, Rayleigh 0.1 / 0.1). Prints medians in ms.
//!
//! Run: `cargo bench -p needlers-core --bench tissue`; `NEEDLERS_BENCH_MAX_NODES` skips larger meshes.

use std::time::Instant;

use nalgebra::Vector3;
use needlers_core::mesh::{box_mesh, BoxFace, TetMesh};
use needlers_core::scene::SceneConfig;
use needlers_core::sparse::{FactorKind, FactorOrdering};
use needlers_core::tissue::{Rayleigh, StepTimings, Tissue};
use needlers_core::Result;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn container(mesh: &TetMesh) -> Vec<usize> {
    let mut fixed: Vec<usize> = [
        BoxFace::ZMax,
        BoxFace::XMin,
        BoxFace::XMax,
        BoxFace::YMin,
        BoxFace::YMax,
    ]
    .iter()
    .flat_map(|&f| mesh.nodes_on_face(f, 1e-9))
    .collect();
    fixed.sort_unstable();
    fixed.dedup();
    fixed
}

fn run(mesh: TetMesh, kind: FactorKind, ordering: FactorOrdering, steps: usize) -> Result<()> {
    let (nodes, tets) = (mesh.node_count(), mesh.tet_count());
    let fixed = container(&mesh);
    let mut forces = vec![Vector3::zeros(); nodes];
    if let Some(&c) = mesh.nodes_where(|p| p.norm() < 1e-9).first() {
        forces[c] = Vector3::new(0.0, 0.0, 0.3);
    }
    let rayleigh = Rayleigh {
        mass: 0.1,
        stiffness: 0.1,
    };
    // The default scene's foam.
    let foam = SceneConfig::default_scene()?.tissue.material();
    let t = Instant::now();
    let mut tissue = Tissue::with_factorization(mesh, foam, &fixed, rayleigh, kind, ordering)?;
    let setup_ms = 1e3 * t.elapsed().as_secs_f64();
    let mut timings: Vec<StepTimings> = Vec::with_capacity(steps);
    let mut totals = Vec::with_capacity(steps);
    for _ in 0..steps {
        let t = Instant::now();
        tissue.step(0.01, &forces)?;
        totals.push(1e3 * t.elapsed().as_secs_f64());
        timings.push(tissue.last_step_timings());
    }
    let med = |f: fn(&StepTimings) -> f64| median(timings.iter().map(|t| 1e3 * f(t)).collect());
    let (a_nnz, l_nnz) = tissue.matrix_nnz();
    println!(
        "{:>6} {:>6} {:>6} {:>11} {:>5} {:>8} {:>9} {:>8.1} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>8.3} {:>8.2}",
        nodes,
        tets,
        tissue.dof_count(),
        format!("{kind:?}{}", if tissue.is_supernodal() { "/sn" } else { "/simp" }),
        match ordering {
            FactorOrdering::Amd => "AMD",
            FactorOrdering::NestedDissection => "ND",
        },
        a_nnz,
        l_nnz,
        setup_ms,
        med(|t| t.rotations_s),
        med(|t| t.assembly_s),
        med(|t| t.factorization_s),
        med(|t| t.rhs_s),
        med(|t| t.solve_s),
        median(totals),
    );
    Ok(())
}

fn main() -> Result<()> {
    println!(
        "{:>6} {:>6} {:>6} {:>11} {:>5} {:>8} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "nodes",
        "tets",
        "dofs",
        "cholesky",
        "order",
        "nnz(A)",
        "nnz(L)",
        "setup",
        "rotate",
        "assemble",
        "factor",
        "rhs",
        "solve",
        "step"
    );
    println!("(times in ms; step columns are medians over repeated steps)");
    let max_nodes = std::env::var("NEEDLERS_BENCH_MAX_NODES")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .unwrap_or(usize::MAX);
    // The uniform grids, and the default scene's graded grid (3 549 nodes).
    let graded = SceneConfig::default_scene()?;
    let mut meshes: Vec<(TetMesh, usize)> = Vec::new();
    for (cells, steps) in [
        ([7, 7, 9], 21),
        ([8, 8, 12], 21),
        ([10, 10, 14], 15),
        ([14, 14, 19], 9),
        ([16, 16, 18], 7),
        ([20, 20, 24], 5),
    ] {
        if (cells[0] + 1) * (cells[1] + 1) * (cells[2] + 1) <= max_nodes {
            meshes.push((box_mesh([0.1, 0.1, 0.14], cells)?, steps));
        }
        if cells == [10, 10, 14] && graded.tissue.node_count() <= max_nodes {
            meshes.push((graded.tissue.mesh()?, 15));
        }
    }
    for (mesh, steps) in meshes {
        for (kind, ordering) in [
            (FactorKind::Auto, FactorOrdering::NestedDissection),
            (FactorKind::Auto, FactorOrdering::Amd),
            (FactorKind::Simplicial, FactorOrdering::NestedDissection),
            (FactorKind::Supernodal, FactorOrdering::NestedDissection),
        ] {
            run(mesh.clone(), kind, ordering, steps)?;
        }
    }
    Ok(())
}
