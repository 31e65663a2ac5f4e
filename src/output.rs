//! Every file a command writes (a figure, a page, a table, a JUnit file)
//! goes through `write_output`: it is never one of the command's inputs,
//! it is written whole or not at all (a temporary file in the same folder,
//! renamed over the final name, so a full disk or a crash leaves no
//! truncated PNG under it), and a symlink at its name is replaced, never
//! written through (the file it points to is left as it was).

use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// Why an output was not written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The output is one of the command's inputs (the same file, or the symlink it was read through).
    #[error("{path} is {what} {input}: refusing to write over an input; choose another output")]
    IsInput {
        /// The output as given.
        path: PathBuf,
        /// What the input is to the user (`the log`).
        what: String,
        /// The input as given.
        input: PathBuf,
    },
    /// Something other than a file or a symlink is at the output's name.
    #[error("{path} is {kind}, not a regular file: refusing to replace it; choose another output")]
    NotRegular {
        /// The output as given.
        path: PathBuf,
        /// What is there (`a folder`, `a FIFO`).
        kind: &'static str,
    },
    /// Writing or renaming failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The output as given.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
}

/// One file a command reads, and what it is to the user (`the log`).
#[derive(Debug, Clone, Copy)]
pub struct Input<'a> {
    /// What the file is to the user, as an error names it (`the log`).
    pub what: &'a str,
    /// The file as given.
    pub path: &'a Path,
}

/// Device and inode of what `path` names (the link itself when `follow` is false).
fn identity(path: &Path, follow: bool) -> Option<(u64, u64)> {
    let meta = if follow {
        std::fs::metadata(path)
    } else {
        std::fs::symlink_metadata(path)
    };
    meta.ok().map(|m| (m.dev(), m.ino()))
}

/// The input that `path` names, if any: the same file (or hard link), or
/// the very symlink an input was read through (replacing it would change
/// what the input's path names). A symlink at `path` to an input is not
/// the input: it is replaced, and the input stays as it was.
pub(crate) fn input_at<'a>(path: &Path, inputs: &[Input<'a>]) -> Option<Input<'a>> {
    let here = identity(path, false)?;
    inputs.iter().copied().find(|input| {
        identity(input.path, true) == Some(here) || identity(input.path, false) == Some(here)
    })
}

/// Whether `path` may be written as an output: it is none of `inputs`, and
/// nothing but a regular file or a symlink is there (a FIFO or a device is
/// not a file to replace, and opening a FIFO would block). What
/// `write_output` checks first; a command checks every output with it
/// before it writes any.
pub fn check_output(path: &Path, inputs: &[Input<'_>]) -> Result<(), OutputError> {
    if let Some(input) = input_at(path, inputs) {
        return Err(OutputError::IsInput {
            path: path.into(),
            what: input.what.into(),
            input: input.path.into(),
        });
    }
    if let Ok(meta) = std::fs::symlink_metadata(path) {
        if let Some(kind) = crate::world::not_regular(&meta).filter(|_| !meta.is_symlink()) {
            return Err(OutputError::NotRegular {
                path: path.into(),
                kind,
            });
        }
    }
    Ok(())
}

/// Writes `path` whole, or not at all: `fill` writes the content to the
/// temporary path it is given (named like `path`, with its extension, in
/// the same folder), which then replaces `path` (a symlink there included)
/// in one rename. Refuses what [`check_output`] refuses.
pub(crate) fn write_output<E: From<OutputError>>(
    path: &Path,
    inputs: &[Input<'_>],
    fill: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    check_output(path, inputs)?;
    let io = |source: std::io::Error| OutputError::Io {
        path: path.into(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map_or("out".into(), |n| n.to_string_lossy());
    // The same extension: what `fill` writes may be chosen by it (plotters).
    let suffix = path
        .extension()
        .map_or(String::new(), |e| format!(".{}", e.to_string_lossy()));
    // As a plain create would make it (0666 less the umask), not tempfile's 0600.
    let mode = std::os::unix::fs::PermissionsExt::from_mode(0o666);
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(&suffix)
        .permissions(mode)
        .tempfile_in(dir)
        .map_err(io)?;
    fill(tmp.path())?;
    tmp.as_file().sync_all().map_err(io)?;
    tmp.persist(path).map_err(|e| io(e.error))?;
    Ok(())
}

/// `write_output` of bytes.
pub fn write_bytes(path: &Path, inputs: &[Input<'_>], bytes: &[u8]) -> Result<(), OutputError> {
    write_output(path, inputs, |tmp| {
        std::fs::write(tmp, bytes).map_err(|source| OutputError::Io {
            path: path.into(),
            source,
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_output_replaces_a_symlink_and_never_writes_through_it() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("target.txt");
        std::fs::write(&target, "precious").unwrap();
        let link = dir.path().join("index.html");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        write_bytes(&link, &[], b"page").unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "precious");
        assert!(!std::fs::symlink_metadata(&link).unwrap().is_symlink());
        assert_eq!(std::fs::read_to_string(&link).unwrap(), "page");
        // Nothing but the two files: the temporary one was renamed.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[test]
    fn an_input_is_never_an_output_by_name_hard_link_or_its_own_symlink() {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("trajectories.png");
        std::fs::write(&log, "log").unwrap();
        let hard = dir.path().join("hard.png");
        std::fs::hard_link(&log, &hard).unwrap();
        let via = dir.path().join("via.mcap");
        std::os::unix::fs::symlink(&log, &via).unwrap();
        let inputs = [Input {
            what: "the log",
            path: &via,
        }];
        for out in [&log, &hard, &via] {
            let e = write_bytes(out, &inputs, b"png").unwrap_err();
            assert!(
                e.to_string().contains("refusing to write over an input"),
                "{e}"
            );
        }
        assert_eq!(std::fs::read_to_string(&log).unwrap(), "log");
    }

    #[test]
    fn a_fifo_is_refused_and_left_alone() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("junit.xml");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
        let e = write_bytes(&fifo, &[], b"<xml/>").unwrap_err();
        assert!(
            e.to_string().contains("is a FIFO, not a regular file"),
            "{e}"
        );
        assert!(std::os::unix::fs::FileTypeExt::is_fifo(
            &std::fs::symlink_metadata(&fifo).unwrap().file_type()
        ));
    }

    #[test]
    fn a_failed_fill_leaves_neither_a_partial_file_nor_the_old_one_changed() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("results.csv");
        std::fs::write(&out, "old").unwrap();
        let r: Result<(), OutputError> = write_output(&out, &[], |tmp| {
            std::fs::write(tmp, "half").unwrap();
            Err(OutputError::Io {
                path: tmp.into(),
                source: std::io::Error::other("disk full"),
            })
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
