//! `nsbsim bench`: the per-tick cost table (or JSON), and where the log's bytes go.

use std::path::PathBuf;

use super::{load_world, CliError, CliResult, Outcome};
use nsbsim::run::bench::{
    measure_graph, measure_memory, measure_with, measure_world, median_row, world_text, BenchRow,
    GraphRow, LogSize, MemoryRow, AGENTS, OBSTACLES,
};
use nsbsim::world::{Overrides, World};

#[derive(clap::Args, Debug)]
pub(super) struct BenchArgs {
    /// Ticks per size (1 to 1,000,000).
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    ticks: u64,
    /// Agent counts, e.g. `5,100,1000` (default 5,100,1000,10000,100000).
    #[arg(long, value_delimiter = ',', value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    agents: Vec<u64>,
    /// Obstacle counts, e.g. `4,1000` (default 4,1000,10000).
    #[arg(long, value_delimiter = ',', value_parser = clap::value_parser!(u64).range(0..=10_000_000))]
    obstacles: Vec<u64>,
    /// Measure this world file's whole run instead of the generated sizes.
    #[arg(long, conflicts_with_all = ["agents", "obstacles", "ticks"])]
    world: Option<PathBuf>,
    /// Also show where the log's bytes go: each channel alone, compressed as
    /// the writer does, and each `/agents` field's bytes per agent per logged tick.
    #[arg(long)]
    log_size: bool,
    /// Measure every size this many times, in turn, and report each
    /// figure's median and the range of full / floor (1 to 99). This
    /// machine's speed drifts from minute to minute: use 5 for a ratio.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=99))]
    repeat: u64,
    /// One JSON object per size (times in s per tick) instead of the table.
    #[arg(long)]
    json: bool,
    /// Instead of the per-tick cost: each world's peak RSS over whole runs
    /// of `--durations` (default the 1,000 × 1,000 generated world, or `--world`).
    #[arg(long, conflicts_with_all = ["ticks", "log_size"])]
    memory: bool,
    /// Agent counts of the communication-graph rows (`[network] kind = "range"`
    /// against the separation query, over `--ticks` ticks); `0` for none.
    #[arg(long, value_delimiter = ',', default_values_t = [1000], conflicts_with = "world",
          value_parser = clap::value_parser!(u64).range(0..=10_000_000))]
    graph_agents: Vec<u64>,
    /// The communication range of the graph rows, m.
    #[arg(long, default_value_t = 10.0, value_parser = positive_range)]
    graph_range: f64,
    /// With `--memory`: the simulated durations to run, s.
    #[arg(long, value_delimiter = ',', default_values_t = [10.0, 100.0], requires = "memory")]
    durations: Vec<f64>,
}

/// A range in metres: finite and > 0.
fn positive_range(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(r) if r.is_finite() && r > 0.0 => Ok(r),
        _ => Err(format!(
            "expected a range in metres, finite and > 0, got `{text}`"
        )),
    }
}

/// The sizes asked for, or `default` when none were.
fn pick(given: &[u64], default: &[usize]) -> Vec<usize> {
    if given.is_empty() {
        default.to_vec()
    } else {
        given.iter().map(|&n| n as usize).collect()
    }
}

pub(super) fn bench(args: &BenchArgs) -> CliResult {
    if args.memory {
        return memory(args);
    }
    let world = match &args.world {
        Some(path) => {
            let start = std::time::Instant::now();
            Some((load_world(Some(path))?, start.elapsed().as_secs_f64()))
        }
        None => None,
    };
    let sizes: Vec<(usize, usize)> = match &world {
        Some((w, _)) => vec![(w.agents().len(), w.obstacles().len())],
        None => pick(&args.agents, AGENTS)
            .into_iter()
            .flat_map(|a| {
                pick(&args.obstacles, OBSTACLES)
                    .into_iter()
                    .map(move |o| (a, o))
            })
            .collect(),
    };
    // Each round measures every size once, so a slow minute of the machine
    // falls on all of them; the rounds' medians are reported.
    let mut rounds: Vec<Vec<(BenchRow, Option<LogSize>)>> = vec![Vec::new(); sizes.len()];
    for round in 1..=args.repeat {
        for (&(a, o), measured) in sizes.iter().zip(&mut rounds) {
            if !args.json {
                let of = if args.repeat > 1 {
                    format!(" ({round} of {})", args.repeat)
                } else {
                    String::new()
                };
                eprintln!("measuring {a} agents × {o} obstacles{of}");
            }
            let log_size = args.log_size && round == 1;
            measured.push(match &world {
                Some((w, parse)) => measure_world(w.clone(), *parse, log_size),
                None => measure_with(a, o, args.ticks, log_size),
            });
        }
    }
    let measured: Vec<(BenchRow, Option<LogSize>)> = rounds
        .into_iter()
        .map(|mut runs| {
            let rows: Vec<BenchRow> = runs.iter().map(|(r, _)| r.clone()).collect();
            (median_row(&rows), runs.swap_remove(0).1)
        })
        .collect();
    let mut graphs = Vec::new();
    if args.world.is_none() {
        for &a in args.graph_agents.iter().filter(|&&a| a > 0) {
            if !args.json {
                eprintln!("measuring the communication graph of {a} agents");
            }
            graphs.push(measure_graph(a as usize, args.graph_range, args.ticks));
        }
    }
    if args.json {
        for (row, size) in &measured {
            let mut v = serde_json::to_value(row).expect("a row always serialises");
            if let Some(size) = size {
                v["log_size"] = serde_json::to_value(size).expect("sizes serialise");
            }
            outln!("{v}")?;
        }
        for g in &graphs {
            let v = serde_json::json!({ "graph": g });
            outln!("{v}")?;
        }
        return Ok(Outcome::Success);
    }
    let rows: Vec<_> = measured.iter().map(|(r, _)| r.clone()).collect();
    outln!("{}", table(&rows))?;
    if !graphs.is_empty() {
        outln!(
            "\ncommunication graph (kind = \"range\") against the separation query\n{}",
            graph_table(&graphs)
        )?;
    }
    for (row, size) in &measured {
        if let Some(size) = size {
            let (channels, fields) = size_tables(size);
            outln!(
                "\n{} agents × {} obstacles: {} logged ticks, /agents {:.1} B per agent per logged tick after compression\n{channels}\n{fields}",
                row.agents,
                row.obstacles,
                size.logged_ticks,
                size.bytes_per_agent_tick
            )?;
        }
    }
    Ok(Outcome::Success)
}

/// `--memory`: one row per world and duration, each run's own peak RSS.
fn memory(args: &BenchArgs) -> CliResult {
    let worlds: Vec<World> = match &args.world {
        Some(path) => vec![load_world(Some(path))?],
        None => {
            let mut worlds = Vec::new();
            for &a in &pick(&args.agents, &[1_000]) {
                for &o in &pick(&args.obstacles, &[1_000]) {
                    let text = world_text(a, o, 1);
                    worlds.push(
                        World::parse(&text, "bench.toml").expect("the generated world is valid"),
                    );
                }
            }
            worlds
        }
    };
    let mut rows = Vec::new();
    for world in &worlds {
        for &d in &args.durations {
            let overrides = Overrides {
                duration: Some(d),
                ..Overrides::default()
            };
            let world = world.clone().with_overrides(&overrides).map_err(|mut e| {
                // The library names `run`'s flag; here the value came from `--durations`.
                e.flag = e.flag.map(|f| f.replacen("--duration", "--durations", 1));
                CliError::input(e)
            })?;
            if !args.json {
                eprintln!("running {} for {d} s", world.name());
            }
            let Some(row) = measure_memory(world).map_err(CliError::input)? else {
                return Err(CliError::Input(
                    "cannot measure a run's own peak memory on this machine: it needs \
                     Linux's /proc/self/clear_refs (writable) and /proc/self/status"
                        .to_string(),
                ));
            };
            rows.push(row);
        }
    }
    if args.json {
        for r in &rows {
            outln!(
                "{}",
                serde_json::to_value(r).expect("a row always serialises")
            )?;
        }
    } else {
        outln!("{}", memory_table(&rows))?;
    }
    Ok(Outcome::Success)
}

/// The table of [`measure_memory`] rows, each row's peak against that of
/// the first row of the same world (its shortest run when durations go up).
fn memory_table(rows: &[MemoryRow]) -> comfy_table::Table {
    let mut t = comfy_table::Table::new();
    t.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED);
    t.set_header(vec![
        "world",
        "agents",
        "obstacles",
        "duration [s]",
        "ticks",
        "RSS before [MB]",
        "peak RSS [MB]",
        "peak / the world's first",
    ]);
    let mb = |b: u64| format!("{:.1}", b as f64 / 1e6);
    for r in rows {
        let first = rows.iter().find(|f| f.world == r.world).unwrap_or(r);
        t.add_row(vec![
            r.world.clone(),
            r.agents.to_string(),
            r.obstacles.to_string(),
            format!("{}", r.duration),
            r.ticks.to_string(),
            mb(r.rss_before),
            mb(r.peak_rss),
            format!("{:.3}", r.peak_rss as f64 / first.peak_rss.max(1) as f64),
        ]);
    }
    t
}

fn ms(s: f64) -> String {
    format!("{:.3}", s * 1e3)
}

fn table(rows: &[BenchRow]) -> comfy_table::Table {
    let mut t = comfy_table::Table::new();
    t.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED);
    t.set_header(vec![
        "agents",
        "obstacles",
        "ticks",
        "start-up [s]",
        "full [ms]",
        "controller [ms]",
        "perception [ms]",
        "physics [ms]",
        "logging [ms]",
        "log thread [ms]",
        "unlogged [ms]",
        "logging share",
        "bare step [ms]",
        "queries [ms]",
        "ticks/s",
        "agent-ticks/s",
        "dt [s]",
        "wall s / sim s",
        "µs / agent / sim s",
        "full / floor",
    ]);
    for r in rows {
        t.add_row(vec![
            r.agents.to_string(),
            r.obstacles.to_string(),
            r.ticks.to_string(),
            format!("{:.3}", r.startup),
            ms(r.full),
            ms(r.controller),
            ms(r.perception),
            ms(r.physics),
            ms(r.logging),
            ms(r.log_thread),
            ms(r.full_unlogged),
            format!("{:.0}%", 100.0 * r.logging_share),
            ms(r.bare_step),
            ms(r.queries),
            format!("{:.1}", r.ticks_per_second),
            format!("{:.3e}", r.agent_ticks_per_second),
            r.dt.to_string(),
            format!("{:.3}", r.wall_per_sim_second),
            format!("{:.1}", r.us_per_agent_sim_second),
            if r.repeats > 1 {
                format!("{:.2} ({:.2}-{:.2})", r.ratio, r.ratio_min, r.ratio_max)
            } else {
                format!("{:.2}", r.ratio)
            },
        ]);
    }
    t
}

/// The graph rows: building the range graph each tick, λ₂ each logged tick
/// (10 Hz), and the separation query each tick, in ms.
fn graph_table(rows: &[GraphRow]) -> comfy_table::Table {
    let mut t = comfy_table::Table::new();
    t.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED);
    t.set_header(vec![
        "agents",
        "range [m]",
        "ticks",
        "edges / tick",
        "graph [ms/tick]",
        "λ₂ [ms/logged tick]",
        "separation [ms/tick]",
        "(graph + λ₂) / separation",
    ]);
    for r in rows {
        t.add_row(vec![
            r.agents.to_string(),
            r.range.to_string(),
            r.ticks.to_string(),
            format!("{:.0}", r.edges),
            ms(r.graph),
            ms(r.lambda2),
            ms(r.separation),
            format!("{:.2}", r.ratio),
        ]);
    }
    t
}

/// The channels and `/agents` fields of `size` as two tables.
fn size_tables(size: &LogSize) -> (comfy_table::Table, comfy_table::Table) {
    let mut c = comfy_table::Table::new();
    c.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED);
    c.set_header(vec!["channel", "messages", "raw [B]", "compressed [B]"]);
    for ch in &size.channels {
        c.add_row(vec![
            ch.topic.clone(),
            ch.messages.to_string(),
            ch.raw.to_string(),
            ch.compressed.to_string(),
        ]);
    }
    let mut f = comfy_table::Table::new();
    f.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED);
    f.set_header(vec![
        "/agents field",
        "raw [B/agent/tick]",
        "compressed [B/agent/tick]",
    ]);
    for field in &size.fields {
        f.add_row(vec![
            field.field.clone(),
            format!("{:.2}", field.raw),
            format!("{:.2}", field.compressed),
        ]);
    }
    (c, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(world: &str, peak_mb: u64) -> MemoryRow {
        MemoryRow {
            world: world.into(),
            agents: 5,
            obstacles: 4,
            duration: 1.0,
            ticks: 200,
            rss_before: 1_000_000,
            peak_rss: peak_mb * 1_000_000,
        }
    }

    #[test]
    fn the_graph_table_prints_each_row_and_its_ratio() {
        let row = GraphRow {
            agents: 1000,
            range: 10.0,
            ticks: 40,
            edges: 12345.0,
            graph: 0.0004,
            lambda2: 0.002,
            separation: 0.0005,
            ratio: 1.0,
        };
        let t = graph_table(&[row]).to_string();
        for cell in ["1000", "12345", "0.400", "2.000", "0.500", "1.00"] {
            assert!(t.contains(cell), "{cell} in {t}");
        }
        assert!(positive_range("0").is_err() && positive_range("inf").is_err());
        assert_eq!(positive_range("7.5"), Ok(7.5));
    }

    #[test]
    fn the_memory_table_compares_each_peak_with_its_worlds_first() {
        let t = memory_table(&[row("a", 10), row("b", 40), row("a", 25)]).to_string();
        assert!(t.contains("peak RSS [MB]"), "{t}");
        let ratios: Vec<&str> = t
            .lines()
            .filter(|l| l.contains(" a ") || l.contains(" b "))
            .filter_map(|l| l.trim_end().trim_end_matches('│').rsplit('┆').next())
            .map(str::trim)
            .collect();
        assert_eq!(ratios, ["1.000", "1.000", "2.500"], "{t}");
    }
}
