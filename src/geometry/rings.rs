//! Curves at a fixed distance from an obstacle's surface: the rings the scene
//! and the figures draw around obstacles.

use std::sync::LazyLock;

#[cfg(any(test, feature = "report"))]
use super::Obstacle;
use super::PlacedShape;
use crate::math::Vec2;

/// Points per full turn of a ring.
const RING_SAMPLES: usize = 96;

/// The unit directions of a ring's samples, counter-clockwise from +x:
/// computed once, since a scene of 10,000 obstacles draws 20,000 rings and
/// their sines and cosines were most of its cost.
fn ring_directions() -> &'static [Vec2; RING_SAMPLES] {
    static DIRECTIONS: LazyLock<[Vec2; RING_SAMPLES]> = LazyLock::new(|| {
        std::array::from_fn(|k| {
            let a = std::f64::consts::TAU * k as f64 / RING_SAMPLES as f64;
            Vec2::new(libm::cos(a), libm::sin(a))
        })
    });
    &DIRECTIONS
}

/// The closed curve at `distance` from a convex shape's surface (its Minkowski sum with a disc).
pub fn offset_ring(s: &PlacedShape, distance: f64) -> Vec<Vec2> {
    let support = s.shape.as_support_map();
    ring_directions()
        .iter()
        .map(|&dir| {
            let base = match support {
                Some(m) => m.support_point(&s.pose, dir),
                None => s.pose.translation,
            };
            base + distance * dir
        })
        .collect()
}

/// Rings around a polyline: one stadium per segment.
pub fn segment_rings(points: &[[f64; 2]], distance: f64) -> Vec<Vec<Vec2>> {
    points
        .windows(2)
        .map(|w| {
            let (a, b) = (Vec2::from(w[0]), Vec2::from(w[1]));
            let dir = (b - a).try_normalize().unwrap_or(Vec2::X);
            let start = libm::atan2(dir.y, dir.x) + std::f64::consts::FRAC_PI_2;
            let half = RING_SAMPLES / 2;
            let arc = |c: Vec2, from: f64| {
                (0..=half).map(move |k| {
                    let t = from + std::f64::consts::PI * k as f64 / half as f64;
                    c + distance * Vec2::new(libm::cos(t), libm::sin(t))
                })
            };
            arc(a, start)
                .chain(arc(b, start + std::f64::consts::PI))
                .collect()
        })
        .collect()
}

/// Points per full turn of the report's offset curves (they are drawn large).
#[cfg(any(test, feature = "report"))] // drawn by the report only
const CURVE_SAMPLES: usize = 192;

/// The true offset curves at `distance` from an obstacle's surface, each a
/// closed list (first point repeated): a circle of radius `radius + distance`,
/// a polygon's edges moved out by `distance` joined by arcs round its corners,
/// a polyline's outline (both sides, round caps, arcs round the outer side of
/// each bend). No circle at every vertex, no chord cutting a corner.
#[cfg(any(test, feature = "report"))] // drawn by the report only
pub fn offset_curves(o: &Obstacle, distance: f64) -> Vec<Vec<Vec2>> {
    let closed = |mut ring: Vec<Vec2>| {
        if let Some(&first) = ring.first() {
            ring.push(first);
        }
        vec![ring]
    };
    match o {
        Obstacle::Point { at } => closed(circle(Vec2::from(*at), distance)),
        Obstacle::Circle { at, radius } => closed(circle(Vec2::from(*at), radius + distance)),
        Obstacle::Rectangle { at, size, angle } => {
            let (c, s) = (libm::cos(*angle), libm::sin(*angle));
            let (hx, hy) = (size[0] / 2.0, size[1] / 2.0);
            let corners = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
                .map(|(x, y)| Vec2::new(at[0] + c * x - s * y, at[1] + s * x + c * y));
            closed(offset_cycle(&corners, distance))
        }
        Obstacle::Polygon { points } => {
            let mut v: Vec<Vec2> = points.iter().map(|p| Vec2::from(*p)).collect();
            if super::placed::signed_area(points) < 0.0 {
                v.reverse();
            }
            closed(offset_cycle(&v, distance))
        }
        Obstacle::Polyline { points } => {
            // Out along the chain and back: the right side of that cycle is both sides.
            let mut v: Vec<Vec2> = points.iter().map(|p| Vec2::from(*p)).collect();
            v.dedup();
            if v.len() == 1 {
                return closed(circle(v[0], distance));
            }
            let back: Vec<Vec2> = v[1..v.len() - 1].iter().rev().copied().collect();
            v.extend(back);
            closed(offset_cycle(&v, distance))
        }
    }
}

#[cfg(any(test, feature = "report"))] // drawn by the report only
fn circle(c: Vec2, r: f64) -> Vec<Vec2> {
    (0..CURVE_SAMPLES)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / CURVE_SAMPLES as f64;
            c + r * Vec2::new(libm::cos(a), libm::sin(a))
        })
        .collect()
}

/// The curve at `d` right of the cyclic path `v` (outside, for a
/// counter-clockwise polygon): at a left turn an arc round the vertex, at a
/// right turn the two offset edges' crossing.
#[cfg(any(test, feature = "report"))] // drawn by the report only
fn offset_cycle(v: &[Vec2], d: f64) -> Vec<Vec2> {
    let n = v.len();
    let right = |a: Vec2, b: Vec2| {
        let e = (b - a).try_normalize().unwrap_or(Vec2::X);
        Vec2::new(e.y, -e.x)
    };
    let mut out = Vec::new();
    for i in 0..n {
        let (prev, here, next) = (v[(i + n - 1) % n], v[i], v[(i + 1) % n]);
        let (n_in, n_out) = (right(prev, here), right(here, next));
        let (e_in, e_out) = (here - prev, next - here);
        let cross = e_in.x * e_out.y - e_in.y * e_out.x;
        let turn = libm::atan2(
            n_in.x * n_out.y - n_in.y * n_out.x,
            n_in.x * n_out.x + n_in.y * n_out.y,
        );
        let reversal =
            e_in.dot(e_out) < 0.0 && cross.abs() <= 1e-12 * e_in.length() * e_out.length();
        if cross > 0.0 || reversal {
            // Left turn or the end of a polyline: arc from n_in to n_out counter-clockwise.
            let span = if reversal { std::f64::consts::PI } else { turn };
            let steps =
                ((span / std::f64::consts::TAU * CURVE_SAMPLES as f64).ceil() as usize).max(1);
            let a0 = libm::atan2(n_in.y, n_in.x);
            out.extend((0..=steps).map(|k| {
                let a = a0 + span * k as f64 / steps as f64;
                here + d * Vec2::new(libm::cos(a), libm::sin(a))
            }));
        } else if cross < 0.0 {
            // Right turn: where the offset edges cross.
            let (p, q) = (prev + d * n_in, here + d * n_out);
            let denom = e_in.x * e_out.y - e_in.y * e_out.x;
            let t = ((q - p).x * e_out.y - (q - p).y * e_out.x) / denom;
            out.push(p + t * e_in);
        } else {
            out.push(here + d * n_in);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::PlacedShape;

    fn distances(o: &Obstacle, d: f64) -> Vec<f64> {
        let s = PlacedShape::from_obstacle(o);
        offset_curves(o, d)
            .iter()
            .flatten()
            .map(|p| s.shape.distance_to_point(&s.pose, *p, true))
            .collect()
    }

    /// Every sample at `d`, and every chord's midpoint nearly so (no corner cut).
    fn assert_all_at(o: &Obstacle, d: f64) {
        for (k, dist) in distances(o, d).into_iter().enumerate() {
            assert!(
                (dist - d).abs() < 1e-9,
                "{} sample {k}: {dist} ≠ {d}",
                o.kind()
            );
        }
        let s = PlacedShape::from_obstacle(o);
        for ring in offset_curves(o, d) {
            for w in ring.windows(2) {
                let mid = (w[0] + w[1]) / 2.0;
                let dist = s.shape.distance_to_point(&s.pose, mid, true);
                // An arc of radius ρ sampled 192 times per turn sags by ρ(1 − cos(π/192)) ≈ 1.34e-4 ρ.
                let rho = d + match o {
                    Obstacle::Circle { radius, .. } => *radius,
                    _ => 0.0,
                };
                assert!(
                    dist > d - 1.5e-4 * rho,
                    "{}: chord cuts in to {dist} < {d}",
                    o.kind()
                );
            }
        }
    }

    #[test]
    fn a_circle_ring_is_evenly_sampled_from_plus_x_at_radius_plus_distance() {
        let o = Obstacle::Circle {
            at: [3.0, -2.0],
            radius: 1.5,
        };
        let ring = offset_ring(&PlacedShape::from_obstacle(&o), 0.75);
        assert_eq!(ring.len(), RING_SAMPLES);
        let centre = Vec2::new(3.0, -2.0);
        for (k, p) in ring.iter().enumerate() {
            let r = *p - centre;
            assert!(
                (r.length() - 2.25).abs() < 1e-12,
                "sample {k} at {}",
                r.length()
            );
            let turn = std::f64::consts::TAU * k as f64 / RING_SAMPLES as f64;
            let off = (r.y.atan2(r.x) - turn).rem_euclid(std::f64::consts::TAU);
            assert!(
                off.min(std::f64::consts::TAU - off) < 1e-12,
                "sample {k} {off} off its angle"
            );
        }
        // The table is shared, so a second ring of another size has the same directions.
        let again = offset_ring(&PlacedShape::from_obstacle(&o), 0.0);
        for (p, q) in ring.iter().zip(&again) {
            assert!(((*p - centre).normalize() - (*q - centre).normalize()).length() < 1e-12);
        }
    }

    #[test]
    fn every_sample_of_a_polygon_ring_is_at_the_distance() {
        let poly = Obstacle::Polygon {
            points: vec![[0.0, 0.0], [4.0, 0.0], [5.0, 3.0], [1.0, 4.0]],
        };
        assert_all_at(&poly, 1.7);
        let cw = Obstacle::Polygon {
            points: vec![[1.0, 4.0], [5.0, 3.0], [4.0, 0.0], [0.0, 0.0]],
        };
        assert_all_at(&cw, 0.5);
        let rect = Obstacle::Rectangle {
            at: [2.0, -1.0],
            size: [3.0, 1.0],
            angle: 0.4,
        };
        assert_all_at(&rect, 2.25);
        assert_all_at(
            &Obstacle::Circle {
                at: [1.0, 2.0],
                radius: 3.0,
            },
            1.5,
        );
    }

    #[test]
    fn the_scene_ring_cuts_polygon_corners_the_report_curve_does_not() {
        let poly = Obstacle::Polygon {
            points: vec![[0.0, 0.0], [4.0, 0.0], [5.0, 3.0], [1.0, 4.0]],
        };
        let s = PlacedShape::from_obstacle(&poly);
        let d = 1.7;
        let mut ring = offset_ring(&s, d);
        ring.push(ring[0]);
        let worst = ring
            .windows(2)
            .map(|w| {
                s.shape
                    .distance_to_point(&s.pose, (w[0] + w[1]) / 2.0, true)
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            worst < d - 1.5e-4 * d,
            "the direction-sampled ring sags to {worst}"
        );
        assert_all_at(&poly, d);
    }

    #[test]
    fn a_polyline_ring_is_its_outline_not_a_circle_per_vertex() {
        let wall = Obstacle::Polyline {
            points: vec![[0.0, 0.0], [10.0, 0.0], [10.0, 8.0], [16.0, 2.0]],
        };
        assert_all_at(&wall, 1.0);
        assert_eq!(
            offset_curves(&wall, 1.0).len(),
            1,
            "one outline, not a stadium per segment"
        );
    }
}
