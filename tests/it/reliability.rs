//! No run loses its log, and the same world writes the same bytes.

use crate::common::shown;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use nsbsim::log::raw::{first_difference, read_raw};
use nsbsim::log::{read_log, RawMessage};
use nsbsim::run::{run, RunOptions};
use nsbsim::world::{Overrides, World};

const BIN: &str = env!("CARGO_BIN_EXE_nsbsim");
const BASE: &str = include_str!("../fixtures/base.toml");

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn paper_obstacles() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/paper-obstacles.toml")
}

fn nsbsim(args: &[&str]) -> std::process::Output {
    Command::new(BIN).args(args).output().expect("nsbsim runs")
}

/// `/events` lines hold their text as a protobuf string: raw UTF-8 bytes.
fn events_text(events: &[RawMessage]) -> Vec<String> {
    events
        .iter()
        .map(|e| String::from_utf8_lossy(&e.data).into_owned())
        .collect()
}

fn run_to(world: World, output: &Path, duration: f64) {
    let opts = RunOptions {
        output: output.to_path_buf(),
        command_line: "nsbsim run (test)".into(),
        ..RunOptions::default()
    };
    let world = world
        .with_overrides(&Overrides {
            duration: Some(duration),
            ..Overrides::default()
        })
        .expect("a valid duration");
    run(world, &opts).expect("the log is written");
}

#[test]
fn same_world_writes_byte_identical_logs() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.mcap"), dir.path().join("b.mcap"));
    // Long enough for several chunks (closed every simulated second and every 256 KiB).
    run_to(World::default_world(), &a, 6.0);
    run_to(World::default_world(), &b, 6.0);
    let (a, b) = (std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
    assert!(a.len() > 500_000, "a substantial log: {} bytes", a.len());
    assert!(a == b, "the two logs differ");
}

#[test]
fn replay_matches_its_own_log_and_reports_a_difference() {
    let dir = tempfile::tempdir().unwrap();
    let world = dir.path().join("w.toml");
    std::fs::write(&world, BASE).unwrap();
    let log = dir.path().join("a.mcap");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let out = nsbsim(&[
        "run",
        &s(&world),
        "-o",
        &s(&log),
        "--controller",
        "asymptotic",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let replay = dir.path().join("b.mcap");
    let out = nsbsim(&["run", "--replay", &s(&log), "-o", &s(&replay)]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(
        stdout.contains(&format!("replay matches {}", log.display())),
        "{stdout}"
    );
    // The override was replayed: the controller is recorded in the new log too.
    let data = read_log(&replay).unwrap();
    assert_eq!(data.metadata["controller"], "asymptotic");

    // A log cut short does not match a full rerun of its world.
    let bytes = std::fs::read(&log).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let fixed = dir.path().join("fixed.mcap");
    assert!(nsbsim(&["recover", &s(&cut), &s(&fixed)]).status.success());
    let out = nsbsim(&[
        "run",
        "--replay",
        &s(&fixed),
        "-o",
        &s(&dir.path().join("c.mcap")),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("replay differs from"), "{stdout}");

    // And the comparison itself names the first differing message.
    let short = dir.path().join("short.mcap");
    run_to(World::parse(BASE, "w.toml").unwrap(), &short, 0.5);
    let full = dir.path().join("full.mcap");
    run_to(World::parse(BASE, "w.toml").unwrap(), &full, 1.0);
    let diff = first_difference(&read_raw(&full).unwrap(), &read_raw(&short).unwrap());
    assert!(diff.is_some_and(|d| d.starts_with("message ")));
}

#[test]
fn blow_up_world_stops_with_an_error_event_and_a_finished_log() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("blow.mcap");
    let out = Command::new(BIN)
        .args(["run", fixture("blow-up.toml").to_str().unwrap(), "-o"])
        .arg(&log)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    // The controller names its own value (the sim knows no NSB quantity).
    let what = "agent 0: theta.mass is not finite at tick 11 (t = 0.11 s)";
    assert!(
        stderr.contains(&format!("error: the run blew up: {what}")),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");

    let data = read_log(&log).expect("a finished, readable log");
    assert!(data.truncated.is_none());
    let summary = data.summary.expect("a summary");
    assert!(!summary.completed);
    assert_eq!(summary.stop_reason.as_deref(), Some(what));
    assert!(events_text(&data.events)
        .iter()
        .any(|e| e.contains(&format!("run stopped: {what}"))));
    // Ticks 0-10 are logged; the blown-up tick 11 is not written as if it were data.
    assert_eq!(data.agents.len(), 11);
    assert!(data.agents.iter().all(|a| a.t < 0.105));
}

/// Where a run writes `log` until it is finished.
fn partial(log: &Path) -> PathBuf {
    let mut name = log.as_os_str().to_owned();
    name.push(".partial");
    name.into()
}

/// Starts a long run and waits until its log (still `NAME.partial`) has grown past `bytes`.
fn start_long_run(log: &Path, bytes: u64) -> std::process::Child {
    let child = Command::new(BIN)
        .args([
            "run",
            paper_obstacles().to_str().unwrap(),
            "--duration",
            "100000",
            "-o",
        ])
        .arg(log)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while std::fs::metadata(partial(log)).map_or(0, |m| m.len()) < bytes {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "the log never grew"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child
}

fn signal(child: &std::process::Child, sig: i32) {
    // SAFETY: sending a signal to our own child process.
    let r = unsafe { libc::kill(child.id() as libc::pid_t, sig) };
    assert_eq!(r, 0);
}

fn stops_cleanly_on(sig: i32, name: &str, code: i32) {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("long.mcap");
    let child = start_long_run(&log, 300_000);
    signal(&child, sig);
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(code), "{stdout}");
    assert!(
        stdout.contains(&format!("{name} received")),
        "the summary is printed: {stdout}"
    );

    let data = read_log(&log).expect("a readable log");
    assert!(data.truncated.is_none(), "finished: {:?}", data.truncated);
    let summary = data.summary.clone().expect("a summary record");
    assert!(!summary.completed);
    let reason = summary.stop_reason.unwrap();
    assert!(reason.contains(&format!("{name} received")), "{reason}");
    assert!(events_text(&data.events)
        .iter()
        .any(|e| e.contains("run stopped at t = ") && e.contains(name)));
    assert!(data.last_time() > 1.0);
}

#[test]
fn sigint_finishes_the_log_and_exits_130() {
    stops_cleanly_on(libc::SIGINT, "SIGINT", 130);
}

#[test]
fn sigterm_finishes_the_log_and_exits_143() {
    stops_cleanly_on(libc::SIGTERM, "SIGTERM", 143);
}

#[test]
fn sigkill_leaves_a_log_that_recovers() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("killed.mcap");
    let mut child = start_long_run(&log, 600_000);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    // The unfinished log stays NAME.partial: NAME is only ever a finished log.
    assert!(!log.exists());
    let log = partial(&log);

    let data = read_log(&log).expect("what was written reads back");
    assert!(data.truncated.is_some(), "a killed run has no footer");
    assert!(data.summary.is_none());
    assert!(!data.agents.is_empty(), "completed chunks are readable");
    assert!(
        data.resolved_text.is_some(),
        "the world is on disk from the start"
    );
    let reached = data.last_time();
    assert!(reached > 1.0);

    let out = nsbsim(&["check", log.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "completed fails: {stderr}");
    assert!(stderr.contains("is truncated"), "{stderr}");
    assert!(
        stderr.contains(&format!("it reaches t = {reached:.3} s of 100000 s")),
        "{stderr}"
    );

    let fixed = dir.path().join("fixed.mcap");
    let out = nsbsim(&["recover", log.to_str().unwrap(), fixed.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(
        stdout.contains(&format!("up to t = {reached:.3} s")),
        "{stdout}"
    );

    let again = read_log(&fixed).expect("the recovered log reads");
    assert!(again.truncated.is_none(), "{:?}", again.truncated);
    assert_eq!(again.agents, data.agents);
    assert_eq!(again.metrics, data.metrics);
    assert_eq!(again.scene, data.scene);
    assert_eq!(again.world_text, data.world_text);
    assert_eq!(again.resolved_text, data.resolved_text);
    assert_eq!(again.metadata, data.metadata);
    assert_eq!(again.events.len(), data.events.len() + 1);
    assert!(events_text(&again.events)
        .last()
        .unwrap()
        .contains("recovered by `nsbsim recover`"));
    let summary = again.summary.expect("a rebuilt summary");
    assert!(!summary.completed);

    let out = nsbsim(&["check", fixed.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(1),
        "runs; only `completed` fails: {stderr}"
    );
    assert!(!stderr.contains("truncated"), "{stderr}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("completed"));
}

/// Where each chunk record starts and ends in a whole MCAP file, and its
/// compressed records' range.
fn chunks_of(bytes: &[u8]) -> Vec<(usize, std::ops::Range<usize>)> {
    let u64_at = |i: usize| u64::from_le_bytes(bytes[i..i + 8].try_into().unwrap()) as usize;
    let (mut at, mut out) = (8, Vec::new());
    while at + 9 <= bytes.len() && bytes[at] != 0x02 {
        let len = u64_at(at + 1);
        if bytes[at] == 0x06 {
            let compression = u32::from_le_bytes(bytes[at + 37..at + 41].try_into().unwrap());
            let size_at = at + 41 + compression as usize;
            out.push((at, size_at + 8..size_at + 8 + u64_at(size_at)));
        }
        at += 9 + len;
    }
    out
}

#[test]
fn a_damaged_chunk_is_named_by_check_and_skipped_by_recover() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("a.mcap");
    run_to(World::default_world(), &log, 4.0);
    let mut bytes = std::fs::read(&log).unwrap();
    let chunks = chunks_of(&bytes);
    assert!(chunks.len() >= 4, "{chunks:?}");
    // One bit in a middle chunk's compressed records.
    let k = chunks.len() / 2;
    let (chunk_at, records) = chunks[k].clone();
    let ns = |i: usize| u64::from_le_bytes(bytes[i..i + 8].try_into().unwrap()) as f64 * 1e-9;
    let (start, end) = (ns(chunk_at + 9), ns(chunk_at + 17));
    let name = format!(
        "chunk {} (log time {start:.3}–{end:.3} s, at byte {chunk_at})",
        k + 1
    );
    assert!(start > 0.5 && end < 3.5, "{name}");
    bytes[records.start + records.len() / 2] ^= 0x10;
    let bad = dir.path().join("bad.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();

    let out = nsbsim(&["check", &s(&bad)]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        // A flipped bit in zstd data fails its CRC or its decompression first,
        // depending on where it lands; either way the chunk is named.
        err.contains(&format!("{name} is damaged: ")),
        "{err}"
    );

    let fixed = dir.path().join("fixed.mcap");
    let out = nsbsim(&["recover", &s(&bad), &s(&fixed)]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stdout.contains("already complete"), "{stdout}");
    assert!(stdout.contains("1 damaged part skipped"), "{stdout}");
    assert!(stderr.contains(&format!("skipped {name}")), "{stderr}");
    // The rest is kept: ticks before and after the damaged second, and the summary.
    let data = read_log(&fixed).expect("the recovered log reads");
    let times: Vec<f64> = data.agents.iter().map(|a| a.t).collect();
    assert!(times.iter().any(|&t| t < start) && times.iter().any(|&t| t > end));
    assert!(
        !times.iter().any(|&t| t > start + 1e-9 && t < end - 1e-9),
        "the damaged chunk's ticks are gone: {name} {times:?}"
    );
    assert!(data.summary.is_some());
    let events = events_text(&data.events).join("\n");
    assert!(
        events.contains(&format!("skipped as damaged: {name}")),
        "{events}"
    );
}

#[test]
fn two_concurrent_runs_to_one_output_leave_a_complete_log_of_one() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("same.mcap");
    let start = |duration: &str| {
        Command::new(BIN)
            .args(["run", paper_obstacles().to_str().unwrap(), "--duration"])
            .arg(duration)
            .arg("-o")
            .arg(&log)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (start("20"), start("30"));
    // Both write at once, each its own `.partial`.
    let t0 = Instant::now();
    while !(partial(&log).exists()
        && dir.path().join("same.mcap.partial-2").exists()
        && t0.elapsed() < Duration::from_secs(60))
    {
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(
        partial(&log).exists() && dir.path().join("same.mcap.partial-2").exists(),
        "the two runs overlapped"
    );
    for child in [a, b] {
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let data = read_log(&log).expect("the finished file reads");
    assert!(data.truncated.is_none(), "{:?}", data.truncated);
    let summary = data.summary.as_ref().expect("a summary");
    assert!(summary.completed);
    assert!(
        [20.0, 30.0].contains(&summary.t_end),
        "the summary of one run: {}",
        summary.t_end
    );
    // Every tick of that run, none of the other's.
    let ticks = (summary.t_end / World::load(&paper_obstacles()).unwrap().dt()).round();
    assert_eq!(data.agents.len() as f64, ticks, "one run's ticks");
    assert!((data.last_time() - summary.t_end).abs() < 0.01);
    // Nothing half-written is left.
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("same.mcap")]);
}

/// A generated world of 90,000 agents: seconds to load and build, over a
/// second a tick.
fn big_world(dir: &Path) -> PathBuf {
    let world = dir.join("big.toml");
    std::fs::write(
        &world,
        "name = \"big\"\n[simulation]\nduration = 100.0\nlog_rate = 10.0\nscene_rate = 2.0\n\
         [checks]\nmin_clearance = 0.0\n\
         [formation]\nvelocity = [2.0, 0.0]\nshape = {kind = \"grid\", spacing = 6.0}\n\
         [[agent_groups]]\ngrid = {rows = 300, cols = 300, spacing = 3.0, origin = [-900.0, 0.0]}\n",
    )
    .unwrap();
    world
}

fn spawn_run(world: &Path, log: &Path) -> std::process::Child {
    Command::new(BIN)
        .arg("run")
        .arg(world)
        .arg("-o")
        .arg(log)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn sigterm_during_start_up_ends_the_run_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let world = big_world(dir.path());
    let log = dir.path().join("big.mcap");
    let child = spawn_run(&world, &log);
    // Still loading, validating or building 90,000 agents.
    std::thread::sleep(Duration::from_millis(50));
    signal(&child, libc::SIGTERM);
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(143), "{stderr}");
    assert!(
        stderr.contains("SIGTERM received during start-up: stopped before the run began"),
        "{stderr}"
    );
    assert!(!log.exists(), "no run, no finished log");
}

#[test]
fn a_second_signal_exits_at_once_leaving_a_recoverable_log() {
    let dir = tempfile::tempdir().unwrap();
    let world = big_world(dir.path());
    let log = dir.path().join("big.mcap");
    let child = spawn_run(&world, &log);
    // The first logged tick is on disk (its chunk of several MB complete:
    // the file's size alone says nothing, a chunk is streamed in).
    let t0 = Instant::now();
    while read_log(&partial(&log)).map_or(true, |d| d.agents.is_empty()) {
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "the run never logged"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    signal(&child, libc::SIGTERM);
    std::thread::sleep(Duration::from_millis(100));
    signal(&child, libc::SIGINT);
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(
        stderr.contains("second SIGINT received: exiting at once"),
        "{stderr}"
    );
    assert!(!log.exists());
    // As after SIGKILL: what was written reads, and recovers.
    let data = read_log(&partial(&log)).expect("the .partial reads");
    assert!(data.truncated.is_some());
    assert!(!data.agents.is_empty());
    let fixed = dir.path().join("fixed.mcap");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let out = nsbsim(&["recover", &s(&partial(&log)), &s(&fixed)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(read_log(&fixed).unwrap().truncated.is_none());
}

#[test]
fn a_fifo_is_refused_as_world_and_as_output_without_blocking() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a plain mkfifo on a path in our temporary folder.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let world = dir.path().join("w.toml");
    std::fs::write(&world, BASE).unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    // No reader and no writer on the FIFO: opening it would block.
    let out = nsbsim(&["run", &s(&world), "-o", &s(&fifo)]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!(
            "cannot write the log {}: it is a FIFO, not a regular file",
            fifo.display()
        )),
        "{stderr}"
    );
    let is_fifo = |p: &Path| {
        use std::os::unix::fs::FileTypeExt;
        std::fs::metadata(p).unwrap().file_type().is_fifo()
    };
    assert!(is_fifo(&fifo), "the FIFO is still there, not renamed over");
    for args in [
        vec!["run", s(&fifo).leak()],
        vec!["validate", s(&fifo).leak()],
    ] {
        let out = nsbsim(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("it is a FIFO, not a regular file"),
            "{stderr}"
        );
    }
    let out = nsbsim(&["recover", &s(&fifo), &s(&dir.path().join("x.mcap"))]);
    assert_eq!(out.status.code(), Some(2));
    let out = nsbsim(&["recover", &s(&dir.path().join("missing.mcap")), &s(&fifo)]);
    assert_eq!(out.status.code(), Some(2));
    assert!(is_fifo(&fifo));
}

#[test]
fn values_outside_the_simulated_ranges_are_located_errors() {
    for (find, replace, key) in [
        ("mass = 1.0", "mass = 1e-156", "agents[0].mass"),
        ("at = [20.0, 0.0]", "at = [0.0, 1e155]", "obstacles[0].at"),
        (
            "max_force = 20.0",
            "max_force = 1e300",
            "agents[0].max_force",
        ),
        ("c_sigma = 4.0", "c_sigma = 1e-30", "controller.c_sigma"),
        ("radius = 0.5", "radius = 1e9", "agents[0].radius"),
        (
            "start = [3.0, 0.0]",
            "start = [3e8, 0.0]",
            "agents[1].start",
        ),
        ("dt = 0.01", "dt = 1e-7", "simulation.dt"),
    ] {
        let text = BASE.replacen(find, replace, 1);
        assert_ne!(text, BASE, "{find}");
        let e = shown(&World::parse(&text, "w.toml").expect_err(replace));
        assert!(
            e.starts_with("error: w.toml:")
                && e.contains(&format!("`{key}`: "))
                && e.contains("outside the range nsbsim simulates"),
            "{replace}: {e}"
        );
    }
    // The binary says the same, exit 2.
    let dir = tempfile::tempdir().unwrap();
    let w = dir.path().join("w.toml");
    std::fs::write(&w, BASE.replacen("mass = 1.0", "mass = 1e-156", 1)).unwrap();
    let out = nsbsim(&["validate", w.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("expected |value| in [1e-6, 1e9] kg"));
}

#[test]
fn every_failed_check_says_why_even_with_nothing_measured() {
    use nsbsim::log::RunSummary;
    let world = World::parse(BASE, "w.toml").unwrap();
    // A run that stopped before its first tick: nothing was measured.
    let mut summary = RunSummary::new(&world, "nftsm");
    summary.stop_reason = Some("agent 0: force is not finite at tick 0 (t = 0.000 s)".into());
    let results = nsbsim::run::checks::evaluate(&world, &summary);
    let failed: Vec<_> = results.iter().filter(|r| !r.pass).collect();
    assert!(failed.len() >= 3, "{results:?}");
    for r in &failed {
        let why = r.detail.as_deref().unwrap_or("");
        assert!(!why.is_empty(), "{} fails without a reason", r.name);
    }
    let detail = |name: &str| {
        results
            .iter()
            .find(|r| r.name == name)
            .and_then(|r| r.detail.clone())
            .unwrap()
    };
    assert!(detail("min_clearance").starts_with("no min_clearance was measured in any tick"));
    assert_eq!(
        detail("formation_settled"),
        "no tick ran: agent 0: force is not finite at tick 0 (t = 0.000 s)"
    );
}

#[test]
fn messages_say_what_happened() {
    let dir = tempfile::tempdir().unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let world = dir.path().join("w.toml");
    std::fs::write(&world, BASE).unwrap();
    // A parent that is a file.
    let afile = dir.path().join("afile");
    std::fs::write(&afile, "x").unwrap();
    let out = nsbsim(&["run", &s(&world), "-o", &s(&afile.join("x.mcap"))]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!("{} is a file, not a folder", afile.display())),
        "{stderr}"
    );
    let log = dir.path().join("a.mcap");
    assert!(nsbsim(&["run", &s(&world), "-o", &s(&log)])
        .status
        .success());
    let out = nsbsim(&["recover", &s(&log), &s(&afile.join("y.mcap"))]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        std::fs::read_dir(dir.path()).unwrap().count() == 3,
        "nothing left behind"
    );
    // A log cut before resolved.toml does not claim world.toml's duration.
    let short = dir.path().join("short.mcap");
    assert!(
        nsbsim(&["run", &s(&world), "--duration", "0.5", "-o", &s(&short)])
            .status
            .success()
    );
    let bytes = std::fs::read(&short).unwrap();
    let name = bytes
        .windows(13)
        .position(|w| w == b"resolved.toml")
        .unwrap();
    // opcode, length, log time, create time, name length: 29 bytes before the name.
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..name - 29]).unwrap();
    let out = nsbsim(&["check", &s(&cut)]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("of a duration the log does not record (it was cut before resolved.toml; world.toml says 1 s)"),
        "{stderr}"
    );
    std::fs::remove_file(&cut).unwrap();
    std::fs::remove_file(&short).unwrap();
    // A tiny --duration is shown as a number, not 300 digits.
    let out = nsbsim(&["run", &s(&world), "--duration", "1e-300", "-o", &s(&log)]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr.starts_with("error: --duration 1e-300: "), "{stderr}");
    assert!(stderr.len() < 400, "{stderr}");
    // validate rejects the name run would reject.
    let long = dir.path().join("long.toml");
    std::fs::write(
        &long,
        BASE.replacen(
            "name = \"base\"",
            &format!("name = \"{}\"", "n".repeat(300)),
            1,
        ),
    )
    .unwrap();
    let out = nsbsim(&["validate", &s(&long)]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("`name`: is 300 bytes long, expected at most 200"),
        "{stderr}"
    );
}

#[test]
fn fifty_thousand_bad_agents_are_each_located() {
    // Measured: 0.7 s for `nsbsim validate` (56 s before line lookups were indexed).
    let n = 50_000;
    let points: Vec<String> = (0..n).map(|i| format!("[{}.0, 0.0]", 3 * i)).collect();
    let mut text = format!(
        "name = \"bad\"\n[simulation]\ndt = 0.01\nduration = 1.0\n[formation]\npoints = [{}]\n",
        points.join(",")
    );
    for i in 0..n {
        text.push_str(&format!(
            "[[agents]]\nstart = [{}.0, 0.0]\nmass = -1.0\n",
            3 * i
        ));
    }
    let errors = shown(&World::parse(&text, "bad.toml").unwrap_err());
    let lines: Vec<&str> = errors.lines().collect();
    assert_eq!(lines.len(), n);
    for (i, line) in lines.iter().enumerate().step_by(4999) {
        // Agent i's `mass` is on line 6 + 3·i + 3, at column 8.
        assert_eq!(
            *line,
            format!(
                "error: bad.toml:{}:8: `agents[{i}].mass`: is -1, expected a number > 0",
                9 + 3 * i
            )
        );
    }
}

/// A 1e6-vertex polyline (was 65 s, 11 GB and a 5.8 GB first
/// `/scene` message for two ticks; now about 6 s and 1.0 GB on the 2-core
/// machine, measured with `/usr/bin/time`). The scene draws it decimated to
/// `POLYLINE_BUDGET` vertices, one message per entity type, each far under the cap.
#[test]
fn a_200_000_vertex_polyline_runs_two_ticks_with_small_scene_messages() {
    use foxglove::Decode;
    let dir = tempfile::tempdir().unwrap();
    // 200 times the display budget (a million vertices: docs/reliability.md):
    // 999 × 200 + 1, so every 200th vertex drawn is exactly the budget.
    let n = 199_801;
    let points: Vec<String> = (0..n)
        .map(|i| {
            format!(
                "[{:.3}, {:.1}]",
                200.0 + i as f64 * 0.001,
                (i % 2) as f64 * 0.5
            )
        })
        .collect();
    let base = std::fs::read_to_string(paper_obstacles()).unwrap();
    let world = dir.path().join("huge.toml");
    std::fs::write(
        &world,
        format!(
            "{base}\n[[obstacles]]\nshape = \"polyline\"\npoints = [{}]\n",
            points.join(",")
        ),
    )
    .unwrap();
    let log = dir.path().join("huge.mcap");
    let out = nsbsim(&[
        "run",
        world.to_str().unwrap(),
        "--duration",
        "0.01",
        "-o",
        log.to_str().unwrap(),
    ]);
    // The world's own checks may fail (exit 1); the run and its log must not.
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let data = read_log(&log).expect("the log opens");
    assert_eq!(data.agents.len(), 2, "two ticks");
    let mut largest = 0;
    let mut drawn = None;
    for raw in &data.scene {
        largest = largest.max(raw.data.len());
        let update = foxglove::messages::SceneUpdate::decode(raw.data.as_slice()).unwrap();
        if let Some(e) = update.entities.iter().find(|e| e.id == "obstacle/4") {
            drawn = Some(e.lines[0].points.len());
            assert!(e.metadata[0]
                .value
                .contains(&format!("1000 of {n} vertices")));
        }
    }
    assert_eq!(drawn, Some(1000), "decimated to the display budget");
    // Rings: two stadiums of 98 points round each of 999 drawn segments, ~5 MB.
    assert!(largest < 16 << 20, "largest /scene message {largest} B");
    assert!(
        largest > 1 << 20,
        "the rings message is the largest: {largest} B"
    );
}

#[test]
fn a_cut_log_says_where_it_ends_not_the_parser_internals() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("a.mcap");
    run_to(World::default_world(), &log, 4.0);
    let bytes = std::fs::read(&log).unwrap();
    let chunks = chunks_of(&bytes);
    // Cut in the middle of a chunk's records, as a kill leaves a file.
    let (chunk_at, records) = chunks[chunks.len() / 2].clone();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..(records.start + records.end) / 2]).unwrap();
    let ends = format!("the file ends inside the record at byte {chunk_at}");
    let out = nsbsim(&["check", cut.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(&ends), "{stderr}");
    assert!(stderr.contains("`nsbsim recover` rewrites it"), "{stderr}");
    assert!(
        !stderr.contains("limit") && !stderr.contains("opcode"),
        "{stderr}"
    );
    let fixed = dir.path().join("fixed.mcap");
    let out = nsbsim(&["recover", cut.to_str().unwrap(), fixed.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && stdout.contains(&ends), "{stdout}");
}
