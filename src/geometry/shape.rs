//! Obstacles in their true shapes, as a world file writes them.

use serde::{Deserialize, Serialize};

/// An obstacle in its true shape; `shape` selects the variant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
pub enum Obstacle {
    Point {
        at: [f64; 2],
    },
    Circle {
        at: [f64; 2],
        radius: f64,
    },
    /// A box of `size = [width, height]` centred at `at`, turned by `angle` rad.
    Rectangle {
        at: [f64; 2],
        size: [f64; 2],
        #[serde(default)]
        angle: f64,
    },
    /// A convex polygon, vertices in order.
    Polygon {
        points: Vec<[f64; 2]>,
    },
    /// An open chain of segments (a wall).
    Polyline {
        points: Vec<[f64; 2]>,
    },
}

impl Obstacle {
    /// The same obstacle moved by `d` (where a moving obstacle is drawn).
    pub fn translated(&self, d: [f64; 2]) -> Obstacle {
        let add = |p: &[f64; 2]| [p[0] + d[0], p[1] + d[1]];
        let all = |ps: &[[f64; 2]]| ps.iter().map(add).collect();
        match self {
            Obstacle::Point { at } => Obstacle::Point { at: add(at) },
            Obstacle::Circle { at, radius } => Obstacle::Circle {
                at: add(at),
                radius: *radius,
            },
            Obstacle::Rectangle { at, size, angle } => Obstacle::Rectangle {
                at: add(at),
                size: *size,
                angle: *angle,
            },
            Obstacle::Polygon { points } => Obstacle::Polygon {
                points: all(points),
            },
            Obstacle::Polyline { points } => Obstacle::Polyline {
                points: all(points),
            },
        }
    }

    pub fn kind(&self) -> &'static str {
        match self {
            Obstacle::Point { .. } => "point",
            Obstacle::Circle { .. } => "circle",
            Obstacle::Rectangle { .. } => "rectangle",
            Obstacle::Polygon { .. } => "polygon",
            Obstacle::Polyline { .. } => "polyline",
        }
    }
}
