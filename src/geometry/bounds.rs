//! Bounds on boxes that the nearest-obstacle search, its warm start and the
//! agents' separation search share: a box's signed distance, and how much
//! rounding the warm searches allow for.

use rapier2d_f64::parry::bounding_volume::Aabb;
use rapier2d_f64::parry::query::PointQuery;

use crate::math::Vec2;

/// The near-miss band of a warm search (of obstacles, and of agents in
/// `separation.rs`), relative to the coordinates' scale: about 4.5·10⁶ ulps,
/// far above the few ulps by which a rounded box distance can exceed the
/// rounded distance to the shape inside it.
pub(super) const WARM_SLACK: f64 = 1e-9;

/// The largest coordinate magnitude of any of `boxes`: the scale of the
/// rounding errors in a box and in its shape's distance.
pub(super) fn coordinate_scale<'a>(boxes: impl IntoIterator<Item = &'a Aabb>) -> f64 {
    boxes
        .into_iter()
        .map(|b| b.mins.abs().max(b.maxs.abs()).max_element())
        .fold(0.0, f64::max)
}

/// A lower bound on the signed distance from `p` to anything inside `aabb`:
/// the distance outside, minus the depth inside (so overlapping obstacles are
/// ranked by how deep the centre is, not pruned at the first one found).
pub(super) fn signed_box_distance(aabb: &Aabb, p: Vec2) -> f64 {
    let outside = aabb.distance_to_local_point(p, true);
    if outside > 0.0 {
        return outside;
    }
    let depth = (p - aabb.mins).min(aabb.maxs - p);
    -depth.x.min(depth.y)
}
