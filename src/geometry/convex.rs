//! Which polygons parry accepts as convex obstacles.

use rapier2d_f64::parry::shape::SharedShape;

use super::placed::signed_area;
use crate::math::Vec2;

/// Accepts a convex polygon of at least three vertices and positive area, in either order.
pub fn check_convex_polygon(points: &[[f64; 2]]) -> Result<(), String> {
    if points.len() < 3 {
        return Err(format!(
            "has {} point(s), expected at least 3 vertices of a convex polygon",
            points.len()
        ));
    }
    if let Some(i) = (0..points.len()).find(|&i| points[i] == points[(i + 1) % points.len()]) {
        return Err(format!(
            "repeats vertex {i} as vertex {}, expected distinct vertices of a convex polygon",
            (i + 1) % points.len()
        ));
    }
    let area = signed_area(points);
    if area.abs() < 1e-12 {
        return Err(
            "encloses zero area, expected the vertices of a convex polygon with area > 0".into(),
        );
    }
    let n = points.len();
    for i in 0..n {
        let (a, b, c) = (points[i], points[(i + 1) % n], points[(i + 2) % n]);
        let cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
        if cross * area.signum() < -1e-12 {
            return Err(format!(
                "is not convex (it turns the other way at vertex {}), expected a convex polygon with vertices in order",
                (i + 1) % n
            ));
        }
    }
    let mut vertices: Vec<Vec2> = points.iter().map(|p| Vec2::from(*p)).collect();
    if area < 0.0 {
        vertices.reverse();
    }
    if SharedShape::convex_polyline_unmodified(vertices).is_none() {
        return Err("is too degenerate for a convex polygon (edges too short), expected distinct, well-separated vertices".into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygon_checks() {
        assert!(check_convex_polygon(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]).is_ok());
        assert!(check_convex_polygon(&[[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]]).is_ok());
        assert!(check_convex_polygon(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
            .unwrap_err()
            .contains("zero area"));
        assert!(check_convex_polygon(&[
            [0.0, 0.0],
            [2.0, 0.0],
            [1.0, 0.5],
            [2.0, 2.0],
            [0.0, 2.0]
        ])
        .unwrap_err()
        .contains("not convex"));
        assert!(check_convex_polygon(&[[0.0, 0.0], [1.0, 0.0]])
            .unwrap_err()
            .contains("at least 3"));
    }
}
