//! World generators: `[[agent_groups]]`, `[[obstacle_fields]]` and
//! `[formation] shape`, expanded into ordinary agents, obstacles and points when
//! the world is resolved.
//!
//! Random placement draws from one ChaCha8 generator (`rand_chacha`, portable:
//! the same seed gives the same points on every machine) seeded with the
//! entry's `seed`: each candidate centre takes two 64-bit draws, x then y, each
//! mapped to `[0, 1)` as `(u >> 11) · 2⁻⁵³` and scaled into the region. A
//! candidate closer than `min_gap + 2·r` (r the entity's bounding radius) to an
//! accepted one is rejected; neighbours are found in a hash grid of cells
//! `d/√2` wide (at most one centre per cell, 5×5 cells searched), so placing n
//! points costs O(n) expected. Requests denser than
//! [`RANDOM_PACKING`] points per `d²` of the region grown by `d` are refused
//! up front (random sequential placement jams near 0.70), and the number of
//! draws is bounded, so an impossible request is an error, never a hang.

use std::collections::HashMap;

use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};

use super::schema::{FieldShape, FormationShape, GridSpec, ObstacleField, RandomSpec, ShapeKind};
use super::validate::LENGTH_RANGE;
use crate::geometry::Obstacle;
use crate::math::show;

/// `(key, what is wrong)`, like the validator's problems.
pub(crate) type Problems = Vec<(String, String)>;

/// The most random points per `d²` of the region (grown by `d`) accepted.
pub(crate) const RANDOM_PACKING: f64 = 0.45;
/// The most entities one generator may make.
pub(crate) const MAX_GENERATED: u64 = 10_000_000;
/// The most agents, and the most obstacles, one world may have in all
/// (written and generated): checked on the counts the generators ask for,
/// before any is made, so six small entries cannot ask for 6 × 10⁷ agents.
pub(crate) const MAX_TOTAL: u64 = 10_000_000;

/// How many entities a generator entry asks for (saturating), and the key that says so.
pub(crate) fn requested(
    grid_spec: Option<&GridSpec>,
    random_spec: Option<&RandomSpec>,
    path: &str,
) -> (u64, String) {
    match (grid_spec, random_spec) {
        (Some(g), _) => (g.rows.saturating_mul(g.cols), format!("{path}.grid")),
        (None, Some(r)) => (r.count, format!("{path}.random.count")),
        (None, None) => (0, path.to_string()),
    }
}

/// The first entry whose request brings the total past [`MAX_TOTAL`],
/// reported at its key; `explicit` entities are written out in the file.
pub(crate) fn check_total(
    what: &str,
    explicit: usize,
    requests: impl Iterator<Item = (u64, String)>,
    problems: &mut Problems,
) -> bool {
    let mut total = explicit as u64;
    for (n, key) in requests {
        total = total.saturating_add(n);
        if total > MAX_TOTAL {
            problems.push((
                key,
                format!(
                    "brings the {what}s to {total} in all, expected at most {MAX_TOTAL} {what}s in one world (written and generated together)"
                ),
            ));
            return false;
        }
    }
    true
}

/// The centres of a `grid = {…}` generator, row by row; `None` after reporting problems.
pub(crate) fn grid(
    g: &GridSpec,
    path: &str,
    bound_radius: f64,
    problems: &mut Problems,
) -> Option<Vec<[f64; 2]>> {
    let before = problems.len();
    for (key, v) in [("rows", g.rows), ("cols", g.cols)] {
        if v == 0 {
            problems.push((format!("{path}.{key}"), "is 0, expected at least 1".into()));
        }
    }
    if g.rows.saturating_mul(g.cols) > MAX_GENERATED {
        problems.push((
            format!("{path}.rows"),
            format!(
                "makes {} × {} = {} entities, expected at most {MAX_GENERATED}",
                g.rows,
                g.cols,
                g.rows.saturating_mul(g.cols)
            ),
        ));
    }
    if !g.origin.iter().all(|v| v.is_finite()) {
        problems.push((
            format!("{path}.origin"),
            format!("is {:?}, expected finite numbers", g.origin),
        ));
    }
    let several = g.rows.saturating_mul(g.cols) > 1;
    if !(g.spacing.is_finite() && g.spacing > 0.0) {
        problems.push((
            format!("{path}.spacing"),
            format!("is {}, expected a finite number > 0", show(g.spacing)),
        ));
    } else if let Some(why) = out_of_range(g.spacing, LENGTH_RANGE, "m") {
        problems.push((format!("{path}.spacing"), why));
    } else if several && bound_radius.is_finite() && g.spacing < 2.0 * bound_radius {
        problems.push((
            format!("{path}.spacing"),
            format!(
                "is {} m, less than twice the radius {} m: neighbours would overlap; expected spacing ≥ {}",
                show(g.spacing),
                show(bound_radius),
                show(2.0 * bound_radius)
            ),
        ));
    }
    if problems.len() > before {
        return None;
    }
    let mut out = Vec::with_capacity((g.rows * g.cols) as usize);
    for r in 0..g.rows {
        for c in 0..g.cols {
            out.push([
                g.origin[0] + g.spacing * c as f64,
                g.origin[1] + g.spacing * r as f64,
            ]);
        }
    }
    Some(out)
}

/// The validator's range message for a finite, non-zero `value` outside `[lo, hi]`.
fn out_of_range(value: f64, (lo, hi): (f64, f64), unit: &str) -> Option<String> {
    let a = value.abs();
    (a != 0.0 && !(lo..=hi).contains(&a)).then(|| {
        format!(
            "is {}, outside the range nsbsim simulates: expected |value| in [{lo:e}, {hi:e}] {unit}",
            show(value)
        )
    })
}

/// A uniform draw in `[0, 1)` from the top 53 bits of one 64-bit output.
fn unit(rng: &mut ChaCha8Rng) -> f64 {
    crate::math::unit_interval(rng.next_u64())
}

/// The centres of a `random = {…}` generator; `None` after reporting problems.
pub(crate) fn random(
    r: &RandomSpec,
    path: &str,
    default_seed: u64,
    bound_radius: f64,
    problems: &mut Problems,
) -> Option<Vec<[f64; 2]>> {
    let before = problems.len();
    let [[x0, y0], [x1, y1]] = r.region;
    if r.count == 0 {
        problems.push((format!("{path}.count"), "is 0, expected at least 1".into()));
    } else if r.count > MAX_GENERATED {
        problems.push((
            format!("{path}.count"),
            format!("is {}, expected at most {MAX_GENERATED}", r.count),
        ));
    }
    if ![x0, y0, x1, y1].iter().all(|v| v.is_finite()) {
        problems.push((
            format!("{path}.region"),
            format!("is {:?}, expected finite numbers", r.region),
        ));
    } else if !(x0 < x1 && y0 < y1) {
        problems.push((
            format!("{path}.region"),
            format!(
                "is {:?}, expected [[x0, y0], [x1, y1]] with x0 < x1 and y0 < y1",
                r.region
            ),
        ));
    }
    if !(r.min_gap.is_finite() && r.min_gap >= 0.0) {
        problems.push((
            format!("{path}.min_gap"),
            format!("is {}, expected a finite number ≥ 0", show(r.min_gap)),
        ));
    } else if let Some(why) = out_of_range(r.min_gap, (0.0, LENGTH_RANGE.1), "m") {
        problems.push((format!("{path}.min_gap"), why));
    }
    if problems.len() > before || !bound_radius.is_finite() {
        return None;
    }
    let d = r.min_gap + 2.0 * bound_radius.max(0.0);
    let (w, h) = (x1 - x0, y1 - y0);
    let n = r.count as usize;
    if d > 0.0 && n > 1 {
        let fit = (RANDOM_PACKING * (w + d) * (h + d) / (d * d))
            .floor()
            .max(1.0);
        if r.count as f64 > fit {
            problems.push((
                format!("{path}.count"),
                format!(
                    "is {}, more than the {} that fit at random in a {} m × {} m region with centres {} m apart (min_gap {} m + twice the radius {} m); expected a larger region, a smaller count or min_gap, or a grid",
                    r.count, show(fit), show(w), show(h), show(d), show(r.min_gap), show(bound_radius.max(0.0))
                ),
            ));
            return None;
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(r.seed.unwrap_or(default_seed));
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(n);
    let cell = d / std::f64::consts::SQRT_2;
    let mut cells: HashMap<(i64, i64), u32> = HashMap::with_capacity(if d > 0.0 { n } else { 0 });
    let budget = 64 * n as u64 + 1024;
    let mut draws = 0u64;
    while out.len() < n && draws < budget {
        draws += 1;
        let p = [x0 + unit(&mut rng) * w, y0 + unit(&mut rng) * h];
        if d > 0.0 {
            let (cx, cy) = ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64);
            let near = (cx - 2..=cx + 2).any(|i| {
                (cy - 2..=cy + 2).any(|j| {
                    cells.get(&(i, j)).is_some_and(|&k| {
                        let q = out[k as usize];
                        (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) < d * d
                    })
                })
            });
            if near {
                continue;
            }
            cells.insert((cx, cy), out.len() as u32);
        }
        out.push(p);
    }
    if out.len() < n {
        problems.push((
            format!("{path}.count"),
            format!(
                "is {}, but only {} centres {} m apart were placed in {draws} draws; expected a larger region, a smaller count or min_gap, or a grid",
                r.count,
                out.len(),
                show(d)
            ),
        ));
        return None;
    }
    Some(out)
}

/// Centres of a generator entry that has `grid` or `random` (exactly one).
pub(crate) fn centres(
    grid_spec: Option<&GridSpec>,
    random_spec: Option<&RandomSpec>,
    path: &str,
    default_seed: u64,
    bound_radius: f64,
    problems: &mut Problems,
) -> Option<Vec<[f64; 2]>> {
    match (grid_spec, random_spec) {
        (Some(g), None) => grid(g, &format!("{path}.grid"), bound_radius, problems),
        (None, Some(r)) => random(
            r,
            &format!("{path}.random"),
            default_seed,
            bound_radius,
            problems,
        ),
        (Some(_), Some(_)) => {
            problems.push((
                format!("{path}.random"),
                "is given with `grid`; expected one of `grid = {…}` or `random = {…}`".into(),
            ));
            None
        }
        (None, None) => {
            problems.push((
                path.to_string(),
                "places nothing; expected `grid = {rows, cols, spacing, origin}` or `random = {count, region, min_gap, seed}`".into(),
            ));
            None
        }
    }
}

/// The shape's obstacle at `at`, and the radius of its bounding disc; `None` after problems.
pub(crate) fn field_template(
    f: &ObstacleField,
    path: &str,
    problems: &mut Problems,
) -> Option<(Obstacle, f64)> {
    let before = problems.len();
    let mut unused = |key: &str, present: bool| {
        if present {
            problems.push((
                format!("{path}.{key}"),
                format!("is given for a {:?} field, which has none", f.shape).to_lowercase(),
            ));
        }
    };
    let template = match f.shape {
        FieldShape::Point => {
            unused("radius", f.radius.is_some());
            unused("size", f.size.is_some());
            unused("angle", f.angle.is_some());
            Some((Obstacle::Point { at: [0.0, 0.0] }, 0.0))
        }
        FieldShape::Circle => {
            unused("size", f.size.is_some());
            unused("angle", f.angle.is_some());
            match f.radius {
                Some(radius) if radius.is_finite() && radius > 0.0 => Some((
                    Obstacle::Circle {
                        at: [0.0, 0.0],
                        radius,
                    },
                    radius,
                )),
                Some(radius) => {
                    problems.push((
                        format!("{path}.radius"),
                        format!("is {}, expected a finite number > 0", show(radius)),
                    ));
                    None
                }
                None => {
                    problems.push((
                        path.to_string(),
                        "has no `radius`; a circle field needs `radius = 1.0`".into(),
                    ));
                    None
                }
            }
        }
        FieldShape::Rectangle => {
            unused("radius", f.radius.is_some());
            let angle = f.angle.unwrap_or(0.0);
            if !angle.is_finite() {
                problems.push((
                    format!("{path}.angle"),
                    format!("is {}, expected a finite number", show(angle)),
                ));
            }
            match f.size {
                Some(size) if size.iter().all(|v| v.is_finite() && *v > 0.0) => Some((
                    Obstacle::Rectangle {
                        at: [0.0, 0.0],
                        size,
                        angle,
                    },
                    0.5 * size[0].hypot(size[1]),
                )),
                Some(size) => {
                    problems.push((
                        format!("{path}.size"),
                        format!("is {size:?}, expected a finite width and height > 0"),
                    ));
                    None
                }
                None => {
                    problems.push((
                        path.to_string(),
                        "has no `size`; a rectangle field needs `size = [width, height]`".into(),
                    ));
                    None
                }
            }
        }
    };
    (problems.len() == before).then_some(template).flatten()
}

/// The template moved to `at`.
pub(crate) fn placed(template: &Obstacle, at: [f64; 2]) -> Obstacle {
    match template {
        Obstacle::Circle { radius, .. } => Obstacle::Circle {
            at,
            radius: *radius,
        },
        Obstacle::Rectangle { size, angle, .. } => Obstacle::Rectangle {
            at,
            size: *size,
            angle: *angle,
        },
        _ => Obstacle::Point { at },
    }
}

/// `n` formation points of `shape`, their mean at `origin`; `None` after problems.
pub(crate) fn formation(
    shape: &FormationShape,
    n: usize,
    origin: [f64; 2],
    problems: &mut Problems,
) -> Option<Vec<[f64; 2]>> {
    let s = shape.spacing;
    if !(s.is_finite() && s > 0.0) {
        problems.push((
            "formation.shape.spacing".into(),
            format!("is {}, expected a finite number > 0", show(s)),
        ));
        return None;
    }
    // Tinier, every point coincides in f64 with its neighbours; larger, the
    // points leave the coordinates nsbsim simulates.
    if let Some(why) = out_of_range(s, LENGTH_RANGE, "m") {
        problems.push(("formation.shape.spacing".into(), why));
        return None;
    }
    if !origin.iter().all(|v| v.is_finite()) {
        problems.push((
            "formation.shape.origin".into(),
            format!("is {origin:?}, expected finite numbers"),
        ));
        return None;
    }
    let mut points: Vec<[f64; 2]> = match shape.kind {
        ShapeKind::Grid => {
            let cols = (n as f64).sqrt().ceil().max(1.0) as usize;
            (0..n)
                .map(|i| [s * (i % cols) as f64, s * (i / cols) as f64])
                .collect()
        }
        ShapeKind::Line => (0..n).map(|i| [0.0, s * i as f64]).collect(),
        ShapeKind::Wedge => {
            let arm = s * std::f64::consts::FRAC_1_SQRT_2;
            (0..n)
                .map(|k| {
                    let row = k.div_ceil(2) as f64;
                    let side = if k % 2 == 1 { -1.0 } else { 1.0 };
                    [-arm * row, side * arm * row]
                })
                .collect()
        }
        ShapeKind::Circle => {
            if n == 1 {
                vec![[0.0, 0.0]]
            } else {
                let step = 2.0 * std::f64::consts::PI / n as f64;
                let radius = s / (2.0 * libm::sin(step / 2.0));
                (0..n)
                    .map(|i| {
                        let a = step * i as f64;
                        [radius * libm::cos(a), radius * libm::sin(a)]
                    })
                    .collect()
            }
        }
    };
    let mean = mean(&points);
    for p in &mut points {
        *p = [p[0] - mean[0] + origin[0], p[1] - mean[1] + origin[1]];
    }
    Some(points)
}

/// The mean of `points` (the origin of none).
pub(crate) fn mean(points: &[[f64; 2]]) -> [f64; 2] {
    if points.is_empty() {
        return [0.0, 0.0];
    }
    let sum = points
        .iter()
        .fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]]);
    [sum[0] / points.len() as f64, sum[1] / points.len() as f64]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(count: u64, side: f64, min_gap: f64) -> RandomSpec {
        RandomSpec {
            count,
            region: [[0.0, 0.0], [side, side]],
            min_gap,
            seed: Some(7),
        }
    }

    #[test]
    fn random_points_keep_their_gap_and_repeat_with_the_seed() {
        let mut problems = Vec::new();
        let a = random(&spec(2000, 100.0, 0.5), "r", 0, 0.5, &mut problems).unwrap();
        let b = random(&spec(2000, 100.0, 0.5), "r", 0, 0.5, &mut problems).unwrap();
        assert!(problems.is_empty());
        assert_eq!(a, b);
        assert_eq!(a.len(), 2000);
        // A brute-force check of what the grid promised (test only: O(n²)).
        for (i, p) in a.iter().enumerate() {
            assert!((0.0..100.0).contains(&p[0]) && (0.0..100.0).contains(&p[1]));
            for q in &a[i + 1..] {
                assert!((p[0] - q[0]).hypot(p[1] - q[1]) >= 1.5);
            }
        }
        let other = RandomSpec {
            seed: Some(8),
            ..spec(2000, 100.0, 0.5)
        };
        assert_ne!(random(&other, "r", 0, 0.5, &mut problems).unwrap(), a);
    }

    #[test]
    fn random_points_are_pinned() {
        // ChaCha8 is portable: these bits are the same on every machine.
        let mut problems = Vec::new();
        let p = random(&spec(2, 10.0, 0.0), "r", 0, 0.0, &mut problems).unwrap();
        let again = random(&spec(2, 10.0, 0.0), "r", 0, 0.0, &mut problems).unwrap();
        assert_eq!(p, again);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let x = unit(&mut rng) * 10.0;
        assert_eq!(p[0][0], x);
    }

    #[test]
    fn formation_shapes_are_centred_and_spaced() {
        let mut problems = Vec::new();
        for kind in [
            ShapeKind::Grid,
            ShapeKind::Circle,
            ShapeKind::Wedge,
            ShapeKind::Line,
        ] {
            let shape = FormationShape {
                kind,
                spacing: 3.0,
                origin: None,
            };
            let p = formation(&shape, 9, [10.0, -4.0], &mut problems).unwrap();
            assert_eq!(p.len(), 9);
            let m = mean(&p);
            assert!((m[0] - 10.0).abs() < 1e-9 && (m[1] + 4.0).abs() < 1e-9);
            let nearest = (1..9)
                .map(|j| (p[0][0] - p[j][0]).hypot(p[0][1] - p[j][1]))
                .fold(f64::INFINITY, f64::min);
            assert!((nearest - 3.0).abs() < 1e-9, "{kind:?}: {nearest}");
        }
        assert!(problems.is_empty());
    }
}
