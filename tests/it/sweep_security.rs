//! Sweeps against hostile input: values that would inject shell commands into
//! `sweep.sbatch`, records that lie (corrupt, copied under another id,
//! edited), special files where `plan.json` or a record should be, runs whose
//! log could not be written, concurrent writers of one record, and random
//! `choice` keys with fewer combinations than samples.

use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::succeeded;

use nsbsim::sweep::collect::collect;
use nsbsim::sweep::run::{record_path, run_sweep, write_atomic, RunConfig, RunRecord};
use nsbsim::sweep::{Shard, SweepFile};

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// 2 runs of 0.05 s of the paper's obstacle world.
const TINY: &str = "[grid]\n\"simulation.duration\" = [0.05]\n\"controller.c_sigma\" = [2.0, 4.0]\n[outputs]\nkeep_logs = \"none\"\n";

/// 4 runs of 0.05 s.
const FOUR: &str = "[grid]\n\"simulation.duration\" = [0.05]\n\"controller.c_sigma\" = [2.0, 4.0]\n\"controller.c_s\" = [1.0, 2.0]\n[outputs]\nkeep_logs = \"none\"\n";

/// A sweep file `file` with `name` (TOML-escaped here) on paper-obstacles.
fn sweep_at(file: &Path, name: &str, body: &str) -> PathBuf {
    let name = toml::Value::String(name.into()).to_string();
    let text = format!(
        "name = {name}\nbase = \"{}\"\n{body}",
        repo("worlds/paper-obstacles.toml").display()
    );
    std::fs::create_dir_all(file.parent().unwrap()).unwrap();
    std::fs::write(file, text).unwrap();
    file.to_path_buf()
}

fn nsbsim_in(cwd: &Path, path_env: Option<&str>, args: &[&str]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_nsbsim"));
    cmd.args(args).current_dir(cwd);
    if let Some(p) = path_env {
        cmd.env("PATH", p);
    }
    cmd.output().unwrap()
}

/// The error output of `nsbsim sweep slurm SWEEP -o DIR MORE…` run in `cwd`,
/// which must refuse it with exit 2.
fn slurm_refused(cwd: &Path, sweep: &str, dir: &str, more: &[&str]) -> String {
    let mut args = vec!["sweep", "slurm", sweep, "-o", dir];
    args.extend(more);
    let out = nsbsim_in(cwd, None, &args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    err
}

fn config(jobs: usize) -> RunConfig {
    RunConfig {
        jobs,
        shard: Shard::ALL,
        stop: None,
        stop_reason: None,
        verbose: false,
    }
}

/// Every file named `PWNED` under `dir`.
fn markers(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            if (name == "PWNED" || name.ends_with("srun-PWNED")) && !p.is_dir() {
                found.push(p.clone());
            }
            if p.is_dir() && !p.is_symlink() {
                stack.push(p);
            }
        }
    }
    found
}

const INJECTIONS: [&str; 6] = [
    "x\necho INJECTED; touch PWNED\n#",
    "x\rtouch PWNED",
    "x$(touch PWNED)",
    "x`touch PWNED`",
    "x'; touch PWNED; '",
    "x\"; touch PWNED; \"",
];

#[test]
fn values_that_would_inject_into_the_batch_script_are_refused_with_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let cwd = tmp.path();
    let sweep = sweep_at(&cwd.join("s.toml"), "ok", TINY);
    let s = sweep.to_str().unwrap();
    for (i, bad) in INJECTIONS.iter().enumerate() {
        let out_dir = cwd.join(format!("o{i}"));
        let o = out_dir.to_str().unwrap();
        for (flag, value) in [("--partition", *bad), ("--time", *bad)] {
            let err = slurm_refused(cwd, s, o, &[flag, value]);
            assert!(err.starts_with(&format!("error: {flag} ")), "{err}");
            assert!(!out_dir.exists(), "{flag} {value:?}: nothing is written");
        }
        // A control character in the sweep's name: a located error of the sweep file.
        if bad.contains(char::is_control) {
            let named = sweep_at(&cwd.join(format!("n{i}.toml")), bad, TINY);
            let err = slurm_refused(cwd, named.to_str().unwrap(), o, &[]);
            assert!(
                err.contains(&format!("n{i}.toml:1:8: `name`: expected")),
                "{err}"
            );
            assert!(err.contains("control characters"), "{err}");
            assert!(!out_dir.exists());
            // The output folder with a control character (a newline ends the
            // `#SBATCH --output=` line and starts a command).
            let dir = cwd.join(format!("p{i}{bad}"));
            let err = slurm_refused(cwd, s, dir.to_str().unwrap(), &[]);
            assert!(err.contains("control character"), "{err}");
            assert!(!dir.join("sweep.sbatch").exists());
        }
    }
    // A folder sbatch's unquoted `#SBATCH --output=` cannot carry (a space, a quote).
    for odd in ["with space", "quo'te", "dq\"uote", "per%cent"] {
        let dir = cwd.join(odd);
        let err = slurm_refused(cwd, s, dir.to_str().unwrap(), &[]);
        assert!(err.contains("#SBATCH --output="), "{err}");
    }
    // Good values are still taken.
    let out = nsbsim_in(
        cwd,
        None,
        &[
            "sweep",
            "slurm",
            s,
            "-o",
            cwd.join("good").to_str().unwrap(),
            "--partition",
            "short,long-2",
            "--time",
            "1-00:30:00",
        ],
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(markers(cwd).is_empty(), "{:?}", markers(cwd));
}

/// A fake `sbatch` that runs each array task of the script with `bash -x`
/// (tracing every command it runs into `$TRACE`), and a fake `srun` that
/// leaves a marker: the batch script must run nothing but nsbsim.
fn fake_slurm(bin: &Path) {
    std::fs::create_dir_all(bin).unwrap();
    let sbatch = r#"#!/bin/sh
for script; do :; done
last=$(sed -n 's/^#SBATCH --array=0-\([0-9]*\)$/\1/p' "$script")
i=0
while [ "$i" -le "$last" ]; do
  SLURM_ARRAY_TASK_ID=$i bash -x "$script" >/dev/null 2>>"$TRACE" || exit 1
  i=$((i + 1))
done
echo 4242
"#;
    let srun = "#!/bin/sh\ntouch \"$TRACE.srun-PWNED\"\n";
    for (name, text) in [("sbatch", sbatch), ("srun", srun)] {
        let p = bin.join(name);
        std::fs::write(&p, text).unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
}

#[test]
fn hostile_but_allowed_values_are_quoted_and_only_nsbsim_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let cwd = tmp.path();
    // Quotes, `$(…)`, backticks and spaces in the sweep file's folder (quoted
    // in the exec line), `$(…)` and backticks in the name and the output
    // folder (no whitespace or quotes: allowed in `#SBATCH --output=`).
    let folder = cwd.join("a'b $(touch PWNED) `touch PWNED` \"c\"");
    let sweep = sweep_at(
        &folder.join("s'$(touch PWNED).toml"),
        "n$(touch PWNED)`touch PWNED`'\"",
        TINY,
    );
    let out_dir = cwd.join("o$(touch${IFS}PWNED)`touch${IFS}PWNED`");
    let bin = cwd.join("bin");
    fake_slurm(&bin);
    let trace = cwd.join("trace.log");
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap());
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_nsbsim"));
    let out = cmd
        .args([
            "sweep",
            "slurm",
            sweep.to_str().unwrap(),
            "-o",
            out_dir.to_str().unwrap(),
            "--tasks",
            "2",
            "--partition",
            "debug",
            "--time",
            "5",
            "--submit",
            "--wait",
        ])
        .current_dir(cwd)
        .env("PATH", &path)
        .env("TRACE", &trace)
        .output()
        .unwrap();
    let stdout = succeeded(&out);
    assert!(stdout.contains("submitted job 4242"), "{stdout}");
    let script = out_dir.join("sweep.sbatch");
    let text = std::fs::read_to_string(&script).unwrap();
    assert!(
        text.contains("#SBATCH --job-name=nsbsim-n__touch_PWNED__touch_PWNED___\n"),
        "{text}"
    );
    // The script parses as bash.
    let syntax = Command::new("bash")
        .arg("-n")
        .arg(&script)
        .output()
        .unwrap();
    assert!(
        syntax.status.success(),
        "{}",
        String::from_utf8_lossy(&syntax.stderr)
    );
    // Each task ran exactly `set` and `exec nsbsim …`, nothing else.
    let traced = std::fs::read_to_string(&trace).unwrap();
    let commands: Vec<&str> = traced.lines().filter(|l| l.starts_with('+')).collect();
    assert_eq!(commands.len(), 4, "{traced}");
    for c in &commands {
        assert!(
            *c == "+ set -euo pipefail"
                || c.starts_with(&format!(
                    "+ exec {} sweep run ",
                    env!("CARGO_BIN_EXE_nsbsim")
                )),
            "{traced}"
        );
    }
    assert!(markers(cwd).is_empty(), "{:?}", markers(cwd));
    // nsbsim did run: both runs are recorded.
    let c = collect(&out_dir).unwrap();
    assert_eq!((c.records.len(), c.missing.len()), (2, 0));
}

/// Runs `args`, killing it past `limit` (a hang is a failure, not a stuck test).
fn within(limit: Duration, args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_nsbsim"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            child.kill().unwrap();
            child.wait().unwrap();
            panic!("nsbsim {args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn read_record(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn records_are_checked_invalid_ones_reported_and_rerun() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = sweep_at(&tmp.path().join("four.toml"), "four", FOUR);
    let out = tmp.path().join("out");
    let plan = SweepFile::load(&sweep).unwrap().plan().unwrap();
    let r = run_sweep(&plan, &out, &config(2)).unwrap();
    assert_eq!((r.done, r.skipped), (4, 0));
    let ids: Vec<String> = plan.runs.iter().map(|r| r.id.clone()).collect();
    let path = |k: usize| record_path(&out, &ids[k]);
    // Run 0: corrupt. Run 1: run 3's record copied under run 1's id.
    std::fs::write(path(0), "{\"id\": ").unwrap();
    std::fs::copy(path(3), path(1)).unwrap();
    // Run 2: an edited exit code. Run 3: an edited id.
    let mut edited = read_record(&path(2));
    edited["exit_code"] = 7.into();
    std::fs::write(path(2), edited.to_string()).unwrap();
    let mut renamed = read_record(&path(3));
    renamed["id"] = "zzzz".into();
    std::fs::write(path(3), renamed.to_string()).unwrap();
    let c = collect(&out).unwrap();
    assert!(c.records.is_empty(), "{:?}", c.records);
    let why: Vec<(usize, &str)> = c.invalid.iter().map(|(i, _, w)| (*i, w.as_str())).collect();
    assert_eq!(why.len(), 4, "{why:?}");
    assert!(why[0].1.starts_with("not a run record"), "{why:?}");
    assert!(why[1].1.contains("names run id"), "{why:?}");
    assert!(why[2].1.contains("exit code 7"), "{why:?}");
    assert!(why[3].1.contains("\"zzzz\""), "{why:?}");
    let csv = std::fs::read_to_string(&c.csv).unwrap();
    assert_eq!(csv.lines().count(), 1, "only the header: {csv}");
    let html = std::fs::read_to_string(&c.html).unwrap();
    assert!(html.contains("Invalid records"), "{html}");
    // The command line says so and exits 1.
    let cli = within(
        Duration::from_secs(60),
        &["sweep", "collect", out.to_str().unwrap()],
    );
    assert_eq!(cli.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&cli.stdout);
    assert!(stdout.contains("collected 0 of 4 runs"), "{stdout}");
    assert!(stdout.contains("invalid record of run 2"), "{stdout}");
    // Resume reruns exactly those four.
    let r = run_sweep(&plan, &out, &config(2)).unwrap();
    assert_eq!((r.skipped, r.invalid_rerun, r.done), (0, 4, 4));
    let c = collect(&out).unwrap();
    assert_eq!((c.records.len(), c.invalid.len()), (4, 0));
    for (k, (i, rec)) in c.records.iter().enumerate() {
        assert_eq!((*i, &rec.id), (k, &ids[k]));
    }
    // Again: nothing to do.
    let r = run_sweep(&plan, &out, &config(2)).unwrap();
    assert_eq!((r.skipped, r.done), (4, 0));
}

#[test]
fn special_files_as_plan_or_record_are_refused_without_hanging() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = sweep_at(&tmp.path().join("t.toml"), "t", TINY);
    let s = sweep.to_str().unwrap();
    let limit = Duration::from_secs(60);
    // plan.json as a FIFO: `run` and `collect` refuse it at once.
    let fifo_dir = tmp.path().join("fifo");
    std::fs::create_dir_all(&fifo_dir).unwrap();
    let fifo = fifo_dir.join("plan.json");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: mkfifo on a NUL-terminated path this test owns.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
    for args in [
        vec!["sweep", "run", s, "-o", fifo_dir.to_str().unwrap()],
        vec!["sweep", "collect", fifo_dir.to_str().unwrap()],
    ] {
        let out = within(limit, &args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("is a FIFO, not a regular file"), "{err}");
    }
    // plan.json a symlink to /dev/zero: refused, not read for ever.
    let zero_dir = tmp.path().join("zero");
    std::fs::create_dir_all(&zero_dir).unwrap();
    std::os::unix::fs::symlink("/dev/zero", zero_dir.join("plan.json")).unwrap();
    let out = within(limit, &["sweep", "collect", zero_dir.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("is a character device, not a regular file"),
        "{err}"
    );
    // A record that is a symlink to /dev/zero, or a FIFO: invalid, and rerun.
    let out_dir = tmp.path().join("out");
    let plan = SweepFile::load(&sweep).unwrap().plan().unwrap();
    run_sweep(&plan, &out_dir, &config(1)).unwrap();
    let first = record_path(&out_dir, &plan.runs[0].id);
    std::fs::remove_file(&first).unwrap();
    std::os::unix::fs::symlink("/dev/zero", &first).unwrap();
    let second = record_path(&out_dir, &plan.runs[1].id);
    std::fs::remove_file(&second).unwrap();
    let c = std::ffi::CString::new(second.to_str().unwrap()).unwrap();
    // SAFETY: as above.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
    let out = within(limit, &["sweep", "collect", out_dir.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("invalid record of run 0") && stdout.contains("symlink"),
        "{stdout}"
    );
    assert!(
        stdout.contains("invalid record of run 1") && stdout.contains("FIFO"),
        "{stdout}"
    );
    let out = within(limit, &["sweep", "run", s, "-o", out_dir.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(
        stdout.contains("2 runs had a record that is not valid"),
        "{stdout}"
    );
    assert!(collect(&out_dir).unwrap().invalid.is_empty());
}

#[test]
fn a_run_whose_log_could_not_be_written_is_tried_again() {
    let tmp = tempfile::tempdir().unwrap();
    let body = TINY.replace("keep_logs = \"none\"", "keep_logs = \"all\"");
    let sweep = sweep_at(&tmp.path().join("l.toml"), "l", &body);
    let out = tmp.path().join("out");
    let plan = SweepFile::load(&sweep).unwrap().plan().unwrap();
    // A folder where run 0's log goes: its log cannot be written.
    let log = out.join("logs").join(format!("{}.mcap", plan.runs[0].id));
    std::fs::create_dir_all(&log).unwrap();
    let r = run_sweep(&plan, &out, &config(1)).unwrap();
    assert_eq!((r.done, r.not_ok), (2, 2));
    let c = collect(&out).unwrap();
    assert_eq!(c.records[0].1.status.name(), "error", "{:?}", c.records[0]);
    std::fs::remove_dir(&log).unwrap();
    let r = run_sweep(&plan, &out, &config(1)).unwrap();
    assert_eq!((r.skipped, r.error_retried, r.done), (1, 1, 1));
    let c = collect(&out).unwrap();
    assert_eq!(c.records[0].1.status.name(), "checks_failed");
    assert!(log.is_file());
}

#[test]
fn writers_of_one_record_in_one_process_never_share_a_temporary_file() {
    // Threads of one process have one pid, as two shards in separate PID
    // namespaces may: each write must still go through its own temporary file.
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("r.json");
    let texts: Vec<String> = (0..8)
        .map(|t| format!("{{\"writer\": {t}}}\n").repeat(200))
        .collect();
    std::thread::scope(|s| {
        for t in &texts {
            let path = &path;
            s.spawn(move || {
                for _ in 0..50 {
                    write_atomic(path, t.as_bytes()).unwrap();
                }
            });
        }
    });
    let last = std::fs::read_to_string(&path).unwrap();
    assert!(texts.contains(&last), "a torn write");
    let names: Vec<String> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert_eq!(
        names,
        vec!["r.json".to_string()],
        "temporary files left behind"
    );
}

fn random_sweep(dir: &Path, body: &str) -> Result<nsbsim::sweep::Plan, String> {
    let file = sweep_at(&dir.join("c.toml"), "c", body);
    SweepFile::load(&file)
        .and_then(|s| s.plan())
        .map_err(|e| e.to_string())
}

#[test]
fn random_choices_draw_distinct_worlds_up_to_the_number_there_are() {
    let tmp = tempfile::tempdir().unwrap();
    let body = |samples: usize, seed: u64| {
        format!("[grid]\n\"simulation.duration\" = [0.05]\n[random]\nsamples = {samples}\nseed = {seed}\n\"missions.avoidance.robustness\" = {{choice = [0.25, 0.5]}}\n\"controller.kind\" = {{choice = [\"nftsm\", \"asymptotic\"]}}\n")
    };
    // 2 × 2 combinations: 4 samples are the 4 of them, whatever the seed.
    for seed in 0..20 {
        let plan = random_sweep(tmp.path(), &body(4, seed)).unwrap();
        let mut shown: Vec<String> = plan
            .runs
            .iter()
            .map(|r| format!("{} {}", r.values[1], r.values[2]))
            .collect();
        shown.sort();
        shown.dedup();
        assert_eq!(shown.len(), 4, "seed {seed}: {shown:?}");
    }
    // 5 samples of 4 combinations: a located error saying how many there are.
    let e = random_sweep(tmp.path(), &body(5, 0)).unwrap_err();
    assert!(
        e.contains("c.toml:6:11: `random.samples`: asks for 5 samples"),
        "{e}"
    );
    assert!(e.contains("4 distinct combinations"), "{e}");
    // The README's own example: robustness from {0.25, 0.5} with a continuous
    // key beside it is no finite space; 5 samples plan 5 distinct runs.
    let plan = random_sweep(
        tmp.path(),
        "[random]\nsamples = 5\nseed = 0\n\"missions.avoidance.robustness\" = {choice = [0.25, 0.5]}\n\"agent_defaults.mass\" = {uniform = [0.8, 2.0]}\n",
    )
    .unwrap();
    assert_eq!(plan.runs.len(), 5);
    let only = random_sweep(
        tmp.path(),
        "[random]\nsamples = 5\nseed = 0\n\"missions.avoidance.robustness\" = {choice = [0.25, 0.5]}\n",
    )
    .unwrap_err();
    assert!(only.contains("2 distinct combinations"), "{only}");
    assert!(!only.contains("same world"), "{only}");
}

#[test]
fn run_records_name_their_parameters() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = sweep_at(&tmp.path().join("p.toml"), "p", TINY);
    let out = tmp.path().join("out");
    let plan = SweepFile::load(&sweep).unwrap().plan().unwrap();
    run_sweep(&plan, &out, &config(1)).unwrap();
    let text = std::fs::read_to_string(record_path(&out, &plan.runs[1].id)).unwrap();
    let r: RunRecord = serde_json::from_str(&text).unwrap();
    assert_eq!(r.params, vec!["0.05".to_string(), "4".to_string()]);
}

#[test]
fn an_edited_plan_no_longer_matches_its_digest() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = sweep_at(&tmp.path().join("d.toml"), "d", TINY);
    let out = tmp.path().join("out");
    let plan = SweepFile::load(&sweep).unwrap().plan().unwrap();
    run_sweep(&plan, &out, &config(1)).unwrap();
    assert!(collect(&out).is_ok());
    let path = out.join("plan.json");
    let text = std::fs::read_to_string(&path).unwrap();
    // Run 1's c_sigma shown as 8 instead of 4: the table would lie.
    std::fs::write(&path, text.replacen("\"4\"", "\"8\"", 1)).unwrap();
    let e = collect(&out).unwrap_err().to_string();
    assert!(e.contains("do not match its digest"), "{e}");
}
