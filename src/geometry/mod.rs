//! Geometry: obstacle shapes and the queries on them. A leaf: it imports
//! nothing of this crate but `math`.
//!
//! One query per file, the way parry lays out its own: [`nearest`] (step 2's
//! clearance and `r̂`), [`warm`] (the same answer from last tick's, usually
//! without a search), [`separation`] (agent to agent), [`rings`] (curves at a
//! distance from a surface), `bounds` (box distances the searches share), [`convex`] (which polygons are valid), [`graph`] (who hears whom), [`motion`]
//! (where a moving obstacle is at time t).

mod bounds;
mod convex;
mod graph;
mod motion;
mod nearest;
mod placed;
mod rings;
mod separation;
mod shape;
mod warm;

pub(crate) use convex::check_convex_polygon;
pub use graph::Graph;
pub(crate) use graph::{candidate_edges, Links};
pub use motion::{Motion, Trajectory};
pub use nearest::{Nearest, ObstacleMap};
pub(crate) use placed::PlacedShape;
#[cfg(feature = "report")]
pub(crate) use rings::offset_curves;
pub(crate) use rings::{offset_ring, segment_rings};
pub(crate) use separation::{nearest_agents, AgentMap, AgentTree};
pub use shape::Obstacle;
pub use warm::WarmStart;
