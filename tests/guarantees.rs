//! What nsbsim guarantees whatever it is given (issue 15): no command writes
//! over a file it reads, no panic on odd flags or a failing stdout, no
//! unbounded read of a special or huge file. README's "Guarantees" table names
//! these tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_nsbsim");
const BASE: &str = include_str!("fixtures/base.toml");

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
