//! Clipping to the plotted area, in data coordinates.
//!
//! Plotters draws paths and polygons wherever their points map to, also
//! outside the plotting area (over the axes, the legend, the note), and the
//! axes clamp far points, which bends lines that leave the area. So every
//! line, ring and filled shape is cut to the plotted rectangle first.

type P = (f64, f64);

/// One edge of the rectangle: which side is inside, and where a segment crosses it.
type Edge = (fn(P, &Rect) -> bool, fn(P, P, &Rect) -> P);

/// An axis-aligned rectangle `x0..=x1 × y0..=y1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Rect {
    pub(super) x0: f64,
    pub(super) x1: f64,
    pub(super) y0: f64,
    pub(super) y1: f64,
}

impl Rect {
    pub(super) fn contains(&self, (x, y): P) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }
}

/// The part of segment `a`–`b` inside `r` (Liang–Barsky), with the segment
/// parameters where it starts and ends (`0` and `1` when nothing is cut).
fn clip_segment(a: P, b: P, r: &Rect) -> Option<(P, P, f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-dx, a.0 - r.x0),
        (dx, r.x1 - a.0),
        (-dy, a.1 - r.y0),
        (dy, r.y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
    Some((at(t0), at(t1), t0, t1))
}

/// The pieces of polyline `pts` inside `r`, in order.
pub(super) fn clip_polyline(pts: &[P], r: &Rect) -> Vec<Vec<P>> {
    if let [p] = pts {
        return if r.contains(*p) {
            vec![vec![*p]]
        } else {
            vec![]
        };
    }
    let mut out: Vec<Vec<P>> = Vec::new();
    let mut piece: Vec<P> = Vec::new();
    for w in pts.windows(2) {
        let Some((p, q, t0, t1)) = clip_segment(w[0], w[1], r) else {
            continue;
        };
        if t0 > 0.0 || piece.is_empty() {
            if !piece.is_empty() {
                out.push(std::mem::take(&mut piece));
            }
            piece.push(p);
        }
        piece.push(q);
        if t1 < 1.0 {
            out.push(std::mem::take(&mut piece));
        }
    }
    if !piece.is_empty() {
        out.push(piece);
    }
    out
}

/// Polygon `pts` cut to `r` (Sutherland–Hodgman; `r` is convex, so the
/// result is one polygon, possibly empty).
pub(super) fn clip_polygon(pts: &[P], r: &Rect) -> Vec<P> {
    let edges: [Edge; 4] = [
        (|p, r| p.0 >= r.x0, |a, b, r| cross_x(a, b, r.x0)),
        (|p, r| p.0 <= r.x1, |a, b, r| cross_x(a, b, r.x1)),
        (|p, r| p.1 >= r.y0, |a, b, r| cross_y(a, b, r.y0)),
        (|p, r| p.1 <= r.y1, |a, b, r| cross_y(a, b, r.y1)),
    ];
    let mut poly = pts.to_vec();
    for (inside, cross) in edges {
        let input = std::mem::take(&mut poly);
        let Some(&last) = input.last() else {
            return poly;
        };
        let mut prev = last;
        for &cur in &input {
            match (inside(prev, r), inside(cur, r)) {
                (true, true) => poly.push(cur),
                (true, false) => poly.push(cross(prev, cur, r)),
                (false, true) => {
                    poly.push(cross(prev, cur, r));
                    poly.push(cur);
                }
                (false, false) => {}
            }
            prev = cur;
        }
    }
    poly
}

fn cross_x(a: P, b: P, x: f64) -> P {
    let t = (x - a.0) / (b.0 - a.0);
    (x, a.1 + t * (b.1 - a.1))
}

fn cross_y(a: P, b: P, y: f64) -> P {
    let t = (y - a.1) / (b.1 - a.1);
    (a.0 + t * (b.0 - a.0), y)
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: Rect = Rect {
        x0: 0.0,
        x1: 10.0,
        y0: 0.0,
        y1: 10.0,
    };

    #[test]
    fn a_polyline_is_cut_where_it_leaves_and_rejoins() {
        let pts = [
            (-5.0, 5.0),
            (5.0, 5.0),
            (15.0, 5.0),
            (15.0, 8.0),
            (5.0, 8.0),
        ];
        let pieces = clip_polyline(&pts, &R);
        assert_eq!(
            pieces,
            vec![
                vec![(0.0, 5.0), (5.0, 5.0), (10.0, 5.0)],
                vec![(10.0, 8.0), (5.0, 8.0)]
            ]
        );
        let inside = [(1.0, 1.0), (2.0, 2.0), (3.0, 1.0)];
        assert_eq!(clip_polyline(&inside, &R), vec![inside.to_vec()]);
        assert!(clip_polyline(&[(20.0, 20.0), (30.0, 20.0)], &R).is_empty());
    }

    #[test]
    fn a_polygon_is_cut_to_the_rectangle() {
        let square = [(-5.0, -5.0), (5.0, -5.0), (5.0, 5.0), (-5.0, 5.0)];
        let cut = clip_polygon(&square, &R);
        let area: f64 = cut
            .iter()
            .zip(cut.iter().cycle().skip(1))
            .map(|(a, b)| a.0 * b.1 - b.0 * a.1)
            .sum::<f64>()
            / 2.0;
        assert!((area - 25.0).abs() < 1e-9, "{cut:?}");
        assert!(cut.iter().all(|&p| R.contains(p)));
        assert!(clip_polygon(&[(20.0, 20.0), (30.0, 20.0), (30.0, 30.0)], &R).is_empty());
    }
}
