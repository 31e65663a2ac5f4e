//! The nearest other agent of every agent, by surface distance.

use crate::math::Vec2;

/// For each agent, the surface distance `‖q_i − q_j‖ − r_i − r_j` to its
/// nearest other agent and that agent's index (`None` alone). One pass over
/// the pairs: O(n²), so only computed when a world checks `min_separation`.
pub(crate) fn nearest_agents(positions: &[Vec2], radii: &[f64], out: &mut [Option<(f64, usize)>]) {
    out.fill(None);
    for i in 0..positions.len() {
        for j in i + 1..positions.len() {
            let d = (positions[i] - positions[j]).length() - radii[i] - radii[j];
            for (me, other) in [(i, j), (j, i)] {
                if out[me].is_none_or(|(best, _)| d < best) {
                    out[me] = Some((d, other));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_agent_names_its_nearest_neighbour() {
        let q = [
            Vec2::new(0.0, 0.0),
            Vec2::new(3.0, 0.0),
            Vec2::new(10.0, 0.0),
        ];
        let mut out = [None; 3];
        nearest_agents(&q, &[0.5, 0.5, 1.0], &mut out);
        assert_eq!(out[0], Some((2.0, 1)));
        assert_eq!(out[1], Some((2.0, 0)));
        assert_eq!(out[2], Some((5.5, 1)));
        let mut alone = [Some((1.0, 7))];
        nearest_agents(&q[..1], &[0.5], &mut alone);
        assert_eq!(alone, [None]);
    }
}
