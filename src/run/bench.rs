//! `nsbsim bench`: per-tick cost against agent and obstacle counts, printed as a
//! table. Speed is measured here, never asserted in tests.

use std::fmt::Write as _;
use std::time::Instant;

use super::{run, RunOptions};
use crate::world::World;

/// One measured configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchRow {
    pub agents: usize,
    pub obstacles: usize,
    pub ticks: u64,
    pub seconds: f64,
    pub log_bytes: u64,
}

impl BenchRow {
    pub fn micros_per_tick(&self) -> f64 {
        self.seconds * 1e6 / self.ticks as f64
    }
    pub fn micros_per_agent_tick(&self) -> f64 {
        self.micros_per_tick() / self.agents as f64
    }
}

/// A world of `agents` on a grid forming a wider grid while moving through
/// `obstacles` point obstacles laid out ahead of them.
pub fn synthetic_world(agents: usize, obstacles: usize, duration: f64) -> World {
    let side = (agents as f64).sqrt().ceil() as usize;
    let mut text = format!(
        "name = \"bench-{agents}x{obstacles}\"\n[simulation]\nduration = {duration}\nlog_rate = 20.0\n\
         [checks]\nmin_clearance = 0.0\n[formation]\nvelocity = [2.0, 0.0]\npoints = ["
    );
    for i in 0..agents {
        let (r, c) = ((i / side) as f64, (i % side) as f64);
        write!(text, "[{}, {}],", 6.0 * c, 6.0 * r).expect("writing to a String");
    }
    text.push_str("]\n");
    for i in 0..agents {
        let (r, c) = ((i / side) as f64, (i % side) as f64);
        write!(
            text,
            "[[agents]]\nstart = [{}, {}]\n",
            3.0 * c - 30.0,
            3.0 * r
        )
        .expect("writing to a String");
    }
    let oside = (obstacles as f64).sqrt().ceil().max(1.0) as usize;
    for j in 0..obstacles {
        let (r, c) = ((j / oside) as f64, (j % oside) as f64);
        write!(
            text,
            "[[obstacles]]\nshape = \"point\"\nat = [{}, {}]\n",
            40.0 + 23.0 * c,
            -11.0 + 23.0 * r
        )
        .expect("writing to a String");
    }
    World::parse(&text, "bench").expect("the synthetic world is valid")
}

/// Runs one configuration for `ticks` ticks, logging into a temporary file.
pub fn measure(agents: usize, obstacles: usize, ticks: u64) -> BenchRow {
    let world = synthetic_world(agents, obstacles, ticks as f64 * 0.005);
    let dir = std::env::temp_dir().join(format!("nsbsim-bench-{}", std::process::id()));
    let output = dir.join(format!("{}.mcap", world.name));
    let opts = RunOptions {
        output: output.clone(),
        ..RunOptions::default()
    };
    let start = Instant::now();
    let outcome = run(world, &opts).expect("the temporary folder is writable");
    let seconds = start.elapsed().as_secs_f64();
    let log_bytes = std::fs::metadata(&output).map_or(0, |m| m.len());
    let _ = std::fs::remove_dir_all(&dir);
    BenchRow {
        agents,
        obstacles,
        ticks: outcome.summary.ticks,
        seconds,
        log_bytes,
    }
}

pub const DEFAULT_CASES: &[(usize, usize)] = &[(5, 4), (50, 4), (500, 4), (50, 400), (500, 400)];

pub fn table(rows: &[BenchRow]) -> comfy_table::Table {
    let mut t = comfy_table::Table::new();
    t.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED);
    t.set_header(vec![
        "agents",
        "obstacles",
        "ticks",
        "wall [s]",
        "µs / tick",
        "µs / agent·tick",
        "log [MB]",
    ]);
    for r in rows {
        t.add_row(vec![
            r.agents.to_string(),
            r.obstacles.to_string(),
            r.ticks.to_string(),
            format!("{:.3}", r.seconds),
            format!("{:.1}", r.micros_per_tick()),
            format!("{:.2}", r.micros_per_agent_tick()),
            format!("{:.2}", r.log_bytes as f64 / 1e6),
        ]);
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn synthetic_worlds_are_valid_and_sized_as_asked() {
        let w = synthetic_world(7, 3, 1.0);
        assert_eq!(
            (w.agents.len(), w.obstacles.len(), w.formation.points.len()),
            (7, 3, 7)
        );
        let row = measure(3, 2, 20);
        assert_eq!(row.ticks, 20);
        assert!(row.log_bytes > 0);
    }
}
