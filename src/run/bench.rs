//! `nsbsim bench`: the cost of a tick and of its parts against agent and
//! obstacle counts, on generated worlds. Speed is measured here, never
//! asserted in tests.
//!
//! Per size, in one process: the full tick of `nsbsim run` (logging at 10 Hz,
//! scene at 2 Hz), split into the controller (steps 3-9), the obstacle queries
//! as the run makes them (step 2) and the logging (summary, events, MCAP);
//! then, on the same world, the physics floor: the run's simulation again
//! (untimed, no log) recording every tick's body forces, a bare rapier step
//! (a fresh build of the same bodies and colliders stepped with exactly those
//! forces, moving obstacles moved as in the run, nothing else: the run's own
//! motion, bit for bit) and the obstacle queries alone (one BVH
//! nearest-obstacle query per agent at the replayed positions of each tick).
//! The floor is bare step + queries.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use serde::Serialize;

use super::{run, RunOptions};
use crate::geometry::ObstacleMap;
use crate::log::raw::read_raw;
use crate::log::size::{agent_field_sizes, channel_sizes, ChannelSize, FieldSize};
use crate::log::{LogError, AGENTS_TOPIC};
use crate::math::Vec2;
use crate::sim::{Replay, Simulation};
use crate::world::World;

/// One measured size; times are seconds per tick.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchRow {
    pub agents: usize,
    pub obstacles: usize,
    pub ticks: u64,
    /// The world's step, s.
    pub dt: f64,
    /// s: parse, generate and validate the world file, build the simulation, open the log.
    pub startup: f64,
    /// s per tick: everything `nsbsim run` does per tick.
    pub full: f64,
    /// s per tick: the controller (steps 3-9) inside the full tick.
    pub controller: f64,
    /// s per tick: perception (step 2) inside the full tick.
    pub perception: f64,
    /// s per tick: rapier's step inside the full tick.
    pub physics: f64,
    /// s per tick: summary, events and handing the tick to the log, inside the full tick.
    pub logging: f64,
    /// s per tick: the log writer's own thread (encode, compress, write), beside the full tick.
    pub log_thread: f64,
    /// s per tick: rapier's step inside the tick of the same run without a
    /// log (the run the floor's forces are recorded from).
    pub physics_unlogged: f64,
    /// s per tick: that same run's whole tick (steps 1-11, no summary, no
    /// events, no log): what [`Self::full`] costs without logging.
    pub full_unlogged: f64,
    /// 1 − full_unlogged / full: the share of the run's time that logging
    /// adds (the writer's thread works beside the run; only what the run
    /// waits for counts).
    pub logging_share: f64,
    /// s per tick: rapier alone on the run's forces (a fresh build of the
    /// world stepped with the body forces the run applied, tick by tick).
    pub bare_step: f64,
    /// s per tick: one nearest-obstacle query per agent at the replayed
    /// positions (what the run's perception had to answer), nothing else.
    pub queries: f64,
    pub ticks_per_second: f64,
    pub agent_ticks_per_second: f64,
    /// Wall time per simulated second, s (`full / dt`): what a user compares
    /// across steps and with other simulators.
    pub wall_per_sim_second: f64,
    /// Wall time per agent per simulated second, µs.
    pub us_per_agent_sim_second: f64,
    /// full / (bare_step + queries); over repeats, the median of their ratios.
    pub ratio: f64,
    /// Over repeats ([`median_row`]): the lowest and the highest ratio
    /// (both `ratio` for one measurement) and how many measurements.
    pub ratio_min: f64,
    pub ratio_max: f64,
    pub repeats: usize,
    pub log_bytes: u64,
    /// B: the recorded forces the floor replays (ticks × agents × 16 B).
    pub replay_bytes: u64,
}

/// The largest divisor of `n` at most √n: the rows of an n-agent block.
fn rows_of(n: usize) -> usize {
    (1..=(n as f64).sqrt() as usize)
        .rev()
        .find(|r| n.is_multiple_of(*r))
        .unwrap_or(1)
}

/// A world file of `agents` on a 3 m grid moving (2 m/s along x) into a 6 m
/// grid formation past `obstacles` random point obstacles (one per 400 m²
/// on average, at least 5 m apart) ahead of them; `log_rate = 10`, `scene_rate = 2`.
pub fn world_text(agents: usize, obstacles: usize, ticks: u64) -> String {
    let rows = rows_of(agents.max(1));
    let cols = agents.max(1) / rows;
    let height = 3.0 * (rows - 1) as f64;
    let x0 = -3.0 * (cols - 1) as f64 - 10.0;
    let side = (400.0 * obstacles as f64).sqrt().max(20.0);
    let mut text = format!(
        "name = \"bench-{agents}x{obstacles}\"\n\
         [simulation]\nduration = {}\nlog_rate = 10.0\nscene_rate = 2.0\n\
         [checks]\nmin_clearance = 0.0\n\
         [formation]\nvelocity = [2.0, 0.0]\nshape = {{kind = \"grid\", spacing = 6.0}}\n\
         [[agent_groups]]\ngrid = {{rows = {rows}, cols = {cols}, spacing = 3.0, origin = [{x0:?}, 0.0]}}\n",
        ticks as f64 * 0.005,
    );
    if obstacles > 0 {
        let (y0, y1) = (height / 2.0 - side / 2.0, height / 2.0 + side / 2.0);
        text.push_str(&format!(
            "[[obstacle_fields]]\nshape = \"point\"\n\
             random = {{count = {obstacles}, region = [[10.0, {y0:?}], [{:?}, {y1:?}]], min_gap = 5.0, seed = 1}}\n",
            10.0 + side
        ));
    }
    text
}

/// Every tick's body forces of `world`'s simulation (no log), flat: tick
/// `k`'s force on agent `i` at `k·n + i`. Stops where a run would stop (a
/// non-finite state), after the last tick rapier stepped. Also the physics
/// part of this run's ticks (step 10, as [`crate::sim::StepTimes::physics`]), s summed:
/// the in-tick step without a log writer's thread beside it; and the whole
/// of this run's ticks, s.
fn record_forces(world: &World) -> (Vec<Vec2>, f64, f64) {
    let mut sim = Simulation::new(world.clone());
    sim.time_steps();
    let n = world.agents.len();
    let mut forces = Vec::with_capacity(n * world.ticks() as usize);
    let ticking = Instant::now();
    while !sim.finished() {
        let before = sim.time();
        let stepped = sim.step().is_ok();
        // A value found non-finite after step 10 (in the records) stops the
        // run after rapier stepped: that tick's forces belong to the replay.
        if stepped || sim.time() > before {
            forces.extend_from_slice(sim.forces());
        }
        if !stepped {
            break;
        }
    }
    let whole = ticking.elapsed().as_secs_f64();
    let physics = sim.step_times().map_or(0.0, |t| t.physics);
    (forces, physics, whole)
}

/// The floor on `world` replaying `forces` (from [`record_forces`]): a bare
/// rapier step and the obstacle queries alone, s per tick. Each tick, the
/// queries (moving obstacles placed at `k·dt`, one cold nearest query per
/// agent, on this thread) run at the positions the replay has reached, then
/// rapier steps; reading the positions is not timed.
fn floor(world: &World, forces: &[Vec2]) -> (f64, f64) {
    let n = world.agents.len().max(1);
    let ticks = (forces.len() / n).max(1) as f64;
    let dt = world.simulation.dt;
    let radii: Vec<f64> = world.agents.iter().map(|a| a.radius).collect();
    let mut map = ObstacleMap::with_motion(&world.obstacles, &world.trajectories());
    let mut replay = Replay::new(world);
    let (mut q, mut v) = (vec![Vec2::ZERO; n], vec![Vec2::ZERO; n]);
    let (mut step, mut queries) = (Duration::ZERO, Duration::ZERO);
    let mut sink = 0.0;
    for (k, f) in forces.chunks_exact(n).enumerate() {
        replay.read(&mut q, &mut v);
        let start = Instant::now();
        map.move_to(k as f64 * dt);
        for (p, r) in q.iter().zip(&radii) {
            if let Some(near) = map.nearest(*p, *r) {
                sink += near.clearance;
            }
        }
        let queried = Instant::now();
        replay.step(f);
        step += queried.elapsed();
        queries += queried - start;
    }
    std::hint::black_box(sink);
    (step.as_secs_f64() / ticks, queries.as_secs_f64() / ticks)
}

/// Where the bytes of a measured run's log go (`nsbsim bench --log-size`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LogSize {
    pub agents: usize,
    /// `/agents` messages in the log.
    pub logged_ticks: usize,
    /// `/agents` alone, compressed as the writer does, B per agent per logged tick.
    pub bytes_per_agent_tick: f64,
    pub channels: Vec<ChannelSize>,
    /// Each `/agents` field's bytes per agent per logged tick (first: `all`).
    pub fields: Vec<FieldSize>,
}

/// Measures one size for `ticks` ticks, logging into a temporary file.
pub fn measure(agents: usize, obstacles: usize, ticks: u64) -> BenchRow {
    measure_with(agents, obstacles, ticks, false).0
}

/// [`measure`], and with `log_size` where the log's bytes went.
pub fn measure_with(
    agents: usize,
    obstacles: usize,
    ticks: u64,
    log_size: bool,
) -> (BenchRow, Option<LogSize>) {
    let text = world_text(agents, obstacles, ticks);
    let start = Instant::now();
    let world = World::parse(&text, "bench.toml").expect("the generated world is valid");
    let parse = start.elapsed().as_secs_f64();
    measure_world(world, parse, log_size)
}

/// Measures a whole run of `world` (parsed in `parse` s), logging into a temporary file.
pub fn measure_world(world: World, parse: f64, log_size: bool) -> (BenchRow, Option<LogSize>) {
    // A folder of its own: measurements may run side by side in one process.
    let dir = tempfile::Builder::new()
        .prefix("nsbsim-bench-")
        .tempdir()
        .expect("the temporary folder is writable");
    let output: PathBuf = dir.path().join(format!("{}.mcap", world.name));
    let opts = RunOptions {
        output: output.clone(),
        timing: true,
        ..RunOptions::default()
    };
    let outcome = run(world.clone(), &opts).expect("the temporary folder is writable");
    let log_bytes = std::fs::metadata(&output).map_or(0, |m| m.len());
    let size = log_size.then(|| {
        let raw = read_raw(&output).expect("the log just written reads");
        let fields = agent_field_sizes(&raw, world.agents.len());
        LogSize {
            agents: world.agents.len(),
            logged_ticks: raw
                .messages
                .iter()
                .filter(|(h, _)| raw.topic(h.channel_id) == AGENTS_TOPIC)
                .count(),
            bytes_per_agent_tick: fields.first().map_or(0.0, |f| f.compressed),
            channels: channel_sizes(&raw),
            fields,
        }
    });
    drop(dir);
    let timing = outcome.timing.expect("timing was asked for");
    let n = outcome.summary.ticks.max(1) as f64;
    let (forces, physics_unlogged, whole_unlogged) = record_forces(&world);
    let stepped = (forces.len() / world.agents.len().max(1)).max(1) as f64;
    let (physics_unlogged, full_unlogged) = (physics_unlogged / stepped, whole_unlogged / stepped);
    let replay_bytes = std::mem::size_of_val(forces.as_slice()) as u64;
    let (bare_step, queries) = floor(&world, &forces);
    drop(forces);
    let full = timing.ticks / n;
    let ratio = full / (bare_step + queries);
    // The rates and the logging share are `with_rates`'s.
    let row = BenchRow {
        agents: world.agents.len(),
        obstacles: world.obstacles.len(),
        ticks: outcome.summary.ticks,
        dt: world.simulation.dt,
        startup: parse + timing.startup,
        full,
        controller: timing.step.control / n,
        perception: timing.step.perceive / n,
        physics: timing.step.physics / n,
        physics_unlogged,
        full_unlogged,
        logging_share: 0.0,
        logging: timing.logging / n,
        log_thread: timing.log_thread / n,
        bare_step,
        queries,
        ticks_per_second: 0.0,
        agent_ticks_per_second: 0.0,
        wall_per_sim_second: 0.0,
        us_per_agent_sim_second: 0.0,
        ratio,
        ratio_min: ratio,
        ratio_max: ratio,
        repeats: 1,
        log_bytes,
        replay_bytes,
    };
    (with_rates(row), size)
}

/// `row` with the figures that follow from its full and unlogged ticks:
/// the rates, the wall time per simulated second and the logging share.
fn with_rates(row: BenchRow) -> BenchRow {
    let agents = row.agents as f64;
    BenchRow {
        logging_share: 1.0 - row.full_unlogged / row.full,
        ticks_per_second: 1.0 / row.full,
        agent_ticks_per_second: agents / row.full,
        wall_per_sim_second: row.full / row.dt,
        us_per_agent_sim_second: 1e6 * row.full / row.dt / agents.max(1.0),
        ..row
    }
}

/// The median of each figure over repeated measurements of one size
/// (`nsbsim bench --repeat`). This machine's speed drifts by a fifth from one
/// minute to the next, and the full tick and its floor are measured a few
/// seconds apart, so one measurement's ratio says little: `ratio` is the
/// median of the measurements' own ratios (each full tick against the floor
/// measured right after it), with their range beside it; it can differ from
/// the ratio of the medians. The rates and the logging share follow from
/// the median full and unlogged ticks. Sizes, ticks and bytes are the same
/// in every measurement (the runs are deterministic) and are taken from
/// the first.
///
/// # Panics
/// When `rows` is empty.
pub fn median_row(rows: &[BenchRow]) -> BenchRow {
    let first = rows.first().expect("at least one measurement");
    let median = |figure: fn(&BenchRow) -> f64| {
        let mut values: Vec<f64> = rows.iter().map(figure).collect();
        values.sort_by(f64::total_cmp);
        let mid = values.len() / 2;
        if values.len() % 2 == 1 {
            values[mid]
        } else {
            (values[mid - 1] + values[mid]) / 2.0
        }
    };
    let ratios = rows.iter().map(|r| r.ratio);
    with_rates(BenchRow {
        startup: median(|r| r.startup),
        full: median(|r| r.full),
        controller: median(|r| r.controller),
        perception: median(|r| r.perception),
        physics: median(|r| r.physics),
        logging: median(|r| r.logging),
        log_thread: median(|r| r.log_thread),
        physics_unlogged: median(|r| r.physics_unlogged),
        full_unlogged: median(|r| r.full_unlogged),
        bare_step: median(|r| r.bare_step),
        queries: median(|r| r.queries),
        ratio: median(|r| r.ratio),
        ratio_min: ratios.clone().fold(f64::INFINITY, f64::min),
        ratio_max: ratios.fold(f64::NEG_INFINITY, f64::max),
        repeats: rows.len(),
        ..first.clone()
    })
}

/// Peak resident memory of one whole run (`nsbsim bench --memory`), bytes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MemoryRow {
    pub world: String,
    pub agents: usize,
    pub obstacles: usize,
    /// Simulated s.
    pub duration: f64,
    pub ticks: u64,
    /// The process's resident memory when the run started (the world built,
    /// what earlier runs of this process left to the allocator).
    pub rss_before: u64,
    /// The process's peak resident memory during the run (Linux `VmHWM`,
    /// reset to the current RSS just before it).
    pub peak_rss: u64,
}

/// Runs `world` (its whole duration), logging into a temporary file as
/// `nsbsim run` does, and measures the process's peak RSS over that run alone.
/// `Ok(None)` where the kernel cannot reset the peak (not Linux, or
/// `/proc/self/clear_refs` not writable): then no honest per-run peak exists
/// in one process. An error is the run's own (its log could not be written).
pub fn measure_memory(world: World) -> Result<Option<MemoryRow>, LogError> {
    let dir = tempfile::Builder::new()
        .prefix("nsbsim-memory-")
        .tempdir()
        .map_err(|source| LogError::Io {
            path: std::env::temp_dir(),
            source,
        })?;
    let opts = RunOptions {
        output: dir.path().join(format!("{}.mcap", world.name)),
        ..RunOptions::default()
    };
    let (name, agents, obstacles) = (
        world.name.clone(),
        world.agents.len(),
        world.obstacles.len(),
    );
    let duration = world.simulation.duration;
    let Some(rss_before) = rss::reset_peak() else {
        return Ok(None);
    };
    let outcome = run(world, &opts);
    let peak_rss = rss::peak();
    drop(dir);
    let ticks = outcome?.summary.ticks;
    Ok(peak_rss.map(|peak_rss| MemoryRow {
        world: name,
        agents,
        obstacles,
        duration,
        ticks,
        rss_before,
        peak_rss,
    }))
}

/// Linux's per-process memory counters, read from `/proc/self` (a few
/// lines of text: no crate needed for them).
mod rss {
    fn status_kb(key: &str) -> Option<u64> {
        let status = std::fs::read_to_string("/proc/self/status").ok()?;
        let line = status.lines().find(|l| l.starts_with(key))?;
        let kb = line[key.len()..].trim().trim_end_matches("kB").trim();
        kb.parse::<u64>().ok()
    }

    /// Sets the peak ("high water mark") to the current RSS (`clear_refs`
    /// value 5, Linux ≥ 4.0); returns that RSS, bytes.
    pub(super) fn reset_peak() -> Option<u64> {
        std::fs::write("/proc/self/clear_refs", "5").ok()?;
        Some(status_kb("VmRSS:")? * 1024)
    }

    /// The peak RSS since the last reset, bytes.
    pub(super) fn peak() -> Option<u64> {
        Some(status_kb("VmHWM:")? * 1024)
    }
}

/// The default sizes of the scaling table: agents × obstacles.
pub const AGENTS: &[usize] = &[5, 100, 1_000, 10_000, 100_000];
pub const OBSTACLES: &[usize] = &[4, 1_000, 10_000];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeats_report_each_figure_s_median_and_the_ratios_range() {
        let one = measure(3, 2, 20);
        let with = |full: f64, bare_step: f64, ratio: f64| BenchRow {
            full,
            bare_step,
            ratio,
            ..one.clone()
        };
        let rows = [
            with(3.0, 1.0, 1.5),
            with(1.0, 4.0, 1.1),
            with(2.0, 2.0, 1.9),
        ];
        let m = median_row(&rows);
        assert_eq!((m.full, m.bare_step, m.ratio), (2.0, 2.0, 1.5));
        assert_eq!((m.ratio_min, m.ratio_max, m.repeats), (1.1, 1.9, 3));
        assert_eq!((m.agents, m.ticks, m.log_bytes), (3, 20, one.log_bytes));
        assert_eq!(m.ticks_per_second, 0.5);
        assert_eq!(m.agent_ticks_per_second, 1.5);
        assert_eq!(m.wall_per_sim_second, 2.0 / one.dt);
        assert_eq!(m.logging_share, 1.0 - one.full_unlogged / 2.0);
        // An even count takes the mean of the middle two.
        let m = median_row(&rows[..2]);
        assert_eq!((m.full, m.ratio, m.repeats), (2.0, 1.3, 2));
        assert_eq!(
            (one.ratio_min, one.ratio_max, one.repeats),
            (one.ratio, one.ratio, 1)
        );
    }

    #[test]
    fn generated_bench_worlds_are_valid_and_sized_as_asked() {
        for (a, o) in [(5, 4), (7, 3), (12, 0)] {
            let w = World::parse(&world_text(a, o, 10), "b.toml").unwrap();
            assert_eq!((w.agents.len(), w.obstacles.len()), (a, o));
        }
        let row = measure(3, 2, 20);
        assert_eq!((row.agents, row.obstacles, row.ticks), (3, 2, 20));
        assert!(row.log_bytes > 0);
        assert!(row.full > 0.0 && row.bare_step > 0.0 && row.ratio > 0.0);
        // The floor replayed the run's 20 ticks of 3 agents' forces (16 B each).
        assert_eq!(row.replay_bytes, 20 * 3 * 16);
        assert!(row.physics_unlogged > 0.0);
        assert!(row.full_unlogged >= row.physics_unlogged);
        assert!(row.logging_share < 1.0);
        let json = serde_json::to_value(&row).unwrap();
        assert_eq!(json["agents"], 3);
        assert!(json["full_unlogged"].as_f64().unwrap() > 0.0);
        assert!(json["logging_share"].is_f64());
        let (row, size) = measure_with(4, 1, 40, true);
        let size = size.unwrap();
        // 40 ticks at 10 Hz (every 20th) and the last: 3 logged ticks of 4 agents.
        assert_eq!((size.agents, size.logged_ticks), (4, 3));
        // /agents, /controller, /metrics, /events, /summary and the scene's topics.
        assert_eq!(size.channels.len(), 5 + crate::log::SCENE_TOPICS.len());
        let all = &size.fields[0];
        assert_eq!(all.field, "all");
        let agents = size.channels.iter().find(|c| c.topic == "/agents").unwrap();
        assert_eq!(all.raw, agents.raw as f64 / 12.0);
        assert_eq!(size.bytes_per_agent_tick, agents.compressed as f64 / 12.0);
        // Every field costs raw bytes except those never set here (no noise,
        // nobody fails, no obstacle moves).
        for f in &size.fields[1..] {
            let unset = [
                "failed",
                "measured_q",
                "measured_v",
                "avoiding",
                "saturated",
                "obstacle_velocity",
            ];
            assert_eq!(f.raw == 0.0, unset.contains(&f.field.as_str()), "{f:?}");
        }
        assert!(row.log_bytes > agents.compressed);
    }
}

/// The communication graph's cost against separation's (`[network] kind =
/// "range"`), s per tick, on the positions of [`world_text`]'s world as it runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GraphRow {
    pub agents: usize,
    /// m: the communication range.
    pub range: f64,
    pub ticks: u64,
    /// Mean directed edges per tick.
    pub edges: f64,
    /// s per tick: the range graph from the grid, its compressed rows and its components.
    pub graph: f64,
    /// s per logged tick (10 Hz): λ₂ by restarted Lanczos, warm-started as in a run.
    pub lambda2: f64,
    /// s per tick: each agent's nearest other agent from the BVH (the separation query).
    pub separation: f64,
    /// The graph's whole cost per tick (`graph` + `lambda2` spread over the
    /// ticks between logged ones) over `separation`'s.
    pub ratio: f64,
}

/// Measures [`GraphRow`] for `agents` over `ticks` ticks at communication `range`.
pub fn measure_graph(agents: usize, range: f64, ticks: u64) -> GraphRow {
    use crate::geometry::{candidate_edges, nearest_agents, Graph, Links};
    let world = World::parse(&world_text(agents, 0, ticks), "bench.toml")
        .expect("the generated world is valid");
    let n = world.agents.len();
    let radii: Vec<f64> = world.agents.iter().map(|a| a.radius).collect();
    let live = vec![true; n];
    let mut sim = Simulation::new(world);
    let (mut q, mut pairs, mut graph) = (vec![Vec2::ZERO; n], Vec::new(), Graph::default());
    let mut near = vec![None; n];
    let (mut t_graph, mut t_l2, mut t_sep) = (Duration::ZERO, Duration::ZERO, Duration::ZERO);
    let (mut edges, mut logged, mut k) = (0usize, 0u32, 0u64);
    let mut sink = 0.0;
    let mut fiedler = Vec::new();
    while !sim.finished() {
        let tick = sim.step().expect("the bench world stays finite");
        q.iter_mut().zip(tick.agents).for_each(|(q, a)| *q = a.q);
        let start = Instant::now();
        candidate_edges(&Links::Range(range), &q, &live, &mut pairs);
        graph.set_edges(n, &mut pairs);
        sink += graph.components(&live) as f64;
        let built = Instant::now();
        nearest_agents(&q, &radii, &mut near);
        t_sep += built.elapsed();
        t_graph += built - start;
        edges += graph.edge_count();
        // λ₂ at the log's rate, 10 Hz = every 20th tick of 5 ms.
        if k.is_multiple_of(20) {
            let start = Instant::now();
            // Warm-started from the last logged tick's Fiedler vector, as the run does.
            sink += graph.connectivity_warm(&live, &mut fiedler);
            t_l2 += start.elapsed();
            logged += 1;
        }
        k += 1;
    }
    std::hint::black_box(sink);
    let per = k.max(1) as f64;
    let separation = t_sep.as_secs_f64() / per;
    GraphRow {
        agents: n,
        range,
        ticks: k,
        edges: edges as f64 / per,
        graph: t_graph.as_secs_f64() / per,
        lambda2: t_l2.as_secs_f64() / logged.max(1) as f64,
        separation,
        ratio: (t_graph + t_l2).as_secs_f64() / per / separation.max(f64::MIN_POSITIVE),
    }
}
