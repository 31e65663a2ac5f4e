//! `nsbsim bench`: the per-tick cost table (or JSON).

use super::{CliResult, Outcome};
use crate::run::bench::{measure, table, AGENTS, OBSTACLES};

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
    /// One JSON object per size (times in s per tick) instead of the table.
    #[arg(long)]
    json: bool,
}

pub(super) fn bench(args: &BenchArgs) -> CliResult {
    let pick = |given: &[u64], default: &[usize]| -> Vec<usize> {
        if given.is_empty() {
            default.to_vec()
        } else {
            given.iter().map(|&n| n as usize).collect()
        }
    };
    let agents = pick(&args.agents, AGENTS);
    let obstacles = pick(&args.obstacles, OBSTACLES);
    let mut rows = Vec::new();
    for &a in &agents {
        for &o in &obstacles {
            let row = measure(a, o, args.ticks);
            if args.json {
                println!(
                    "{}",
                    serde_json::to_string(&row).expect("a row always serialises")
                );
            } else {
                eprintln!("measured {a} agents × {o} obstacles");
            }
            rows.push(row);
        }
    }
    if !args.json {
        println!("{}", table(&rows));
    }
    Ok(Outcome::Success)
}
