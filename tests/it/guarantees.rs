//! What nsbsim guarantees whatever it is given: no command writes
//! over a file it reads, no panic on odd flags or a failing stdout, no
//! unbounded read of a special or huge file. README's "Guarantees" table names
//! these tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_nsbsim");
const BASE: &str = include_str!("../fixtures/base.toml");

fn nsbsim(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("nsbsim runs")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A small world in `dir`, and a 0.1 s log of it.
fn world_and_log(dir: &Path) -> (PathBuf, PathBuf) {
    let world = dir.join("w.toml");
    std::fs::write(&world, BASE).unwrap();
    let log = dir.join("l.mcap");
    let o = nsbsim(&["run", s(&world), "-o", s(&log), "--duration", "0.1"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    (world, log)
}

/// `args` exits 2 saying it refuses, and every file in `unchanged` keeps its bytes.
fn refused(args: &[&str], unchanged: &[&Path]) {
    let before: Vec<Vec<u8>> = unchanged
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    let o = nsbsim(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    assert!(
        stderr(&o).contains("refusing to write over an input"),
        "{args:?}: {}",
        stderr(&o)
    );
    for (p, b) in unchanged.iter().zip(before) {
        assert_eq!(
            std::fs::read(p).unwrap(),
            b,
            "{} was changed by {args:?}",
            p.display()
        );
    }
}

#[test]
fn no_command_writes_over_a_file_it_reads() {
    let dir = tempfile::tempdir().unwrap();
    let (world, log) = world_and_log(dir.path());
    let link = dir.path().join("link.toml");
    std::os::unix::fs::symlink(&world, &link).unwrap();
    let hard = dir.path().join("hard.mcap");
    std::fs::hard_link(&log, &hard).unwrap();
    let dotted = dir.path().join(".").join("w.toml");
    refused(&["run", s(&world), "-o", s(&world)], &[&world]);
    refused(&["run", s(&world), "-o", s(&link)], &[&world]);
    refused(&["run", s(&link), "-o", s(&dotted)], &[&world]);
    refused(&["check", s(&log), "--junit", s(&log)], &[&log]);
    refused(&["check", s(&log), "--junit", s(&hard)], &[&log]);
    refused(
        &["check", s(&log), "--world", s(&world), "--junit", s(&world)],
        &[&log, &world],
    );
    refused(&["run", "--replay", s(&log), "-o", s(&log)], &[&log]);
    refused(&["recover", s(&log), s(&hard)], &[&log]);
    // A sweep whose output folder would write over its own sweep file.
    let out = dir.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    let sweep = out.join("plan.json");
    std::fs::write(
        &sweep,
        format!(
            "name = \"g\"\nbase = \"{}\"\n[grid]\n\"simulation.seed\" = [1, 2]\n",
            world.display()
        ),
    )
    .unwrap();
    refused(&["sweep", "run", s(&sweep), "-o", s(&out)], &[&sweep]);
    refused(&["sweep", "slurm", s(&sweep), "-o", s(&out)], &[&sweep]);
    // Different files are fine.
    let junit = dir.path().join("junit.xml");
    let o = nsbsim(&["check", s(&log), "--junit", s(&junit)]);
    assert!(matches!(o.status.code(), Some(0 | 1)), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&junit)
        .unwrap()
        .contains("<testsuite"));
}

#[test]
fn odd_flags_and_a_full_stdout_are_errors_not_panics() {
    let dir = tempfile::tempdir().unwrap();
    let (world, log) = world_and_log(dir.path());
    let out = dir.path().join("o.mcap");
    for bad in ["1e20", "inf", "nan", "0", "-1", "86401"] {
        let flag = format!("--chunk-wall={bad}");
        let o = nsbsim(&["run", s(&world), "-o", s(&out), &flag]);
        assert_eq!(
            o.status.code(),
            Some(2),
            "--chunk-wall {bad}: {}",
            stderr(&o)
        );
        assert!(stderr(&o).contains("--chunk-wall"), "{}", stderr(&o));
    }
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    let to_full = |args: &[&str]| {
        Command::new(BIN)
            .args(args)
            .stdin(Stdio::null())
            .stdout(full())
            .output()
            .unwrap()
    };
    for args in [
        vec!["validate", s(&world)],
        vec!["check", s(&log)],
        vec!["check", s(&log), "--json"],
        vec!["run", s(&world), "-o", s(&out), "--duration", "0.1"],
        vec!["recover", s(&log), s(&out)],
    ] {
        let o = to_full(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("cannot write to stdout: No space left on device"),
            "{args:?}: {}",
            stderr(&o)
        );
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    }
}

#[test]
fn special_and_huge_files_are_refused_without_reading_them() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo");
    let c = std::ffi::CString::new(s(&fifo)).unwrap();
    // SAFETY: a plain mkfifo(3) on a path we own.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let out = dir.path().join("o.mcap");
    for special in ["/dev/zero", s(&fifo), s(dir.path())] {
        for args in [
            vec!["validate", special],
            vec!["run", special, "-o", s(&out)],
            vec!["check", special],
            vec!["report", special, "-o", s(dir.path())],
            vec!["recover", special, s(&out)],
            vec!["run", "--replay", special, "-o", s(&out)],
        ] {
            let start = std::time::Instant::now();
            let o = nsbsim(&args);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
            assert!(
                stderr(&o).contains("not a regular file"),
                "{args:?}: {}",
                stderr(&o)
            );
            assert!(
                start.elapsed().as_secs() < 10,
                "{args:?} took {:?}",
                start.elapsed()
            );
        }
    }
    // A world file over 64 MiB (sparse: no disk used) is refused by its size.
    let huge = dir.path().join("huge.toml");
    std::fs::File::create(&huge)
        .unwrap()
        .set_len(nsbsim::world::MAX_WORLD_BYTES + 1)
        .unwrap();
    let o = nsbsim(&["validate", s(&huge)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("larger than the limit of 67108864 bytes"),
        "{}",
        stderr(&o)
    );
}

/// `nsbsim ARGS` with its address space capped at `bytes` (so a reader that
/// tries to allocate gigabytes aborts instead of taking the machine's memory)
/// and a wall-time limit of 60 s.
fn nsbsim_capped(args: &[&str], bytes: u64) -> Output {
    use std::os::unix::process::CommandExt;
    let mut cmd = Command::new(BIN);
    cmd.args(args).stdin(Stdio::null());
    // SAFETY: setrlimit(2) only, between fork and exec.
    unsafe {
        cmd.pre_exec(move || {
            let cap = libc::rlimit {
                rlim_cur: bytes,
                rlim_max: bytes,
            };
            libc::setrlimit(libc::RLIMIT_AS, &cap);
            let cpu = libc::rlimit {
                rlim_cur: 60,
                rlim_max: 60,
            };
            libc::setrlimit(libc::RLIMIT_CPU, &cpu);
            Ok(())
        });
    }
    cmd.output().expect("nsbsim runs")
}

/// A copy of the log at `good` (its schemas, channels, world and metadata)
/// with `extra` messages `(topic, log time, payload)` added at its end, as
/// the mcap crate writes them (valid CRCs, zstd chunks).
fn with_messages(good: &Path, out: &Path, extra: &[(&str, u64, Vec<u8>)]) {
    let raw = nsbsim::log::raw::read_raw(good).unwrap();
    let file = std::io::BufWriter::new(std::fs::File::create(out).unwrap());
    let mut w = mcap::WriteOptions::new()
        .profile(raw.profile.clone())
        .create(file)
        .unwrap();
    for s in &raw.schemas {
        w.add_schema_with_id(s.id, &s.name, &s.encoding, &s.data)
            .unwrap();
    }
    for c in &raw.channels {
        w.add_channel_with_id(
            c.id,
            c.schema_id,
            &c.topic,
            &c.message_encoding,
            &c.metadata,
        )
        .unwrap();
    }
    for a in &raw.attachments {
        w.attach(&mcap::Attachment {
            log_time: a.log_time,
            create_time: a.create_time,
            name: a.name.clone(),
            media_type: a.media_type.clone(),
            data: a.data.clone().into(),
        })
        .unwrap();
    }
    for m in &raw.metadata {
        w.write_metadata(m).unwrap();
    }
    let mut sequence = 0;
    for (h, d) in &raw.messages {
        w.write_to_known_channel(h, d).unwrap();
        sequence = sequence.max(h.sequence + 1);
    }
    for (topic, log_time, data) in extra {
        let channel = raw.channels.iter().find(|c| c.topic == *topic).unwrap();
        let header = mcap::records::MessageHeader {
            channel_id: channel.id,
            sequence,
            log_time: *log_time,
            publish_time: *log_time,
        };
        w.write_to_known_channel(&header, data).unwrap();
        sequence += 1;
    }
    w.finish().unwrap();
}

/// Every reader of a hostile log exits 2 naming the damage, within a 2 GiB
/// address space (today's readers needed gigabytes and aborted).
fn every_reader_rejects(log: &Path, dir: &Path, says: &[&str]) {
    let out = dir.join("recovered.mcap");
    let report = dir.join("report");
    for args in [
        vec!["check", s(log)],
        vec!["report", s(log), "-o", s(&report)],
        vec!["compare", s(log), "-o", s(&report)],
        vec!["run", "--replay", s(log), "-o", s(&out)],
    ] {
        let o = nsbsim_capped(&args, 2 << 30);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        for want in says {
            assert!(err.contains(want), "{args:?}: {err}");
        }
    }
    // `recover` keeps the rest, leaving the damaged message out.
    let o = nsbsim_capped(&["recover", s(log), s(&out)], 2 << 30);
    assert_eq!(o.status.code(), Some(0), "recover: {}", stderr(&o));
    assert!(stderr(&o).contains(says[0]), "{}", stderr(&o));
    let back = nsbsim::log::read_log(&out).expect("the recovered log reads whole");
    assert!(back.truncated.is_none());
}

#[test]
fn a_small_log_that_decodes_to_gigabytes_is_damage_not_an_abort() {
    let dir = tempfile::tempdir().unwrap();
    let (_, good) = world_and_log(dir.path());
    let agents = nsbsim::log::read_log(&good).unwrap().agents[0].agents.len();
    // One `/agents` message of 10⁸ empty agents (`agents` = field 2, length 0):
    // 200 MB that zstd packs in kilobytes, 12 GB once decoded.
    let log = dir.path().join("bomb.mcap");
    let payload = [0x12u8, 0x00].repeat(100_000_000);
    with_messages(&good, &log, &[("/agents", 50_000_000, payload)]);
    let size = std::fs::metadata(&log).unwrap().len();
    assert!(size < 200_000, "a small file: {size} B");
    let allows = format!("it is 200000000 bytes; the log's world ({agents} agents) allows");
    let name = "the /agents message at log time 0.050 s";
    every_reader_rejects(&log, dir.path(), &[&allows, name, "of its records)"]);
    // Within the size of one message of its world, but not its agents.
    let few = dir.path().join("few.mcap");
    let payload = [0x12u8, 0x00].repeat(30_000);
    with_messages(&good, &few, &[("/agents", 50_000_000, payload)]);
    let allows = format!("it holds 30000 agents; the log's world allows {agents}");
    every_reader_rejects(&few, dir.path(), &[&allows, name]);

    // Many more `/metrics` messages than the world has ticks (0.1 s / 10 ms = 10).
    let flood = dir.path().join("flood.mcap");
    let empty: Vec<_> = (0..1000).map(|k| ("/metrics", k, Vec::new())).collect();
    with_messages(&good, &flood, &empty);
    every_reader_rejects(
        &flood,
        dir.path(),
        &["the log's world allows 12 (10 ticks)"],
    );
}

#[test]
fn an_endless_file_is_read_no_further_than_its_size() {
    // /proc says its files are empty and reads them without end (pagemap: 17 GB).
    let o = nsbsim_capped(&["check", "/proc/self/pagemap"], 1 << 30);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is not an MCAP file"), "{}", stderr(&o));
}

#[test]
fn outputs_replace_a_symlink_and_never_write_over_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let (_, log) = world_and_log(dir.path());
    // A log named like one of the figures, reported into its own folder.
    let named = dir.path().join("trajectories.png");
    std::fs::copy(&log, &named).unwrap();
    refused(&["report", s(&named), "-o", s(dir.path())], &[&named]);
    let compared = dir.path().join("compare_q_tilde.svg");
    std::fs::copy(&log, &compared).unwrap();
    refused(
        &["compare", s(&log), s(&compared), "-o", s(dir.path())],
        &[&compared],
    );
    // Nothing was written before the refusal.
    assert!(!dir.path().join("index.html").exists());
    // A symlink named like an output is replaced; its target is left as it was.
    let precious = dir.path().join("precious.txt");
    std::fs::write(&precious, "keep me").unwrap();
    for (cmd, names) in [
        (
            "report",
            ["index.html", "clearance.png", "trajectories.svg"],
        ),
        (
            "compare",
            [
                "index.html",
                "compare_q_tilde.png",
                "compare_position_error.svg",
            ],
        ),
    ] {
        let out = dir.path().join(format!("{cmd}-out"));
        std::fs::create_dir(&out).unwrap();
        for n in names {
            std::os::unix::fs::symlink(&precious, out.join(n)).unwrap();
        }
        let o = nsbsim(&[cmd, s(&log), "-o", s(&out)]);
        assert_eq!(o.status.code(), Some(0), "{cmd}: {}", stderr(&o));
        assert_eq!(
            std::fs::read_to_string(&precious).unwrap(),
            "keep me",
            "{cmd}"
        );
        for n in names {
            let meta = std::fs::symlink_metadata(out.join(n)).unwrap();
            assert!(
                meta.is_file() && meta.len() > 100,
                "{cmd}: {n} is the output"
            );
        }
        // And no temporary file is left behind.
        let stray: Vec<_> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with('.'))
            .collect();
        assert!(stray.is_empty(), "{cmd}: {stray:?}");
    }
    // `check --junit` through a symlink replaces the link too.
    let junit = dir.path().join("junit.xml");
    std::os::unix::fs::symlink(&precious, &junit).unwrap();
    let o = nsbsim(&["check", s(&log), "--junit", s(&junit)]);
    assert!(matches!(o.status.code(), Some(0 | 1)), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&precious).unwrap(), "keep me");
    assert!(std::fs::read_to_string(&junit)
        .unwrap()
        .contains("<testsuite"));
}

#[test]
fn sweep_collect_never_writes_over_its_sweep_file_or_base_world() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let world = out.join("index.html");
    std::fs::write(&world, BASE.replace("duration = ", "duration = 0.05 #")).unwrap();
    let sweep = out.join("results.csv");
    std::fs::write(
        &sweep,
        "name = \"g\"\nbase = \"index.html\"\n[grid]\n\"simulation.seed\" = [1, 2]\n",
    )
    .unwrap();
    let o = nsbsim(&["sweep", "run", s(&sweep), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    refused(&["sweep", "collect", s(&out)], &[&sweep, &world]);
}

#[test]
fn help_and_version_to_a_full_stdout_exit_2() {
    for flag in ["--help", "--version", "-h", "-V"] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let o = Command::new(BIN)
            .arg(flag)
            .stdin(Stdio::null())
            .stdout(full)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{flag}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("error: cannot write to stdout: No space left on device"),
            "{flag}: {}",
            stderr(&o)
        );
    }
    let o = nsbsim(&["--version"]);
    assert_eq!(o.status.code(), Some(0));
}

#[test]
fn a_junit_fifo_is_refused_without_blocking() {
    let dir = tempfile::tempdir().unwrap();
    let (_, log) = world_and_log(dir.path());
    let fifo = dir.path().join("junit.xml");
    let c = std::ffi::CString::new(s(&fifo)).unwrap();
    // SAFETY: a plain mkfifo(3) on a path we own.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let start = std::time::Instant::now();
    let mut child = Command::new(BIN)
        .args(["check", s(&log), "--junit", s(&fifo)])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed().as_secs() > 20 {
            child.kill().unwrap();
            panic!("check --junit FIFO blocked");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("is a FIFO, not a regular file"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn recover_of_a_file_without_a_world_says_there_is_nothing_to_recover() {
    let dir = tempfile::tempdir().unwrap();
    let magic = dir.path().join("magic.mcap");
    std::fs::write(&magic, b"\x89MCAP0\r\n").unwrap();
    let out = dir.path().join("out.mcap");
    let o = nsbsim(&["recover", s(&magic), s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("magic.mcap: nothing to recover: it holds no world"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
    assert!(
        std::fs::read_dir(dir.path()).unwrap().count() == 1,
        "nothing written"
    );
}
