//! Graded box grids: exact walls and fine band, bounded growth, conforming positive meshes, and
//! refusal of bad gradings, poor cells and oversized requests.

use std::collections::HashSet;

use nalgebra::Vector3;
use needlers_core::mesh::{
    graded_box_mesh, BoxGrid, Grading, TetMesh, MAX_BOX_NODES, MAX_CELL_ASPECT_RATIO,
};
use needlers_core::NeedlersError;

use crate::random_support::Rng;

const BOX_M: [f64; 3] = [0.1, 0.1, 0.14];

/// 4 mm cells within 12 mm of the z axis down to 120 mm, growing by 1.25 to 12 mm.
const EXAMPLE: Grading = Grading {
    fine_spacing_m: 0.004,
    fine_half_width_m: 0.012,
    fine_depth_m: 0.12,
    growth_ratio: 1.25,
    coarse_spacing_m: 0.012,
};

fn widths(axis: &[f64]) -> Vec<f64> {
    axis.windows(2).map(|w| w[1] - w[0]).collect()
}

/// The 1D rule on every axis: exact walls, the fine band's spacing, growth and cap respected,
/// x and y mirror-symmetric.
fn check_axes(grid: &BoxGrid, size: [f64; 3], g: &Grading) {
    let h = g.fine_spacing_m;
    for k in 0..3 {
        let a = grid.axis(k);
        let (lo, hi) = if k < 2 {
            (-0.5 * size[k], 0.5 * size[k])
        } else {
            (0.0, size[2])
        };
        assert_eq!(
            (a[0], a[a.len() - 1]),
            (lo, hi),
            "axis {k} ends off the walls"
        );
        let band = if k < 2 {
            g.fine_half_width_m
        } else {
            g.fine_depth_m
        };
        let w = widths(a);
        for (i, &d) in w.iter().enumerate() {
            let mid = 0.5 * (a[i] + a[i + 1]);
            let inside = if k < 2 { mid.abs() < band } else { mid < band };
            if inside {
                assert!(
                    (d - h).abs() < 1e-12 * h,
                    "axis {k} cell {i}: {d} in the band"
                );
            }
            assert!(
                d <= g.coarse_spacing_m * (1.0 + 1e-12),
                "axis {k} cell {i}: {d}"
            );
            if i > 0 {
                let ratio = (d / w[i - 1]).max(w[i - 1] / d);
                assert!(
                    ratio <= g.growth_ratio * (1.0 + 1e-9),
                    "axis {k} cells {i}: ratio {ratio} > {}",
                    g.growth_ratio
                );
            }
        }
        if k < 2 {
            assert_eq!(a.len() % 2, 1, "a node on the axis");
            for i in 0..a.len() {
                assert_eq!(a[i], -a[a.len() - 1 - i], "axis {k} not symmetric");
            }
        }
    }
}

/// Positive elements, total volume, conformity and a boundary that lies on the box.
fn check_mesh(mesh: &TetMesh, grid: &BoxGrid, size: [f64; 3]) {
    assert_eq!(mesh.node_count(), grid.node_count());
    assert_eq!(mesh.tet_count(), grid.tet_count());
    for e in 0..mesh.tet_count() {
        assert!(mesh.tet_volume(e).unwrap() > 0.0, "element {e}");
    }
    let volume = size[0] * size[1] * size[2];
    assert!((mesh.total_volume() - volume).abs() < 1e-12 * volume);
    let counts = mesh.face_counts();
    assert!(counts.values().all(|&c| c == 1 || c == 2));
    let [nx, ny, nz] = grid.cells();
    let boundary = counts.values().filter(|&&c| c == 1).count();
    assert_eq!(
        boundary,
        4 * (nx * ny + ny * nz + nx * nz),
        "non-conforming"
    );
    let (lo, hi) = mesh.bounding_box();
    for f in mesh.surface_faces() {
        let on_box = (0..3).any(|k| {
            f.iter().all(|&n| mesh.nodes()[n][k] == lo[k])
                || f.iter().all(|&n| mesh.nodes()[n][k] == hi[k])
        });
        assert!(on_box, "boundary face {f:?} is not on the box surface");
    }
}

#[test]
fn example_grading_is_exact_bounded_and_conforming() {
    let grid = BoxGrid::graded(BOX_M, &EXAMPLE).unwrap();
    check_axes(&grid, BOX_M, &EXAMPLE);
    // Fine band: 2 x 3 cells in x and y, 30 in z; 12 mm reached toward the side walls.
    // Fine band: 2 x 3 cells in x and y, 30 in z; then 5 cells growing to the side walls
    // (38 mm cannot hold a 12 mm cell at ratio 1.25, so the last is about 10.9 mm) and 4 to the
    // bottom.
    assert_eq!(grid.cells(), [16, 16, 34]);
    assert_eq!((grid.node_count(), grid.tet_count()), (10_115, 52_224));
    let wx = widths(grid.axis(0));
    assert_eq!(wx.iter().filter(|&&d| d < 0.0041).count(), 6);
    assert!(wx[0] > 0.0105 && wx[0] <= 0.012, "wall cell {}", wx[0]);
    assert_eq!(grid.axis(2)[30], 30.0 * 0.004);
    assert!(grid.max_cell_aspect_ratio() <= MAX_CELL_ASPECT_RATIO);
    let mesh = graded_box_mesh(BOX_M, &EXAMPLE).unwrap();
    check_mesh(&mesh, &grid, BOX_M);
    // The elements are mirror-symmetric about x = 0 and y = 0, not just the nodes.
    let [nx, ny, _] = grid.cells();
    let ijk = |n: usize| {
        (
            n % (nx + 1),
            (n / (nx + 1)) % (ny + 1),
            n / ((nx + 1) * (ny + 1)),
        )
    };
    let node = |i: usize, j: usize, k: usize| i + (nx + 1) * (j + (ny + 1) * k);
    let sorted = |mut t: [usize; 4]| {
        t.sort_unstable();
        t
    };
    let tets: HashSet<[usize; 4]> = mesh.tets().iter().map(|&t| sorted(t)).collect();
    for t in mesh.tets() {
        let mirror_x = t.map(|n| {
            let (i, j, k) = ijk(n);
            node(nx - i, j, k)
        });
        let mirror_y = t.map(|n| {
            let (i, j, k) = ijk(n);
            node(i, ny - j, k)
        });
        assert!(tets.contains(&sorted(mirror_x)) && tets.contains(&sorted(mirror_y)));
    }
}

#[test]
fn local_size_follows_the_grading() {
    let grid = BoxGrid::graded(BOX_M, &EXAMPLE).unwrap();
    let mesh = grid.mesh().unwrap();
    for z in [0.0, 0.001, 0.05, 0.1199] {
        let p = Vector3::new(0.0005, -0.0003, z);
        assert!((grid.local_size_at(&p).unwrap() - 0.004).abs() < 1e-15);
        assert!((mesh.local_size_at(&p).unwrap() - 0.004).abs() < 1e-12);
        assert!((grid.spacing_at(2, z).unwrap() - 0.004).abs() < 1e-15);
    }
    // Below the band, toward the walls, cells are coarser; the grid and the mesh agree.
    let mut rng = Rng(0x2545f4914f6cdd1d);
    for _ in 0..200 {
        let p = Vector3::new(
            0.1 * (rng.unit() - 0.5),
            0.1 * (rng.unit() - 0.5),
            0.14 * rng.unit(),
        );
        let (from_grid, from_mesh) = (grid.local_size_at(&p), mesh.local_size_at(&p));
        assert!(
            (from_grid.unwrap() - from_mesh.unwrap()).abs() < 1e-12,
            "at {p:?}"
        );
    }
    assert!(grid.spacing_at(2, 0.139).unwrap() > 0.004);
    assert!(grid.spacing_at(0, 0.049).unwrap() > 0.0105);
    assert_eq!(grid.spacing_at(2, 0.14), grid.spacing_at(2, 0.1399999));
    assert_eq!(grid.spacing_at(2, -1e-9), None);
    assert_eq!(grid.local_size_at(&Vector3::new(0.06, 0.0, 0.01)), None);
    assert_eq!(mesh.local_size_at(&Vector3::new(0.0, 0.0, 0.15)), None);
}

#[test]
fn band_edges_round_up_to_whole_cells_and_may_reach_the_walls() {
    // 10 mm rounds up to three 4 mm cells.
    let g = Grading {
        fine_half_width_m: 0.01,
        ..EXAMPLE
    };
    let grid = BoxGrid::graded(BOX_M, &g).unwrap();
    assert_eq!(
        grid.axis(0),
        BoxGrid::graded(BOX_M, &EXAMPLE).unwrap().axis(0)
    );
    // A band covering the whole box is a uniform grid of the fine spacing.
    let g = Grading {
        fine_spacing_m: 0.01,
        fine_half_width_m: 0.05,
        fine_depth_m: 0.14,
        ..EXAMPLE
    };
    let grid = BoxGrid::graded(BOX_M, &g).unwrap();
    assert_eq!(grid.cells(), [10, 10, 14]);
    check_axes(&grid, BOX_M, &g);
    check_mesh(&grid.mesh().unwrap(), &grid, BOX_M);
}

#[test]
fn random_gradings_keep_every_invariant() {
    let mut rng = Rng(0x9e3779b97f4a7c15);
    let (mut accepted, mut meshed) = (0, 0);
    for case in 0..300 {
        let size = [
            0.04 + 0.1 * rng.unit(),
            0.04 + 0.1 * rng.unit(),
            0.04 + 0.15 * rng.unit(),
        ];
        let reach = (0.5 * size[0]).min(0.5 * size[1]).min(size[2]);
        let h = 0.002 + 0.008 * rng.unit();
        let g = Grading {
            fine_spacing_m: h,
            fine_half_width_m: (0.5 * size[0].min(size[1])) * rng.unit().max(0.01),
            fine_depth_m: size[2] * rng.unit().max(0.01),
            growth_ratio: 1.05 + 0.45 * rng.unit(),
            coarse_spacing_m: (h * (1.0 + 4.0 * rng.unit())).min(reach),
        };
        match BoxGrid::graded(size, &g) {
            Ok(grid) => {
                accepted += 1;
                check_axes(&grid, size, &g);
                assert!(grid.max_cell_aspect_ratio() <= MAX_CELL_ASPECT_RATIO);
                if case % 10 == 0 {
                    meshed += 1;
                    check_mesh(&grid.mesh().unwrap(), &grid, size);
                }
            }
            // Bands that round past a wall or stop just short of it, and coarse cells too long
            // for the fine ones, are the only refusals in this range.
            Err(NeedlersError::InvalidParameter { name, .. }) => assert!(
                [
                    "fine_half_width_m",
                    "fine_depth_m",
                    "coarse_spacing_m",
                    "fine_spacing_m"
                ]
                .contains(&name.as_str()),
                "case {case}: {g:?} refused by {name}"
            ),
            Err(e) => panic!("case {case}: {e}"),
        }
    }
    assert!(accepted > 150 && meshed > 10, "{accepted} accepted");
}

fn refused(size: [f64; 3], g: Grading) -> (String, String, String) {
    match BoxGrid::graded(size, &g) {
        Err(NeedlersError::InvalidParameter {
            name,
            got,
            expected,
        }) => (name, got, expected),
        other => panic!("expected a refusal of {g:?}, got {other:?}"),
    }
}

#[test]
fn bad_gradings_are_refused_by_name() {
    let g = EXAMPLE;
    for (bad, name) in [
        (
            Grading {
                fine_spacing_m: 0.0,
                ..g
            },
            "fine_spacing_m",
        ),
        (
            Grading {
                fine_spacing_m: f64::NAN,
                ..g
            },
            "fine_spacing_m",
        ),
        (
            Grading {
                fine_spacing_m: 0.06,
                ..g
            },
            "fine_spacing_m",
        ),
        (
            Grading {
                fine_half_width_m: -0.01,
                ..g
            },
            "fine_half_width_m",
        ),
        (
            Grading {
                fine_half_width_m: 0.051,
                ..g
            },
            "fine_half_width_m",
        ),
        (
            Grading {
                fine_depth_m: 0.0,
                ..g
            },
            "fine_depth_m",
        ),
        (
            Grading {
                fine_depth_m: 0.15,
                ..g
            },
            "fine_depth_m",
        ),
        (
            Grading {
                growth_ratio: 1.0,
                ..g
            },
            "growth_ratio",
        ),
        (
            Grading {
                growth_ratio: 1.51,
                ..g
            },
            "growth_ratio",
        ),
        (
            Grading {
                growth_ratio: f64::INFINITY,
                ..g
            },
            "growth_ratio",
        ),
        (
            Grading {
                coarse_spacing_m: 0.003,
                ..g
            },
            "coarse_spacing_m",
        ),
        (
            Grading {
                coarse_spacing_m: 0.051,
                ..g
            },
            "coarse_spacing_m",
        ),
        // 40 mm rounds up to two 30 mm cells, past the wall at 50 mm.
        (
            Grading {
                fine_spacing_m: 0.03,
                fine_half_width_m: 0.04,
                coarse_spacing_m: 0.03,
                ..g
            },
            "fine_half_width_m",
        ),
        // Twelve 4 mm cells end 2 mm from the side walls: too short a gap at ratio 1.25.
        (
            Grading {
                fine_half_width_m: 0.0475,
                ..g
            },
            "fine_half_width_m",
        ),
        // Twenty-two 6 mm cells end 8 mm from the bottom: 7.5 mm grows past the wall in one
        // cell, two cells need at least 4.8 + 3.84 mm.
        (
            Grading {
                fine_spacing_m: 0.006,
                fine_depth_m: 0.13,
                ..g
            },
            "fine_depth_m",
        ),
    ] {
        let (got, value, expected) = refused(BOX_M, bad);
        assert_eq!(got, name, "{bad:?}: {expected}");
        assert!(!value.is_empty() && !expected.is_empty());
    }
    let (_, value, expected) = refused(
        BOX_M,
        Grading {
            growth_ratio: 1.6,
            ..g
        },
    );
    assert_eq!(value, "1.6");
    assert!(expected.contains("(1, 1.5]"), "{expected}");
    let (_, _, expected) = refused(
        BOX_M,
        Grading {
            fine_half_width_m: 0.0475,
            ..g
        },
    );
    assert!(expected.contains("too short"), "{expected}");
    let e = BoxGrid::graded([0.1, 0.0, 0.1], &g).unwrap_err();
    assert!(matches!(e, NeedlersError::InvalidParameter { name, .. } if name == "size_m[1]"));
}

#[test]
fn cells_beyond_the_aspect_bound_are_refused() {
    // 1 mm cells next to 12 mm ones: aspect ratio 12 > 8.
    let g = Grading {
        fine_spacing_m: 0.001,
        fine_depth_m: 0.02,
        ..EXAMPLE
    };
    let (name, value, expected) = refused(BOX_M, g);
    assert_eq!(
        (name.as_str(), value.as_str()),
        ("coarse_spacing_m", "0.012")
    );
    assert!(
        expected.contains("aspect ratio") && expected.contains("12.00"),
        "{expected}"
    );
    // The same fine cells with 8 mm coarse ones are accepted, at the bound.
    let g = Grading {
        coarse_spacing_m: 0.008,
        ..g
    };
    let grid = BoxGrid::graded(BOX_M, &g).unwrap();
    assert!((grid.max_cell_aspect_ratio() - 8.0).abs() < 1e-9);
}

#[test]
fn oversized_requests_are_refused_before_allocating() {
    // 1e-300 m cells: about 1e298 per axis, which could not even be counted into memory.
    for h in [1e-300, 1e-6, 5e-4] {
        let g = Grading {
            fine_spacing_m: h,
            coarse_spacing_m: 0.001_f64.max(h),
            ..EXAMPLE
        };
        let (name, value, expected) = refused(BOX_M, g);
        assert_eq!(name, "grading", "{h}: {value}");
        assert_eq!(expected, format!("at most {MAX_BOX_NODES} nodes"));
        assert!(value.contains("nodes"), "{value}");
    }
    // Uniform grids too, including counts whose product overflows.
    for cells in [[100, 100, 100], [usize::MAX, 2, 2], [1 << 40, 1 << 40, 1]] {
        match BoxGrid::uniform(BOX_M, cells) {
            Err(NeedlersError::InvalidParameter { name, .. }) => assert_eq!(name, "cells"),
            other => panic!("{cells:?}: {other:?}"),
        }
    }
    assert!(BoxGrid::uniform(BOX_M, [57, 57, 58]).is_ok());
}

#[test]
fn explicit_axes_are_validated() {
    let grid =
        BoxGrid::from_axes([vec![-1.0, 0.0, 2.0], vec![0.0, 1.0], vec![0.0, 0.5, 3.0]]).unwrap();
    assert_eq!((grid.node_count(), grid.tet_count()), (18, 24));
    let mesh = grid.mesh().unwrap();
    check_mesh(&mesh, &grid, [3.0, 1.0, 3.0]);
    for (axes, name) in [
        ([vec![0.0], vec![0.0, 1.0], vec![0.0, 1.0]], "axes[0]"),
        (
            [vec![0.0, 1.0], vec![0.0, 0.0], vec![0.0, 1.0]],
            "axes[1][1]",
        ),
        (
            [vec![0.0, 1.0], vec![0.0, 1.0], vec![f64::NAN, 1.0]],
            "axes[2][0]",
        ),
    ] {
        match BoxGrid::from_axes(axes) {
            Err(NeedlersError::InvalidParameter { name: got, .. }) => assert_eq!(got, name),
            other => panic!("expected a refusal naming {name}, got {other:?}"),
        }
    }
}
