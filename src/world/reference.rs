//! The formation's reference trajectory: the desired points `P_i(t)`, the
//! desired barycenter `b_d(t)` and its velocity `V(t)` of step 3.
//!
//! Without `[[formation.phases]]` and `waypoints` this is the spec's
//! `P_i(t) = p_i + V·t`, `b_d(t) = mean p + V·t`, computed by exactly those
//! formulas. Phases split time into segments: from a phase's `at` on, the
//! offsets `p_i − mean p` are those of its `points` (when given) and the
//! velocity is its `velocity` (when given); the desired barycenter is
//! continuous, so a phase's points give only the new shape. With `waypoints`
//! the desired barycenter moves along the polyline from its first point at
//! `speed` and stops at its last; with `rotate` the offsets turn by the
//! current segment's heading minus the first segment's.

use super::World;
use crate::math::{mean, Vec2};

/// Slack on comparing a tick's time with a phase's start (k·dt carries rounding).
const AT_SLACK: f64 = 1e-9;

/// One stretch of time with a fixed shape and velocity.
#[derive(Debug, Clone, PartialEq)]
struct Segment {
    /// s: when it starts (0 for the formation as written).
    at: f64,
    /// `p_i − mean p` of this segment's shape.
    offsets: Vec<Vec2>,
    /// `P_i(at)` (without waypoints): the first segment's are the `p_i` themselves.
    anchors: Vec<Vec2>,
    /// `b_d(at)` (without waypoints).
    barycenter: Vec2,
    /// `V` during the segment (without waypoints).
    velocity: Vec2,
}

/// The desired barycenter's polyline.
#[derive(Debug, Clone, PartialEq)]
struct Path {
    points: Vec<Vec2>,
    /// Arc length at each point (`cumulative[0] = 0`).
    cumulative: Vec<f64>,
    /// Unit direction of each segment.
    directions: Vec<Vec2>,
    /// Per segment, `(cos, sin)` of its heading minus the first segment's.
    turns: Vec<(f64, f64)>,
    speed: f64,
    rotate: bool,
}

impl Path {
    fn new(points: &[[f64; 2]], speed: f64, rotate: bool) -> Path {
        let points: Vec<Vec2> = points.iter().map(|&p| Vec2::from(p)).collect();
        let mut cumulative = vec![0.0];
        let mut directions = Vec::new();
        for w in points.windows(2) {
            let d = w[1] - w[0];
            let len = d.length();
            cumulative.push(cumulative.last().copied().unwrap_or(0.0) + len);
            directions.push(d / len);
        }
        let heading = |d: Vec2| libm::atan2(d.y, d.x);
        let first = directions.first().map_or(0.0, |&d| heading(d));
        let turns = directions
            .iter()
            .map(|&d| {
                let a = heading(d) - first;
                (libm::cos(a), libm::sin(a))
            })
            .collect();
        Path {
            points,
            cumulative,
            directions,
            turns,
            speed,
            rotate,
        }
    }

    /// The segment the barycenter is on at `t` and how far along it, or `None` past the end.
    fn locate(&self, t: f64) -> Option<(usize, f64)> {
        let s = self.speed * t.max(0.0);
        let total = self.cumulative.last().copied().unwrap_or(0.0);
        if s >= total {
            return None;
        }
        let j = self
            .cumulative
            .partition_point(|&c| c <= s)
            .saturating_sub(1);
        let j = j.min(self.directions.len() - 1);
        Some((j, s - self.cumulative[j]))
    }

    fn position(&self, t: f64) -> Vec2 {
        match self.locate(t) {
            Some((j, along)) => self.points[j] + self.directions[j] * along,
            None => *self.points.last().expect("at least two waypoints"),
        }
    }

    fn velocity(&self, t: f64) -> Vec2 {
        self.locate(t)
            .map_or(Vec2::ZERO, |(j, _)| self.directions[j] * self.speed)
    }

    /// `(cos, sin)` of the turn applied to the offsets at `t`.
    fn turn(&self, t: f64) -> Option<(f64, f64)> {
        if !self.rotate {
            return None;
        }
        let j = self.locate(t).map_or(self.turns.len() - 1, |(j, _)| j);
        Some(self.turns[j])
    }
}

fn turned(o: Vec2, turn: Option<(f64, f64)>) -> Vec2 {
    match turn {
        Some((c, s)) => Vec2::new(c * o.x - s * o.y, s * o.x + c * o.y),
        None => o,
    }
}

/// The desired formation over time: its phases and, optionally, its path.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Reference {
    /// The first is the formation as written, from t = 0.
    segments: Vec<Segment>,
    path: Option<Path>,
}

impl Reference {
    pub fn new(world: &World) -> Reference {
        let f = &world.formation;
        let to_vecs =
            |ps: &[[f64; 2]]| -> Vec<Vec2> { ps.iter().map(|&p| Vec2::from(p)).collect() };
        let centred = |ps: &[Vec2]| -> Vec<Vec2> {
            let m = mean(ps);
            ps.iter().map(|&p| p - m).collect()
        };
        let points = to_vecs(&f.points);
        let mut segments = vec![Segment {
            at: 0.0,
            offsets: centred(&points),
            barycenter: mean(&points),
            anchors: points,
            velocity: Vec2::from(f.velocity),
        }];
        for phase in &f.phases {
            let prev = segments.last().expect("the first segment");
            let offsets = phase
                .points
                .as_deref()
                .map_or_else(|| prev.offsets.clone(), |ps| centred(&to_vecs(ps)));
            let barycenter = prev.barycenter + prev.velocity * (phase.at - prev.at);
            segments.push(Segment {
                at: phase.at,
                anchors: offsets.iter().map(|&o| barycenter + o).collect(),
                offsets,
                barycenter,
                velocity: phase.velocity.map_or(prev.velocity, Vec2::from),
            });
        }
        let path = f
            .waypoints
            .as_deref()
            .map(|w| Path::new(w, f.speed.unwrap_or(0.0), f.rotate));
        Reference { segments, path }
    }

    /// Whether the offsets change over time (phases with points, or turning along a path).
    pub(crate) fn reshapes(&self) -> bool {
        self.segments.len() > 1 || self.path.as_ref().is_some_and(|p| p.rotate)
    }

    fn segment(&self, t: f64) -> &Segment {
        let k = self
            .segments
            .partition_point(|s| s.at <= t + AT_SLACK)
            .saturating_sub(1);
        &self.segments[k]
    }

    /// `V(t)`, the desired barycenter's velocity: the phase's `velocity`, or
    /// `speed` along the path's current segment (zero past its end).
    pub(crate) fn velocity_at(&self, t: f64) -> Vec2 {
        match &self.path {
            Some(path) => path.velocity(t),
            None => self.segment(t).velocity,
        }
    }

    /// `p_i − mean p` at t: the formation in the barycenter frame.
    pub(crate) fn offsets(&self) -> Vec<Vec2> {
        let mut out = Vec::new();
        self.offsets_at(0.0, &mut out);
        out
    }

    /// The offsets at `t` into `out` (resized to the agent count).
    pub(crate) fn offsets_at(&self, t: f64, out: &mut Vec<Vec2>) {
        let turn = self.path.as_ref().and_then(|p| p.turn(t));
        out.clear();
        out.extend(self.segment(t).offsets.iter().map(|&o| turned(o, turn)));
    }

    /// Desired point `P_i(t)`; without phases and waypoints `p_i + V·t` (the paper's `ρ_fd,i`).
    pub(crate) fn desired_point(&self, agent: usize, t: f64) -> Vec2 {
        let seg = self.segment(t);
        match &self.path {
            Some(path) => path.position(t) + turned(seg.offsets[agent], path.turn(t)),
            None => seg.anchors[agent] + seg.velocity * (t - seg.at),
        }
    }

    /// Desired barycenter `b_d(t)`; without phases and waypoints `mean_i p_i + V·t`.
    pub(crate) fn desired_barycenter(&self, t: f64) -> Vec2 {
        match &self.path {
            Some(path) => path.position(t),
            None => {
                let seg = self.segment(t);
                seg.barycenter + seg.velocity * (t - seg.at)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference(formation: &str) -> Reference {
        let text = format!(
            "name = \"r\"\n[simulation]\nduration = 100.0\n[formation]\n{formation}\n\
             [[agents]]\nstart = [0.0, 0.0]\n[[agents]]\nstart = [4.0, 0.0]\n"
        );
        let w = World::parse(&text, "r.toml").unwrap_or_else(|e| panic!("{e}"));
        Reference::new(&w)
    }

    fn close(a: Vec2, b: Vec2) -> bool {
        (a - b).length() < 1e-12
    }

    #[test]
    fn without_phases_the_points_move_at_the_constant_velocity() {
        let r = reference("points = [[0.0, 0.0], [4.0, 0.0]]\nvelocity = [2.0, 1.0]");
        let t = 3.7;
        assert_eq!(
            r.desired_point(1, t),
            Vec2::new(4.0, 0.0) + Vec2::new(2.0, 1.0) * t
        );
        assert_eq!(
            r.desired_barycenter(t),
            Vec2::new(2.0, 0.0) + Vec2::new(2.0, 1.0) * t
        );
        assert!(!r.reshapes());
    }

    #[test]
    fn a_phase_changes_shape_and_velocity_with_a_continuous_barycenter() {
        let r = reference(
            "points = [[0.0, 0.0], [4.0, 0.0]]\nvelocity = [1.0, 0.0]\n\
             [[formation.phases]]\nat = 10.0\npoints = [[0.0, 0.0], [0.0, 6.0]]\n\
             [[formation.phases]]\nat = 20.0\nvelocity = [0.0, -1.0]",
        );
        assert!(r.reshapes());
        // Before: the line along x; at 10 s the barycenter is at (12, 0).
        assert!(close(r.desired_point(1, 9.0), Vec2::new(13.0, 0.0)));
        assert!(close(r.desired_barycenter(10.0), Vec2::new(12.0, 0.0)));
        assert!(close(r.desired_point(1, 10.0), Vec2::new(12.0, 3.0)));
        assert!(close(r.desired_point(0, 15.0), Vec2::new(17.0, -3.0)));
        assert_eq!(r.velocity_at(15.0), Vec2::new(1.0, 0.0));
        // The second phase keeps the shape and turns the velocity.
        assert_eq!(r.velocity_at(25.0), Vec2::new(0.0, -1.0));
        assert!(close(r.desired_barycenter(25.0), Vec2::new(22.0, -5.0)));
        assert!(close(r.desired_point(1, 25.0), Vec2::new(22.0, -2.0)));
        let mut offsets = Vec::new();
        r.offsets_at(25.0, &mut offsets);
        assert_eq!(offsets, vec![Vec2::new(0.0, -3.0), Vec2::new(0.0, 3.0)]);
    }

    #[test]
    fn waypoints_carry_the_barycenter_at_speed_and_stop_at_the_end() {
        let r = reference(
            "points = [[0.0, 0.0], [4.0, 0.0]]\n\
             waypoints = [[0.0, 0.0], [10.0, 0.0], [10.0, 20.0]]\nspeed = 2.0",
        );
        assert!(close(r.desired_barycenter(0.0), Vec2::new(0.0, 0.0)));
        assert!(close(r.desired_barycenter(2.5), Vec2::new(5.0, 0.0)));
        assert_eq!(r.velocity_at(2.5), Vec2::new(2.0, 0.0));
        assert!(close(r.desired_barycenter(7.5), Vec2::new(10.0, 5.0)));
        assert_eq!(r.velocity_at(7.5), Vec2::new(0.0, 2.0));
        assert!(close(r.desired_barycenter(15.0), Vec2::new(10.0, 20.0)));
        assert!(close(r.desired_barycenter(40.0), Vec2::new(10.0, 20.0)));
        assert_eq!(r.velocity_at(40.0), Vec2::ZERO);
        // Without `rotate` the formation is only translated.
        assert!(close(r.desired_point(1, 7.5), Vec2::new(12.0, 5.0)));
        assert!(!r.reshapes());
    }

    #[test]
    fn rotate_turns_the_offsets_with_the_heading() {
        let r = reference(
            "points = [[0.0, 0.0], [4.0, 0.0]]\n\
             waypoints = [[0.0, 0.0], [10.0, 0.0], [10.0, 20.0]]\nspeed = 2.0\nrotate = true",
        );
        assert!(r.reshapes());
        // First segment: as written.
        assert!(close(r.desired_point(1, 2.5), Vec2::new(7.0, 0.0)));
        // Second segment heads +y, 90° left of the first: (2, 0) becomes (0, 2).
        assert!(close(r.desired_point(1, 7.5), Vec2::new(10.0, 7.0)));
        assert!(close(r.desired_point(0, 7.5), Vec2::new(10.0, 3.0)));
        // Past the end it keeps the last heading.
        assert!(close(r.desired_point(1, 50.0), Vec2::new(10.0, 22.0)));
        let mut offsets = Vec::new();
        r.offsets_at(7.5, &mut offsets);
        assert!(close(offsets[1], Vec2::new(0.0, 2.0)));
    }
}
