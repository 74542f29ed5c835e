//! The per-step element passes split over threads, for an insertion that runs alone on a multi-core
//! host (an evaluation or a dataset runs one insertion per core and keeps one thread each).
//!
//! Each thread takes a contiguous range of elements. Rotations are per element, so they equal the
//! one-thread pass's exactly; the forces are summed per thread into its own node buffer and the
//! buffers added in thread order, which changes the summation order (round-off only) and stays
//! deterministic for a given thread count.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use super::element::TetElement;
use super::inversion::InversionStats;
use super::model::compute_step_rotations;
use crate::error::{NeedlersError, Result};

/// Most threads an insertion's element passes may use.
pub const MAX_ELEMENT_THREADS: usize = 64;

/// Below this many elements per thread a pass stays on the calling thread (spawning costs more).
const MIN_ELEMENTS_PER_THREAD: usize = 2048;

/// How many threads a pass over `elements` elements uses when `threads` are allowed.
pub(super) fn pass_threads(threads: usize, elements: usize) -> usize {
    threads.min(elements / MIN_ELEMENTS_PER_THREAD).max(1)
}

/// Checks a thread count given by a caller.
pub(super) fn check_threads(threads: usize) -> Result<usize> {
    if (1..=MAX_ELEMENT_THREADS).contains(&threads) {
        Ok(threads)
    } else {
        Err(NeedlersError::invalid(
            "threads",
            threads,
            &format!("a thread count from 1 to {MAX_ELEMENT_THREADS}"),
        ))
    }
}

/// [`compute_step_rotations`] over `threads` ranges of elements.
pub(super) fn step_rotations(
    threads: usize,
    elements: &[TetElement],
    x: &[Vector3<f64>],
    out: &mut [Matrix3<f64>],
    guesses: &mut [UnitQuaternion<f64>],
    before: &mut [UnitQuaternion<f64>],
) -> Result<()> {
    let threads = pass_threads(threads, elements.len());
    if threads == 1 {
        return compute_step_rotations(0, elements, x, out, guesses, before);
    }
    let chunk = elements.len().div_ceil(threads);
    std::thread::scope(|s| {
        let handles: Vec<_> = elements
            .chunks(chunk)
            .zip(out.chunks_mut(chunk))
            .zip(guesses.chunks_mut(chunk))
            .zip(before.chunks_mut(chunk))
            .enumerate()
            .map(|(k, (((e, o), g), b))| {
                s.spawn(move || compute_step_rotations(k * chunk, e, x, o, g, b))
            })
            .collect();
        // In range order: the first error is the lowest element's, as in one pass.
        handles
            .into_iter()
            .try_for_each(|h| h.join().expect("an element rotation thread panicked"))
    })
}

/// Adds every element's [`TetElement::add_force`] (with `c`, `v`) to `out`, over `threads` ranges
/// of elements; `scratch` holds one node buffer per extra thread (resized here).
#[allow(clippy::too_many_arguments)]
pub(super) fn add_forces(
    threads: usize,
    elements: &[TetElement],
    rotations: &[Matrix3<f64>],
    x: &[Vector3<f64>],
    c: f64,
    v: &[Vector3<f64>],
    out: &mut [Vector3<f64>],
    scratch: &mut Vec<Vec<Vector3<f64>>>,
) {
    let threads = pass_threads(threads, elements.len());
    if threads == 1 {
        for (e, r) in elements.iter().zip(rotations) {
            e.add_force(r, x, c, v, out);
        }
        return;
    }
    let chunk = elements.len().div_ceil(threads);
    scratch.resize_with(threads, Vec::new);
    for buffer in scratch.iter_mut() {
        buffer.clear();
        buffer.resize(out.len(), Vector3::zeros());
    }
    std::thread::scope(|s| {
        for ((e, r), buffer) in elements
            .chunks(chunk)
            .zip(rotations.chunks(chunk))
            .zip(scratch.iter_mut())
        {
            s.spawn(move || {
                for (e, r) in e.iter().zip(r) {
                    e.add_force(r, x, c, v, buffer);
                }
            });
        }
    });
    for buffer in scratch.iter() {
        for (o, f) in out.iter_mut().zip(buffer) {
            *o += f;
        }
    }
}

/// [`InversionStats::of`] over `threads` ranges of elements (the same statistics exactly: ties of
/// the smallest ratio go to the lowest element, as in one pass).
pub(super) fn inversion(
    threads: usize,
    elements: &[TetElement],
    x: &[Vector3<f64>],
) -> InversionStats {
    let threads = pass_threads(threads, elements.len());
    if threads == 1 {
        return InversionStats::of(elements, x);
    }
    let chunk = elements.len().div_ceil(threads);
    let parts: Vec<InversionStats> = std::thread::scope(|s| {
        let handles: Vec<_> = elements
            .chunks(chunk)
            .map(|e| s.spawn(move || InversionStats::of(e, x)))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("an inversion statistics thread panicked"))
            .collect()
    });
    let mut stats = InversionStats {
        inverted_elements: 0,
        smallest_volume_ratio: f64::INFINITY,
        most_compressed_element: None,
    };
    for (k, part) in parts.into_iter().enumerate() {
        stats.inverted_elements += part.inverted_elements;
        if part.smallest_volume_ratio < stats.smallest_volume_ratio {
            stats.smallest_volume_ratio = part.smallest_volume_ratio;
            stats.most_compressed_element = part.most_compressed_element.map(|i| k * chunk + i);
        }
    }
    stats
}
