//! `sweep collect DIR`: `DIR/results.csv` (one row per finished run with a
//! valid record, in plan order) and `DIR/index.html` with its figures, and the
//! runs still missing or whose record is not valid (with what is wrong).
//!
//! Columns: `index,id`, every swept key, `status,exit_code`, every figure of
//! merit of `[outputs] metrics` but the wall time, `error`, then `wall_time`
//! last (when asked for): every byte before that column is the same wherever
//! and however the runs were done. Numbers are written in Rust's shortest
//! round-trip form; an empty cell is a value not measured.

use std::path::{Path, PathBuf};

use super::figures;
use super::metric::Metric;
use super::records::{read_record, RecordState};
use super::run::{read_plan_file, PlanRecord, RunRecord};
use super::SweepError;
use crate::output::{check_output, write_bytes, Input, OutputError};
use crate::report::html::escape;

/// What `collect` found.
#[derive(Debug, Clone, PartialEq)]
pub struct Collected {
    /// The plan the folder was written for (`plan.json`).
    pub plan: PlanRecord,
    /// Records in plan order.
    pub records: Vec<(usize, RunRecord)>,
    /// `(index, id)` of runs without a record.
    pub missing: Vec<(usize, String)>,
    /// `(index, id, what is wrong)` of runs whose record is not valid (not in the table).
    pub invalid: Vec<(usize, String, String)>,
    /// The table written, `DIR/results.csv`.
    pub csv: PathBuf,
    /// The page written, `DIR/index.html`.
    pub html: PathBuf,
}

pub(crate) fn read_plan(dir: &Path) -> Result<PlanRecord, SweepError> {
    let path = dir.join("plan.json");
    read_plan_file(&path)?.ok_or_else(|| {
        SweepError::Other(format!(
            "{}: no such file; is {} a sweep's output folder (`nsbsim sweep run S.toml -o DIR`)?",
            path.display(),
            dir.display()
        ))
    })
}

/// Reads every record there is and writes the table and the figures.
pub fn collect(dir: &Path) -> Result<Collected, SweepError> {
    let plan = read_plan(dir)?;
    let mut records = Vec::new();
    let mut missing = Vec::new();
    let mut invalid = Vec::new();
    for run in &plan.runs {
        match read_record(dir, &plan.metrics, run) {
            RecordState::Valid(r) => records.push((run.index, r)),
            RecordState::Missing => missing.push((run.index, run.id.clone())),
            RecordState::Invalid(why) => invalid.push((run.index, run.id.clone(), why)),
        }
    }
    let (csv, html) = (dir.join("results.csv"), dir.join("index.html"));
    let read = read_files(dir, &plan);
    let inputs = read
        .iter()
        .map(|(what, path)| Input { what, path })
        .collect::<Vec<_>>();
    // Both checked before either is written.
    let refused = |e: OutputError| SweepError::Other(e.to_string());
    check_output(&csv, &inputs)
        .and_then(|()| check_output(&html, &inputs))
        .map_err(refused)?;
    write_bytes(&csv, &inputs, table(&plan, &records).as_bytes()).map_err(refused)?;
    let figs = figures::draw(&plan, &records, dir)?;
    write_bytes(
        &html,
        &inputs,
        page(&plan, &records, &missing, &invalid, &figs).as_bytes(),
    )
    .map_err(refused)?;
    Ok(Collected {
        plan,
        records,
        missing,
        invalid,
        csv,
        html,
    })
}

/// The files `collect` reads or was planned from, which it must not write
/// over: the plan, the sweep file and its base world (when still there).
fn read_files(dir: &Path, plan: &PlanRecord) -> Vec<(&'static str, PathBuf)> {
    let sweep = PathBuf::from(&plan.sweep_file);
    let base = super::SweepFile::load(&sweep)
        .ok()
        .map(|s| ("the base world", s.base));
    let mut out = vec![
        ("the plan", dir.join("plan.json")),
        ("the sweep file", sweep),
    ];
    out.extend(base);
    out
}

fn number(m: Metric, v: Option<f64>) -> String {
    match (m, v) {
        (_, None) => String::new(),
        (Metric::ChecksPassed, Some(x)) => (x == 1.0).to_string(),
        (_, Some(x)) => format!("{x}"),
    }
}

/// The CSV text.
pub(crate) fn table(plan: &PlanRecord, records: &[(usize, RunRecord)]) -> String {
    let measured: Vec<Metric> = plan
        .metrics
        .iter()
        .copied()
        .filter(|m| *m != Metric::WallTime)
        .collect();
    let wall = plan.metrics.contains(&Metric::WallTime);
    let mut header = vec!["index".to_string(), "id".to_string()];
    header.extend(plan.keys.iter().cloned());
    header.extend(["status".into(), "exit_code".into()]);
    header.extend(measured.iter().map(|m| m.name().to_string()));
    header.push("error".into());
    if wall {
        header.push("wall_time".into());
    }
    // The csv crate quotes a cell only where RFC 4180 needs it (a comma, a
    // quote or a line break): an error message may hold any of them.
    let mut out = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    let write = |out: &mut csv::Writer<Vec<u8>>, row: &[String]| {
        out.write_record(row)
            .expect("writing to memory cannot fail");
    };
    write(&mut out, &header);
    for (index, r) in records {
        let mut row = vec![index.to_string(), r.id.clone()];
        row.extend(plan.runs[*index].params.iter().cloned());
        row.extend([r.status.name().to_string(), r.exit_code.to_string()]);
        row.extend(
            measured
                .iter()
                .map(|m| number(*m, r.metrics.get(m.name()).copied().flatten())),
        );
        row.push(r.error.clone().unwrap_or_default());
        if wall {
            row.push(format!("{:.3}", r.wall_time));
        }
        write(&mut out, &row);
    }
    let bytes = out.into_inner().expect("writing to memory cannot fail");
    String::from_utf8(bytes).expect("every cell is UTF-8")
}

fn page(
    plan: &PlanRecord,
    records: &[(usize, RunRecord)],
    missing: &[(usize, String)],
    invalid: &[(usize, String, String)],
    figs: &[PathBuf],
) -> String {
    let mut h = String::new();
    h.push_str(&format!(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>sweep {0}</title>\n<style>body{{font-family:sans-serif;margin:2em}}img{{max-width:48%;margin:0.5%}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 6px}}</style></head><body>\n<h1>sweep {0}</h1>\n",
        escape(&plan.name)
    ));
    let not_ok = records.iter().filter(|(_, r)| r.exit_code != 0).count();
    h.push_str(&format!(
        "<p>From <code>{}</code>: {} runs planned, {} finished ({} not ok), {} missing, {} with an invalid record. Table: <a href=\"results.csv\">results.csv</a>.</p>\n",
        escape(&plan.sweep_file),
        plan.runs.len(),
        records.len(),
        not_ok,
        missing.len(),
        invalid.len()
    ));
    if !invalid.is_empty() {
        h.push_str("<h2>Invalid records (run again by <code>sweep run</code>)</h2>\n<table><tr><th>index</th><th>id</th><th>what is wrong</th></tr>\n");
        for (i, id, why) in invalid {
            h.push_str(&format!(
                "<tr><td>{i}</td><td><code>{}</code></td><td>{}</td></tr>\n",
                escape(id),
                escape(why)
            ));
        }
        h.push_str("</table>\n");
    }
    if !missing.is_empty() {
        h.push_str("<h2>Missing runs</h2>\n<p>");
        let list: Vec<String> = missing
            .iter()
            .map(|(i, id)| format!("{i} <code>{}</code>", escape(id)))
            .collect();
        h.push_str(&list.join(", "));
        h.push_str("</p>\n");
    }
    let failed: Vec<&(usize, RunRecord)> =
        records.iter().filter(|(_, r)| r.exit_code != 0).collect();
    if !failed.is_empty() {
        h.push_str("<h2>Runs not ok</h2>\n<table><tr><th>index</th><th>id</th><th>status</th><th>error</th></tr>\n");
        for (i, r) in failed {
            h.push_str(&format!(
                "<tr><td>{i}</td><td><code>{}</code></td><td>{}</td><td>{}</td></tr>\n",
                r.id,
                r.status.name(),
                escape(r.error.as_deref().unwrap_or(""))
            ));
        }
        h.push_str("</table>\n");
    }
    h.push_str("<h2>Figures</h2>\n");
    for f in figs {
        let rel = f
            .strip_prefix(f.parent().and_then(Path::parent).unwrap_or(Path::new("")))
            .unwrap_or(f);
        h.push_str(&format!(
            "<img src=\"{}\">\n",
            escape(&rel.display().to_string())
        ));
    }
    h.push_str("</body></html>\n");
    h
}
