//! `sweep slurm`: `DIR/sweep.sbatch`, a job array whose task `i` of `N` runs
//! `nsbsim sweep run S.toml -o DIR --shard i/N` (the same binary, by absolute
//! path, so it must be on a file system the nodes share), and with `--submit`
//! hands it to `sbatch`. Tasks log to `DIR/slurm/<job>_<task>.out`.
//!
//! The script is run by a shell on the cluster, so nothing from the user
//! reaches it unchecked: every value is refused if it holds a control
//! character (a newline would end a line and start a command), the
//! `#SBATCH` values (read by sbatch, unquoted) are kept to the characters
//! they need, and every path in the command line is single-quoted.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::SweepError;

/// The job array `sweep slurm` writes: its size and what it asks of Slurm.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmJob {
    /// Array tasks, one shard each.
    pub tasks: usize,
    /// `--partition`, when given.
    pub partition: Option<String>,
    /// `--time` per task, when given.
    pub time: Option<String>,
    /// Cores per task, passed to `sweep run --jobs`.
    pub cpus: usize,
}

/// `s` as one shell word: single quotes, each `'` written as `'\''`.
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// Refuses a value holding a control character (newline, carriage return, NUL, escape…).
fn no_control(what: &str, value: &str) -> Result<(), SweepError> {
    match value.chars().find(|c| c.is_control()) {
        Some(c) => Err(SweepError::Other(format!(
            "{what} {value:?} holds the control character {c:?}; it would reach the batch script's shell: refusing"
        ))),
        None => Ok(()),
    }
}

/// A partition list as sbatch takes it: names of letters, digits, `_`, `-`, `.`, comma-separated.
fn check_partition(p: &str) -> Result<(), SweepError> {
    no_control("--partition", p)?;
    let name_ok = |n: &str| {
        !n.is_empty()
            && n.chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
    };
    if p.split(',').all(name_ok) {
        Ok(())
    } else {
        Err(SweepError::Other(format!(
            "--partition {p:?}: expected a partition name (letters, digits, `_`, `-`, `.`), or several separated by commas"
        )))
    }
}

/// A time limit in one of sbatch's forms: `M`, `M:S`, `H:M:S`, `D-H`, `D-H:M`,
/// `D-H:M:S` (whole numbers), or `infinite`/`unlimited`.
fn check_time(t: &str) -> Result<(), SweepError> {
    no_control("--time", t)?;
    let number = |s: &str| !s.is_empty() && s.len() <= 9 && s.chars().all(|c| c.is_ascii_digit());
    let ok = match t.split_once('-') {
        _ if t.eq_ignore_ascii_case("infinite") || t.eq_ignore_ascii_case("unlimited") => true,
        Some((days, rest)) => {
            let parts: Vec<&str> = rest.split(':').collect();
            number(days) && parts.len() <= 3 && parts.iter().all(|p| number(p))
        }
        None => {
            let parts: Vec<&str> = t.split(':').collect();
            parts.len() <= 3 && parts.iter().all(|p| number(p))
        }
    };
    if ok {
        Ok(())
    } else {
        Err(SweepError::Other(format!(
            "--time {t:?}: expected a time limit as sbatch takes it: minutes, M:S, H:M:S, D-H, D-H:M or D-H:M:S (e.g. 00:30:00)"
        )))
    }
}

/// A path written into the script: no control characters; `sbatch_line` also
/// keeps out what sbatch's unquoted `#SBATCH --output=` cannot carry.
fn check_path(what: &str, p: &Path, sbatch_line: bool) -> Result<(), SweepError> {
    let Some(text) = p.to_str() else {
        return Err(SweepError::Other(format!(
            "{what} {}: the path is not UTF-8; the batch script cannot name it",
            p.display()
        )));
    };
    no_control(what, text)?;
    if sbatch_line {
        if let Some(c) = text
            .chars()
            .find(|c| c.is_whitespace() || matches!(c, '"' | '\'' | '\\' | '%'))
        {
            return Err(SweepError::Other(format!(
                "{what} {text:?} holds {c:?}, which sbatch's `#SBATCH --output=` line cannot carry (it is read unquoted, `%` is a pattern); use a folder without it"
            )));
        }
    }
    Ok(())
}

impl SlurmJob {
    /// Every option that reaches the script, checked (see the module doc).
    pub fn check(&self) -> Result<(), SweepError> {
        if let Some(p) = &self.partition {
            check_partition(p)?;
        }
        if let Some(t) = &self.time {
            check_time(t)?;
        }
        Ok(())
    }
}

/// The job's name for `#SBATCH --job-name`: the sweep's name with every
/// character but letters, digits, `_`, `-` and `.` written as `_`.
fn job_name(name: &str) -> String {
    let safe: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("nsbsim-{safe}")
}

fn absolute(p: &Path) -> Result<PathBuf, SweepError> {
    std::path::absolute(p).map_err(|e| SweepError::io(p, e))
}

/// The batch script's text, or why a value cannot be written into it.
pub(crate) fn script(
    exe: &Path,
    sweep_file: &Path,
    dir: &Path,
    name: &str,
    job: &SlurmJob,
) -> Result<String, SweepError> {
    job.check()?;
    no_control("the sweep's name", name)?;
    check_path("the nsbsim binary", exe, false)?;
    check_path("the sweep file", sweep_file, false)?;
    check_path("-o", dir, true)?;
    let word = |p: &Path| quote(&p.display().to_string());
    let mut s = String::from(
        "#!/bin/bash\n# Written by `nsbsim sweep slurm`: one array task per shard of the sweep.\n",
    );
    s.push_str(&format!("#SBATCH --job-name={}\n", job_name(name)));
    s.push_str(&format!("#SBATCH --array=0-{}\n", job.tasks - 1));
    s.push_str(&format!("#SBATCH --cpus-per-task={}\n", job.cpus));
    s.push_str(&format!(
        "#SBATCH --output={}/slurm/%A_%a.out\n",
        dir.display()
    ));
    if let Some(p) = &job.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    if let Some(t) = &job.time {
        s.push_str(&format!("#SBATCH --time={t}\n"));
    }
    s.push_str("set -euo pipefail\n");
    s.push_str(&format!(
        "exec {} sweep run {} -o {} --jobs {} --shard \"$SLURM_ARRAY_TASK_ID/{}\"\n",
        word(exe),
        word(sweep_file),
        word(dir),
        job.cpus,
        job.tasks
    ));
    Ok(s)
}

/// The batch script for the sweep file `sweep_file` writing into `dir`, by
/// absolute paths and with this binary, or why a value cannot be written into
/// it (checked before anything is written).
pub fn script_for(
    sweep_file: &Path,
    dir: &Path,
    name: &str,
    job: &SlurmJob,
) -> Result<String, SweepError> {
    let exe = std::env::current_exe()
        .map_err(|e| SweepError::Other(format!("cannot find the nsbsim binary: {e}")))?;
    script(&exe, &absolute(sweep_file)?, &absolute(dir)?, name, job)
}

/// Writes `text` as `DIR/sweep.sbatch` (and makes `DIR/slurm/`); returns its path.
pub fn write_script(dir: &Path, text: &str) -> Result<PathBuf, SweepError> {
    let dir = absolute(dir)?;
    let logs = dir.join("slurm");
    std::fs::create_dir_all(&logs).map_err(|e| SweepError::io(&logs, e))?;
    let path = dir.join("sweep.sbatch");
    // Whole or not at all: `--submit` must never hand sbatch a truncated script.
    crate::output::write_bytes(&path, &[], text.as_bytes())?;
    Ok(path)
}

/// `sbatch --parsable [--wait] SCRIPT`: the job id.
pub fn submit(script: &Path, wait: bool) -> Result<String, SweepError> {
    let mut cmd = Command::new("sbatch");
    cmd.arg("--parsable");
    if wait {
        cmd.arg("--wait");
    }
    let out = cmd
        .arg(script)
        .output()
        .map_err(|e| SweepError::Other(format!("cannot run sbatch (is Slurm installed?): {e}")))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    let id = stdout
        .lines()
        .next()
        .unwrap_or("")
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_string();
    if id.is_empty() || (!out.status.success() && !wait) {
        return Err(SweepError::Other(format!(
            "sbatch {} failed ({}): {}",
            script.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    if !out.status.success() {
        return Err(SweepError::Other(format!(
            "job {id}: a task failed ({}); see its output in the slurm/ folder: {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    Ok(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_script_is_an_array_of_shards() {
        let job = SlurmJob {
            tasks: 4,
            partition: Some("short".into()),
            time: Some("00:10:00".into()),
            cpus: 2,
        };
        let s = script(
            Path::new("/opt/nsbsim"),
            Path::new("/s/gains.toml"),
            Path::new("/out"),
            "gains",
            &job,
        )
        .unwrap();
        assert!(s.contains("#SBATCH --array=0-3\n"), "{s}");
        assert!(
            s.contains("#SBATCH --partition=short\n#SBATCH --time=00:10:00\n"),
            "{s}"
        );
        assert!(s.contains("#SBATCH --output=/out/slurm/%A_%a.out\n"), "{s}");
        assert!(s.ends_with("exec '/opt/nsbsim' sweep run '/s/gains.toml' -o '/out' --jobs 2 --shard \"$SLURM_ARRAY_TASK_ID/4\"\n"), "{s}");
    }

    #[test]
    fn times_and_partitions_take_sbatch_forms_only() {
        for t in [
            "30",
            "30:00",
            "01:30:00",
            "2-12",
            "2-12:30",
            "2-12:30:00",
            "infinite",
            "UNLIMITED",
        ] {
            assert!(check_time(t).is_ok(), "{t}");
        }
        for t in [
            "", "1:2:3:4", "1-", "-5", "5m", "5 ", "$(id)", "`id`", "5;id", "5\nid",
        ] {
            assert!(check_time(t).is_err(), "{t:?}");
        }
        for p in ["debug", "short,long-2", "gpu.a100_x"] {
            assert!(check_partition(p).is_ok(), "{p}");
        }
        for p in ["", "a,", "a b", "a'b", "a\"b", "$(id)", "a\nb", "a;b"] {
            assert!(check_partition(p).is_err(), "{p:?}");
        }
        assert_eq!(job_name("x y/$(z)"), "nsbsim-x_y___z_");
    }
}
