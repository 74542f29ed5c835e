//! The coupling's forces are physical: they balance between the needle, the tissue, the robot
//! base and the foam's supports, they match an independent beam-on-foundation estimate, and they
//! (with the tip's response) converge as the foam mesh is refined.

use nalgebra::{DMatrix, DVector, Vector3};
use needlers_core::insertion::{Insertion, StepReport};
use needlers_core::scene::SceneConfig;

/// The open-loop pivot: push the tip to `depth_m`, move the base `lateral_m` along +x at the
/// insertion speed (the orientation follows the remote centre of motion), then hold it for 60
/// steps so the damped system settles. Returns the scene, the last report and the tip's
/// displacement (m) over the pivot.
fn pivot(cells: [usize; 3], depth_m: f64, lateral_m: f64) -> (Insertion, StepReport, Vector3<f64>) {
    let mut config = SceneConfig::packaged("thin-needle").unwrap();
    config.tissue.cells = cells;
    let mut sim = Insertion::new(config.clone()).unwrap();
    let step = config.controller.insertion_speed_m_s * sim.dt_s();
    while sim.tip_position_m().z < depth_m {
        sim.step(&Vector3::new(0.0, 0.0, step)).unwrap();
    }
    let before = sim.tip_position_m();
    let moves = (lateral_m / step).ceil() as usize;
    for _ in 0..moves {
        sim.step(&Vector3::new(lateral_m / moves as f64, 0.0, 0.0))
            .unwrap();
    }
    let mut last = None;
    for _ in 0..60 {
        last = Some(sim.step(&Vector3::zeros()).unwrap());
    }
    let shift = sim.tip_position_m() - before;
    (sim, last.unwrap(), shift)
}

/// Lateral force magnitudes summed over the tip and the shaft (N).
fn lateral_sum_n(r: &StepReport) -> f64 {
    r.tip_lateral_force_n + r.shaft_lateral_force_n
}

#[test]
fn forces_balance_between_needle_tissue_base_and_supports() {
    let (mut sim, _, _) = pivot([8, 8, 12], 0.06, 0.003);
    // Constraint force on the needle: minus the one on the tissue (equal and opposite rows).
    let on_needle = -sim.constraint_force_on_tissue_n();
    // The base holds the needle: its internal force at the base node is what the constraints
    // push on it (needle at rest, no load but the constraints).
    let mut needle = sim.needle().clone();
    let f = needle.internal_forces().unwrap();
    let at_base = Vector3::new(f[0], f[1], f[2]);
    // The foam's supports hold the tissue: the fixed nodes' internal forces are what the tissue
    // passes on to them (the supports' reactions are their opposite).
    let internal = sim.tissue_internal_forces().unwrap();
    let to_supports: Vector3<f64> = (0..internal.len())
        .filter(|&n| sim.tissue().is_fixed(n))
        .map(|n| internal[n])
        .sum();
    println!(
        "on needle {on_needle:?}\nbase node internal {at_base:?}\nto supports {to_supports:?}"
    );
    let scale = on_needle.norm();
    assert!(scale > 1e-3, "the pivot loads the needle: {on_needle:?}");
    // Needle: the base's elastic force equals the constraints' resultant.
    assert!(
        (at_base - on_needle).norm() < 0.01 * scale,
        "base {at_base:?} vs {on_needle:?}"
    );
    // Tissue: the supports carry what the needle pushes into it.
    let on_tissue = -on_needle;
    assert!(
        (to_supports - on_tissue).norm() < 0.01 * scale,
        "supports {to_supports:?} vs {on_tissue:?}"
    );
}

/// Lateral deflection of an Euler-Bernoulli beam (bending stiffness `ei`, N m^2) whose base is
/// moved by `offset_m` sideways and turned to aim at the entry point a free length `free_m` away,
/// inserted `inserted_m` into a Winkler foundation of modulus `k` (N/m^2) with a free tip.
/// Returns the integral of the foundation's reaction magnitude (N), its resultant (N) and the
/// tip deflection (m). Cubic beam elements with the consistent foundation matrix.
fn winkler_pivot(ei: f64, k: f64, free_m: f64, inserted_m: f64, offset_m: f64) -> (f64, f64, f64) {
    let n = 360;
    let length = free_m + inserted_m;
    let le = length / n as f64;
    let dofs = 2 * (n + 1);
    let mut kmat = DMatrix::<f64>::zeros(dofs, dofs);
    let bend = DMatrix::from_row_slice(
        4,
        4,
        &[
            12.0,
            6.0 * le,
            -12.0,
            6.0 * le,
            6.0 * le,
            4.0 * le * le,
            -6.0 * le,
            2.0 * le * le,
            -12.0,
            -6.0 * le,
            12.0,
            -6.0 * le,
            6.0 * le,
            2.0 * le * le,
            -6.0 * le,
            4.0 * le * le,
        ],
    ) * (ei / le.powi(3));
    let found = DMatrix::from_row_slice(
        4,
        4,
        &[
            156.0,
            22.0 * le,
            54.0,
            -13.0 * le,
            22.0 * le,
            4.0 * le * le,
            13.0 * le,
            -3.0 * le * le,
            54.0,
            13.0 * le,
            156.0,
            -22.0 * le,
            -13.0 * le,
            -3.0 * le * le,
            -22.0 * le,
            4.0 * le * le,
        ],
    ) * (k * le / 420.0);
    let embedded = |e: usize| (e as f64 + 0.5) * le > free_m;
    for e in 0..n {
        let mut ke = bend.clone();
        if embedded(e) {
            ke += &found;
        }
        for a in 0..4 {
            for b in 0..4 {
                kmat[(2 * e + a, 2 * e + b)] += ke[(a, b)];
            }
        }
    }
    // Base deflection and slope prescribed: the needle's axis from the moved base to the entry.
    let base = [offset_m, -offset_m / free_m];
    let free = dofs - 2;
    let kff = kmat.view((2, 2), (free, free)).into_owned();
    let rhs = -(kmat.view((2, 0), (free, 2)) * DVector::from_row_slice(&base));
    let u = kff.cholesky().expect("SPD").solve(&rhs);
    let w = |node: usize| if node == 0 { base[0] } else { u[2 * node - 2] };
    let (mut magnitude, mut resultant) = (0.0, 0.0);
    for e in (0..n).filter(|&e| embedded(e)) {
        let p = 0.5 * k * (w(e) + w(e + 1));
        magnitude += p.abs() * le;
        resultant += p * le;
    }
    (magnitude, resultant, w(n))
}

#[test]
fn pivot_forces_match_a_beam_on_an_elastic_foundation() {
    let (sim, report, shift) = pivot([8, 8, 12], 0.06, 0.003);
    let config = sim.config();
    let ei = config.needle.young_pa * sim.needle().section().inertia_m4;
    let depth = sim.tip_position_m().z;
    let free = config.needle.length_m - depth;
    // Winkler modulus of a slender elastic pile in an elastic solid, k ~ E_s (the middle of the
    // 0.5-2 E_s range of the laterally-loaded pile literature); the estimate moves by less than
    // 30 % over that range (0.13-0.23 N here), inside the tolerance.
    let k = config.tissue.young_pa;
    let (magnitude, resultant, tip) = winkler_pivot(ei, k, free, depth, 0.003);
    let fe = lateral_sum_n(&report);
    let net = -sim.constraint_force_on_tissue_n().x;
    println!(
        "FE: sum |lateral| {fe:.4} N, resultant {net:.4} N, tip {:.1} um; \
         Winkler beam: {magnitude:.4} N, {resultant:.4} N, tip {:.1} um",
        shift.x * 1e6,
        tip * 1e6
    );
    assert!(
        fe < 1.5 * magnitude && fe > magnitude / 1.5,
        "{fe} vs {magnitude} N"
    );
    assert!(
        (net.abs() / resultant.abs() - 1.0).abs() < 0.5,
        "{net} vs {resultant} N"
    );
}

#[test]
fn tip_response_and_forces_converge_with_the_mesh() {
    let coarse = pivot([8, 8, 12], 0.04, 0.002);
    let fine = pivot([12, 12, 18], 0.04, 0.002);
    let (t0, t1) = (coarse.2.x, fine.2.x);
    let (f0, f1) = (lateral_sum_n(&coarse.1), lateral_sum_n(&fine.1));
    println!(
        "tip shift {:.2} / {:.2} um, lateral sum {f0:.4} / {f1:.4} N",
        t0 * 1e6,
        t1 * 1e6
    );
    assert!(
        t0 < 0.0 && (t0 / t1 - 1.0).abs() < 0.05,
        "tip {t0:e} vs {t1:e} m"
    );
    assert!((f0 / f1 - 1.0).abs() < 0.05, "forces {f0} vs {f1} N");
}
