//! An insertion that inverts foam elements: the default scene with the base swung sideways
//! once the needle is deep. Elements next to the tip invert; the run goes on, reports them, and
//! the foam stays bounded.

use nalgebra::Vector3;
use needlers_core::insertion::Insertion;
use needlers_core::scene::SceneConfig;

/// Largest foam node displacement (m) accepted over the run: half the block's half-width.
const LARGEST_DISPLACEMENT_M: f64 = 0.05;

#[test]
fn a_sideways_swing_of_a_deep_needle_inverts_elements_and_completes() {
    let config = SceneConfig::default_scene().unwrap();
    let mut sim = Insertion::new(config).unwrap();
    // 120 mm in at half the speed limit (0.5 mm per step), then 40 mm along +x over forty
    // steps (the needle pivots about the entry point, so the tip swings about 40 mm the other
    // way and crushes the foam beside it), then twenty steps held.
    let axial = Vector3::new(0.0, 0.0, 0.5 * sim.step_limit_m());
    let side = Vector3::new(1e-3, 0.0, 0.0);
    let mut plan = vec![axial; 241];
    plan.extend([side; 40]);
    plan.extend([Vector3::zeros(); 20]);
    let (mut largest, mut most_inverted, mut steps_inverted) = (0.0_f64, 0, 0);
    for dq in &plan {
        let report = sim.step(dq).unwrap_or_else(|e| panic!("{e}"));
        let tissue = sim.tissue();
        let u = tissue
            .positions()
            .iter()
            .zip(tissue.mesh().nodes())
            .map(|(x, p)| (x - p).norm())
            .fold(0.0, f64::max);
        assert!(u.is_finite() && report.tip_position_m.iter().all(|c| c.is_finite()));
        largest = largest.max(u);
        most_inverted = most_inverted.max(report.tissue_inverted_elements);
        steps_inverted += usize::from(report.tissue_inverted_elements > 0);
        assert_eq!(
            report.tissue_inverted_elements,
            tissue.inversion().inverted_elements
        );
    }
    println!(
        "{} steps, largest foam displacement {:.2} mm, up to {most_inverted} inverted elements \
         over {steps_inverted} steps",
        plan.len(),
        largest * 1e3
    );
    assert_eq!(sim.step_index(), plan.len());
    assert!(most_inverted > 0, "the swing no longer inverts elements");
    assert!(
        largest < LARGEST_DISPLACEMENT_M,
        "largest foam displacement {largest:e} m"
    );
}
