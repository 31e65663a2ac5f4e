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
        // Sort by receiver then sender. The range and k-nearest builders emit
        // the pairs grouped by receiver already: then only each receiver's
        // few senders need sorting (a third of a 1,000-agent graph's build).
        if pairs.windows(2).all(|w| w[0].1 <= w[1].1) {
            let mut at = 0;
            while at < pairs.len() {
                let end = at + pairs[at..].partition_point(|p| p.1 == pairs[at].1);
                pairs[at..end].sort_unstable();
                at = end;
            }
        } else {
            pairs.sort_unstable_by_key(|&(j, i)| (i, j));
        }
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
    /// are disconnected (the component count decides), else to within
    /// [`LAMBDA2_TOLERANCE`] (relative) by restarted Lanczos ([`Graph::connectivity_warm`]
    /// from a fixed start: the answer repeats bit for bit).
    pub fn algebraic_connectivity(&self, live: &[bool]) -> f64 {
        self.connectivity_warm(live, &mut Vec::new())
    }

    /// [`Graph::algebraic_connectivity`] started from `warm` (the previous
    /// graph's Fiedler vector, or empty), which is replaced by this graph's:
    /// a graph that changed little since converges in one short cycle.
    pub(crate) fn connectivity_warm(&self, live: &[bool], warm: &mut Vec<f64>) -> f64 {
        let m = live.iter().filter(|&&l| l).count();
        if m < 2 || self.components(live) > 1 {
            return 0.0;
        }
        let sym = if self.is_symmetric_over(live) {
            None
        } else {
            Some(self.symmetric(live))
        };
        let g = sym.as_ref().unwrap_or(self);
        let f = fiedler(g, live, warm);
        *warm = f.vector;
        f.value
    }

    /// Whether every edge `j → i` joins live agents and has its `i → j` (a
    /// range or undirected graph of the live agents, as the simulation builds
    /// them): then the graph is its own symmetrisation over `live`.
    /// O(edges · log degree), against a sort of every edge.
    fn is_symmetric_over(&self, live: &[bool]) -> bool {
        self.edges().all(|(j, i)| {
            live[i] && live[j] && self.neighbours(j).binary_search(&(i as u32)).is_ok()
        })
    }
}

/// Lanczos steps per cycle: each cycle costs O(steps·(n + edges) + steps²·n).
pub(crate) const LANCZOS_STEPS: usize = 40;
/// Cycles at most; each restarts from the last cycle's Ritz vector.
pub(crate) const LANCZOS_CYCLES: usize = 100;
/// λ₂ is returned once the Ritz pair (θ, y) has residual ‖L y − θ y‖ ≤ this
/// × θ: some eigenvalue of L on 𝟙⊥ then lies within this relative distance
/// of θ, and θ (a Rayleigh quotient there) is never below λ₂.
pub(crate) const LAMBDA2_TOLERANCE: f64 = 1e-6;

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

/// Scales `x` to unit length; false when it is (numerically) zero.
fn normalise(x: &mut [f64]) -> bool {
    let norm = dot(x, x).sqrt();
    // NaN too: a vector that is not a number has no direction.
    if norm.is_nan() || norm <= 1e-150 {
        return false;
    }
    x.iter_mut().for_each(|v| *v /= norm);
    true
}

/// λ₂ and its (unit, 𝟙-free) Ritz vector.
struct Fiedler {
    value: f64,
    vector: Vec<f64>,
}

/// The fixed start: deterministic and far from any graph's eigenvectors.
fn fixed_start(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| libm::sin(1.0 + 0.7 * i as f64) + 0.1)
        .collect()
}

/// λ₂ of the connected symmetric graph `g` by explicitly restarted Lanczos:
/// cycles of [`LANCZOS_STEPS`] from `warm` (a little of the fixed start mixed
/// in, so no component is missing), each restarting from the last Ritz
/// vector, until the residual test of [`LAMBDA2_TOLERANCE`] passes (or
/// [`LANCZOS_CYCLES`]: the value is then still an upper bound of λ₂).
fn fiedler(g: &Graph, live: &[bool], warm: &[f64]) -> Fiedler {
    let n = g.len();
    let count = live.iter().filter(|&&l| l).count();
    let mut q = fixed_start(n);
    if warm.len() == n {
        q.iter_mut().zip(warm).for_each(|(s, w)| *s = w + 1e-3 * *s);
    }
    deflate(&mut q, live, count as f64);
    if !normalise(&mut q) {
        q = fixed_start(n);
        deflate(&mut q, live, count as f64);
        normalise(&mut q);
    }
    // Rounding floor of the residual: ‖L‖ ≤ 2·(largest degree).
    let degree = (0..n).map(|i| g.neighbours(i).len()).max().unwrap_or(0);
    let floor = 1e-13 * 2.0 * degree as f64 * (count as f64).sqrt();
    let steps = (count - 1).min(LANCZOS_STEPS);
    let mut w = vec![0.0; n];
    let mut best = Fiedler {
        value: f64::INFINITY,
        vector: q.clone(),
    };
    for _ in 0..LANCZOS_CYCLES {
        let y = lanczos_cycle(g, live, &q, steps);
        laplacian(g, live, &y, &mut w);
        let theta = dot(&y, &w);
        let residual = w
            .iter()
            .zip(&y)
            .map(|(a, b)| (a - theta * b) * (a - theta * b))
            .sum::<f64>()
            .sqrt();
        if theta < best.value {
            best = Fiedler {
                value: theta,
                vector: y.clone(),
            };
        }
        if residual <= LAMBDA2_TOLERANCE * theta + floor {
            break;
        }
        q = y;
    }
    best.value = best.value.max(0.0);
    best
}

/// One Lanczos cycle of `steps` steps from the unit vector `q0` (𝟙-free) with
/// full reorthogonalisation: the Ritz vector of the smallest Ritz value.
fn lanczos_cycle(g: &Graph, live: &[bool], q0: &[f64], steps: usize) -> Vec<f64> {
    let n = g.len();
    let count = live.iter().filter(|&&l| l).count() as f64;
    let mut q = q0.to_vec();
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
    let theta = smallest_tridiagonal_eigenvalue(&alpha, &beta);
    let s = tridiagonal_eigenvector(&alpha, &beta, theta);
    let mut y = vec![0.0; n];
    for (c, b) in s.iter().zip(&basis) {
        y.iter_mut().zip(b).for_each(|(x, v)| *x += c * v);
    }
    deflate(&mut y, live, count);
    if !normalise(&mut y) {
        return q0.to_vec();
    }
    y
}

/// The eigenvector of the tridiagonal (`a`, `b`) for its smallest eigenvalue
/// `theta`, by inverse iteration: `T − σ` with σ just below `theta` is
/// positive definite, so its LDLᵀ solve needs no pivoting.
fn tridiagonal_eigenvector(a: &[f64], b: &[f64], theta: f64) -> Vec<f64> {
    let m = a.len();
    let scale = a.iter().chain(b).map(|x| x.abs()).fold(1.0, f64::max);
    let sigma = theta - 1e-10 * scale;
    let mut x = vec![1.0; m];
    let mut d = vec![0.0; m];
    let mut l = vec![0.0; m];
    for _ in 0..3 {
        // LDLᵀ of T − σ, then forward and back substitution.
        d[0] = a[0] - sigma;
        for i in 1..m {
            l[i] = b[i - 1] / d[i - 1];
            d[i] = a[i] - sigma - l[i] * b[i - 1];
        }
        for i in 1..m {
            x[i] -= l[i] * x[i - 1];
        }
        for i in 0..m {
            x[i] /= d[i];
        }
        for i in (0..m - 1).rev() {
            x[i] -= l[i + 1] * x[i + 1];
        }
        if !normalise(&mut x) {
            break;
        }
    }
    x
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

    /// λ₂ of the symmetrised graph over the live agents by a dense eigen-solve.
    fn dense_lambda2(g: &Graph, live: &[bool]) -> f64 {
        let idx: Vec<usize> = (0..g.len()).filter(|&i| live[i]).collect();
        let mut at = vec![usize::MAX; g.len()];
        idx.iter().enumerate().for_each(|(k, &i)| at[i] = k);
        let m = idx.len();
        let mut a = nalgebra::DMatrix::<f64>::zeros(m, m);
        for (j, i) in g.edges().filter(|&(j, i)| live[i] && live[j]) {
            a[(at[i], at[j])] = 1.0;
            a[(at[j], at[i])] = 1.0;
        }
        let mut l = -a.clone();
        for k in 0..m {
            l[(k, k)] = a.row(k).sum();
        }
        let mut ev: Vec<f64> = nalgebra::SymmetricEigen::new(l)
            .eigenvalues
            .iter()
            .copied()
            .collect();
        ev.sort_by(f64::total_cmp);
        ev[1]
    }

    /// `n` agents uniformly in a `side` × `side` square (a seeded ChaCha8 stream).
    fn random_points(n: usize, side: f64, seed: u64) -> Vec<Vec2> {
        use rand_chacha::ChaCha8Rng;
        use rand_core::{RngCore, SeedableRng};
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut u = || crate::math::unit_interval(rng.next_u64()) * side;
        (0..n).map(|_| Vec2::new(u(), u())).collect()
    }

    #[test]
    fn lambda2_matches_a_dense_eigen_solve_on_random_range_graphs() {
        let mut connected = 0;
        let mut one_cycle_off = 0;
        for (case, &(n, side, range)) in [
            (200usize, 60.0, 9.0),
            (300, 80.0, 10.0),
            (400, 100.0, 11.0),
            (500, 100.0, 9.5),
            (500, 140.0, 12.0),
            (300, 100.0, 6.0),
        ]
        .iter()
        .enumerate()
        {
            let q = random_points(n, side, case as u64);
            for dead in [0usize, 7] {
                let mut live = vec![true; n];
                (0..dead).for_each(|k| live[k * 13 % n] = false);
                let g = graph(n, &Links::Range(range), &q);
                let got = g.algebraic_connectivity(&live);
                let want = dense_lambda2(&g, &live);
                if g.components(&live) > 1 {
                    assert_eq!(got, 0.0, "case {case}: disconnected");
                    assert!(want.abs() < 1e-9, "case {case}: dense {want}");
                    continue;
                }
                connected += 1;
                assert!(
                    (got - want).abs() <= LAMBDA2_TOLERANCE * want + 1e-10,
                    "case {case}, {dead} dead: {got} vs dense {want}"
                );
                // Never below λ₂: a Rayleigh quotient on 𝟙⊥.
                assert!(got >= want - 1e-10, "case {case}: {got} < {want}");
                // What one unrestarted cycle of 60 steps (the former λ₂) gives.
                let mut q0 = fixed_start(n);
                let m = live.iter().filter(|&&l| l).count() as f64;
                deflate(&mut q0, &live, m);
                normalise(&mut q0);
                let sym = g.symmetric(&live);
                let y = lanczos_cycle(&sym, &live, &q0, 60);
                let mut w = vec![0.0; n];
                laplacian(&sym, &live, &y, &mut w);
                let once = dot(&y, &w);
                one_cycle_off += ((once - want).abs() > LAMBDA2_TOLERANCE * want) as usize;
                eprintln!(
                    "case {case} ({n} agents, {dead} dead): λ₂ {want:.6e}, restarted {:.1e}, one 60-step cycle {:.1e} (relative)",
                    (got - want).abs() / want,
                    (once - want).abs() / want
                );
            }
        }
        assert!(connected >= 6, "{connected} connected cases");
        assert!(one_cycle_off > 0, "some graph needs the restarts");
    }

    #[test]
    fn lambda2_of_a_directed_graph_and_a_warm_start_agree_with_the_dense_solve() {
        let q = random_points(300, 60.0, 99);
        let live = vec![true; 300];
        let close = |got: f64, want: f64| (got - want).abs() <= LAMBDA2_TOLERANCE * want + 1e-10;
        let g = graph(300, &Links::KNearest(8), &q);
        assert_eq!(g.components(&live), 1);
        let (got, want) = (g.algebraic_connectivity(&live), dense_lambda2(&g, &live));
        assert!(close(got, want), "{got} vs {want}");
        // From the Fiedler vector of a slightly different graph: the same λ₂.
        let moved: Vec<Vec2> = q.iter().map(|p| *p * 1.01).collect();
        let h = graph(300, &Links::Range(10.0), &moved);
        let g = graph(300, &Links::Range(10.0), &q);
        assert_eq!(g.components(&live), 1);
        let mut warm = Vec::new();
        h.connectivity_warm(&live, &mut warm);
        let got = g.connectivity_warm(&live, &mut warm);
        let want = dense_lambda2(&g, &live);
        assert!(close(got, want), "{got} vs {want}");
        assert_eq!(warm.len(), 300);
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
