//! `sweep slurm`: `DIR/sweep.sbatch`, a job array whose task `i` of `N` runs
//! `nsbsim sweep run S.toml -o DIR --shard i/N` (the same binary, by absolute
//! path, so it must be on a file system the nodes share), and with `--submit`
//! hands it to `sbatch`. Tasks log to `DIR/slurm/<job>_<task>.out`.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::SweepError;

#[derive(Debug, Clone, PartialEq)]
pub struct SlurmJob {
    pub tasks: usize,
    pub partition: Option<String>,
    pub time: Option<String>,
    /// Cores per task, passed to `sweep run --jobs`.
    pub cpus: usize,
}

fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

fn absolute(p: &Path) -> Result<PathBuf, SweepError> {
    std::path::absolute(p).map_err(|e| SweepError::io(p, e))
}

/// The batch script's text.
pub fn script(exe: &Path, sweep_file: &Path, dir: &Path, name: &str, job: &SlurmJob) -> String {
    let mut s = String::from(
        "#!/bin/bash\n# Written by `nsbsim sweep slurm`: one array task per shard of the sweep.\n",
    );
    s.push_str(&format!("#SBATCH --job-name=nsbsim-{name}\n"));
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
        quote(&exe.display().to_string()),
        quote(&sweep_file.display().to_string()),
        quote(&dir.display().to_string()),
        job.cpus,
        job.tasks
    ));
    s
}

/// Writes `DIR/sweep.sbatch` (and `DIR/slurm/`); returns its path.
pub fn write_script(
    sweep_file: &Path,
    dir: &Path,
    name: &str,
    job: &SlurmJob,
) -> Result<PathBuf, SweepError> {
    let exe = std::env::current_exe()
        .map_err(|e| SweepError::Other(format!("cannot find the nsbsim binary: {e}")))?;
    let dir = absolute(dir)?;
    let logs = dir.join("slurm");
    std::fs::create_dir_all(&logs).map_err(|e| SweepError::io(&logs, e))?;
    let path = dir.join("sweep.sbatch");
    let text = script(&exe, &absolute(sweep_file)?, &dir, name, job);
    std::fs::write(&path, text).map_err(|e| SweepError::io(&path, e))?;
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
        );
        assert!(s.contains("#SBATCH --array=0-3\n"), "{s}");
        assert!(
            s.contains("#SBATCH --partition=short\n#SBATCH --time=00:10:00\n"),
            "{s}"
        );
        assert!(s.contains("#SBATCH --output=/out/slurm/%A_%a.out\n"), "{s}");
        assert!(s.ends_with("exec '/opt/nsbsim' sweep run '/s/gains.toml' -o '/out' --jobs 2 --shard \"$SLURM_ARRAY_TASK_ID/4\"\n"), "{s}");
    }
}
