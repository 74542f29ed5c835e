//! Inverted elements: counted and reported, not treated as a failure.
//!
//! The co-rotational element takes its rotation from the sign-fixed polar decomposition
//! ([`super::polar_rotation`]), so an inverted element (`det F <= 0`) still has a finite energy,
//! force and tangent, and its force points back toward the rest shape (invertible FEM, Irving et
//! al. 2004). A step therefore stops only on non-finite values; inversion is a quality measure of
//! the deformed mesh that callers can watch.

use nalgebra::Vector3;

use super::element::TetElement;
use crate::mesh::signed_volume;

/// How inverted the elements of a configuration are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InversionStats {
    /// Elements with a signed volume `<= 0`.
    pub inverted_elements: usize,
    /// Smallest signed volume over rest volume (dimensionless; 1 at rest, `<= 0` when inverted).
    pub smallest_volume_ratio: f64,
    /// Element with that ratio (`None` for an empty mesh).
    pub most_compressed_element: Option<usize>,
}

impl InversionStats {
    /// The statistics of no element: the start of a tally.
    pub(crate) fn none() -> InversionStats {
        InversionStats {
            inverted_elements: 0,
            smallest_volume_ratio: f64::INFINITY,
            most_compressed_element: None,
        }
    }

    /// The statistics of `elements` at node positions `x` (m, per node).
    pub fn of(elements: &[TetElement], x: &[Vector3<f64>]) -> InversionStats {
        let mut stats = InversionStats::none();
        for (i, e) in elements.iter().enumerate() {
            let ratio = signed_volume(e.nodes.map(|n| x[n])) / e.volume;
            if ratio <= 0.0 {
                stats.inverted_elements += 1;
            }
            if ratio < stats.smallest_volume_ratio {
                stats.smallest_volume_ratio = ratio;
                stats.most_compressed_element = Some(i);
            }
        }
        stats
    }
}
