//! The communication graph of a run as it switches (`[network]`): the graph
//! in force (`kind` and `[[network.phases]]`), rebuilt every tick from the
//! agents' true positions (a radio's range is physical), minus the links that
//! are out. Link outages are drawn from one ChaCha8 generator seeded by the
//! world's `seed` on a stream of its own, links visited in index order on the
//! simulation's thread: the same seed gives the same graph on any thread count.

use std::collections::HashMap;

use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};

use crate::geometry::{candidate_edges, Graph, Links};
use crate::math::Vec2;
use crate::world::{GraphKind, World};

/// The generator stream of link outages (stream 0 is the sensor noise's).
const DROPOUT_STREAM: u64 = 0x6e6574; // "net"

/// What the network was at one tick.
#[derive(Debug, Clone, Copy)]
pub struct NetworkTick<'a> {
    pub graph: &'a Graph,
    /// Connected components of the live agents, links taken both ways.
    pub components: usize,
    /// λ₂ of the symmetrised Laplacian; computed at logged ticks only.
    pub connectivity: Option<f64>,
    /// The graph in force is `complete` (every live agent hears every other).
    pub complete: bool,
}

/// The graph in force and the links that are out.
pub(crate) struct Network {
    /// `(from t, links)`, the first from 0.
    phases: Vec<(f64, Links)>,
    /// Probability that a working link drops during one tick.
    drop_per_tick: f64,
    /// Mean outage, ticks.
    outage_ticks: f64,
    rng: ChaCha8Rng,
    /// Unordered link `(low, high)` → the first tick it works again.
    down: HashMap<(u32, u32), u64>,
    pairs: Vec<(u32, u32)>,
    kept: Vec<(u32, u32)>,
    graph: Graph,
    components: usize,
    connectivity: Option<f64>,
    /// The phase in force is `complete`.
    complete: bool,
    /// The last logged tick's Fiedler vector: where the next λ₂ starts from.
    fiedler: Vec<f64>,
    /// λ₂ at ticks `k` with `k % log_every == 0` and at the last one (as the log writes `/metrics`).
    log_every: u64,
    last: u64,
}

fn links(
    kind: GraphKind,
    range: Option<f64>,
    edges: &[[usize; 2]],
    directed: bool,
    k: Option<usize>,
) -> Links {
    match kind {
        GraphKind::Complete => Links::Complete,
        GraphKind::Range => Links::Range(range.unwrap_or(0.0)),
        GraphKind::Edges => Links::Edges {
            edges: edges.to_vec(),
            directed,
        },
        GraphKind::KNearest => Links::KNearest(k.unwrap_or(1)),
    }
}

/// The log writer's "every k-th tick" for `/metrics` (`log_rate`, default 200 Hz).
fn log_every(world: &World) -> u64 {
    let rate = world.simulation.log_rate.unwrap_or(200.0);
    ((1.0 / (rate * world.simulation.dt)).round() as u64).max(1)
}

impl Network {
    /// The run's network; `None` for the centralised default.
    pub fn new(world: &World) -> Option<Network> {
        let w = &world.network;
        if !w.is_distributed() {
            return None;
        }
        let dt = world.simulation.dt;
        let mut phases = vec![(0.0, links(w.kind, w.range, &w.edges, w.directed, w.k))];
        phases.extend(
            w.phases
                .iter()
                .map(|p| (p.at, links(p.kind, p.range, &p.edges, p.directed, p.k))),
        );
        let mut rng = ChaCha8Rng::seed_from_u64(world.simulation.seed);
        rng.set_stream(DROPOUT_STREAM);
        Some(Network {
            phases,
            drop_per_tick: -libm::expm1(-w.drop_rate * dt),
            outage_ticks: w.outage / dt,
            rng,
            down: HashMap::new(),
            pairs: Vec::new(),
            kept: Vec::new(),
            graph: Graph::default(),
            components: 0,
            connectivity: None,
            complete: false,
            fiedler: Vec::new(),
            log_every: log_every(world),
            last: world.ticks().saturating_sub(1),
        })
    }

    /// The graph of tick `k` at time `t` over the live agents at `q`.
    pub fn update(&mut self, k: u64, t: f64, q: &[Vec2], live: &[bool]) {
        let links = &self.phases[self
            .phases
            .iter()
            .rposition(|(at, _)| *at <= t)
            .unwrap_or(0)]
        .1;
        self.complete = *links == Links::Complete;
        candidate_edges(links, q, live, &mut self.pairs);
        if self.drop_per_tick > 0.0 {
            self.drop_links(k);
        }
        self.graph.set_edges(q.len(), &mut self.pairs);
        self.components = self.graph.components(live);
        self.connectivity = (k.is_multiple_of(self.log_every) || k == self.last)
            .then(|| self.graph.connectivity_warm(live, &mut self.fiedler));
    }

    /// What the network is this tick.
    pub fn tick(&self) -> NetworkTick<'_> {
        NetworkTick {
            graph: &self.graph,
            components: self.components,
            connectivity: self.connectivity,
            complete: self.complete,
        }
    }

    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    /// Removes the links that are out at tick `k`; a link (both directions at
    /// once) that works drops with probability `1 − exp(−drop_rate·dt)` and
    /// then stays out for an exponential time of mean `outage`.
    fn drop_links(&mut self, k: u64) {
        let key = |&(a, b): &(u32, u32)| (a.min(b), a.max(b));
        self.pairs.sort_unstable_by_key(|p| (key(p), *p));
        self.kept.clear();
        let mut last: Option<((u32, u32), bool)> = None;
        for i in 0..self.pairs.len() {
            let p = self.pairs[i];
            let up = match last {
                Some((l, up)) if l == key(&p) => up,
                _ => self.link_works(key(&p), k),
            };
            last = Some((key(&p), up));
            if up {
                self.kept.push(p);
            }
        }
        std::mem::swap(&mut self.pairs, &mut self.kept);
    }

    fn uniform(&mut self) -> f64 {
        // In (0, 1]: never ln(0).
        crate::math::unit_interval_above_zero(self.rng.next_u64())
    }

    fn link_works(&mut self, link: (u32, u32), k: u64) -> bool {
        if let Some(&until) = self.down.get(&link) {
            if k < until {
                return false;
            }
            self.down.remove(&link);
        }
        if self.uniform() > self.drop_per_tick {
            return true;
        }
        let ticks = (-libm::log(self.uniform()) * self.outage_ticks)
            .ceil()
            .max(1.0);
        self.down.insert(link, k + ticks as u64);
        false
    }
}
