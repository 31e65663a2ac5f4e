//! The trajectory figures (the paper's Figures 2 and 5): paths in the plane,
//! obstacles in their true shape with their rings, start/end markers and the
//! desired formation at a few instants; and the same cut to the obstacles.

use crate::geometry::{offset_curves, offset_ring, PlacedShape};
use crate::math::Vec2;
use crate::world::Obstacle;

use super::figures::{
    nice_step, Circle, CircleStyle, Key, Marker, MarkerKind, PlaneFigure, Polygon, Series,
};
use super::run_data::Run;
use super::ticks::Snapshot;
use super::{ACTIVATION_COLOR, FORMATION_COLOR, PLANE_WIDTH, SAFE_COLOR};

/// An obstacle's outline in metres (`None` for points and circles, drawn as discs).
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
        ..Polygon::default()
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

/// One ring of obstacle `o` (`distance` from its surface, for agents of
/// `agent_radius`) as it is drawn: an exact circle around a point or a
/// circle, dashed outlines around the other shapes; `label` above it.
fn ring_shapes(
    fig: &mut PlaneFigure,
    o: &Obstacle,
    (distance, agent_radius): (f64, f64),
    color: usize,
    label: Option<String>,
) {
    let disc = match o {
        Obstacle::Point { at } => Some((at, 0.0)),
        Obstacle::Circle { at, radius } => Some((at, *radius)),
        _ => None,
    };
    if let Some((at, r)) = disc {
        fig.circles.push(Circle {
            center: (at[0], at[1]),
            radius: r + distance + agent_radius,
            style: CircleStyle::Dashed,
            color: Some(color),
            label,
        });
        return;
    }
    let mut label = label;
    for ring in obstacle_rings(o, distance, agent_radius) {
        fig.polygons.push(Polygon {
            points: ring.into_iter().map(|p| (p.x, p.y)).collect(),
            closed: true,
            color: Some(color),
            dashed: true,
            label: label.take(),
        });
    }
}

/// A time mark: when, its time as printed, and where the agents were then.
struct TimeMark<'a> {
    t: f64,
    time: String,
    snap: &'a Snapshot,
}

/// Groups of consecutive marks whose `at` lie within `tol` of the group's
/// first, each with its label (`t = 20, 40, 60 s`): a resting agent or
/// obstacle gets one label instead of a pile.
fn mark_groups<'m, T>(
    marks: &'m [TimeMark<'m>],
    at: impl Fn(&TimeMark) -> Option<T>,
    near: impl Fn(&T, &T) -> bool,
) -> Vec<(T, String, Vec<&'m TimeMark<'m>>)> {
    let mut groups: Vec<(T, String, Vec<&TimeMark>)> = Vec::new();
    for m in marks {
        let Some(p) = at(m) else { continue };
        match groups.last_mut() {
            Some(g) if near(&g.0, &p) => g.2.push(m),
            _ => groups.push((p, String::new(), vec![m])),
        }
    }
    for g in &mut groups {
        let times: Vec<&str> = g.2.iter().map(|m| m.time.as_str()).collect();
        g.1 = format!("t = {} s", times.join(", "));
    }
    groups
}

/// Time marks at round times (a step of 1, 2 or 5 × 10^k giving 3 to 6 of
/// them over the run), each at the first logged tick at or after it.
fn time_marks(run: &Run) -> Vec<TimeMark<'_>> {
    let ticks = &run.ticks;
    let (t0, t1) = (ticks.t_first.unwrap_or(0.0), ticks.t_last);
    let span = t1 - t0;
    // At least four snapshot steps, so that the marks lie on the snapshots' grid.
    let step = nice_step(span, 5).max(4.0 * ticks.snapshot_step());
    let mut times: Vec<f64> = if span > 0.0 && step.is_finite() && step > 0.0 {
        let first = (t0 / step - 1e-9).ceil() as i64;
        let last = (t1 / step + 1e-9).floor() as i64;
        (first..=last).map(|k| k as f64 * step).collect()
    } else {
        vec![t0]
    };
    // The end, when the last round time is well before it (a log that stops
    // a tick short of its duration, or a run cut off).
    if times.last().is_some_and(|&t| t1 - t >= step / 2.0) {
        times.push(t1);
    }
    let mut marks: Vec<TimeMark> = Vec::new();
    for t in times {
        let Some(snap) = ticks.snapshot_at(t) else {
            continue;
        };
        if marks.last().is_some_and(|m| m.snap.t == snap.t) {
            continue;
        }
        let shown = if (snap.t - t).abs() <= 1e-6 * step {
            t
        } else {
            snap.t
        };
        marks.push(TimeMark {
            t: snap.t,
            time: round_time(shown, step),
            snap,
        });
    }
    marks
}

/// `t` with as many decimals as `step` needs, trailing zeros dropped.
fn round_time(t: f64, step: f64) -> String {
    let decimals = (-(step.log10() + 1e-9).floor()).clamp(0.0, 6.0) as usize;
    let s = format!("{t:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Trajectories, obstacles, rings, start/end, the time marks and the desired formation at them.
pub(crate) fn plane_figure(run: &Run, shown: &[usize], note: Option<&str>) -> PlaneFigure {
    let mut fig = PlaneFigure {
        title: format!("Trajectories — {} ({})", run.world.name, run.controller),
        ..PlaneFigure::default()
    };
    let marks = time_marks(run);
    agent_marks(&mut fig, &marks, shown);
    agent_paths(&mut fig, run, shown);
    desired_formation(&mut fig, &marks, shown);
    network_links(&mut fig, run, &marks, shown);
    obstacles_and_rings(&mut fig, run, &marks);
    let mut notes: Vec<String> = note.map(str::to_string).into_iter().collect();
    if !run.world.obstacles.is_empty() {
        let (r, differ) = ring_radius(run);
        notes.push(format!("rings: where an agent's centre is when its surface is at that distance from the obstacle's (distance + agent radius {r} m)"));
        notes.extend(differ);
    }
    fig.note = (!notes.is_empty()).then(|| notes.join(" · "));
    fig
}

/// Several runs of one world in one plane: the first run's obstacles and
/// rings, and the shown agents' paths of every run, coloured by run (dashed
/// every other run) with one legend entry per run (`compare`).
pub(crate) fn overlay_figure(runs: &[Run], labels: &[String]) -> PlaneFigure {
    let first = &runs[0];
    let (shown, note) = super::run_data::shown_agents(first.agent_count());
    let mut fig = PlaneFigure {
        title: format!("Trajectories of {} runs — {}", runs.len(), first.world.name),
        ..PlaneFigure::default()
    };
    for (k, (run, label)) in runs.iter().zip(labels).enumerate() {
        for (j, &i) in shown.iter().enumerate() {
            let pts = run.ticks.path(i);
            if let Some(&end) = pts.last() {
                fig.markers.push(Marker {
                    at: end,
                    kind: MarkerKind::End,
                    color: Some(k),
                    label: None,
                });
            }
            let name = if j == 0 { label.clone() } else { String::new() };
            let mut line = Series::new(name, pts).with_color(k);
            line.dashed = k % 2 == 1;
            fig.series.push(line);
        }
    }
    obstacles_and_rings(&mut fig, first, &time_marks(first));
    fig.note = note;
    fig
}

/// Where each shown agent was at each time mark; the first one's carries
/// the times (one label for the marks where it rested).
fn agent_marks(fig: &mut PlaneFigure, marks: &[TimeMark], shown: &[usize]) {
    for m in marks {
        for (k, &i) in shown.iter().enumerate() {
            if let Some(q) = m.snap.q.get(i) {
                fig.markers.push(Marker {
                    at: (q[0], q[1]),
                    kind: MarkerKind::Mark,
                    color: Some(k),
                    label: None,
                });
            }
        }
    }
    let Some(&first) = shown.first() else { return };
    let tol = 1e-3 * scene_span(marks, shown);
    let at = |m: &TimeMark| m.snap.q.get(first).map(|q| (q[0], q[1]));
    let near = |a: &(f64, f64), b: &(f64, f64)| (a.0 - b.0).hypot(a.1 - b.1) <= tol;
    for (p, label, _) in mark_groups(marks, at, near) {
        fig.markers.push(Marker {
            at: p,
            kind: MarkerKind::Mark,
            color: Some(0),
            label: Some(label),
        });
    }
}

/// The largest side of the box around the shown agents at the marks, m (at least 1).
fn scene_span(marks: &[TimeMark], shown: &[usize]) -> f64 {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for q in marks
        .iter()
        .flat_map(|m| shown.iter().filter_map(|&i| m.snap.q.get(i)))
    {
        (x0, x1, y0, y1) = (x0.min(q[0]), x1.max(q[0]), y0.min(q[1]), y1.max(q[1]));
    }
    (x1 - x0).max(y1 - y0).max(1.0)
}

/// One line per shown agent, with its start and end markers, and a cross
/// where it failed.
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
        if let Some(Some((_, q))) = run.ticks.failed.get(i) {
            fig.markers.push(Marker {
                at: (q[0], q[1]),
                kind: MarkerKind::Failed,
                color: Some(k),
                label: None,
            });
        }
        fig.series
            .push(Series::new(run.agent_label(i), pts).with_color(k));
    }
}

/// The desired points of the shown agents at the time marks, and the
/// desired formation's outline when every agent is shown.
fn desired_formation(fig: &mut PlaneFigure, marks: &[TimeMark], shown: &[usize]) {
    let mut outline = Vec::new();
    for m in marks {
        let desired = &m.snap.desired;
        for (k, &i) in shown.iter().enumerate() {
            if let Some(a) = desired.get(i) {
                fig.markers.push(Marker {
                    at: (a[0], a[1]),
                    kind: MarkerKind::Ghost,
                    color: Some(k),
                    label: None,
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
    if !outline.is_empty() {
        fig.series.push(
            Series::new("desired formation at the time marks", outline)
                .with_color(FORMATION_COLOR)
                .dashed(),
        );
    }
}

/// With `/network`: the graph in force at each time mark (its links between
/// the shown agents, each once: at most 45 for the 10 shown), where the
/// agents were then, as one grey series.
fn network_links(fig: &mut PlaneFigure, run: &Run, marks: &[TimeMark], shown: &[usize]) {
    let network = &run.data.network;
    let n = run.agent_count();
    let mut is_shown = vec![false; n];
    shown
        .iter()
        .filter(|&&i| i < n)
        .for_each(|&i| is_shown[i] = true);
    let mut points = Vec::new();
    for m in marks {
        // The message of the mark's tick (both are written at every logged tick).
        let k = network.partition_point(|n| n.t < m.t - 1e-9);
        let Some(msg) = network.get(k).filter(|n| (n.t - m.t).abs() <= 1e-9) else {
            continue;
        };
        let links = crate::log::scene::links(msg);
        let at = |i: u32| m.snap.q.get(i as usize).map(|q| (q[0], q[1]));
        let drawn = links
            .iter()
            .filter(|(a, b)| {
                is_shown.get(*a as usize) == Some(&true) && is_shown.get(*b as usize) == Some(&true)
            })
            .filter_map(|&(a, b)| Some((at(a)?, at(b)?)));
        for (p, q) in drawn {
            if !points.is_empty() {
                points.push((f64::NAN, f64::NAN));
            }
            points.extend([p, q]);
        }
    }
    if !points.is_empty() {
        fig.series.push(
            Series::new("communication graph at the time marks", points)
                .with_color(ACTIVATION_COLOR),
        );
    }
}

/// One obstacle's shape: a dot for a point, a disc, or an outline.
fn obstacle_shape(fig: &mut PlaneFigure, o: &Obstacle, dot: f64, label: Option<String>) {
    match o {
        Obstacle::Point { at } => fig.circles.push(Circle {
            center: (at[0], at[1]),
            radius: dot,
            style: CircleStyle::Filled,
            color: Some(FORMATION_COLOR),
            label,
        }),
        Obstacle::Circle { at, radius } => fig.circles.push(Circle {
            center: (at[0], at[1]),
            radius: *radius,
            style: CircleStyle::Filled,
            color: None,
            label,
        }),
        _ => fig
            .polygons
            .extend(obstacle_outline(o).map(|p| Polygon { label, ..p })),
    }
}

/// Obstacles in their true shape, with the safety and activation rings; a
/// moving one at each time mark, labelled with the mark's time, and its track.
fn obstacles_and_rings(fig: &mut PlaneFigure, run: &Run, marks: &[TimeMark]) {
    let world = &run.world;
    let av = &world.missions.avoidance;
    let mut span = 1.0_f64;
    for m in &fig.markers {
        span = span.max(m.at.0.abs()).max(m.at.1.abs());
    }
    let dot = (span * 0.004).clamp(0.05, 1.0);
    let label_obstacles = world.obstacles.len() <= 8;
    let (r, _) = ring_radius(run);
    let mut tracks = Vec::new();
    let (t_first, t_last) = (run.ticks.t_first.unwrap_or(0.0), run.ticks.t_last);
    for ((j, written), tr) in world.obstacles.iter().enumerate().zip(world.trajectories()) {
        let name = label_obstacles.then(|| format!("obstacle {j}"));
        // A fixed obstacle once, a moving one at each time mark.
        let poses: Vec<(Obstacle, Option<String>)> = match &tr {
            None => vec![(written.clone(), None)],
            Some(tr) => {
                let steps = 200;
                if !tracks.is_empty() {
                    tracks.push((f64::NAN, f64::NAN));
                }
                tracks.extend((0..=steps).map(|k| {
                    let d = tr.offset(t_first + (t_last - t_first) * k as f64 / steps as f64);
                    let c = PlacedShape::from_obstacle(written).pose.translation + d;
                    (c.x, c.y)
                }));
                // One pose per group of marks it rested at, with their times.
                let at = |m: &TimeMark| {
                    let d = tr.offset(m.t);
                    Some((d.x, d.y))
                };
                let near = |a: &(f64, f64), b: &(f64, f64)| (a.0 - b.0).hypot(a.1 - b.1) <= 1e-9;
                mark_groups(marks, at, near)
                    .into_iter()
                    .map(|(d, label, _)| (written.translated([d.0, d.1]), Some(label)))
                    .collect()
            }
        };
        for (k, (o, when)) in poses.iter().enumerate() {
            obstacle_shape(fig, o, dot, when.clone());
            ring_shapes(fig, o, (av.safe_distance, r), SAFE_COLOR, None);
            let name = name.clone().filter(|_| k == 0);
            ring_shapes(fig, o, (av.activation_distance, r), ACTIVATION_COLOR, name);
        }
    }
    if !tracks.is_empty() {
        fig.series.push(
            Series::new("moving obstacles' tracks", tracks)
                .with_color(FORMATION_COLOR)
                .dashed(),
        );
    }
    if !world.obstacles.is_empty() {
        fig.keys.push(Key {
            label: format!("safe_distance {} m", av.safe_distance),
            color: Some(SAFE_COLOR),
            dashed: true,
        });
        fig.keys.push(Key {
            label: format!("activation_distance {} m", av.activation_distance),
            color: Some(ACTIVATION_COLOR),
            dashed: true,
        });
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
    let mut zoom = full.clone();
    zoom.title = format!(
        "Trajectories near the obstacles — {} ({})",
        run.world.name, run.controller
    );
    zoom.series
        .retain(|s| !s.label.starts_with("desired formation"));
    zoom.view = Some((x0 - pad, x1 + pad, y0 - pad, y1 + pad));
    Some(zoom)
}

/// A width of [`PLANE_WIDTH`] and a height that suits the scene's aspect ratio.
pub(crate) fn plane_size(fig: &PlaneFigure) -> (u32, u32) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    let discs = fig.circles.iter().flat_map(|c| {
        let (x, y, r) = (c.center.0, c.center.1, c.radius);
        [(x - r, y - r), (x + r, y + r)]
    });
    let pts: Vec<(f64, f64)> = match fig.view {
        Some((a, b, c, d)) => vec![(a, c), (b, d)],
        None => fig
            .series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .chain(fig.markers.iter().map(|m| m.at))
            .chain(fig.polygons.iter().flat_map(|p| p.points.iter().copied()))
            .chain(discs)
            .collect(),
    };
    for (x, y) in pts
        .into_iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
    {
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
