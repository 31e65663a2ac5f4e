//! No command writes over a file it reads: every output path is compared with
//! every input, by canonical path and by device and inode (so a symlink or a
//! hard link to an input is the input), before anything is written.

use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

use super::CliError;

/// One file a command reads, and what it is to the user (`the world file`).
pub(super) struct Input<'a> {
    pub what: &'a str,
    pub path: &'a Path,
}

/// Whether `a` and `b` are the same file. A path that does not exist is no
/// file yet: it is the same as another only if both resolve to one place.
pub(super) fn same_file(a: &Path, b: &Path) -> bool {
    if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) {
        if ma.dev() == mb.dev() && ma.ino() == mb.ino() {
            return true;
        }
    }
    match (canonical(a), canonical(b)) {
        (Some(ca), Some(cb)) => ca == cb,
        _ => false,
    }
}

/// The path with every symlink and `..` resolved, also for a file that does
/// not exist yet (its folder is resolved, its name kept).
fn canonical(p: &Path) -> Option<PathBuf> {
    if let Ok(c) = p.canonicalize() {
        return Some(c);
    }
    let name = p.file_name()?;
    let parent = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.canonicalize().ok()?,
        _ => std::env::current_dir().ok()?,
    };
    Some(parent.join(name))
}

/// Exit 2 when the output `flag PATH` is one of the inputs.
pub(super) fn refuse_overwrite(
    flag: &str,
    output: &Path,
    inputs: &[Input<'_>],
) -> Result<(), CliError> {
    for input in inputs {
        if same_file(output, input.path) {
            return Err(CliError::Input(format!(
                "{flag}{} is {} {} (the same file): refusing to write over an input; choose another output",
                output.display(),
                input.what,
                input.path.display()
            )));
        }
    }
    Ok(())
}

/// Exit 2 when an input lies in a folder the command writes into.
pub(super) fn refuse_inside(flag: &str, dir: &Path, inputs: &[Input<'_>]) -> Result<(), CliError> {
    for input in inputs {
        let parent = match input.path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        if same_file(parent, dir) {
            return Err(CliError::Input(format!(
                "{flag}{} holds {} {}, which this command would write over: refusing; choose another output folder",
                dir.display(),
                input.what,
                input.path.display()
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_symlink_and_a_hard_link_are_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.toml");
        std::fs::write(&a, "x").unwrap();
        let link = dir.path().join("link.toml");
        std::os::unix::fs::symlink(&a, &link).unwrap();
        let hard = dir.path().join("hard.toml");
        std::fs::hard_link(&a, &hard).unwrap();
        assert!(same_file(&a, &link));
        assert!(same_file(&a, &hard));
        assert!(!same_file(&a, &dir.path().join("new.mcap")));
        let input = [Input {
            what: "the world file",
            path: &a,
        }];
        assert!(refuse_overwrite("-o ", &link, &input).is_err());
        assert!(refuse_overwrite("-o ", &dir.path().join("b.mcap"), &input).is_ok());
    }
}
