//! The interface compliance's equivalent radius, measured: a uniform line load on the linear
//! tetrahedra of a box mesh, in plane strain (lateral) and anti-plane shear (axial), against the
//! logarithmic field of Kelvin's solution.
//!
//! Far from the line (a few elements) the mesh follows `u(r) = -B p ln r + const`; on the line it
//! stops short. The equivalent radius `r_eq` is where the far-field log, continued inwards, reaches
//! the mesh's displacement of the loaded line: `u_line - u(r) = B p ln(r / r_eq)`.

use nalgebra::Vector3;
use needlers_core::insertion::{node_line_lateral_factor, Interface, NODE_LINE_AXIAL_FACTOR};
use needlers_core::mesh::{box_mesh, BoxFace};
use needlers_core::tissue::{Material, Prescribed, Rayleigh, StaticLoad, Tissue};

const CELLS: usize = 32;
const H_M: f64 = 0.01;
const LAYERS: usize = 2;

/// `(r / h, u_line - <u>(r))` pairs per unit line load (m per N/m), for a line at
/// `(x0, y0)` (m) loaded along `dir` (x: plane strain, z: anti-plane).
/// A line load at `offset_in_cell` (in elements from a node line) in a box of `CELLS` x `CELLS`
/// cubes of edge `H_M` across, `LAYERS` cells of `layer_m` deep. Returns `u_line - <u>(r)` per
/// unit load at the radii `radii_h` (in elements), the interface of the material, and the
/// node-pair rule's `r_eq / h` for the line.
fn line_response(
    offset_in_cell: [f64; 2],
    axial: bool,
    radii_h: &[f64],
    poisson: f64,
    layer_m: f64,
) -> (Vec<f64>, Interface, f64) {
    let size = [
        CELLS as f64 * H_M,
        CELLS as f64 * H_M,
        LAYERS as f64 * layer_m,
    ];
    let mesh = box_mesh(size, [CELLS, CELLS, LAYERS]).unwrap();
    let mut fixed = Vec::new();
    for face in [BoxFace::XMin, BoxFace::XMax, BoxFace::YMin, BoxFace::YMax] {
        fixed.extend(mesh.nodes_on_face(face, 1e-9));
    }
    fixed.sort_unstable();
    fixed.dedup();
    let nodes = mesh.nodes().to_vec();
    let tets = mesh.tets().to_vec();
    let material = Material {
        young_pa: 3e4,
        poisson,
        density_kg_m3: 40.0,
    };
    let interface = Interface::new(material.young_pa, material.poisson, 1e-3).unwrap();
    let mut tissue = Tissue::new(
        mesh,
        material,
        &fixed,
        Rayleigh {
            mass: 0.0,
            stiffness: 0.0,
        },
    )
    .unwrap();
    let dir = if axial { Vector3::z() } else { Vector3::x() };
    // Plane strain / anti-plane: the components out of the problem's plane are held at zero.
    let mut prescribed = Vec::new();
    for n in 0..nodes.len() {
        if fixed.binary_search(&n).is_ok() {
            continue;
        }
        for axis in 0..3 {
            let in_problem = if axial { axis == 2 } else { axis < 2 };
            if !in_problem {
                prescribed.push(Prescribed::axis(n, axis, 0.0));
            }
        }
    }
    let (x0, y0) = (offset_in_cell[0] * H_M, offset_in_cell[1] * H_M);
    let depth = LAYERS as f64 * layer_m;
    let samples = 8 * LAYERS;
    let zs: Vec<f64> = (0..samples)
        .map(|k| (k as f64 + 0.5) * depth / samples as f64)
        .collect();
    let locator_mesh = box_mesh(size, [CELLS, CELLS, LAYERS]).unwrap();
    let locate = |p: Vector3<f64>| locator_mesh.locate(&p).expect("inside the mesh");
    let mut predicted_log = 0.0;
    for &z in &zs {
        let (tet, w) = locate(Vector3::new(x0, y0, z));
        let corners = tets[tet].map(|n| nodes[n]);
        let row = (!axial).then_some(&dir);
        predicted_log += interface
            .equivalent_radius_m(&corners, &w, &Vector3::z(), row)
            .ln();
    }
    let predicted = (predicted_log / zs.len() as f64).exp() / H_M;
    let mut forces = vec![Vector3::zeros(); nodes.len()];
    let load_per_point = depth / samples as f64; // 1 N/m over the depth
    for &z in &zs {
        let (tet, w) = locate(Vector3::new(x0, y0, z));
        for k in 0..4 {
            forces[tets[tet][k]] += dir * (w[k] * load_per_point);
        }
    }
    let u = tissue
        .solve_static_linear(&StaticLoad { forces, prescribed })
        .unwrap();
    let at = |p: Vector3<f64>| {
        let (tet, w) = locate(p);
        (0..4)
            .map(|k| w[k] * u[tets[tet][k]].dot(&dir))
            .sum::<f64>()
    };
    let u_line = zs.iter().map(|&z| at(Vector3::new(x0, y0, z))).sum::<f64>() / zs.len() as f64;
    let angles = 64;
    let drops = radii_h
        .iter()
        .map(|&rh| {
            let r = rh * H_M;
            let mut sum = 0.0;
            for a in 0..angles {
                let t = 2.0 * std::f64::consts::PI * (a as f64 + 0.5) / angles as f64;
                for &z in &zs {
                    sum += at(Vector3::new(x0 + r * t.cos(), y0 + r * t.sin(), z));
                }
            }
            u_line - sum / (angles * zs.len()) as f64
        })
        .collect();
    (drops, interface, predicted)
}

/// `(slope / B, measured r_eq / h, rule's r_eq / h)` for one line.
fn measure(offset: [f64; 2], axial: bool, poisson: f64, layer_m: f64) -> (f64, f64, f64) {
    let radii = [2.0, 3.0, 4.0];
    let (drops, interface, predicted) = line_response(offset, axial, &radii, poisson, layer_m);
    let b = if axial {
        interface.axial_log_compliance
    } else {
        interface.lateral_log_compliance
    };
    // Far field: Kelvin's log slope between 2 and 4 elements from the line.
    let slope = (drops[2] - drops[0]) / (radii[2] / radii[0]).ln();
    let alpha = radii[1] * (-drops[1] / b).exp();
    (slope / b, alpha, predicted)
}

#[test]
fn line_loads_follow_kelvins_log_and_the_node_pair_rule() {
    // Crossing positions over a quarter cell (the mesh is mirror-symmetric about the centre).
    let offsets: Vec<[f64; 2]> = (0..3)
        .flat_map(|i| (0..3).map(move |j| [0.25 * i as f64, 0.25 * j as f64]))
        .collect();
    for poisson in [0.3, 0.45] {
        for axial in [false, true] {
            for &offset in &offsets {
                let (slope, alpha, predicted) = measure(offset, axial, poisson, H_M);
                let kind = if axial { "axial  " } else { "lateral" };
                println!(
                    "nu {poisson} {kind} offset {offset:?}: log slope {slope:.4} of Kelvin's, \
                     r_eq/h {alpha:.3}, rule {predicted:.3}"
                );
                assert!((slope - 1.0).abs() < 0.05, "far field off Kelvin's log");
                // The rule's error in log units, against a compliance's ln(r_eq / a) of 1-3.
                assert!(
                    (predicted / alpha).ln().abs() < 0.05,
                    "rule {predicted} vs {alpha}"
                );
            }
        }
    }
}

#[test]
fn node_line_radius_matches_its_table_and_ignores_the_cell_depth() {
    // Between the table's points (0.33, 0.46) and on them; the depth of the cells along the
    // line does not enter plane strain, nor the rule's size across the needle.
    for (poisson, layer_m) in [(0.0, H_M), (0.33, H_M), (0.46, H_M), (0.45, 2.5 * H_M)] {
        let (_, alpha, predicted) = measure([0.0, 0.0], false, poisson, layer_m);
        let table = node_line_lateral_factor(poisson).unwrap();
        println!("nu {poisson} layer {layer_m}: node line r_eq/h {alpha:.4}, table {table:.4}, rule {predicted:.4}");
        // Cells 2.5x deeper along the needle than across shift r_eq by 0.04 (lateral) and
        // 0.06 (axial) in ln: how the nodal loads split between layers.
        let tol = if layer_m > H_M { 0.05 } else { 0.02 };
        assert!((alpha / table).ln().abs() < tol, "{alpha} vs table {table}");
        assert!((predicted / alpha).ln().abs() < tol);
    }
    let (_, alpha, _) = measure([0.0, 0.0], true, 0.3, 2.5 * H_M);
    assert!(
        (alpha / NODE_LINE_AXIAL_FACTOR).ln().abs() < 0.07,
        "axial {alpha}"
    );
    assert!(node_line_lateral_factor(0.49).is_none());
    assert!(Interface::new(3e4, 0.49, 1e-3).is_err());
}
