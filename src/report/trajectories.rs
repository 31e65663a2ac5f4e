//! The trajectory figures (the paper's Figures 2 and 5): paths in the plane,
//! obstacles in their true shape with their rings, start/end markers and the
//! desired formation at a few instants; and the same cut to the obstacles.

use crate::geometry::{offset_curves, offset_ring, PlacedShape};
use crate::math::Vec2;
use crate::world::Obstacle;

use super::figures::{Circle, CircleStyle, Marker, MarkerKind, PlaneFigure, Polygon, Series};
use super::run_data::{secs, Run};
use super::{ACTIVATION_COLOR, FORMATION_COLOR, PLANE_WIDTH, SAFE_COLOR};

/// Outline and rings of one obstacle, in metres.
fn obstacle_outline(o: &Obstacle) -> Option<Polygon> {
    let points = match o {
        Obstacle::Point { .. } | Obstacle::Circle { .. } => return None,
        Obstacle::Rectangle { .. } | Obstacle::Polygon { .. } => {
            let s = PlacedShape::from_obstacle(o);
            offset_ring(&s, 0.0)
                .into_iter()
                .map(|p| (p.x, p.y))
                .collect()
        }
        Obstacle::Polyline { points } => points.iter().map(|p| (p[0], p[1])).collect(),
    };
    Some(Polygon {
        points,
        closed: !matches!(o, Obstacle::Polyline { .. }),
        color: None,
    })
}

/// The agent radius the rings are drawn for, and a note when agents differ.
fn ring_radius(run: &Run) -> (f64, Option<String>) {
    let radii: Vec<f64> = run.world.agents.iter().map(|a| a.radius).collect();
    let r = radii.iter().copied().fold(f64::INFINITY, f64::min);
    if !r.is_finite() {
        return (0.0, None);
    }
    let differ = radii.iter().any(|&x| x != r);
    (
        r,
        differ.then(|| format!("rings drawn for the smallest agent radius, {r} m")),
    )
}

/// The rings where an agent's centre is when its surface is `distance` from the obstacle's.
fn obstacle_rings(o: &Obstacle, distance: f64, agent_radius: f64) -> Vec<Vec<Vec2>> {
    offset_curves(o, distance + agent_radius)
}

/// Rings joined into one series, separated by a NaN point (which splits the line).
fn rings_series(rings: Vec<Vec<Vec2>>) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for ring in rings {
        if !out.is_empty() {
            out.push((f64::NAN, f64::NAN));
        }
        out.extend(ring.into_iter().map(|p| (p.x, p.y)));
    }
    out
}

/// Trajectories, obstacles, rings, start/end and the desired formation at a few instants.
pub(crate) fn plane_figure(run: &Run, shown: &[usize], note: Option<&str>) -> PlaneFigure {
    let mut fig = PlaneFigure {
        title: format!("Trajectories — {} ({})", run.world.name, run.controller),
        ..PlaneFigure::default()
    };
    agent_paths(&mut fig, run, shown);
    desired_formation(&mut fig, run, shown);
    obstacles_and_rings(&mut fig, run);
    let mut notes: Vec<String> = note.map(str::to_string).into_iter().collect();
    if !run.world.obstacles.is_empty() {
        let (r, differ) = ring_radius(run);
        notes.push(format!("rings: where an agent's centre is when its surface is at that distance from the obstacle's (distance + agent radius {r} m)"));
        notes.extend(differ);
    }
    fig.note = (!notes.is_empty()).then(|| notes.join(" · "));
    fig
}

/// One line per shown agent, with its start and end markers.
fn agent_paths(fig: &mut PlaneFigure, run: &Run, shown: &[usize]) {
    for (k, &i) in shown.iter().enumerate() {
        let pts = run.ticks.path(i);
        if let (Some(&a), Some(&b)) = (pts.first(), pts.last()) {
            fig.markers.push(Marker {
                at: a,
                kind: MarkerKind::Start,
                color: Some(k),
                label: None,
            });
            fig.markers.push(Marker {
                at: b,
                kind: MarkerKind::End,
                color: Some(k),
                label: None,
            });
        }
        fig.series
            .push(Series::new(format!("agent {i}"), pts).with_color(k));
    }
}

/// The desired points of the shown agents at four instants, and the desired
/// formation's outline when every agent is shown.
fn desired_formation(fig: &mut PlaneFigure, run: &Run, shown: &[usize]) {
    // The desired formation at four instants, from the logged desired points.
    let t_last = run.ticks.t_last;
    let t_first = run.ticks.t_first.unwrap_or(0.0);
    let instants: Vec<f64> = (0..4)
        .map(|j| t_first + (t_last - t_first) * j as f64 / 3.0)
        .collect();
    let mut outline = Vec::new();
    let mut at_times = Vec::new();
    for &t in &instants {
        let Some((msg_t, desired)) = run.ticks.desired_near(t) else {
            continue;
        };
        at_times.push(secs(msg_t));
        for (k, &i) in shown.iter().enumerate() {
            if let Some(a) = desired.get(i) {
                fig.markers.push(Marker {
                    at: (a[0], a[1]),
                    kind: MarkerKind::Ghost,
                    color: Some(k),
                    // One time label per instant, beside the first shown agent's point.
                    label: (k == 0).then(|| format!("t = {} s", secs(msg_t))),
                });
            }
        }
        if shown.len() >= 2 && shown.len() == desired.len() {
            if !outline.is_empty() {
                outline.push((f64::NAN, f64::NAN));
            }
            outline.extend(desired.iter().map(|a| (a[0], a[1])));
            if shown.len() >= 3 {
                outline.push((desired[0][0], desired[0][1]));
            }
        }
    }
    at_times.dedup();
    if !outline.is_empty() {
        fig.series.push(
            Series::new(
                format!("desired formation, t = {} s", at_times.join(", ")),
                outline,
            )
            .with_color(FORMATION_COLOR)
            .dashed(),
        );
    }
}

/// One obstacle's shape: a dot for a point, a disc, or an outline.
fn obstacle_shape(fig: &mut PlaneFigure, o: &Obstacle, dot: f64) {
    match o {
        Obstacle::Point { at } => fig.circles.push(Circle {
            center: (at[0], at[1]),
            radius: dot,
            style: CircleStyle::Filled,
            color: Some(FORMATION_COLOR),
            label: None,
        }),
        Obstacle::Circle { at, radius } => fig.circles.push(Circle {
            center: (at[0], at[1]),
            radius: *radius,
            style: CircleStyle::Filled,
            color: None,
            label: None,
        }),
        _ => fig.polygons.extend(obstacle_outline(o)),
    }
}

/// Obstacles in their true shape, with the safety and activation rings.
fn obstacles_and_rings(fig: &mut PlaneFigure, run: &Run) {
    let world = &run.world;
    let av = &world.missions.avoidance;
    let mut span = 1.0_f64;
    for m in &fig.markers {
        span = span.max(m.at.0.abs()).max(m.at.1.abs());
    }
    let dot = (span * 0.004).clamp(0.05, 1.0);
    let label_obstacles = world.obstacles.len() <= 8;
    let (r, _) = ring_radius(run);
    let mut safe = Vec::new();
    let mut activation = Vec::new();
    let mut tracks = Vec::new();
    let (t_first, t_last) = (run.ticks.t_first.unwrap_or(0.0), run.ticks.t_last);
    for ((j, written), tr) in world.obstacles.iter().enumerate().zip(world.trajectories()) {
        let label = label_obstacles.then(|| format!("obstacle {j}"));
        // A moving obstacle: its track over the run, its shape at the four
        // instants of the desired formation, its rings where the run starts.
        let (o, shapes) = match &tr {
            None => (written.clone(), vec![written.clone()]),
            Some(tr) => {
                let at = |t: f64| {
                    let d = tr.offset(t);
                    written.translated([d.x, d.y])
                };
                let steps = 200;
                if !tracks.is_empty() {
                    tracks.push((f64::NAN, f64::NAN));
                }
                tracks.extend((0..=steps).map(|k| {
                    let d = tr.offset(t_first + (t_last - t_first) * k as f64 / steps as f64);
                    let c = PlacedShape::from_obstacle(written).pose.translation + d;
                    (c.x, c.y)
                }));
                let instants = (0..4).map(|k| at(t_first + (t_last - t_first) * k as f64 / 3.0));
                (at(t_first), instants.collect())
            }
        };
        for o in &shapes {
            obstacle_shape(fig, o, dot);
        }
        safe.extend(obstacle_rings(&o, av.safe_distance, r));
        let rings = obstacle_rings(&o, av.activation_distance, r);
        if let (Some(label), Some(top)) = (
            label,
            rings.iter().flatten().max_by(|a, b| a.y.total_cmp(&b.y)),
        ) {
            // An invisible circle carries the label just above the activation ring.
            fig.circles.push(Circle {
                center: (top.x, top.y - 1e-9),
                radius: 1e-9,
                style: CircleStyle::Outline,
                color: Some(ACTIVATION_COLOR),
                label: Some(label),
            });
        }
        activation.extend(rings);
    }
    if !tracks.is_empty() {
        fig.series.push(
            Series::new(
                "moving obstacles' tracks (shown at the formation's instants)",
                tracks,
            )
            .with_color(FORMATION_COLOR)
            .dashed(),
        );
    }
    if !world.obstacles.is_empty() {
        fig.series.push(
            Series::new(
                format!("safe_distance {} m", av.safe_distance),
                rings_series(safe),
            )
            .with_color(SAFE_COLOR)
            .dashed(),
        );
        fig.series.push(
            Series::new(
                format!("activation_distance {} m", av.activation_distance),
                rings_series(activation),
            )
            .with_color(ACTIVATION_COLOR)
            .dashed(),
        );
    }
}

/// The trajectory figure cut to where avoidance was active (the positions of
/// avoiding agents and the activation rings of the obstacles they avoided)
/// and a margin; to every obstacle's ring when no agent ever avoided; `None`
/// without obstacles.
pub(crate) fn zoom_figure(run: &Run, full: &PlaneFigure) -> Option<PlaneFigure> {
    let av = &run.world.missions.avoidance;
    let (r, _) = ring_radius(run);
    let avoided = |j: usize| run.ticks.avoided.get(j).copied().unwrap_or(false);
    let mut active: Vec<Vec2> = run
        .ticks
        .avoiding_at
        .iter()
        .map(|&p| Vec2::from(p))
        .collect();
    let any = (0..run.world.obstacles.len()).any(avoided);
    for (j, o) in run.world.obstacles.iter().enumerate() {
        // A moving obstacle's rings at t = 0 say nothing of where it was avoided.
        let moving = run.world.motions.get(j).is_some_and(|m| !m.is_fixed());
        if !moving && (avoided(j) || !any) {
            active.extend(
                obstacle_rings(o, av.activation_distance, r)
                    .into_iter()
                    .flatten(),
            );
        }
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in active.iter().filter(|p| p.x.is_finite() && p.y.is_finite()) {
        x0 = x0.min(p.x);
        x1 = x1.max(p.x);
        y0 = y0.min(p.y);
        y1 = y1.max(p.y);
    }
    if run.world.obstacles.is_empty() || !(x0 <= x1 && y0 <= y1) {
        return None;
    }
    let pad = (0.15 * (x1 - x0).max(y1 - y0)).max(av.activation_distance);
    let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    let inside = |p: &(f64, f64)| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1;
    let mut zoom = full.clone();
    zoom.title = format!(
        "Trajectories near the obstacles — {} ({})",
        run.world.name, run.controller
    );
    zoom.series
        .retain(|s| !s.label.starts_with("desired formation"));
    for s in &mut zoom.series {
        for p in &mut s.points {
            if !inside(p) {
                *p = (f64::NAN, f64::NAN);
            }
        }
    }
    zoom.series
        .retain(|s| s.points.iter().any(|p| p.0.is_finite() && p.1.is_finite()));
    zoom.markers.retain(|m| inside(&m.at));
    Some(zoom)
}

/// A width of [`PLANE_WIDTH`] and a height that suits the scene's aspect ratio.
pub(crate) fn plane_size(fig: &PlaneFigure) -> (u32, u32) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    let pts = fig
        .series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .chain(fig.markers.iter().map(|m| m.at));
    for (x, y) in pts.filter(|p| p.0.is_finite() && p.1.is_finite()) {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        return (PLANE_WIDTH, 700);
    }
    let aspect = ((y1 - y0) / (x1 - x0).max(1e-9)).clamp(0.05, 5.0);
    // Roughly: the legend and axes take 380 px of the width, title, axes and note 190 px of the height.
    let plot_w = f64::from(PLANE_WIDTH - 380);
    let h = (plot_w * aspect + 190.0).clamp(480.0, 900.0);
    (PLANE_WIDTH, h.round() as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rings_are_the_locus_of_the_agent_centre() {
        let poly = Obstacle::Polygon {
            points: vec![[0.0, 0.0], [4.0, 0.0], [5.0, 3.0], [1.0, 4.0]],
        };
        let s = PlacedShape::from_obstacle(&poly);
        let (d, r) = (2.0, 0.5);
        for p in obstacle_rings(&poly, d, r).iter().flatten() {
            let dist = s.shape.distance_to_point(&s.pose, *p, true);
            assert!((dist - (d + r)).abs() < 1e-9, "{dist} ≠ {}", d + r);
        }
    }
}
