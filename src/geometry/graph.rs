//! The communication graph (`[network]`): who hears whom at one tick, built in
//! O(n + edges) from a uniform grid of the agents (never an n×n matrix), and
//! its algebraic connectivity λ₂ by Lanczos on the edge list.
//!
//! Edges are directed: `j → i` means agent i receives agent j's messages.
//! The graph is stored as each agent's in-neighbours (compressed rows).

use crate::math::Vec2;

/// How the edges of one graph are made.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Links {
    /// Every live agent hears every other live one.
    Complete,
    /// Agents whose centres are within this distance, m (both ways).
    Range(f64),
    /// Explicit `[from, to]` pairs; both ways unless `directed`.
    Edges {
        edges: Vec<[usize; 2]>,
        directed: bool,
    },
    /// Each agent hears its k nearest live others (ties by index).
    KNearest(usize),
}

/// One tick's graph: in-neighbours of every agent, sorted by index.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Graph {
    /// `start[i]..start[i + 1]` indexes `from` for agent i.
    start: Vec<usize>,
    from: Vec<u32>,
}

impl Graph {
    /// Agent `i`'s in-neighbours: the agents whose messages it receives.
    pub fn neighbours(&self, i: usize) -> &[u32] {
        &self.from[self.start[i]..self.start[i + 1]]
    }

    /// Number of agents.
    pub fn len(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    /// Whether the graph has no agents.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of directed edges.
    pub fn edge_count(&self) -> usize {
        self.from.len()
    }

    /// Every directed edge `(from, to)`, by receiver then sender.
    pub fn edges(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        (0..self.len()).flat_map(move |i| self.neighbours(i).iter().map(move |&j| (j as usize, i)))
    }

    /// Rebuilds from `(from, to)` pairs (any order, duplicates and self-loops dropped).
    pub fn set_edges(&mut self, n: usize, pairs: &mut [(u32, u32)]) {
        // Sort by receiver then sender: a counting sort would do, this is O(E log E) and simple.
        pairs.sort_unstable_by_key(|&(j, i)| (i, j));
        self.start.clear();
        self.from.clear();
        self.start.push(0);
        let mut at = 0;
        for i in 0..n as u32 {
            let mut last = None;
            while at < pairs.len() && pairs[at].1 == i {
                let j = pairs[at].0;
                if j != i && last != Some(j) {
                    self.from.push(j);
                    last = Some(j);
                }
                at += 1;
            }
            self.start.push(self.from.len());
        }
    }

    /// The undirected (symmetrised) neighbour lists over the live agents.
    fn symmetric(&self, live: &[bool]) -> Graph {
        let mut pairs: Vec<(u32, u32)> = self
            .edges()
            .filter(|&(j, i)| live[i] && live[j])
            .flat_map(|(j, i)| [(j as u32, i as u32), (i as u32, j as u32)])
            .collect();
        let mut g = Graph::default();
        g.set_edges(self.len(), &mut pairs);
        g
    }

    /// Connected components of the live agents, edges taken both ways.
    pub fn components(&self, live: &[bool]) -> usize {
        let n = self.len();
        let mut parent: Vec<usize> = (0..n).collect();
        fn root(parent: &mut [usize], mut x: usize) -> usize {
            while parent[x] != x {
                parent[x] = parent[parent[x]];
                x = parent[x];
            }
            x
        }
        for (j, i) in self.edges().filter(|&(j, i)| live[i] && live[j]) {
            let (a, b) = (root(&mut parent, j), root(&mut parent, i));
            if a != b {
                parent[a.max(b)] = a.min(b);
            }
        }
        (0..n)
            .filter(|&i| live[i] && root(&mut parent, i) == i)
            .count()
    }

    /// λ₂ of the symmetrised Laplacian over the live agents: exactly 0 when they
    /// are disconnected, else the smallest Ritz value of up to [`LANCZOS_STEPS`]
    /// Lanczos steps orthogonal to 𝟙 (exact up to rounding for ≤ 61 live agents,
    /// an upper bound that converges from above for more).
    pub fn algebraic_connectivity(&self, live: &[bool]) -> f64 {
        let m = live.iter().filter(|&&l| l).count();
        if m < 2 || self.components(live) > 1 {
            return 0.0;
        }
        let sym = self.symmetric(live);
        lanczos_lambda2(&sym, live, (m - 1).min(LANCZOS_STEPS))
    }
}

/// Lanczos steps for λ₂: O(steps·(n + edges) + steps²·n) per logged tick.
pub(crate) const LANCZOS_STEPS: usize = 60;

/// `y = L x` on the symmetric graph `g` (`L = D − A`), zero on failed agents.
fn laplacian(g: &Graph, live: &[bool], x: &[f64], y: &mut [f64]) {
    for i in 0..g.len() {
        let nb = g.neighbours(i);
        y[i] = if live[i] {
            nb.len() as f64 * x[i] - nb.iter().map(|&j| x[j as usize]).sum::<f64>()
        } else {
            0.0
        };
    }
}

/// Removes from `x` its component along 𝟙 over the live agents.
fn deflate(x: &mut [f64], live: &[bool], count: f64) {
    let mean = x
        .iter()
        .zip(live)
        .filter(|(_, &l)| l)
        .map(|(v, _)| v)
        .sum::<f64>()
        / count;
    for (v, &l) in x.iter_mut().zip(live) {
        *v = if l { *v - mean } else { 0.0 };
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The smallest eigenvalue of `L` on 𝟙⊥ by `steps` Lanczos steps with full
/// reorthogonalisation, from a fixed start (the answer repeats bit for bit).
fn lanczos_lambda2(g: &Graph, live: &[bool], steps: usize) -> f64 {
    let n = g.len();
    let count = live.iter().filter(|&&l| l).count() as f64;
    let mut q: Vec<f64> = (0..n)
        .map(|i| libm::sin(1.0 + 0.7 * i as f64) + 0.1)
        .collect();
    deflate(&mut q, live, count);
    let norm = dot(&q, &q).sqrt();
    q.iter_mut().for_each(|v| *v /= norm);
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(steps);
    let (mut alpha, mut beta) = (Vec::new(), Vec::new());
    let mut w = vec![0.0; n];
    for _ in 0..steps {
        laplacian(g, live, &q, &mut w);
        let a = dot(&w, &q);
        alpha.push(a);
        basis.push(q.clone());
        // Full reorthogonalisation (twice is enough) against the basis and 𝟙.
        for _ in 0..2 {
            deflate(&mut w, live, count);
            for b in &basis {
                let c = dot(&w, b);
                w.iter_mut().zip(b).for_each(|(x, y)| *x -= c * y);
            }
        }
        let b = dot(&w, &w).sqrt();
        if b < 1e-10 * (1.0 + a.abs()) {
            break;
        }
        beta.push(b);
        q = w.iter().map(|x| x / b).collect();
    }
    beta.truncate(alpha.len() - 1);
    smallest_tridiagonal_eigenvalue(&alpha, &beta)
}

/// The smallest eigenvalue of the symmetric tridiagonal matrix with diagonal
/// `a` and off-diagonal `b`, by bisection on Sturm sequence counts.
fn smallest_tridiagonal_eigenvalue(a: &[f64], b: &[f64]) -> f64 {
    // Gershgorin bounds.
    let radius = |i: usize| {
        let left = if i > 0 { b[i - 1].abs() } else { 0.0 };
        let right = b.get(i).map_or(0.0, |x| x.abs());
        left + right
    };
    let mut lo = (0..a.len())
        .map(|i| a[i] - radius(i))
        .fold(f64::INFINITY, f64::min);
    let mut hi = (0..a.len())
        .map(|i| a[i] + radius(i))
        .fold(f64::NEG_INFINITY, f64::max);
    // How many eigenvalues are below x.
    let below = |x: f64| {
        let mut count = 0;
        let mut d = 1.0;
        for i in 0..a.len() {
            let off = if i > 0 { b[i - 1] * b[i - 1] } else { 0.0 };
            d = a[i] - x - if i > 0 { off / d } else { 0.0 };
            if d == 0.0 {
                d = -f64::MIN_POSITIVE;
            }
            if d < 0.0 {
                count += 1;
            }
        }
        count
    };
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if below(mid) >= 1 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    (0.5 * (lo + hi)).max(0.0)
}

/// A uniform grid of the live agents' centres, cell size `cell`: the agents of a
/// cell are `order[start[c]..start[c + 1]]` (sorted by cell, then index).
struct Grid {
    cell: f64,
    origin: Vec2,
    cols: i64,
    rows: i64,
    start: Vec<usize>,
    order: Vec<u32>,
}

impl Grid {
    fn new(q: &[Vec2], live: &[bool], cell: f64) -> Grid {
        let pts = || q.iter().zip(live).filter(|(_, &l)| l).map(|(p, _)| *p);
        let lo = pts().fold(Vec2::splat(f64::INFINITY), Vec2::min);
        let hi = pts().fold(Vec2::splat(f64::NEG_INFINITY), Vec2::max);
        let count = live.iter().filter(|&&l| l).count().max(1);
        // At most ~4 cells per agent: a huge range over few agents is still cheap.
        let extent = (hi - lo).max(Vec2::splat(0.0));
        // At most ~12n + 1 cells whatever the spread (a line of agents included).
        let per = 4.0 * count as f64;
        let min_cell = (extent.x * extent.y / per)
            .sqrt()
            .max(extent.max_element() / per);
        let cell = cell.max(min_cell).max(1e-9);
        let cols = ((extent.x / cell).floor() as i64 + 1).max(1);
        let rows = ((extent.y / cell).floor() as i64 + 1).max(1);
        let mut g = Grid {
            cell,
            origin: lo,
            cols,
            rows,
            start: vec![0; (cols * rows) as usize + 1],
            order: Vec::with_capacity(count),
        };
        let mut keyed: Vec<(usize, u32)> = (0..q.len())
            .filter(|&i| live[i])
            .map(|i| (g.index(g.cell_of(q[i])), i as u32))
            .collect();
        keyed.sort_unstable();
        for &(c, _) in &keyed {
            g.start[c + 1] += 1;
        }
        for c in 0..g.start.len() - 1 {
            g.start[c + 1] += g.start[c];
        }
        g.order = keyed.into_iter().map(|(_, i)| i).collect();
        g
    }

    fn cell_of(&self, p: Vec2) -> (i64, i64) {
        let d = (p - self.origin) / self.cell;
        (
            (d.x.floor() as i64).clamp(0, self.cols - 1),
            (d.y.floor() as i64).clamp(0, self.rows - 1),
        )
    }

    fn index(&self, (x, y): (i64, i64)) -> usize {
        (y * self.cols + x) as usize
    }

    /// The agents in the cells of Chebyshev ring `r` around cell `c`.
    fn ring(&self, c: (i64, i64), r: i64, mut f: impl FnMut(u32)) {
        for y in (c.1 - r).max(0)..=(c.1 + r).min(self.rows - 1) {
            for x in (c.0 - r).max(0)..=(c.0 + r).min(self.cols - 1) {
                if (x - c.0).abs().max((y - c.1).abs()) != r {
                    continue;
                }
                let k = self.index((x, y));
                self.order[self.start[k]..self.start[k + 1]]
                    .iter()
                    .for_each(|&j| f(j));
            }
        }
    }
}

/// The candidate edges `(from, to)` of `links` among the live agents at `q`,
/// written into `out` (cleared first).
pub(crate) fn candidate_edges(links: &Links, q: &[Vec2], live: &[bool], out: &mut Vec<(u32, u32)>) {
    out.clear();
    let n = q.len();
    match links {
        Links::Complete => {
            for i in (0..n).filter(|&i| live[i]) {
                out.extend(
                    (0..n)
                        .filter(|&j| j != i && live[j])
                        .map(|j| (j as u32, i as u32)),
                );
            }
        }
        Links::Edges { edges, directed } => {
            for &[a, b] in edges {
                if a < n && b < n && live[a] && live[b] {
                    out.push((a as u32, b as u32));
                    if !directed {
                        out.push((b as u32, a as u32));
                    }
                }
            }
        }
        Links::Range(range) => within_range(q, live, *range, out),
        Links::KNearest(k) => k_nearest(q, live, *k, out),
    }
}

/// Pairs within `range` of each other: the 3×3 cells around each agent of a grid
/// of cell `range`.
fn within_range(q: &[Vec2], live: &[bool], range: f64, out: &mut Vec<(u32, u32)>) {
    if !live.iter().any(|&l| l) {
        return;
    }
    let grid = Grid::new(q, live, range);
    let reach = (range / grid.cell).ceil() as i64;
    for i in (0..q.len()).filter(|&i| live[i]) {
        let c = grid.cell_of(q[i]);
        for r in 0..=reach {
            grid.ring(c, r, |j| {
                if j as usize != i && (q[i] - q[j as usize]).length() <= range {
                    out.push((j, i as u32));
                }
            });
        }
    }
}

/// Each live agent's k nearest live others by centre distance (ties by index):
/// rings of grid cells outwards until the k-th distance is inside the searched square.
fn k_nearest(q: &[Vec2], live: &[bool], k: usize, out: &mut Vec<(u32, u32)>) {
    let count = live.iter().filter(|&&l| l).count();
    if count < 2 || k == 0 {
        return;
    }
    // Cells holding about k agents each on average.
    let grid = Grid::new(q, live, 0.0);
    let mut found: Vec<(f64, u32)> = Vec::new();
    let max_ring = grid.cols.max(grid.rows);
    for i in (0..q.len()).filter(|&i| live[i]) {
        found.clear();
        let c = grid.cell_of(q[i]);
        for r in 0..=max_ring {
            grid.ring(c, r, |j| {
                if j as usize != i {
                    found.push(((q[i] - q[j as usize]).length(), j));
                }
            });
            // Everything not yet seen is at least r·cell away (the agent's own cell aside).
            let seen_within = r as f64 * grid.cell;
            if found.len() >= k {
                found.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                if found[k - 1].0 < seen_within {
                    break;
                }
            }
        }
        found.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        out.extend(found.iter().take(k).map(|&(_, j)| (j, i as u32)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graph(n: usize, links: &Links, q: &[Vec2]) -> Graph {
        let live = vec![true; n];
        let mut pairs = Vec::new();
        candidate_edges(links, q, &live, &mut pairs);
        let mut g = Graph::default();
        g.set_edges(n, &mut pairs);
        g
    }

    fn line(n: usize, spacing: f64) -> Vec<Vec2> {
        (0..n).map(|i| Vec2::new(i as f64 * spacing, 0.0)).collect()
    }

    fn ring_edges(n: usize) -> Links {
        Links::Edges {
            edges: (0..n).map(|i| [i, (i + 1) % n]).collect(),
            directed: false,
        }
    }

    #[test]
    fn lambda2_of_known_graphs() {
        // Ring C_n: λ₂ = 2 − 2 cos(2π/n); path P_n: 2 − 2 cos(π/n); complete K_n: n.
        for n in [3usize, 5, 10, 40] {
            let q = line(n, 1.0);
            let live = vec![true; n];
            let ring = graph(n, &ring_edges(n), &q).algebraic_connectivity(&live);
            let want = 2.0 - 2.0 * (2.0 * std::f64::consts::PI / n as f64).cos();
            assert!((ring - want).abs() < 1e-9, "C_{n}: {ring} vs {want}");
            let path = graph(n, &Links::Range(1.01), &q).algebraic_connectivity(&live);
            let want = 2.0 - 2.0 * (std::f64::consts::PI / n as f64).cos();
            assert!((path - want).abs() < 1e-9, "P_{n}: {path} vs {want}");
            let k = graph(n, &Links::Complete, &q).algebraic_connectivity(&live);
            assert!((k - n as f64).abs() < 1e-9, "K_{n}: {k}");
        }
    }

    #[test]
    fn a_disconnected_graph_has_lambda2_zero_and_two_components() {
        let q = line(6, 1.0);
        let two_paths = Links::Edges {
            edges: vec![[0, 1], [1, 2], [3, 4], [4, 5]],
            directed: true,
        };
        let g = graph(6, &two_paths, &q);
        let live = vec![true; 6];
        assert_eq!(g.components(&live), 2);
        assert_eq!(g.algebraic_connectivity(&live), 0.0);
        // Directed edges: 1 hears 0, 0 does not hear 1.
        assert_eq!(g.neighbours(1), &[0]);
        assert!(g.neighbours(0).is_empty());
        // A failed agent in the middle of a path splits it.
        let path = graph(6, &Links::Range(1.01), &q);
        let mut live = vec![true; 6];
        assert_eq!(path.components(&live), 1);
        live[2] = false;
        assert_eq!(path.components(&live), 2);
    }

    /// The pairs within range by brute force, for comparing the grid with.
    fn brute_range(q: &[Vec2], range: f64) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        for i in 0..q.len() {
            for j in 0..q.len() {
                if i != j && (q[i] - q[j]).length() <= range {
                    out.push((j as u32, i as u32));
                }
            }
        }
        out.sort_unstable_by_key(|&(j, i)| (i, j));
        out
    }

    fn scattered(n: usize) -> Vec<Vec2> {
        (0..n)
            .map(|i| {
                let x = i as f64;
                Vec2::new(libm::sin(x * 12.9898) * 50.0, libm::cos(x * 78.233) * 30.0)
            })
            .collect()
    }

    #[test]
    fn range_and_k_nearest_match_brute_force() {
        let q = scattered(300);
        let live = vec![true; q.len()];
        for range in [0.5, 4.0, 17.0, 500.0] {
            let g = graph(q.len(), &Links::Range(range), &q);
            let got: Vec<(u32, u32)> = g.edges().map(|(j, i)| (j as u32, i as u32)).collect();
            assert_eq!(got, brute_range(&q, range), "range {range}");
        }
        for k in [1usize, 3, 8] {
            let g = graph(q.len(), &Links::KNearest(k), &q);
            for i in 0..q.len() {
                let mut all: Vec<(f64, usize)> = (0..q.len())
                    .filter(|&j| j != i)
                    .map(|j| ((q[i] - q[j]).length(), j))
                    .collect();
                all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                let mut want: Vec<u32> = all[..k].iter().map(|&(_, j)| j as u32).collect();
                want.sort_unstable();
                assert_eq!(g.neighbours(i), want.as_slice(), "k {k}, agent {i}");
            }
            assert_eq!(g.edge_count(), k * q.len());
            let _ = live.len();
        }
    }
}
