//! A shard of a very large sweep plans without building every run's world:
//! 10⁶ runs of swarm-10k (10,000 agents), shard 0 of 10⁶, run as its own
//! process and measured by its peak RSS. Alone in its test binary, so the
//! child's peak is the only one `RUSAGE_CHILDREN` sees.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn one_shard_of_a_million_runs_of_swarm_10k_plans_in_bounded_memory() {
    let tmp = tempfile::tempdir().unwrap();
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/swarm-10k.toml");
    let seeds: Vec<String> = (0..1000).map(|i| i.to_string()).collect();
    // 1000 grid points × 1000 random samples; each run 2 ticks long.
    let text = format!(
        "name = \"huge\"\nbase = \"{}\"\n[grid]\n\"simulation.duration\" = [0.04]\n\"simulation.seed\" = [{}]\n[random]\nsamples = 1000\nseed = 1\n\"controller.c_sigma\" = {{uniform = [2.0, 4.0]}}\n[outputs]\nkeep_logs = \"none\"\nmetrics = [\"final_error\"]\n",
        base.display(),
        seeds.join(", ")
    );
    let sweep = tmp.path().join("huge.toml");
    std::fs::write(&sweep, text).unwrap();
    let out = tmp.path().join("out");
    let started = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_nsbsim"))
        .args([
            "sweep",
            "run",
            sweep.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .args(["--jobs", "1", "--shard", "0/1000000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Building each of 10⁶ worlds of 10,000 agents would take hours: a shard
    // that plans only its own run is done in well under this.
    let limit = Duration::from_secs(300);
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > limit {
            child.kill().unwrap();
            child.wait().unwrap();
            panic!("shard 0 of 10⁶ still planning after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let done = child.wait_with_output().unwrap();
    let elapsed = started.elapsed();
    assert_eq!(
        done.status.code(),
        Some(0),
        "{}{}",
        String::from_utf8_lossy(&done.stdout),
        String::from_utf8_lossy(&done.stderr)
    );
    let stdout = String::from_utf8_lossy(&done.stdout);
    assert!(
        stdout.contains("shard 0/1000000: 1 runs, 0 already done, 1 run now"),
        "{stdout}"
    );
    // SAFETY: getrusage writes into the zeroed struct we pass.
    let peak_kb = unsafe {
        let mut usage: libc::rusage = std::mem::zeroed();
        assert_eq!(libc::getrusage(libc::RUSAGE_CHILDREN, &mut usage), 0);
        usage.ru_maxrss
    };
    let peak_mb = peak_kb as f64 / 1024.0;
    let plan_mb = std::fs::metadata(out.join("plan.json")).unwrap().len() as f64 / 1e6;
    println!(
        "shard 0/1000000 of 10⁶ runs of swarm-10k: peak RSS {peak_mb:.0} MB, {:.1} s, plan.json {plan_mb:.0} MB",
        elapsed.as_secs_f64()
    );
    // Holding every run's world took 2.4 MB a run (4.37 GB for 10⁶); the
    // plan's overrides and ids of 10⁶ runs take a few hundred bytes each
    // (measured: 442 MB in all, base world and plan.json streamed out included).
    assert!(peak_mb < 768.0, "peak RSS {peak_mb:.0} MB");
}
