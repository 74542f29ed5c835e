//! Compliance of the needle-tissue interface: the part of the tissue's response to the needle
//! that the finite-element mesh cannot resolve.
//!
//! The needle is a line in the tissue mesh, but a cylinder of radius `a` in the real foam. Near a
//! line load `p` (N/m) an elastic solid displaces logarithmically with the distance `r` from the
//! line (plane strain, Kelvin's solution): laterally `u(r) = -B_lat p ln r + const` with
//! `B_lat = (3 - 4 nu) / (8 pi G (1 - nu))`, axially (anti-plane shear) `u(r) = -B_ax p ln r + const`
//! with `B_ax = 1 / (2 pi G)`, `G = E / (2 (1 + nu))`. A mesh of element size `h` carrying the
//! load on its linear elements reproduces that field only down to an equivalent radius `r_eq`
//! of order `h` (Peaceman's well radius; measured for our elements, and predicted per point by
//! [`Interface::equivalent_radius_m`]), so the needle's wall at `r = a` moves further than the
//! mesh point by `B p ln(r_eq / a)`. That missing near field is an interface compliance per unit
//! length of needle, `c = B ln(r_eq / a)` (m^2/N), put in series with every coupling row: a
//! coupling point standing for a length `l` of needle gets `c / l` (m/N).
//!
//! With it the response converges with the mesh (the mesh's `ln h` and the interface's cancel)
//! and with the point spacing (the rows become a discretised continuous interface, so their
//! forces stay those of a distributed load however close the points are).

use nalgebra::Vector3;

use crate::error::{NeedlersError, Result};

/// Equivalent radius of a line load along a line of mesh nodes, over the element size across
/// the needle, for lateral (plane-strain) loading: `(poisson, r_eq / h)`, measured on the
/// Kuhn-split box mesh by `tests/integration/insertion_interface.rs`. It grows towards incompressibility as
/// the linear tetrahedra start to lock (their far field then also departs from Kelvin's log:
/// 4 % at 0.45, 6 % at 0.48, 14 % at 0.49). Flat below 0 (0.190 measured at -0.9).
const NODE_LINE_LATERAL: [(f64, f64); 12] = [
    (-1.0, 0.190),
    (-0.5, 0.191),
    (0.0, 0.197),
    (0.1, 0.201),
    (0.2, 0.207),
    (0.3, 0.221),
    (0.35, 0.234),
    (0.4, 0.259),
    (0.42, 0.277),
    (0.45, 0.326),
    (0.47, 0.400),
    (0.48, 0.477),
];
/// Largest Poisson ratio the lateral calibration covers.
pub const MAX_CALIBRATED_POISSON: f64 = 0.48;
/// The same for axial (anti-plane, scalar) loading, independent of the Poisson ratio: measured
/// 0.197; Peaceman's finite-difference value for this problem is exp(-pi/2) = 0.208.
pub const NODE_LINE_AXIAL_FACTOR: f64 = 0.197;

/// `r_eq / h` of a lateral line load on a node line at Poisson ratio `poisson` (interpolated in
/// `ln` between the measured points; `None` above [`MAX_CALIBRATED_POISSON`]).
pub fn node_line_lateral_factor(poisson: f64) -> Option<f64> {
    let table = &NODE_LINE_LATERAL;
    if !(poisson >= table[0].0 && poisson <= MAX_CALIBRATED_POISSON) {
        return None;
    }
    let k = table.windows(2).position(|w| poisson <= w[1].0)?;
    let ((n0, a0), (n1, a1)) = (table[k], table[k + 1]);
    let t = (poisson - n0) / (n1 - n0);
    Some((a0.ln() + t * (a1.ln() - a0.ln())).exp())
}

/// The interface's log coefficients, fixed per scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interface {
    /// `B_lat` (m^2/N): lateral near-field compliance per unit length and unit log of radius.
    pub lateral_log_compliance: f64,
    /// `B_ax` (m^2/N): the same for axial (shear) loading.
    pub axial_log_compliance: f64,
    /// Needle outer radius `a` (m).
    pub needle_radius_m: f64,
    /// `alpha_0` of lateral rows at the foam's Poisson ratio.
    pub node_line_lateral_factor: f64,
    /// `C / B_lat = 1 / (3 - 4 nu)`: weight of the anisotropic `cos^2` term of Kelvin's lateral
    /// field against its log.
    pub lateral_anisotropy: f64,
}

impl Interface {
    /// The interface of a needle of radius `needle_radius_m` in a foam of Young's modulus
    /// `young_pa` and Poisson ratio `poisson`. An error above [`MAX_CALIBRATED_POISSON`], where
    /// the linear tetrahedra lock and no line-load calibration holds.
    pub fn new(young_pa: f64, poisson: f64, needle_radius_m: f64) -> Result<Self> {
        let node_line_lateral_factor = node_line_lateral_factor(poisson).ok_or_else(|| {
            NeedlersError::invalid(
                "tissue.poisson",
                poisson,
                &format!(
                    "a Poisson ratio in [-1, {MAX_CALIBRATED_POISSON}] for the needle coupling: \
                     closer to 0.5 linear tetrahedra lock volumetrically"
                ),
            )
        })?;
        let g = young_pa / (2.0 * (1.0 + poisson));
        let pi = std::f64::consts::PI;
        Ok(Self {
            node_line_lateral_factor,
            lateral_log_compliance: (3.0 - 4.0 * poisson) / (8.0 * pi * g * (1.0 - poisson)),
            axial_log_compliance: 1.0 / (2.0 * pi * g),
            needle_radius_m,
            lateral_anisotropy: 1.0 / (3.0 - 4.0 * poisson),
        })
    }

    /// Equivalent radius (m) of a coupling row at the material point with `weights` in the
    /// element with node positions `corners` (m), on a needle along the unit `tangent`; `row` is
    /// the lateral row's unit direction, `None` for the axial row; `h_m` the element size (m).
    ///
    /// The mesh reads and loads the point through its element's nodes, so the point's line sees
    /// the log field averaged over node pairs: `ln r_eq = sum_kl w_k w_l L_kl`, with
    /// `L_kl = ln d_kl` for the pair's distance across the needle and, laterally, Kelvin's
    /// anisotropy `-(cos^2 theta_kl - 1/2) / (3 - 4 nu)` (`theta_kl`: angle between the pair and
    /// the row). A node with itself, or a pair along the needle, is one node line:
    /// `d = alpha_0 h`, the measured node-line radius, with `h` the element's size across the
    /// needle ([`across_size_m`]). The same test that measures `alpha_0` checks this rule at
    /// other crossing points of a cell (within 0.05 in `ln r_eq`).
    pub fn equivalent_radius_m(
        &self,
        corners: &[Vector3<f64>; 4],
        weights: &[f64; 4],
        tangent: &Vector3<f64>,
        row: Option<&Vector3<f64>>,
    ) -> f64 {
        let h_m = across_size_m(corners, tangent);
        let alpha_0 = if row.is_some() {
            self.node_line_lateral_factor
        } else {
            NODE_LINE_AXIAL_FACTOR
        };
        let node_line = alpha_0 * h_m;
        let mut log_r = 0.0;
        for k in 0..4 {
            for l in 0..4 {
                let w = weights[k] * weights[l];
                if w == 0.0 {
                    continue;
                }
                let d = corners[l] - corners[k];
                let across = d - tangent * tangent.dot(&d);
                // Nodes closer across the needle than a node line's radius act as one line.
                let dist = across.norm().max(node_line);
                let mut term = dist.ln();
                if let (Some(dir), true) = (row, dist > node_line) {
                    let cos = dir.dot(&across) / dist;
                    term -= self.lateral_anisotropy * (cos * cos - 0.5);
                }
                log_r += w * term;
            }
        }
        log_r.exp()
    }

    /// Series compliance (m/N) of a row of equivalent radius `r_eq_m` (m) standing for a needle
    /// length `length_m` (m): `B ln(r_eq / a) / l`, the log taken as
    /// `ln(1 + (r_eq / a)^4) / 4`, which is within 2 % of it from `r_eq = 2 a` up and stays
    /// positive where the mesh nearly resolves the needle's wall (`r_eq -> a`, only reached
    /// locally on scenes that pass [`Interface::check_mesh`]).
    pub fn row_compliance(&self, r_eq_m: f64, length_m: f64, axial: bool) -> f64 {
        let ratio = r_eq_m / self.needle_radius_m;
        let logs = 0.25 * ratio.powi(4).ln_1p();
        let b = if axial {
            self.axial_log_compliance
        } else {
            self.lateral_log_compliance
        };
        b * logs / length_m
    }

    /// Checks that the mesh is coarse enough for the line coupling: a line along mesh nodes has
    /// the smallest equivalent radius, `alpha_0 h` (axial rows), and it must exceed the needle's
    /// radius, or the mesh models a needle thinner than the scene's (its line load then sees
    /// more of the log than the needle does). `smallest_element_m`: the smallest element size
    /// `(6 V)^(1/3)` of the mesh (m).
    pub fn check_mesh(&self, smallest_element_m: f64) -> Result<()> {
        let needed = self.needle_radius_m / NODE_LINE_AXIAL_FACTOR;
        if smallest_element_m >= needed {
            return Ok(());
        }
        Err(NeedlersError::invalid(
            "tissue.cells (or tissue.grading.fine_spacing_m): smallest element size",
            format!("{smallest_element_m:.3e} m"),
            &format!(
                "elements of at least needle.radius_m / {NODE_LINE_AXIAL_FACTOR} = {needed:.3e} m: \
                 on a finer mesh the needle's line coupling models a needle thinner than \
                 needle.radius_m = {:e} m",
                self.needle_radius_m
            ),
        ))
    }
}

/// Size (m) of an element across a needle along the unit `tangent`: `sqrt(2 A)`, with `A` the
/// area of the element's shadow on the plane normal to the needle (a Kuhn tetrahedron of a cube
/// of edge `h` casts a right triangle of legs `h` along any cube axis).
pub fn across_size_m(corners: &[Vector3<f64>; 4], tangent: &Vector3<f64>) -> f64 {
    let p = corners.map(|c| c - tangent * tangent.dot(&c));
    let area2 = |a: Vector3<f64>, b: Vector3<f64>| a.cross(&b).norm();
    // Shadow of four points: the largest triangle, or a convex quadrilateral (half the cross
    // product of its diagonals).
    let mut twice_area: f64 = 0.0;
    for (a, b, c) in [(0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)] {
        twice_area = twice_area.max(area2(p[b] - p[a], p[c] - p[a]));
    }
    for (a, b, c, d) in [(0, 1, 2, 3), (0, 2, 1, 3), (0, 3, 1, 2)] {
        twice_area = twice_area.max(area2(p[b] - p[a], p[d] - p[c]));
    }
    twice_area.sqrt()
}
