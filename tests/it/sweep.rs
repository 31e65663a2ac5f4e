//! Sweeps end to end: plan, run in shards and with several jobs, resume,
//! collect, failures in the table, located errors for bad sweep files, and
//! (ignored unless asked for, as `.ci/run` does) the same sweep through a real
//! Slurm job array.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::succeeded;

use nsbsim::sweep::collect::collect;
use nsbsim::sweep::run::{record_path, run_sweep, RunConfig};
use nsbsim::sweep::{Shard, SweepFile};

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// A sweep file in `dir`, its base world named by absolute path.
fn sweep_file(dir: &Path, name: &str, base: &str, body: &str) -> PathBuf {
    let path = dir.join(format!("{name}.toml"));
    let text = format!(
        "name = \"{name}\"\nbase = \"{}\"\n{body}",
        repo(base).display()
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// 8 runs of 2 s of the paper's obstacle world.
const SMALL: &str = "[grid]\n\"simulation.duration\" = [2.0]\n\"controller.kind\" = [\"nftsm\", \"asymptotic\"]\n\"controller.c_sigma\" = [2.0, 4.0]\n\"controller.c_s\" = [1.0, 2.0]\n[outputs]\nkeep_logs = \"none\"\n";

fn run_all(sweep: &Path, out: &Path, jobs: usize, shard: Shard) -> nsbsim::sweep::run::ShardReport {
    let plan = SweepFile::load(sweep).unwrap().plan().unwrap();
    let config = RunConfig {
        jobs,
        shard,
        stop: None,
        stop_reason: None,
        verbose: false,
    };
    run_sweep(&plan, out, &config).unwrap()
}

/// results.csv without its last column (wall time).
fn without_wall_time(csv: &Path) -> String {
    let text = std::fs::read_to_string(csv).unwrap();
    assert!(text.lines().next().unwrap().ends_with(",wall_time"));
    text.lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n")
        .collect()
}

#[test]
fn shards_and_jobs_give_the_same_table_and_a_killed_sweep_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = sweep_file(tmp.path(), "small", "worlds/paper-obstacles.toml", SMALL);
    let one = tmp.path().join("one");
    let r = run_all(&sweep, &one, 1, Shard::ALL);
    // 2 s of a 90 s world: every run completes but cannot meet `settle_by`.
    assert_eq!((r.runs, r.done, r.skipped, r.not_ok), (8, 8, 0, 8));
    let c = collect(&one).unwrap();
    assert!(c.records.iter().all(|(_, r)| r.exit_code == 1));
    assert!(c.missing.is_empty());
    assert_eq!(c.records.len(), 8);
    // Shards of 4 with 2 jobs each, run in reverse order.
    let sharded = tmp.path().join("sharded");
    for i in (0..4).rev() {
        let r = run_all(&sweep, &sharded, 2, Shard { index: i, count: 4 });
        assert_eq!(r.done, 2);
    }
    collect(&sharded).unwrap();
    assert_eq!(
        without_wall_time(&one.join("results.csv")),
        without_wall_time(&sharded.join("results.csv"))
    );
    // A killed sweep: two records gone (as if their runs never finished).
    let plan = SweepFile::load(&sweep).unwrap().plan().unwrap();
    for run in &plan.runs[2..4] {
        std::fs::remove_file(record_path(&sharded, &run.id)).unwrap();
    }
    let c = collect(&sharded).unwrap();
    let missing: Vec<usize> = c.missing.iter().map(|(i, _)| *i).collect();
    assert_eq!(missing, vec![2, 3]);
    assert_eq!(c.records.len(), 6);
    let html = std::fs::read_to_string(&c.html).unwrap();
    assert!(html.contains("Missing runs"), "{html}");
    let r = run_all(&sweep, &sharded, 2, Shard::ALL);
    assert_eq!((r.skipped, r.done), (6, 2));
    collect(&sharded).unwrap();
    assert_eq!(
        without_wall_time(&one.join("results.csv")),
        without_wall_time(&sharded.join("results.csv"))
    );
    // No temporary files left behind, no logs kept (keep_logs = "none").
    let leftovers: Vec<_> = std::fs::read_dir(sharded.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| !n.ends_with(".json") || n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    assert_eq!(std::fs::read_dir(sharded.join("logs")).unwrap().count(), 0);
    // Another sweep into the same folder is refused.
    let other = sweep_file(
        tmp.path(),
        "other",
        "worlds/paper-obstacles.toml",
        "[grid]\n\"simulation.duration\" = [1.0]\n",
    );
    let plan = SweepFile::load(&other).unwrap().plan().unwrap();
    let config = RunConfig {
        jobs: 1,
        shard: Shard::ALL,
        stop: None,
        stop_reason: None,
        verbose: false,
    };
    let e = run_sweep(&plan, &sharded, &config).unwrap_err().to_string();
    assert!(e.contains("holds another sweep"), "{e}");
}

#[test]
fn failed_and_invalid_runs_are_rows_with_their_error_and_exit_code() {
    let tmp = tempfile::tempdir().unwrap();
    // A blow-up and a run whose random damping is sometimes negative.
    let blow = sweep_file(
        tmp.path(),
        "blow",
        "tests/fixtures/blow-up.toml",
        "[grid]\n\"simulation.seed\" = [0]\n[outputs]\nkeep_logs = \"failed\"\n",
    );
    let out = tmp.path().join("blow-out");
    let r = run_all(&blow, &out, 1, Shard::ALL);
    assert_eq!((r.done, r.not_ok), (1, 1));
    let c = collect(&out).unwrap();
    let csv = std::fs::read_to_string(&c.csv).unwrap();
    let row = csv.lines().nth(1).unwrap();
    assert!(row.contains(",blew_up,1,"), "{csv}");
    assert!(row.contains("the run blew up: agent"), "{csv}");
    let id = &c.records[0].1.id;
    assert!(
        out.join("logs").join(format!("{id}.mcap")).exists(),
        "failed run keeps its log"
    );

    let noisy = sweep_file(
        tmp.path(),
        "noisy",
        "worlds/paper-formation.toml",
        "[grid]\n\"simulation.duration\" = [0.5]\n[random]\nsamples = 6\nseed = 5\n\"agent_defaults.damping\" = {normal = [0.0, 0.2]}\n",
    );
    let out = tmp.path().join("noisy-out");
    run_all(&noisy, &out, 2, Shard::ALL);
    let c = collect(&out).unwrap();
    let csv = std::fs::read_to_string(&c.csv).unwrap();
    let invalid: Vec<&str> = csv.lines().filter(|l| l.contains(",invalid,2,")).collect();
    assert!(!invalid.is_empty() && invalid.len() < 6, "{csv}");
    assert!(
        invalid[0].contains("noisy.toml:8:28: `agent_defaults.damping`: = -"),
        "{csv}"
    );
    assert!(c.missing.is_empty());
}

fn nsbsim(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_nsbsim"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn the_command_line_plans_and_rejects_bad_sweep_files_with_exit_2() {
    let out = nsbsim(&[
        "sweep",
        "plan",
        repo("sweeps/gains.toml").to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0));
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 12);
    assert_eq!(lines[0]["params"]["controller.kind"], "nftsm");
    let out = nsbsim(&[
        "sweep",
        "plan",
        repo("sweeps/uncertainty.toml").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains(": 50 runs"));

    let tmp = tempfile::tempdir().unwrap();
    let bad = sweep_file(
        tmp.path(),
        "bad",
        "worlds/paper-obstacles.toml",
        "[grid]\n\"controller.c_sigma\" = [2.0, 0.0]\n",
    );
    let out = nsbsim(&[
        "sweep",
        "run",
        bad.to_str().unwrap(),
        "-o",
        tmp.path().join("o").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.starts_with("error: "), "{err}");
    assert!(
        err.contains("bad.toml:4:30: `controller.c_sigma`: = 0:"),
        "{err}"
    );
    assert!(
        !tmp.path().join("o").exists(),
        "nothing is written for a bad sweep file"
    );
    let typo = sweep_file(
        tmp.path(),
        "typo",
        "worlds/paper-obstacles.toml",
        "[grid]\n\"missions.avoidance.safe_distnce\" = [1.0]\n",
    );
    let out = nsbsim(&["sweep", "plan", typo.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("typo.toml:4:38: `missions.avoidance.safe_distnce`"),
        "{err}"
    );
    assert!(err.contains("did you mean `safe_distance`"), "{err}");
    let out = nsbsim(&["sweep", "collect", tmp.path().to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let out = nsbsim(&[
        "sweep",
        "run",
        bad.to_str().unwrap(),
        "-o",
        "x",
        "--shard",
        "4/4",
    ]);
    assert_eq!(out.status.code(), Some(2));
}

/// Needs a running Slurm (`scripts/slurm-local.sh start`); `.ci/run` runs it
/// with `-- --ignored`. 8 runs in 4 array tasks, then compared byte for byte
/// (wall time excluded) with `sweep run --jobs 1`.
#[test]
#[ignore]
fn slurm_array_matches_a_local_run() {
    // Slurm runs the tasks as this user from this folder: keep the output where
    // the node can see it (one node here, so any local path).
    let tmp = tempfile::tempdir().unwrap();
    let sweep = sweep_file(tmp.path(), "small", "worlds/paper-obstacles.toml", SMALL);
    let local = tmp.path().join("local");
    let cluster = tmp.path().join("cluster");
    let s = sweep.to_str().unwrap();
    let out = nsbsim(&[
        "sweep",
        "run",
        s,
        "-o",
        local.to_str().unwrap(),
        "--jobs",
        "1",
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = nsbsim(&["sweep", "collect", local.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0));
    let out = nsbsim(&[
        "sweep",
        "slurm",
        s,
        "-o",
        cluster.to_str().unwrap(),
        "--tasks",
        "4",
        "--time",
        "00:05:00",
        "--submit",
        "--wait",
    ]);
    let stdout = succeeded(&out);
    assert!(stdout.contains("submitted job "), "{stdout}");
    let script = std::fs::read_to_string(cluster.join("sweep.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=0-3"), "{script}");
    // Each of the 4 tasks did its 2 runs.
    let task_logs: Vec<String> = std::fs::read_dir(cluster.join("slurm"))
        .unwrap()
        .map(|e| std::fs::read_to_string(e.unwrap().path()).unwrap())
        .collect();
    assert_eq!(task_logs.len(), 4, "{task_logs:?}");
    for log in &task_logs {
        assert!(log.contains(": 2 runs, 0 already done, 2 run now"), "{log}");
    }
    let out = nsbsim(&["sweep", "collect", cluster.to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert_eq!(
        without_wall_time(&local.join("results.csv")),
        without_wall_time(&cluster.join("results.csv"))
    );
    println!(
        "slurm: 8 runs in 4 array tasks match the local run byte for byte (wall time excluded)"
    );
}

#[test]
fn a_killed_sweep_leaves_only_whole_records_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    // 8 runs of 60 s simulated (a fraction of a second of work each); the
    // kill comes when the first record is whole, so it lands mid-way however
    // fast the machine is.
    let body = SMALL.replace("[2.0]", "[60.0]");
    let sweep = sweep_file(tmp.path(), "kill", "worlds/paper-obstacles.toml", &body);
    let out = tmp.path().join("out");
    let args = [
        "sweep",
        "run",
        sweep.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--jobs",
        "1",
    ];
    // SIGKILL mid-way (as Slurm does past a task's time limit).
    let mut child = Command::new(env!("CARGO_BIN_EXE_nsbsim"))
        .args(args)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let records = || -> Vec<std::path::PathBuf> {
        let Ok(dir) = std::fs::read_dir(out.join("runs")) else {
            return Vec::new();
        };
        dir.map(|e| e.unwrap().path())
            // A temporary file (a dot name) is never read as a record.
            .filter(|p| !p.file_name().unwrap().to_string_lossy().starts_with('.'))
            .collect()
    };
    let started = std::time::Instant::now();
    while records().is_empty() {
        assert!(started.elapsed().as_secs() < 300, "no run ever finished");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let whole = records().len();
    for path in records() {
        let text = std::fs::read_to_string(&path).unwrap();
        serde_json::from_str::<serde_json::Value>(&text).unwrap();
    }
    assert!(whole < 8, "the kill came too late to test anything");
    // SIGTERM: the running run stops at a tick boundary, unrecorded; exit 143.
    let child = Command::new(env!("CARGO_BIN_EXE_nsbsim"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(300));
    // SAFETY: signalling a child process this test started and still owns.
    unsafe {
        libc::kill(child.id() as i32, libc::SIGTERM);
    }
    let done = child.wait_with_output().unwrap();
    if done.status.code() == Some(143) {
        let stdout = String::from_utf8_lossy(&done.stdout);
        assert!(
            stdout.contains("run the same command again to resume"),
            "{stdout}"
        );
    }
    // Resuming finishes the rest.
    let again = nsbsim(&args);
    assert_eq!(again.status.code(), Some(0));
    let stdout = String::from_utf8_lossy(&again.stdout);
    if whole > 0 {
        assert!(!stdout.contains(" 0 already done"), "{stdout}");
    }
    let c = collect(&out).unwrap();
    assert!(c.missing.is_empty() && c.records.len() == 8);
}
