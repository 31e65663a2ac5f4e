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
