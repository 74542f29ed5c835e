//! The per-step element passes split over threads, for an insertion that runs alone on a multi-core
//! host (an evaluation or a dataset runs one insertion per core and keeps one thread each).
//!
//! Each thread takes a contiguous range of elements. Rotations are per element, so they equal the
//! one-thread pass's exactly; the forces are summed per thread into its own node buffer and the
//! buffers added in thread order, which changes the summation order (round-off only) and stays
//! deterministic for a given thread count.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use super::inversion::InversionStats;
use super::lanes::{ElementLanes, LANES};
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

/// Elements per thread of a pass over `elements` on `threads`: whole blocks of the lane passes.
fn chunk_len(elements: usize, threads: usize) -> usize {
    elements.div_ceil(threads).next_multiple_of(LANES)
}

/// The step's rotations and the inversion statistics at `x` ([`ElementLanes::step_rotations`])
/// over `threads` ranges of elements.
pub(super) fn step_rotations(
    threads: usize,
    lanes: &ElementLanes,
    x: &[Vector3<f64>],
    out: &mut [Matrix3<f64>],
    guesses: &mut [UnitQuaternion<f64>],
    before: &mut [UnitQuaternion<f64>],
) -> Result<InversionStats> {
    let threads = pass_threads(threads, lanes.len());
    if threads == 1 {
        return lanes.step_rotations(0, x, out, guesses, before);
    }
    let chunk = chunk_len(lanes.len(), threads);
    let parts = std::thread::scope(|s| {
        let handles: Vec<_> = out
            .chunks_mut(chunk)
            .zip(guesses.chunks_mut(chunk))
            .zip(before.chunks_mut(chunk))
            .enumerate()
            .map(|(k, ((o, g), b))| s.spawn(move || lanes.step_rotations(k * chunk, x, o, g, b)))
            .collect();
        // In range order: the first error is the lowest element's, as in one pass.
        handles
            .into_iter()
            .map(|h| h.join().expect("an element rotation thread panicked"))
            .collect::<Result<Vec<_>>>()
    })?;
    Ok(merged(parts, chunk))
}

/// Adds every element's co-rotational force (with `c`, `v`; [`ElementLanes::add_forces`]) to
/// `out`, over `threads` ranges of elements; `scratch` holds one node buffer per thread (resized
/// here).
#[allow(clippy::too_many_arguments)]
pub(super) fn add_forces(
    threads: usize,
    lanes: &ElementLanes,
    rotations: &[Matrix3<f64>],
    x: &[Vector3<f64>],
    c: f64,
    v: &[Vector3<f64>],
    out: &mut [Vector3<f64>],
    scratch: &mut Vec<Vec<Vector3<f64>>>,
) {
    let threads = pass_threads(threads, lanes.len());
    if threads == 1 {
        lanes.add_forces(0, rotations, x, c, v, out);
        return;
    }
    let chunk = chunk_len(lanes.len(), threads);
    scratch.resize_with(threads, Vec::new);
    for buffer in scratch.iter_mut() {
        buffer.clear();
        buffer.resize(out.len(), Vector3::zeros());
    }
    std::thread::scope(|s| {
        for (k, (r, buffer)) in rotations.chunks(chunk).zip(scratch.iter_mut()).enumerate() {
            s.spawn(move || lanes.add_forces(k * chunk, r, x, c, v, buffer));
        }
    });
    for buffer in scratch.iter() {
        for (o, f) in out.iter_mut().zip(buffer) {
            *o += f;
        }
    }
}

/// [`InversionStats::of`] over `threads` ranges of elements ([`ElementLanes::inversion`]; the same
/// counts, ties of the smallest ratio to the lowest element, as in one pass).
pub(super) fn inversion(
    threads: usize,
    lanes: &ElementLanes,
    x: &[Vector3<f64>],
) -> InversionStats {
    let len = lanes.len();
    let threads = pass_threads(threads, len);
    if threads == 1 {
        return lanes.inversion(0, len, x);
    }
    let chunk = chunk_len(len, threads);
    let parts: Vec<InversionStats> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..len)
            .step_by(chunk)
            .map(|first| s.spawn(move || lanes.inversion(first, chunk.min(len - first), x)))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("an inversion statistics thread panicked"))
            .collect()
    });
    merged(parts, chunk)
}

/// The statistics of consecutive ranges of `chunk` elements (each counting its elements from its
/// first) as one pass's: ties of the smallest ratio go to the lowest element.
fn merged(parts: Vec<InversionStats>, chunk: usize) -> InversionStats {
    let mut stats = InversionStats::none();
    for (k, part) in parts.into_iter().enumerate() {
        stats.inverted_elements += part.inverted_elements;
        if part.smallest_volume_ratio < stats.smallest_volume_ratio {
            stats.smallest_volume_ratio = part.smallest_volume_ratio;
            stats.most_compressed_element = part.most_compressed_element.map(|i| k * chunk + i);
        }
    }
    stats
}
