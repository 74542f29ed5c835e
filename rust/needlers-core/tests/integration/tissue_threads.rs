//! The tissue's element passes split over threads: the same rotations and inversion statistics as
//! on one thread, forces and steps equal up to round-off (only the summation order changes),
//! errors naming the same element, and bad thread counts refused.

use nalgebra::Vector3;
use needlers_core::mesh::{box_mesh, BoxFace};
use needlers_core::tissue::{Rayleigh, TangentRefresh, Tissue, MAX_ELEMENT_THREADS};
use needlers_core::NeedlersError;

use crate::random_support::Rng;
use crate::tissue_support::TEST_FOAM;

/// A foam of 12 x 12 x 12 cells (10 368 tetrahedra: enough for 2 and 3 threads to split the
/// passes), fixed at its bottom, its nodes displaced at random by up to `amplitude_m`.
fn foam(threads: usize, amplitude_m: f64) -> Tissue {
    let mesh = box_mesh([0.1, 0.1, 0.1], [12, 12, 12]).unwrap();
    let fixed = mesh.nodes_on_face(BoxFace::ZMax, 1e-9);
    let mut tissue = Tissue::new(mesh, TEST_FOAM, &fixed, Rayleigh::default()).unwrap();
    tissue
        .set_tangent_refresh(TangentRefresh::WhenRotated {
            max_rotation_rad: 0.02,
        })
        .unwrap();
    tissue.set_threads(threads).unwrap();
    let mut rng = Rng(0x0dd_ba11_cafe_f00d);
    let x: Vec<Vector3<f64>> = tissue
        .positions()
        .iter()
        .map(|p| p + amplitude_m * Vector3::new(rng.next(), rng.next(), rng.next()))
        .collect();
    tissue.set_positions(&x).unwrap();
    tissue
}

/// A downward load on the top face's nodes (N each).
fn top_load(tissue: &Tissue) -> Vec<Vector3<f64>> {
    tissue
        .positions()
        .iter()
        .map(|p| {
            if p.z.abs() < 1e-9 {
                Vector3::new(0.02, -0.01, 0.05)
            } else {
                Vector3::zeros()
            }
        })
        .collect()
}

fn max_difference(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).amax())
        .fold(0.0, f64::max)
}

#[test]
fn threaded_steps_match_one_thread_to_round_off() {
    let mut serial = foam(1, 1e-3);
    let loads = top_load(&serial);
    let mut threaded: Vec<Tissue> = [2, 3].map(|t| foam(t, 1e-3)).into();
    for step in 0..12 {
        serial.step(0.01, &loads).unwrap();
        for tissue in &mut threaded {
            tissue.step(0.01, &loads).unwrap();
            // Positions are ~0.1 m and move by millimetres: round-off in the force sums leaves
            // differences many orders of magnitude below a micrometre.
            let dx = max_difference(serial.positions(), tissue.positions());
            assert!(
                dx < 1e-12,
                "step {step}, {} threads: positions differ by {dx:e} m",
                tissue.threads()
            );
            let dv = max_difference(serial.velocities(), tissue.velocities());
            assert!(dv < 1e-9, "step {step}: velocities differ by {dv:e} m/s");
            let (a, b) = (serial.inversion(), tissue.inversion());
            assert_eq!(a.inverted_elements, b.inverted_elements);
            assert_eq!(a.most_compressed_element, b.most_compressed_element);
            assert!((a.smallest_volume_ratio - b.smallest_volume_ratio).abs() < 1e-12);
        }
    }
    // The steps did move the foam (a test of equal no-ops would pass trivially).
    assert!(max_difference(serial.positions(), foam(1, 1e-3).positions()) > 1e-5);
}

#[test]
fn inversion_statistics_and_errors_name_the_same_elements() {
    // Large random displacements invert some elements.
    let mut serial = foam(1, 6e-3);
    let threaded = foam(2, 6e-3);
    let stats = serial.inversion();
    assert!(
        stats.inverted_elements > 0,
        "the test needs inverted elements"
    );
    assert_eq!(stats, threaded.inversion());
    // A node so far out that its elements' rotations overflow, in the last elements' range: the
    // threaded pass reports the same (first) element as one pass.
    let mut x = serial.positions().to_vec();
    let last = x.len() - 1;
    x[last] = Vector3::new(1e306, -1e306, 1e306);
    let messages: Vec<String> = [&mut serial, &mut { threaded }]
        .into_iter()
        .map(|tissue| {
            tissue.set_positions(&x).unwrap();
            let loads = vec![Vector3::zeros(); x.len()];
            match tissue.step(0.01, &loads) {
                Err(NeedlersError::Diverged(message)) => message,
                other => panic!("a step from overflowing positions gave {other:?}"),
            }
        })
        .collect();
    assert_eq!(messages[0], messages[1]);
    // It lies in the second thread's range (so the range's offset is what names it).
    let element: usize = messages[0]
        .split_whitespace()
        .nth(1)
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no element index in {:?}", messages[0]));
    assert!(element >= 10_368 / 2, "{}", messages[0]);
}

#[test]
fn thread_counts_outside_the_range_are_refused() {
    let mut tissue = foam(1, 0.0);
    for bad in [0, MAX_ELEMENT_THREADS + 1] {
        match tissue.set_threads(bad) {
            Err(NeedlersError::InvalidParameter { name, .. }) => assert_eq!(name, "threads"),
            other => panic!("threads = {bad}: expected an InvalidParameter error, got {other:?}"),
        }
        assert_eq!(
            tissue.threads(),
            1,
            "a refused count leaves the setting unchanged"
        );
    }
}
