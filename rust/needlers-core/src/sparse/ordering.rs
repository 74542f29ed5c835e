//! Fill-reducing orderings: faer's AMD, or a geometric nested dissection of the block nodes.

use nalgebra::Vector3;

/// Which fill-reducing ordering the Cholesky factorisation uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FactorOrdering {
    /// Approximate minimum degree on the scalar pattern (faer's AMD).
    Amd,
    /// Nested dissection of the block nodes by recursive coordinate bisection (needs the node
    /// coordinates): for the structured box grids of the scenes each separator is a plane of
    /// nodes, which gives large dense supernodes.
    #[default]
    NestedDissection,
}

/// Parts of at most this many nodes are not dissected further.
const LEAF_NODES: usize = 4;

/// Nested-dissection elimination order of `coords.len()` nodes with adjacency lists `neighbours`
/// (symmetric, self-loops ignored): `order[k]` is the node eliminated `k`-th.
///
/// Each part is split at the median coordinate along the longest side of its bounding box; the
/// nodes at or above the median that touch a node below it form the separator, ordered after
/// both halves (so the halves' eliminations never fill across it). Any mesh gets a valid
/// ordering; on a structured grid the separators are grid planes.
pub fn nested_dissection(coords: &[Vector3<f64>], neighbours: &[Vec<usize>]) -> Vec<usize> {
    assert_eq!(coords.len(), neighbours.len());
    let mut order = Vec::with_capacity(coords.len());
    // Stamp of the part below the median of the current split (avoids clearing a mask).
    let mut below = vec![usize::MAX; coords.len()];
    let mut split_id = 0;
    // Explicit stack of parts: `Part` to dissect, or `Emit` a finished separator.
    enum Task {
        Part(Vec<usize>),
        Emit(Vec<usize>),
    }
    let mut stack = vec![Task::Part((0..coords.len()).collect())];
    while let Some(task) = stack.pop() {
        let nodes = match task {
            Task::Emit(sep) => {
                order.extend(sep);
                continue;
            }
            Task::Part(nodes) => nodes,
        };
        if nodes.len() <= LEAF_NODES {
            order.extend(nodes);
            continue;
        }
        let Some((low, high)) = bisect(&nodes, coords) else {
            order.extend(nodes);
            continue;
        };
        split_id += 1;
        for &n in &low {
            below[n] = split_id;
        }
        let (separator, rest): (Vec<usize>, Vec<usize>) = high
            .into_iter()
            .partition(|&n| neighbours[n].iter().any(|&m| below[m] == split_id));
        // Popped in reverse: low part first, then the rest of the high part, then the separator.
        stack.push(Task::Emit(separator));
        stack.push(Task::Part(rest));
        stack.push(Task::Part(low));
    }
    order
}

/// Splits `nodes` at the median coordinate of the longest bounding-box side into the nodes
/// strictly below it and the others; `None` when no side separates them (coincident nodes).
fn bisect(nodes: &[usize], coords: &[Vector3<f64>]) -> Option<(Vec<usize>, Vec<usize>)> {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for &n in nodes {
        lo = lo.inf(&coords[n]);
        hi = hi.sup(&coords[n]);
    }
    let extent = hi - lo;
    let mut axes = [0, 1, 2];
    axes.sort_by(|&a, &b| extent[b].total_cmp(&extent[a]));
    for axis in axes {
        let mut values: Vec<f64> = nodes.iter().map(|&n| coords[n][axis]).collect();
        let mid = values.len() / 2;
        let (_, median, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
        let median = *median;
        let (low, high): (Vec<usize>, Vec<usize>) =
            nodes.iter().partition(|&&n| coords[n][axis] < median);
        if !low.is_empty() {
            return Some((low, high));
        }
    }
    None
}
