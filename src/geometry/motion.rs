//! Moving obstacles: how an obstacle moves as the world file writes it
//! ([`Motion`]), and where it is at time t ([`Trajectory`]). Physics,
//! perception and the scene all place a moving obstacle through
//! [`Trajectory::offset`], so the three never disagree.

use serde::{Deserialize, Serialize};

use crate::math::Vec2;

/// The motion keys of an `[[obstacles]]` entry; all absent: the obstacle is fixed.
///
/// Either `velocity = [vx, vy]` (constant), or `path = [[x, y], …]` with
/// `speed` and `loop`: the obstacle is translated by `path(s) − path[0]`,
/// with `s = speed·t` the arc length along the polyline (so a circle written
/// with `at = path[0]` has its centre on the path), stopping at the last
/// point, or with `loop = true` going on from the last point back to the
/// first and round again.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Motion {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<Vec<[f64; 2]>>,
    /// m/s along `path`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// Back to the first point of `path` and round again (default false).
    #[serde(default, rename = "loop", skip_serializing_if = "Option::is_none")]
    pub looped: Option<bool>,
}

impl Motion {
    pub fn is_fixed(&self) -> bool {
        self == &Motion::default()
    }

    /// The resolved motion; `None` for a fixed obstacle. Call on validated
    /// motions only (a path of ≥ 2 distinct consecutive points, `speed > 0`).
    pub fn trajectory(&self) -> Option<Trajectory> {
        if let Some(v) = self.velocity {
            return Some(Trajectory::Constant(Vec2::from(v)));
        }
        let path = self.path.as_ref()?;
        let mut points: Vec<Vec2> = path.iter().map(|p| Vec2::from(*p)).collect();
        let looped = self.looped.unwrap_or(false);
        if looped && points.first() != points.last() {
            points.push(points[0]);
        }
        let mut starts = Vec::with_capacity(points.len());
        let mut s = 0.0;
        for w in points.windows(2) {
            starts.push(s);
            s += (w[1] - w[0]).length();
        }
        Some(Trajectory::Path {
            origin: points[0],
            points,
            starts,
            length: s,
            speed: self.speed.unwrap_or(0.0),
            looped,
        })
    }
}

/// A moving obstacle's motion, resolved.
#[derive(Debug, Clone, PartialEq)]
pub enum Trajectory {
    /// A constant velocity, m/s.
    Constant(Vec2),
    /// Along a polyline at `speed` (closed when `looped`).
    Path {
        origin: Vec2,
        points: Vec<Vec2>,
        /// Arc length at the start of each segment.
        starts: Vec<f64>,
        /// Total length (with the closing segment when looped).
        length: f64,
        speed: f64,
        looped: bool,
    },
}

impl Trajectory {
    /// The segment and the distance along it at time `t`; `None` once a
    /// non-looping path has ended.
    fn locate(&self, t: f64) -> Option<(usize, f64)> {
        let Trajectory::Path {
            starts,
            length,
            speed,
            looped,
            ..
        } = self
        else {
            return None;
        };
        let mut s = speed * t.max(0.0);
        if *looped {
            s %= length;
        } else if s >= *length {
            return None;
        }
        // The last segment starting at or before s.
        let k = starts.partition_point(|&a| a <= s).saturating_sub(1);
        Some((k, s - starts[k]))
    }

    /// Where the obstacle is at time `t`, as a translation of its pose as written.
    pub fn offset(&self, t: f64) -> Vec2 {
        match self {
            Trajectory::Constant(v) => *v * t,
            Trajectory::Path { origin, points, .. } => match self.locate(t) {
                Some((k, along)) => {
                    let (a, b) = (points[k], points[k + 1]);
                    let len = (b - a).length();
                    a + (b - a) * (along / len) - *origin
                }
                None => points[points.len() - 1] - *origin,
            },
        }
    }

    /// The obstacle's velocity at time `t` (zero once a path has ended).
    pub fn velocity(&self, t: f64) -> Vec2 {
        match self {
            Trajectory::Constant(v) => *v,
            Trajectory::Path { points, speed, .. } => match self.locate(t) {
                Some((k, _)) => {
                    let d = points[k + 1] - points[k];
                    d * (*speed / d.length())
                }
                None => Vec2::ZERO,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(points: &[[f64; 2]], speed: f64, looped: bool) -> Trajectory {
        Motion {
            path: Some(points.to_vec()),
            speed: Some(speed),
            looped: Some(looped),
            ..Motion::default()
        }
        .trajectory()
        .unwrap()
    }

    #[test]
    fn constant_velocity_moves_linearly() {
        let m = Motion {
            velocity: Some([1.0, -2.0]),
            ..Motion::default()
        };
        let tr = m.trajectory().unwrap();
        assert_eq!(tr.offset(2.0), Vec2::new(2.0, -4.0));
        assert_eq!(tr.velocity(7.0), Vec2::new(1.0, -2.0));
        assert!(Motion::default().trajectory().is_none());
        assert!(Motion::default().is_fixed() && !m.is_fixed());
    }

    #[test]
    fn a_path_is_followed_by_arc_length_and_stops_at_its_end() {
        // An L: 3 m along +x, then 4 m along +y, at 2 m/s.
        let tr = path(&[[1.0, 1.0], [4.0, 1.0], [4.0, 5.0]], 2.0, false);
        assert_eq!(tr.offset(0.0), Vec2::ZERO);
        assert!((tr.offset(1.0) - Vec2::new(2.0, 0.0)).length() < 1e-12);
        assert!((tr.offset(2.0) - Vec2::new(3.0, 1.0)).length() < 1e-12);
        assert!((tr.velocity(1.0) - Vec2::new(2.0, 0.0)).length() < 1e-12);
        assert!((tr.velocity(2.0) - Vec2::new(0.0, 2.0)).length() < 1e-12);
        // 7 m long: at 3.5 s it is at the end, and stays there, still.
        assert!((tr.offset(3.5) - Vec2::new(3.0, 4.0)).length() < 1e-12);
        assert!((tr.offset(100.0) - Vec2::new(3.0, 4.0)).length() < 1e-12);
        assert_eq!(tr.velocity(3.5), Vec2::ZERO);
    }

    #[test]
    fn a_looped_path_comes_back_along_its_closing_segment() {
        // A 3-4-5 triangle, 12 m round, at 1 m/s.
        let tr = path(&[[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]], 1.0, true);
        // 9.5 m: half-way down the closing 5 m segment, heading to the start.
        let at = tr.offset(9.5);
        assert!((at - Vec2::new(1.5, 2.0)).length() < 1e-12, "{at:?}");
        let v = tr.velocity(9.5);
        assert!((v - Vec2::new(-0.6, -0.8)).length() < 1e-12, "{v:?}");
        // Round again: 12 m later it is where it was.
        assert!((tr.offset(21.5) - at).length() < 1e-9);
        assert!(tr.offset(12.0).length() < 1e-12);
        // A loop already closed by its author gets no extra zero-length segment.
        let closed = path(&[[0.0, 0.0], [3.0, 0.0], [3.0, 4.0], [0.0, 0.0]], 1.0, true);
        assert_eq!(closed, tr);
    }

    #[test]
    fn velocity_is_the_derivative_of_the_offset() {
        let tr = path(&[[0.0, 0.0], [2.0, 1.0], [-1.0, 3.0]], 1.5, true);
        for k in 0..200 {
            let t = 0.037 * k as f64;
            let h = 1e-6;
            let fd = (tr.offset(t + h) - tr.offset(t)) / h;
            // Away from the corners the finite difference is the velocity.
            if (fd - tr.velocity(t)).length() > 1e-5 {
                let v0 = tr.velocity(t);
                let v1 = tr.velocity(t + h);
                assert_ne!(v0, v1, "t = {t}: {fd:?} vs {v0:?} inside a segment");
            }
        }
    }
}
