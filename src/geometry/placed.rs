//! A world-file obstacle as a parry shape and its pose.

use rapier2d_f64::math::{Pose, Rotation};
use rapier2d_f64::parry::shape::SharedShape;

use super::Obstacle;
use crate::math::Vec2;

/// A parry shape and its placement, built from a world-file obstacle.
#[derive(Clone)]
pub struct PlacedShape {
    pub shape: SharedShape,
    pub pose: Pose,
}

impl PlacedShape {
    pub fn from_obstacle(o: &Obstacle) -> PlacedShape {
        let at = |p: &[f64; 2]| Pose::from_translation(Vec2::from(*p));
        match o {
            Obstacle::Point { at: p } => PlacedShape {
                shape: SharedShape::ball(0.0),
                pose: at(p),
            },
            Obstacle::Circle { at: p, radius } => PlacedShape {
                shape: SharedShape::ball(*radius),
                pose: at(p),
            },
            Obstacle::Rectangle { at: p, size, angle } => PlacedShape {
                shape: SharedShape::cuboid(size[0] / 2.0, size[1] / 2.0),
                // libm, not the platform's sin/cos, so every machine places the box identically.
                pose: Pose::from_parts(
                    Vec2::from(*p),
                    Rotation::from_cos_sin_unchecked(libm::cos(*angle), libm::sin(*angle)),
                ),
            },
            Obstacle::Polygon { points } => {
                let mut vertices: Vec<Vec2> = points.iter().map(|p| Vec2::from(*p)).collect();
                if signed_area(points) < 0.0 {
                    vertices.reverse();
                }
                PlacedShape {
                    shape: SharedShape::convex_polyline_unmodified(vertices)
                        .expect("polygons are checked convex when the world is loaded"),
                    pose: Pose::IDENTITY,
                }
            }
            Obstacle::Polyline { points } => PlacedShape {
                shape: SharedShape::polyline(points.iter().map(|p| Vec2::from(*p)).collect(), None),
                pose: Pose::IDENTITY,
            },
        }
    }

    /// The same shape and rotation with its translation removed: drawn round the origin.
    pub fn at_origin(&self) -> PlacedShape {
        PlacedShape {
            shape: self.shape.clone(),
            pose: Pose::from_parts(Vec2::ZERO, self.pose.rotation),
        }
    }
}

/// Twice-signed area / 2 of a polygon (positive for counter-clockwise vertices).
pub(crate) fn signed_area(points: &[[f64; 2]]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| {
            let (a, b) = (points[i], points[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        / 2.0
}
