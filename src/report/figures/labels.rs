//! Placing text labels beside points so that no two overlap.
//!
//! Time marks of a slow or resting formation fall on (nearly) the same
//! pixels; drawn at one fixed offset their texts run into each other. Each
//! label instead takes the first free place of a list of candidates around
//! its point: beside it, then stacked one text row further away at a time.

/// A box in pixels, `x0..x1 × y0..y1` (y downwards).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Bx {
    pub(super) x0: i32,
    pub(super) y0: i32,
    pub(super) x1: i32,
    pub(super) y1: i32,
}

impl Bx {
    pub(super) fn overlaps(&self, o: &Bx) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }

    fn within(&self, o: &Bx) -> bool {
        self.x0 >= o.x0 && self.x1 <= o.x1 && self.y0 >= o.y0 && self.y1 <= o.y1
    }
}

/// Where a label prefers to go relative to its point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Prefer {
    /// Right of the point, a little above (marker labels).
    Beside,
    /// Centred above the point (labels of circles and polygons).
    Above,
}

/// A label to place: its point, its size in pixels, where it prefers to go.
pub(super) type Request = ((i32, i32), (u32, u32), Prefer);

/// How many rows a label may be pushed away from its point.
const MAX_ROWS: i32 = 8;

/// Top-left corners to try for a `w × h` label at `at`, `gap` px away, in order.
fn candidates(at: (i32, i32), (w, h): (i32, i32), gap: i32, prefer: Prefer) -> Vec<(i32, i32)> {
    let (ax, ay) = at;
    let mut out = Vec::new();
    for row in 0..MAX_ROWS {
        let up = ay - gap - h - row * h;
        let down = ay + gap + row * h;
        let centred = ax - w / 2;
        let right = ax + gap;
        let left = ax - gap - w;
        let row_candidates = match prefer {
            Prefer::Beside => [(right, up), (right, down), (left, up), (left, down)],
            Prefer::Above => [(centred, up), (right, up), (left, up), (centred, down)],
        };
        out.extend(row_candidates);
    }
    out
}

/// Places labels of `sizes` at their points `at`, in order, inside `bounds`
/// and clear of each other and of `taken`; returns each one's top-left
/// corner, or `None` for a label with no free place (it is not drawn).
pub(super) fn place_labels(
    requests: &[Request],
    gap: i32,
    bounds: Bx,
    taken: &[Bx],
) -> Vec<Option<(i32, i32)>> {
    let mut placed: Vec<Bx> = taken.to_vec();
    requests
        .iter()
        .map(|&(at, (w, h), prefer)| {
            let (w, h) = (w as i32, h as i32);
            let spot = candidates(at, (w, h), gap, prefer)
                .into_iter()
                .map(|(x, y)| Bx {
                    x0: x,
                    y0: y,
                    x1: x + w,
                    y1: y + h,
                })
                .find(|b| b.within(&bounds) && !placed.iter().any(|p| p.overlaps(b)))?;
            placed.push(spot);
            Some((spot.x0, spot.y0))
        })
        .collect()
}
