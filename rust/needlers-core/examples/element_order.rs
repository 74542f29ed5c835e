//! Linear against quadratic tetrahedra for the foam's field beside a needle-like line load: the
//! static, small-strain displacement of the default scene's foam block (its size, Young's modulus,
//! Poisson's ratio and fixed faces) under a uniform lateral line load along the insertion axis,
//! on uniform grids split into six tetrahedra each (the scenes' box mesh), with 4-node (P1) or 10-node
//! (P2, edge midpoints) elements. It prints, per mesh, its nodes, reduced DOFs, the stored entries of
//! the matrix and of its Cholesky factor (the scenes' nested-dissection ordering), and the load-wise
//! displacement at fixed material points 10, 15 and 20 mm from the axis: the quantity of the
//! convergence study that keeps the default scene's mesh at 7 mm.
//!
//! A P2 grid of spacing `h` has exactly the nodes of the P1 grid of spacing `h / 2`, so the two
//! element orders compare at equal node counts; the finest P2 grid is the reference.
//!
//! Run: `cargo run --release -p needlers-core --example element_order` (`LOAD_DEPTH_MM`, default
//! 80: the loaded length of the axis from the top face; `FINEST=0` skips the finest grids of each
//! order, which take about 1 GB together).

use std::collections::HashMap;
use std::time::Instant;

use nalgebra::{Matrix3, Vector3};
use needlers_core::mesh::{box_mesh, TetMesh};
use needlers_core::scene::{FoamFace, SceneConfig, TissueConfig};
use needlers_core::sparse::{nested_dissection, BlockPattern, FactorKind, SparseCholesky};

/// Lateral line load (N/m along the axis), in `+x`: 0.4 N over 80 mm, the size of the convergence
/// study's pivot force sum (the response is linear, so only the ratios between meshes matter).
const LINE_LOAD_N_M: f64 = 5.0;

/// Directions from the axis (unit, `+x` along the load, `+y` across it), distances from it (m) and
/// depths (m) of the probes.
const PROBE_DIRECTIONS: [(&str, [f64; 2]); 2] = [("along", [1.0, 0.0]), ("across", [0.0, 1.0])];
const PROBE_RADII_M: [f64; 3] = [0.010, 0.015, 0.020];
const PROBE_DEPTHS_M: [f64; 3] = [0.02, 0.04, 0.06];

/// A P2 element's edges, by local vertex: node `4 + k` is the midpoint of `EDGES[k]`.
const EDGES: [[usize; 2]; 6] = [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]];

/// The degree-2 rule on a tetrahedron: four points `(a, b, b, b)` and permutations, equal weights.
const GAUSS_A: f64 = 0.585_410_196_624_968_5;
const GAUSS_B: f64 = 0.138_196_601_125_010_5;

struct Mesh {
    /// The foam block: size, material and fixed faces.
    foam: TissueConfig,
    /// The scenes' box mesh of the grid's vertices (its node order and locator).
    vertices: TetMesh,
    /// Node positions (m): the vertices, then (P2) the edge midpoints.
    nodes: Vec<Vector3<f64>>,
    /// Element nodes: the 4 vertices of the box mesh's element, then (P2) the midpoints of `EDGES`.
    elements: Vec<Vec<usize>>,
    quadratic: bool,
}

impl Mesh {
    fn new(foam: &TissueConfig, cells: [usize; 3], quadratic: bool) -> needlers_core::Result<Mesh> {
        let vertices = box_mesh(foam.size_m, cells)?;
        let mut nodes = vertices.nodes().to_vec();
        let mut midpoints: HashMap<(usize, usize), usize> = HashMap::new();
        let mut elements = Vec::with_capacity(vertices.tet_count());
        for tet in vertices.tets() {
            let mut element = tet.to_vec();
            if quadratic {
                for [a, b] in EDGES {
                    let key = (tet[a].min(tet[b]), tet[a].max(tet[b]));
                    let id = *midpoints.entry(key).or_insert_with(|| {
                        nodes.push(0.5 * (nodes[key.0] + nodes[key.1]));
                        nodes.len() - 1
                    });
                    element.push(id);
                }
            }
            elements.push(element);
        }
        Ok(Mesh {
            foam: foam.clone(),
            vertices,
            nodes,
            elements,
            quadratic,
        })
    }

    /// Whether a node lies on one of the foam's fixed faces.
    fn fixed(&self, p: &Vector3<f64>) -> bool {
        self.foam
            .fixed_faces
            .iter()
            .any(|&face| on_face(face, &self.foam.size_m, p))
    }

    /// Lame's parameters of the foam (Pa).
    fn lame(&self) -> (f64, f64) {
        let (e, nu) = (self.foam.young_pa, self.foam.poisson);
        (
            e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
            e / (2.0 * (1.0 + nu)),
        )
    }
}

/// Whether `p` (m) lies on `face` of a block of `size_m` centred on the axis in `x` and `y`, with
/// its top face at `z = 0`.
fn on_face(face: FoamFace, size_m: &[f64; 3], p: &Vector3<f64>) -> bool {
    let tol = 1e-9;
    let (hx, hy) = (0.5 * size_m[0], 0.5 * size_m[1]);
    match face {
        FoamFace::Top => p.z < tol,
        FoamFace::Bottom => p.z > size_m[2] - tol,
        FoamFace::Sides => p.x.abs() > hx - tol || p.y.abs() > hy - tol,
        FoamFace::XMin => p.x < -hx + tol,
        FoamFace::XMax => p.x > hx - tol,
        FoamFace::YMin => p.y < -hy + tol,
        FoamFace::YMax => p.y > hy - tol,
    }
}

/// Shape functions of an element at barycentric coordinates `l`.
fn shape(l: &[f64; 4], quadratic: bool) -> Vec<f64> {
    if !quadratic {
        return l.to_vec();
    }
    let mut n: Vec<f64> = l.iter().map(|&li| li * (2.0 * li - 1.0)).collect();
    n.extend(EDGES.iter().map(|&[a, b]| 4.0 * l[a] * l[b]));
    n
}

/// Shape-function gradients (1/m) at barycentric coordinates `l`, from the barycentric
/// coordinates' gradients `g`.
fn shape_gradients(l: &[f64; 4], g: &[Vector3<f64>; 4], quadratic: bool) -> Vec<Vector3<f64>> {
    if !quadratic {
        return g.to_vec();
    }
    let mut d: Vec<Vector3<f64>> = (0..4).map(|i| g[i] * (4.0 * l[i] - 1.0)).collect();
    d.extend(
        EDGES
            .iter()
            .map(|&[a, b]| (g[b] * l[a] + g[a] * l[b]) * 4.0),
    );
    d
}

/// Isotropic small-strain stiffness of element `e` (row-major, `3 n x 3 n`, `n` its nodes).
fn element_stiffness(mesh: &Mesh, e: usize) -> Vec<f64> {
    let v = &mesh.elements[e];
    let x0 = mesh.nodes[v[0]];
    let jac = Matrix3::from_columns(&[
        mesh.nodes[v[1]] - x0,
        mesh.nodes[v[2]] - x0,
        mesh.nodes[v[3]] - x0,
    ]);
    let volume = jac.determinant().abs() / 6.0;
    let inv = jac.try_inverse().expect("a non-degenerate element");
    // Gradients of the barycentric coordinates: rows of J^-1, and minus their sum.
    let (g1, g2, g3) = (
        inv.row(0).transpose(),
        inv.row(1).transpose(),
        inv.row(2).transpose(),
    );
    let g = [-(g1 + g2 + g3), g1, g2, g3];
    let (lambda, mu) = mesh.lame();
    let n = v.len();
    let mut k = vec![0.0; 9 * n * n];
    let points: Vec<[f64; 4]> = if mesh.quadratic {
        (0..4)
            .map(|q| {
                let mut l = [GAUSS_B; 4];
                l[q] = GAUSS_A;
                l
            })
            .collect()
    } else {
        vec![[0.25; 4]]
    };
    let weight = volume / points.len() as f64;
    for l in &points {
        let d = shape_gradients(l, &g, mesh.quadratic);
        for a in 0..n {
            for b in 0..n {
                let dot = d[a].dot(&d[b]);
                for i in 0..3 {
                    for j in 0..3 {
                        let mut value = lambda * d[a][i] * d[b][j] + mu * d[a][j] * d[b][i];
                        if i == j {
                            value += mu * dot;
                        }
                        k[(3 * a + i) * 3 * n + 3 * b + j] += weight * value;
                    }
                }
            }
        }
    }
    k
}

/// Consistent nodal forces (N) of the line load along the axis `x = y = 0`, `0 <= z <= depth_m`.
fn line_load(mesh: &Mesh, depth_m: f64) -> Vec<Vector3<f64>> {
    let mut f = vec![Vector3::zeros(); mesh.nodes.len()];
    let on_axis = |p: &Vector3<f64>| p.x.abs() < 1e-9 && p.y.abs() < 1e-9;
    // Every axis edge belongs to several elements: load each edge once.
    let mut seen = std::collections::HashSet::new();
    for tet in &mesh.elements {
        for (k, &[a, b]) in EDGES.iter().enumerate() {
            let (pa, pb) = (mesh.nodes[tet[a]], mesh.nodes[tet[b]]);
            let key = (tet[a].min(tet[b]), tet[a].max(tet[b]));
            if !(on_axis(&pa) && on_axis(&pb)) || pa.z.max(pb.z) > depth_m + 1e-9 {
                continue;
            }
            if !seen.insert(key) {
                continue;
            }
            let force = Vector3::x() * (LINE_LOAD_N_M * (pa.z - pb.z).abs());
            if mesh.quadratic {
                f[tet[a]] += force / 6.0;
                f[tet[b]] += force / 6.0;
                f[tet[4 + k]] += force * (2.0 / 3.0);
            } else {
                f[tet[a]] += force / 2.0;
                f[tet[b]] += force / 2.0;
            }
        }
    }
    f
}

struct Solved {
    nodes: usize,
    dofs: usize,
    matrix_nnz: usize,
    factor_nnz: usize,
    factor_s: f64,
    /// Load-wise displacement (m) at each probe: direction, then radius, then depth.
    probes: Vec<f64>,
}

fn solve(mesh: &Mesh, depth_m: f64) -> needlers_core::Result<Solved> {
    // Free nodes, numbered in node order.
    let mut free_of_node = vec![None; mesh.nodes.len()];
    let mut free_nodes = Vec::new();
    for (i, p) in mesh.nodes.iter().enumerate() {
        if !mesh.fixed(p) {
            free_of_node[i] = Some(free_nodes.len());
            free_nodes.push(i);
        }
    }
    let groups: Vec<Vec<usize>> = mesh
        .elements
        .iter()
        .map(|tet| tet.iter().filter_map(|&n| free_of_node[n]).collect())
        .collect();
    let coords: Vec<Vector3<f64>> = free_nodes.iter().map(|&n| mesh.nodes[n]).collect();
    let mut neighbours = vec![Vec::new(); free_nodes.len()];
    for g in &groups {
        for &a in g {
            neighbours[a].extend(g.iter().copied().filter(|&b| b != a));
        }
    }
    for list in &mut neighbours {
        list.sort_unstable();
        list.dedup();
    }
    // The scenes' ordering: nested dissection of the nodes, the pattern stored in that order.
    let order = nested_dissection(&coords, &neighbours);
    let mut position = vec![0; order.len()];
    for (k, &node) in order.iter().enumerate() {
        position[node] = k;
    }
    let permuted: Vec<Vec<usize>> = groups
        .iter()
        .map(|g| g.iter().map(|&k| position[k]).collect())
        .collect();
    let pattern = BlockPattern::from_groups(free_nodes.len(), permuted.iter().map(Vec::as_slice));
    let mut values = vec![0.0; pattern.nnz()];
    for (e, tet) in mesh.elements.iter().enumerate() {
        let k = element_stiffness(mesh, e);
        let n = tet.len();
        for a in 0..n {
            let Some(ra) = free_of_node[tet[a]].map(|f| position[f]) else {
                continue;
            };
            for b in 0..n {
                let Some(rb) = free_of_node[tet[b]].map(|f| position[f]) else {
                    continue;
                };
                for i in 0..3 {
                    for j in 0..3 {
                        let (row, col) = (3 * ra + i, 3 * rb + j);
                        if row < col {
                            continue;
                        }
                        let slot = pattern.slot(row, col).expect("coupled nodes are stored");
                        values[slot] += k[(3 * a + i) * 3 * n + 3 * b + j];
                    }
                }
            }
        }
    }
    let dof_of_index: Vec<usize> = order
        .iter()
        .flat_map(|&k| [3 * k, 3 * k + 1, 3 * k + 2])
        .collect();
    let mut cholesky =
        SparseCholesky::with_permuted_pattern(&pattern, FactorKind::Auto, &dof_of_index)?;
    let t0 = Instant::now();
    cholesky.factorize(&values)?;
    let factor_s = t0.elapsed().as_secs_f64();
    let load = line_load(mesh, depth_m);
    let mut u: Vec<f64> = free_nodes
        .iter()
        .flat_map(|&n| [load[n].x, load[n].y, load[n].z])
        .collect();
    cholesky.solve_in_place(&mut u)?;
    let mut probes = Vec::new();
    for (_, [dx, dy]) in PROBE_DIRECTIONS {
        for (r, z) in PROBE_RADII_M
            .iter()
            .flat_map(|&r| PROBE_DEPTHS_M.iter().map(move |&z| (r, z)))
        {
            let p = Vector3::new(dx * r, dy * r, z);
            let (e, l) = mesh
                .vertices
                .locate(&p)
                .expect("the probes lie inside the foam");
            let n = shape(&l, mesh.quadratic);
            let ux: f64 = mesh.elements[e]
                .iter()
                .zip(&n)
                .filter_map(|(&node, &w)| free_of_node[node].map(|f| w * u[3 * f]))
                .sum();
            probes.push(ux);
        }
    }
    Ok(Solved {
        nodes: mesh.nodes.len(),
        dofs: 3 * free_nodes.len(),
        matrix_nnz: pattern.nnz(),
        factor_nnz: cholesky.factor_nnz(),
        factor_s,
        probes,
    })
}

/// The patch test of an element order: under a linear displacement field `u = A x` every element
/// carries the same uniform stress `sigma`, so the assembled forces `K u` cancel at the nodes inside
/// the block, and the strain energy `u^T K u` is `sigma : epsilon` times the block's volume. Returns
/// the largest interior force over the largest force on the boundary, and the energy's relative
/// error.
fn patch_test(foam: &TissueConfig, quadratic: bool) -> needlers_core::Result<(f64, f64)> {
    let mesh = Mesh::new(foam, [2, 2, 2], quadratic)?;
    let a = Matrix3::new(
        0.010, 0.004, -0.002, 0.003, -0.006, 0.005, 0.001, 0.002, 0.008,
    );
    let u: Vec<Vector3<f64>> = mesh.nodes.iter().map(|x| a * x).collect();
    let mut f: Vec<Vector3<f64>> = vec![Vector3::zeros(); mesh.nodes.len()];
    for (e, tet) in mesh.elements.iter().enumerate() {
        let k = element_stiffness(&mesh, e);
        let n = tet.len();
        for (p, &na) in tet.iter().enumerate() {
            for (q, &nb) in tet.iter().enumerate() {
                for i in 0..3 {
                    for j in 0..3 {
                        f[na][i] += k[(3 * p + i) * 3 * n + 3 * q + j] * u[nb][j];
                    }
                }
            }
        }
    }
    let on_boundary = |x: &Vector3<f64>| {
        [FoamFace::Top, FoamFace::Bottom, FoamFace::Sides]
            .into_iter()
            .any(|face| on_face(face, &foam.size_m, x))
    };
    let (mut inside, mut outside) = (0.0_f64, 0.0_f64);
    for (x, force) in mesh.nodes.iter().zip(&f) {
        if on_boundary(x) {
            outside = outside.max(force.norm());
        } else {
            inside = inside.max(force.norm());
        }
    }
    let energy: f64 = u.iter().zip(&f).map(|(u, f)| u.dot(f)).sum();
    let strain = 0.5 * (a + a.transpose());
    let (lambda, mu) = mesh.lame();
    let stress = Matrix3::identity() * (lambda * strain.trace()) + strain * (2.0 * mu);
    let volume: f64 = foam.size_m.iter().product();
    let exact = volume * stress.component_mul(&strain).sum();
    Ok((inside / outside, (energy - exact).abs() / exact))
}

fn main() -> needlers_core::Result<()> {
    let foam = SceneConfig::default_scene()?.tissue;
    for quadratic in [false, true] {
        let (forces, energy) = patch_test(&foam, quadratic)?;
        let order = if quadratic { "P2" } else { "P1" };
        eprintln!(
            "patch test, {order}: interior / boundary force {forces:.1e}, strain energy off by {energy:.1e}"
        );
        if forces > 1e-10 || energy > 1e-10 {
            return Err(needlers_core::NeedlersError::Solver(format!(
                "the {order} patch test fails (interior / boundary force {forces:e}, energy off by \
                 {energy:e}): the element is wrong"
            )));
        }
    }
    let depth_m = std::env::var("LOAD_DEPTH_MM")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .map_or(0.08, |mm| 1e-3 * mm);
    let finest = !matches!(std::env::var("FINEST").as_deref(), Ok("0"));
    // (label, cells per axis, quadratic); even counts across keep the axis on grid lines. P2 on a
    // grid has the nodes of P1 on the grid twice as fine, so the rows pair up by node count.
    let mut meshes = vec![
        ("P1 10 mm", [10, 10, 14], false),
        ("P1 7.1 mm", [14, 14, 20], false),
        ("P1 5 mm", [20, 20, 28], false),
        ("P2 16.7 mm", [6, 6, 8], true),
        ("P2 12.5 mm", [8, 8, 12], true),
        ("P2 10 mm", [10, 10, 14], true),
    ];
    if finest {
        meshes.push(("P1 3.6 mm", [28, 28, 40], false));
        meshes.push(("P2 7.1 mm", [14, 14, 20], true));
    }
    let mut results = Vec::new();
    for (label, cells, quadratic) in &meshes {
        let mesh = Mesh::new(&foam, *cells, *quadratic)?;
        let solved = solve(&mesh, depth_m)?;
        eprintln!(
            "{label}: {} nodes, factorised in {:.2} s",
            solved.nodes, solved.factor_s
        );
        results.push((label, solved));
    }
    // The last grid is the finest P2 one.
    let reference = results.last().expect("grids to compare").1.probes.clone();
    println!(
        "load {LINE_LOAD_N_M} N/m in x along x = y = 0 from z = 0 to {:.0} mm; u_x (um) at 10, 15 and 20 mm \
         from the axis along the load (x) and across it (y), each the mean over z = 20, 40, 60 mm, and \
         its difference to the finest P2 grid",
        1e3 * depth_m
    );
    let mut header = String::from("| mesh | nodes | DOFs | matrix entries | factor entries |");
    let mut rule = String::from("|---|---:|---:|---:|---:|");
    for (direction, _) in PROBE_DIRECTIONS {
        for r in PROBE_RADII_M {
            header.push_str(&format!(" {direction} {:.0} mm |", 1e3 * r));
            rule.push_str("---:|");
        }
    }
    println!("{header}\n{rule}");
    let d = PROBE_DEPTHS_M.len();
    let mean =
        |v: &[f64], probe: usize| v[probe * d..(probe + 1) * d].iter().sum::<f64>() / d as f64;
    for (label, s) in &results {
        let mut row = format!(
            "| {label} | {} | {} | {} | {} |",
            s.nodes, s.dofs, s.matrix_nnz, s.factor_nnz
        );
        for probe in 0..PROBE_DIRECTIONS.len() * PROBE_RADII_M.len() {
            let (value, reference) = (mean(&s.probes, probe), mean(&reference, probe));
            row.push_str(&format!(
                " {:.1} ({:+.1} %) |",
                1e6 * value,
                100.0 * (value - reference) / reference.abs()
            ));
        }
        println!("{row}");
    }
    Ok(())
}
