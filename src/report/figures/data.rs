//! Data preparation: finite pieces, decimation, extents.

use plotters::prelude::RGBColor;

use super::axes::usable;
use super::{palette_color, Series, MAX_POINTS_PER_SERIES};

/// A series ready to draw: finite pieces, decimated, colour resolved.
#[derive(Clone)]
pub(super) struct Line {
    pub(super) label: String,
    pub(super) segments: Vec<Vec<(f64, f64)>>,
    pub(super) color: RGBColor,
    pub(super) dashed: bool,
}

impl Line {
    /// Splits `series` at unusable points (after `map`, which may reject or
    /// transform a point) and decimates long pieces.
    pub(super) fn new(
        series: &Series,
        index: usize,
        map: impl Fn((f64, f64)) -> Option<(f64, f64)>,
        keep_x_extrema: bool,
    ) -> Self {
        let mut segments = Vec::new();
        let mut current = Vec::new();
        for &p in &series.points {
            match map(p).filter(|&(x, y)| usable(x) && usable(y)) {
                Some(q) => current.push(q),
                None => {
                    if !current.is_empty() {
                        segments.push(std::mem::take(&mut current));
                    }
                }
            }
        }
        if !current.is_empty() {
            segments.push(current);
        }
        let total: usize = segments.iter().map(Vec::len).sum();
        if total > MAX_POINTS_PER_SERIES {
            for seg in &mut segments {
                let budget = (MAX_POINTS_PER_SERIES * seg.len() / total).max(16);
                *seg = decimate(seg, budget, keep_x_extrema);
            }
        }
        Self {
            label: series.label.trim().to_string(),
            segments,
            color: palette_color(series.color.unwrap_or(index)),
            dashed: series.dashed,
        }
    }

    pub(super) fn points(&self) -> impl Iterator<Item = &(f64, f64)> {
        self.segments.iter().flatten()
    }
}

/// Reduces `points` to about `max` points: per bucket of consecutive points
/// it keeps the first, the last and those with the smallest and largest y
/// (and x, if `keep_x_extrema`), in their original order, so peaks survive.
pub(crate) fn decimate(points: &[(f64, f64)], max: usize, keep_x_extrema: bool) -> Vec<(f64, f64)> {
    let per_bucket = if keep_x_extrema { 6 } else { 4 };
    if points.len() <= max.max(per_bucket) {
        return points.to_vec();
    }
    let buckets = (max / per_bucket).max(1);
    let bucket_len = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(buckets * per_bucket);
    for chunk in points.chunks(bucket_len) {
        let arg = |key: fn(&(f64, f64)) -> f64, want_max: bool| {
            let mut best = 0;
            for (i, p) in chunk.iter().enumerate() {
                let better = if want_max {
                    key(p) > key(&chunk[best])
                } else {
                    key(p) < key(&chunk[best])
                };
                if better {
                    best = i;
                }
            }
            best
        };
        let mut idx = vec![0, chunk.len() - 1, arg(|p| p.1, false), arg(|p| p.1, true)];
        if keep_x_extrema {
            idx.push(arg(|p| p.0, false));
            idx.push(arg(|p| p.0, true));
        }
        idx.sort_unstable();
        idx.dedup();
        out.extend(idx.into_iter().map(|i| chunk[i]));
    }
    out
}

/// Min/max accumulator over usable values.
#[derive(Clone, Copy)]
pub(super) struct Extent {
    pub(super) lo: f64,
    pub(super) hi: f64,
}

impl Extent {
    pub(super) const EMPTY: Self = Self {
        lo: f64::INFINITY,
        hi: f64::NEG_INFINITY,
    };

    pub(super) fn add(&mut self, v: f64) {
        if usable(v) {
            self.lo = self.lo.min(v);
            self.hi = self.hi.max(v);
        }
    }

    pub(super) fn is_empty(&self) -> bool {
        self.lo > self.hi
    }
}
