//! Curves at a fixed distance from an obstacle's surface: the rings the scene
//! and the figures draw around obstacles.

use super::PlacedShape;
use crate::math::Vec2;

/// Points per full turn of a ring.
const RING_SAMPLES: usize = 96;

/// The closed curve at `distance` from a convex shape's surface (its Minkowski sum with a disc).
pub fn offset_ring(s: &PlacedShape, distance: f64) -> Vec<Vec2> {
    let support = s.shape.as_support_map();
    (0..RING_SAMPLES)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / RING_SAMPLES as f64;
            let dir = Vec2::new(libm::cos(a), libm::sin(a));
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
