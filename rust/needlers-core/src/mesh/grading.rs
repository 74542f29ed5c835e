//! Graded node coordinates of a box grid: fine around the insertion axis, coarse toward the walls.
//!
//! Every axis gets a fine band of uniform spacing, then cells that grow geometrically toward the
//! wall until they reach the coarse spacing. In `x` and `y` the band is `|x| <= w` around the `z`
//! axis (the grid is mirror-symmetric about `x = 0` and `y = 0`); in `z` it runs from the top face
//! `z = 0` down to a fine depth. The three axes combine as a tensor product (see
//! [`BoxGrid::graded`](super::BoxGrid::graded)), so the Kuhn split keeps the mesh conforming.

use crate::error::{NeedlersError, Result};

/// Largest accepted [`Grading::growth_ratio`]: beyond 1.5 neighbouring cells differ too much for
/// linear tetrahedra to carry the stress gradient smoothly.
pub const MAX_GROWTH_RATIO: f64 = 1.5;

/// Relative tolerance (of the fine spacing) within which a band edge counts as on a wall or on a
/// whole number of fine cells; absorbs the rounding of decimal inputs such as `0.012 / 0.004`.
const SNAP_RELATIVE: f64 = 1e-9;

/// Bisection steps for the growth ratio of a region; 200 halvings reach the resolution of `f64`.
const BISECTION_STEPS: usize = 200;

/// Grading rule of a box grid (lengths in m).
///
/// Along `x` and `y` the fine band is `[-W, W]` with `W = n * fine_spacing_m`, `n` the smallest
/// whole number of fine cells covering `fine_half_width_m`; along `z` it is `[0, D]`, `D` the
/// fine depth rounded up the same way. A band edge within `1e-9 * fine_spacing_m` of a whole cell
/// or of a wall is snapped to it. Between a band edge and its wall lie the fewest cells of widths
/// `min(h r^k, coarse_spacing_m)`, `k = 1, 2, ...` (`h` the fine spacing) that can fill the
/// distance with `r <= growth_ratio`; `r` is then solved so that the last node lands exactly on
/// the wall. Neighbouring cells therefore differ by at most `growth_ratio` (in either direction:
/// a gap shorter than a few fine cells can need `r < 1`), and no cell exceeds `coarse_spacing_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grading {
    /// Cell width inside the fine band (m), along every axis; `> 0` and at most the smallest of
    /// the box's half-widths and depth.
    pub fine_spacing_m: f64,
    /// Half-width of the fine band around the `z` axis, in `x` and `y` (m); `> 0` and at most
    /// half the box's narrower side.
    pub fine_half_width_m: f64,
    /// Depth of the fine band below the top face `z = 0` (m); `> 0` and at most the box depth.
    pub fine_depth_m: f64,
    /// Largest width ratio of neighbouring cells outside the band (dimensionless), in
    /// `(1, MAX_GROWTH_RATIO]`; 1.1-1.3 is the usual range.
    pub growth_ratio: f64,
    /// Largest cell width, reached toward the walls (m); at least `fine_spacing_m` and at most the
    /// smallest of the box's half-widths and depth.
    pub coarse_spacing_m: f64,
}

impl Grading {
    /// Checks every value's range against the box `size_m = [sx, sy, sz]` (m, assumed valid).
    ///
    /// Errors: [`NeedlersError::InvalidParameter`] naming the field, its value and the range.
    pub fn validate(&self, size_m: [f64; 3]) -> Result<()> {
        let reach = (0.5 * size_m[0]).min(0.5 * size_m[1]).min(size_m[2]);
        let within = |name: &str, v: f64, hi: f64, what: &str| {
            if v.is_finite() && v > 0.0 && v <= hi {
                Ok(())
            } else {
                Err(NeedlersError::invalid(
                    name,
                    v,
                    &format!("a length in (0, {hi}] m ({what})"),
                ))
            }
        };
        within(
            "fine_spacing_m",
            self.fine_spacing_m,
            reach,
            "at most the smallest of the box's half-widths and depth",
        )?;
        within(
            "fine_half_width_m",
            self.fine_half_width_m,
            0.5 * size_m[0].min(size_m[1]),
            "at most half the box's narrower side",
        )?;
        within(
            "fine_depth_m",
            self.fine_depth_m,
            size_m[2],
            "at most the box depth",
        )?;
        let g = self.growth_ratio;
        if !(g.is_finite() && g > 1.0 && g <= MAX_GROWTH_RATIO) {
            return Err(NeedlersError::invalid(
                "growth_ratio",
                g,
                &format!("a ratio in (1, {MAX_GROWTH_RATIO}]"),
            ));
        }
        let c = self.coarse_spacing_m;
        if !(c.is_finite() && c >= self.fine_spacing_m && c <= reach) {
            return Err(NeedlersError::invalid(
                "coarse_spacing_m",
                c,
                &format!(
                    "a length in [fine_spacing_m = {}, {reach}] m (at most the smallest of the \
                     box's half-widths and depth)",
                    self.fine_spacing_m
                ),
            ));
        }
        Ok(())
    }

    /// Cells per axis `[cx, cy, cz]` of the graded grid of the box `size_m` (m), computed without
    /// allocating; `None` in an entry means more than `limit` cells along that axis.
    ///
    /// Errors: as [`Grading::validate`], plus a fine band that rounds past the wall or a gap
    /// between band and wall that no admissible growth can fill (both name the band parameter).
    pub fn cell_counts(&self, size_m: [f64; 3], limit: usize) -> Result<[Option<usize>; 3]> {
        self.validate(size_m)?;
        let mut counts = [None; 3];
        for (axis, count) in counts.iter_mut().enumerate() {
            let side = self.side(axis, size_m, limit)?;
            *count = side.and_then(|s| {
                let half = s.fine + s.growth;
                // x and y mirror the half-axis about 0.
                let cells = if axis < 2 { 2 * half } else { half };
                (cells <= limit).then_some(cells)
            });
        }
        Ok(counts)
    }

    /// Node coordinates (m) per axis, strictly increasing, starting and ending exactly on the
    /// walls. Call after [`Grading::cell_counts`] has bounded the sizes.
    pub(crate) fn axes(&self, size_m: [f64; 3]) -> Result<[Vec<f64>; 3]> {
        let mut axes: [Vec<f64>; 3] = Default::default();
        for (axis, coords) in axes.iter_mut().enumerate() {
            let Some(side) = self.side(axis, size_m, usize::MAX)? else {
                unreachable!("an unlimited count is always returned");
            };
            let half = self.half_axis(&side);
            *coords = if axis < 2 {
                // Negating is exact, so the grid is exactly symmetric and hits -wall exactly.
                let mut full: Vec<f64> = half.iter().skip(1).rev().map(|x| -x).collect();
                full.extend_from_slice(&half);
                full
            } else {
                half
            };
        }
        Ok(axes)
    }

    /// The fine band and growth region of one half-axis (`x >= 0`, `y >= 0` or all of `z`).
    /// `None` when it has more than `limit` cells.
    fn side(&self, axis: usize, size_m: [f64; 3], limit: usize) -> Result<Option<Side>> {
        let h = self.fine_spacing_m;
        let (name, band, wall) = if axis < 2 {
            (
                "fine_half_width_m",
                self.fine_half_width_m,
                0.5 * size_m[axis],
            )
        } else {
            ("fine_depth_m", self.fine_depth_m, size_m[2])
        };
        let fine_f = (band / h - SNAP_RELATIVE).ceil().max(1.0);
        if fine_f > limit as f64 {
            return Ok(None);
        }
        let fine = fine_f as usize;
        let edge = fine_f * h;
        let gap = wall - edge;
        if gap < -SNAP_RELATIVE * h {
            return Err(NeedlersError::invalid(
                name,
                band,
                &format!(
                    "a band that, rounded up to {fine} fine cells of {h} m ({edge} m), stays \
                     within the wall at {wall} m"
                ),
            ));
        }
        if gap <= SNAP_RELATIVE * h {
            return Ok(Some(Side {
                fine,
                growth: 0,
                ratio: 1.0,
                wall,
            }));
        }
        let (g, cap) = (self.growth_ratio, self.coarse_spacing_m);
        // The fewest cells that reach the wall growing at the full ratio.
        let mut growth = 0;
        let mut reach = 0.0;
        let mut width = h;
        while reach < gap {
            if growth >= limit {
                return Ok(None);
            }
            width = (width * g).min(cap);
            reach += width;
            growth += 1;
        }
        let fill = |r: f64| growth_widths(h, r, cap, growth).sum::<f64>();
        if fill(1.0 / g) > gap {
            return Err(NeedlersError::invalid(
                name,
                band,
                &format!(
                    "a band ending on the wall or farther from it: the {gap:.3e} m left between \
                     the band edge at {edge} m and the wall at {wall} m is too short for cells \
                     of {h} m changing by a ratio of at most {g}"
                ),
            ));
        }
        let (mut lo, mut hi) = (1.0 / g, g);
        for _ in 0..BISECTION_STEPS {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if fill(mid) < gap {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(Some(Side {
            fine,
            growth,
            ratio: hi,
            wall,
        }))
    }

    /// Coordinates of one half-axis from 0 to its wall.
    fn half_axis(&self, side: &Side) -> Vec<f64> {
        let h = self.fine_spacing_m;
        let mut coords = Vec::with_capacity(side.fine + side.growth + 1);
        // Products, not running sums, so the band's spacing is exact to one rounding.
        coords.extend((0..=side.fine).map(|i| i as f64 * h));
        let mut x = side.fine as f64 * h;
        for w in growth_widths(h, side.ratio, self.coarse_spacing_m, side.growth) {
            x += w;
            coords.push(x);
        }
        // The solved ratio fills the gap to within rounding; the wall itself is exact.
        *coords.last_mut().expect("at least one fine cell") = side.wall;
        coords
    }
}

/// One half-axis: `fine` cells of the fine spacing, then `growth` cells growing by `ratio`.
struct Side {
    fine: usize,
    growth: usize,
    ratio: f64,
    wall: f64,
}

/// Widths `min(h r^k, cap)`, `k = 1..=count`.
fn growth_widths(h: f64, r: f64, cap: f64, count: usize) -> impl Iterator<Item = f64> {
    (1..=count).scan(h, move |w, _| {
        *w *= r;
        Some(w.min(cap))
    })
}
