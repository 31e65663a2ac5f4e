//! The NSB missions and their composition by priority (steps 3-4 of the spec).
//!
//! Every function here works on one tick's data and allocates nothing but the
//! output it is handed, so a tick stays O(n).

pub(crate) use crate::math::mean;
use crate::math::{clamp_length, Vec2};

/// Formation mission (3): `q̇_ς = Q_ς^† Δ_ς ρ̃_ς` with `Q_ς^† = Q_ς`, the centring projector.
///
/// `offsets[i] = p_i − mean p` are the desired positions in the barycenter
/// frame, `barycenter = mean q`. Writes `vf_i` into `out`.
pub fn formation_velocities(
    positions: &[Vec2],
    offsets: &[Vec2],
    barycenter: Vec2,
    gain: f64,
    out: &mut [Vec2],
) {
    for ((o, &q), &p) in out.iter_mut().zip(positions).zip(offsets) {
        *o = gain * formation_error(p, q, barycenter);
    }
    center(out);
}

/// `ρ̃_ς,i = ρ_ς,r,i − ρ_ς,i`: the desired offset minus the agent's offset from the barycenter.
fn formation_error(offset: Vec2, q: Vec2, barycenter: Vec2) -> Vec2 {
    offset - (q - barycenter)
}

/// [`formation_velocities`] over the live agents alone ("Failed agents" of
/// the spec): their offsets `p_i − mean_live p`, their barycenter, and the
/// centring projector over them; `vf_i = 0` for a failed agent. Returns the
/// live barycenter `b` and `shift = mean_live (p − mean p)`, by which the
/// desired barycenter of the live agents moves.
pub fn live_formation_velocities(
    positions: &[Vec2],
    offsets: &[Vec2],
    live: &[bool],
    gain: f64,
    out: &mut [Vec2],
) -> (Vec2, Vec2) {
    let count = live.iter().filter(|&&l| l).count().max(1) as f64;
    let alive = |xs: &[Vec2]| {
        xs.iter()
            .zip(live)
            .filter(|(_, &l)| l)
            .map(|(x, _)| *x)
            .sum::<Vec2>()
            / count
    };
    // p_i − mean_live p = (p_i − mean p) − mean_live (p − mean p).
    let shift = alive(offsets);
    let b = alive(positions);
    for (i, o) in out.iter_mut().enumerate() {
        *o = if live[i] {
            gain * formation_error(offsets[i] - shift, positions[i], b)
        } else {
            Vec2::ZERO
        };
    }
    let m = alive(out);
    for (vf, _) in out.iter_mut().zip(live).filter(|(_, &l)| l) {
        *vf -= m;
    }
    (b, shift)
}

/// The centring projector `Q_ς` of (2), `x_i ← x_i − mean_j x_j`: O(n), never a dense matrix.
pub fn center(values: &mut [Vec2]) {
    let m = mean(values);
    for v in values.iter_mut() {
        *v -= m;
    }
}

/// Barycenter mission (spec step 3, from the cited NSB work): `vb = V + λ_b (b_d − b)`.
pub fn barycenter_velocity(velocity: Vec2, gain: f64, desired: Vec2, barycenter: Vec2) -> Vec2 {
    velocity + gain * (desired - barycenter)
}

/// Motion mission velocity of one agent: `vm_i = vf_i + vb`, saturated to `speed_limit`.
pub fn motion_velocity(vf: Vec2, vb: Vec2, speed_limit: Option<f64>) -> Vec2 {
    let vm = vf + vb;
    match speed_limit {
        Some(limit) => clamp_length(vm, limit),
        None => vm,
    }
}

/// A mission's output for one agent: its velocity and the rows of its Jacobian.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TaskOutput {
    /// The motion mission commands both coordinates (Jacobian = I₂).
    Full(Vec2),
    /// One avoidance row `r̂ᵀ` (step 4; its sidestep is the controller's, which
    /// keeps the side from tick to tick).
    Along { velocity: Vec2, direction: Vec2 },
    /// Several rows `J`: velocity `J^† s` and null-space projector `I − J^† J`
    /// (symmetric, `[n_xx, n_xy, n_yy]`).
    Rows { velocity: Vec2, null: [f64; 3] },
}

impl TaskOutput {
    /// `(I − J^† J) x`: what of `x` is left in this task's null space.
    pub fn null_space_projection(&self, x: Vec2) -> Vec2 {
        match *self {
            TaskOutput::Full(_) => Vec2::ZERO,
            TaskOutput::Along { direction, .. } => x - direction * direction.dot(x),
            TaskOutput::Rows {
                null: [a, b, c], ..
            } => Vec2::new(a * x.x + b * x.y, b * x.x + c * x.y),
        }
    }

    fn velocity(&self) -> Vec2 {
        match *self {
            TaskOutput::Full(v) => v,
            TaskOutput::Along { velocity, .. } | TaskOutput::Rows { velocity, .. } => velocity,
        }
    }
}

/// Singular values of a task's Jacobian below this are dropped from its
/// pseudo-inverse (two parallel rows count once).
const PINV_TOLERANCE: f64 = 1e-9;

/// Several rows `r̂_jᵀ` with speeds `s_j`: `J^† s` and `I − J^† J` through the
/// 2×2 eigen-decomposition of `JᵀJ = Σ r̂_j r̂_jᵀ` ("Several obstacles at once").
pub fn stacked_rows(rows: &[(Vec2, f64)]) -> TaskOutput {
    let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
    let mut jts = Vec2::ZERO;
    for &(r, s) in rows {
        a += r.x * r.x;
        b += r.x * r.y;
        c += r.y * r.y;
        jts += s * r;
    }
    // Eigenvalues λ = m ± h of [[a, b], [b, c]], eigenvectors e1 (λ1 ≥ λ2) and e2 ⊥ e1.
    let (m, h) = ((a + c) / 2.0, ((a - c) / 2.0).hypot(b));
    let angle = 0.5 * libm::atan2(2.0 * b, a - c);
    let e1 = Vec2::new(libm::cos(angle), libm::sin(angle));
    let e2 = Vec2::new(-e1.y, e1.x);
    let tol = PINV_TOLERANCE * PINV_TOLERANCE; // on λ = σ²
    let mut velocity = Vec2::ZERO;
    let mut range = [0.0; 3];
    for (lambda, e) in [(m + h, e1), (m - h, e2)] {
        if lambda > tol {
            velocity += e * (e.dot(jts) / lambda);
            range = [
                range[0] + e.x * e.x,
                range[1] + e.x * e.y,
                range[2] + e.y * e.y,
            ];
        }
    }
    TaskOutput::Rows {
        velocity,
        null: [1.0 - range[0], -range[1], 1.0 - range[2]],
    }
}

/// NSB composition (13), per agent, levels in priority order (highest first):
/// `v = v_1 + N_1 (v_2 + N_2 (v_3 + …))`, with `N_k = I − J_k^† J_k`.
/// `null_space(k, task, x)` gives `N_k x` for level `k`'s lower-priority
/// velocity `x`; it sees every level, also one whose task is off (`None`, whose
/// null space is the whole plane), so a sidestep can keep its state there.
pub fn compose(
    levels: &[Option<TaskOutput>],
    mut null_space: impl FnMut(usize, Option<&TaskOutput>, Vec2) -> Vec2,
) -> Vec2 {
    levels
        .iter()
        .enumerate()
        .rev()
        .fold(Vec2::ZERO, |lower, (k, level)| {
            let kept = null_space(k, level.as_ref(), lower);
            level.as_ref().map_or(kept, |task| task.velocity() + kept)
        })
}

/// [`compose`] with each task's own projection `I − J^† J`.
#[cfg(test)]
fn compose_plain(levels: &[Option<TaskOutput>]) -> Vec2 {
    compose(levels, |_, task, x| {
        task.map_or(x, |t| t.null_space_projection(x))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_live_formation_is_the_formation_mission_of_the_live_agents() {
        let q = [
            Vec2::new(0.0, 0.0),
            Vec2::new(5.0, 1.0),
            Vec2::new(-2.0, 3.0),
        ];
        let points = [
            Vec2::new(0.0, 0.0),
            Vec2::new(4.0, 0.0),
            Vec2::new(0.0, 4.0),
        ];
        let offsets: Vec<Vec2> = points.iter().map(|&p| p - mean(&points)).collect();
        // All live: (3) itself.
        let (mut all, mut live) = ([Vec2::ZERO; 3], [Vec2::ZERO; 3]);
        formation_velocities(&q, &offsets, mean(&q), 0.5, &mut all);
        let (b, shift) = live_formation_velocities(&q, &offsets, &[true; 3], 0.5, &mut live);
        assert!(shift.length() < 1e-15 && (b - mean(&q)).length() < 1e-15);
        for (a, l) in all.iter().zip(&live) {
            assert!((*a - *l).length() < 1e-15);
        }
        // Agent 2 failed: (3) over agents 0 and 1 alone, as if 2 were never there.
        let mut two = [Vec2::ZERO; 2];
        let offsets2: Vec<Vec2> = points[..2]
            .iter()
            .map(|&p| p - mean(&points[..2]))
            .collect();
        formation_velocities(&q[..2], &offsets2, mean(&q[..2]), 0.5, &mut two);
        let (b, shift) =
            live_formation_velocities(&q, &offsets, &[true, true, false], 0.5, &mut live);
        assert_eq!(live[2], Vec2::ZERO);
        assert!((b - mean(&q[..2])).length() < 1e-15);
        assert!((mean(&points) + shift - mean(&points[..2])).length() < 1e-12);
        for (a, l) in two.iter().zip(&live) {
            assert!((*a - *l).length() < 1e-12, "{a:?} {l:?}");
        }
    }
    use nalgebra::DMatrix;

    /// The paper's dense `Q_ς = diag{A, …}` of (2), here for one coordinate.
    fn dense_projector(n: usize) -> DMatrix<f64> {
        DMatrix::from_fn(n, n, |i, j| if i == j { 1.0 } else { 0.0 } - 1.0 / n as f64)
    }

    #[test]
    fn projector_is_idempotent_and_its_own_pseudo_inverse() {
        for n in [2, 5, 9] {
            let q = dense_projector(n);
            assert!((&q * &q - &q).abs().max() < 1e-12, "Q² = Q");
            let pinv = q.clone().pseudo_inverse(1e-10).unwrap();
            assert!((&pinv - &q).abs().max() < 1e-10, "Q^† = Q");
        }
    }

    #[test]
    fn center_equals_the_dense_projector() {
        let xs = [
            Vec2::new(1.0, -2.0),
            Vec2::new(4.0, 0.5),
            Vec2::new(-3.0, 7.0),
            Vec2::new(0.25, 1.0),
            Vec2::new(9.0, -6.0),
        ];
        let mut centred = xs;
        center(&mut centred);
        let q = dense_projector(xs.len());
        let x = DMatrix::from_fn(xs.len(), 1, |i, _| xs[i].x);
        let y = DMatrix::from_fn(xs.len(), 1, |i, _| xs[i].y);
        let (qx, qy) = (&q * x, &q * y);
        for i in 0..xs.len() {
            assert!((centred[i].x - qx[i]).abs() < 1e-12);
            assert!((centred[i].y - qy[i]).abs() < 1e-12);
        }
        // Idempotent in its O(n) form too.
        let mut twice = centred;
        center(&mut twice);
        for i in 0..xs.len() {
            assert!((twice[i] - centred[i]).length() < 1e-12);
        }
    }

    #[test]
    fn formation_velocity_vanishes_in_formation_and_has_zero_mean() {
        let offsets = [
            Vec2::new(-1.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 2.0),
        ];
        let shift = Vec2::new(10.0, -3.0);
        let positions: Vec<Vec2> = offsets.iter().map(|&p| p + shift).collect();
        let mut out = [Vec2::ZERO; 3];
        formation_velocities(&positions, &offsets, mean(&positions), 0.5, &mut out);
        assert!(out.iter().all(|v| v.length() < 1e-12));
        let skewed = [
            positions[0] + Vec2::new(1.0, 1.0),
            positions[1],
            positions[2],
        ];
        formation_velocities(&skewed, &offsets, mean(&skewed), 0.5, &mut out);
        assert!(mean(&out).length() < 1e-12);
        assert!(
            out[0].x < 0.0 && out[0].y < 0.0,
            "pulls the stray agent back"
        );
    }

    #[test]
    fn composition_keeps_the_higher_task_exact() {
        let r = Vec2::new(0.6, 0.8);
        let avoid = TaskOutput::Along {
            velocity: 3.0 * r,
            direction: r,
        };
        let motion = TaskOutput::Full(Vec2::new(-4.0, 1.0));
        let v = compose_plain(&[Some(avoid), Some(motion)]);
        // Along r̂ the avoidance velocity is kept exactly; across it, the motion velocity.
        assert!((v.dot(r) - 3.0).abs() < 1e-12);
        let across = Vec2::new(-0.8, 0.6);
        assert!((v.dot(across) - motion.velocity().dot(across)).abs() < 1e-12);
        // Motion first: its Jacobian is full rank, nothing is left for avoidance.
        assert_eq!(
            compose_plain(&[Some(motion), Some(avoid)]),
            motion.velocity()
        );
        assert_eq!(compose_plain(&[Some(motion)]), motion.velocity());
        // A task that is off passes the one below it through.
        assert_eq!(compose_plain(&[None, Some(motion)]), motion.velocity());
    }

    #[test]
    fn stacked_rows_solve_both_rows_and_count_parallel_rows_once() {
        let (x, y) = (Vec2::new(1.0, 0.0), Vec2::new(0.0, 1.0));
        // A corner: two orthogonal walls, each row kept exactly; nothing left below.
        let corner = stacked_rows(&[(x, 2.0), (y, 3.0)]);
        assert!((corner.velocity() - Vec2::new(2.0, 3.0)).length() < 1e-12);
        assert!(corner.null_space_projection(Vec2::new(5.0, -7.0)).length() < 1e-12);
        // Two rows at 60°: J v = s holds for both.
        let r2 = Vec2::new(0.5, 0.75f64.sqrt());
        let v = stacked_rows(&[(x, 1.0), (r2, 2.0)]).velocity();
        assert!((v.dot(x) - 1.0).abs() < 1e-12 && (v.dot(r2) - 2.0).abs() < 1e-12);
        // Parallel rows: the least-squares speed, and the tangent stays free.
        let par = stacked_rows(&[(x, 1.0), (x, 3.0)]);
        assert!((par.velocity() - Vec2::new(2.0, 0.0)).length() < 1e-12);
        let kept = par.null_space_projection(Vec2::new(4.0, 5.0));
        assert!((kept - Vec2::new(0.0, 5.0)).length() < 1e-12, "{kept:?}");
        // One row equals the single-row task without sidestep.
        let one = stacked_rows(&[(r2, 2.0)]);
        assert!((one.velocity() - 2.0 * r2).length() < 1e-12);
    }
}
