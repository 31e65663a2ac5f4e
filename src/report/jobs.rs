//! Figures to draw, drawn in parallel, and the files of a report's directory.

use std::path::{Path, PathBuf};

use super::figures::{self, LineChart, PlaneFigure};
use super::table::Table;
use super::{FigureFile, ReportError, ReportFiles, CHART_SIZE};
use crate::output::{check_output, write_bytes, write_output, Input};

/// A figure to draw, with its file stem.
pub(crate) enum Job {
    Line(String, LineChart),
    Plane(String, PlaneFigure, (u32, u32)),
}

impl Job {
    pub(crate) fn name(&self) -> &str {
        match self {
            Job::Line(n, _) | Job::Plane(n, _, _) => n,
        }
    }

    pub(crate) fn title(&self) -> &str {
        match self {
            Job::Line(_, c) => &c.title,
            Job::Plane(_, p, _) => &p.title,
        }
    }

    pub(crate) fn size(&self) -> (u32, u32) {
        match self {
            Job::Line(..) => CHART_SIZE,
            Job::Plane(_, _, size) => *size,
        }
    }

    /// The figure's two files in `dir`.
    fn files(&self, dir: &Path) -> [PathBuf; 2] {
        ["png", "svg"].map(|ext| dir.join(format!("{}.{ext}", self.name())))
    }

    /// Draws both files, each whole or not at all (see [`write_output`]).
    pub(crate) fn draw(&self, dir: &Path, inputs: &[Input]) -> Result<FigureFile, ReportError> {
        let [png, svg] = self.files(dir);
        write_output(&png, inputs, |png_tmp| {
            write_output(&svg, inputs, |svg_tmp| {
                match self {
                    Job::Line(_, c) => figures::draw_line_chart(c, png_tmp, svg_tmp, self.size())?,
                    Job::Plane(_, p, size) => figures::draw_plane(p, png_tmp, svg_tmp, *size)?,
                }
                Ok::<(), ReportError>(())
            })
        })?;
        Ok(FigureFile {
            name: self.name().to_string(),
            title: self.title().to_string(),
            png,
            svg,
            size: self.size(),
        })
    }
}

/// Every file the jobs and the page would write in `dir`, checked against the
/// inputs before anything is drawn: a log named like a figure is refused
/// whole, not after half the report is written.
fn refuse_inputs(jobs: &[Job], dir: &Path, inputs: &[Input]) -> Result<(), ReportError> {
    let page = dir.join(INDEX);
    let files = jobs.iter().flat_map(|j| j.files(dir)).chain([page]);
    for path in files {
        check_output(&path, inputs)?;
    }
    Ok(())
}

/// Draws every job, on as many threads as there are cores (at most 4), keeping the order.
pub(crate) fn draw_all(
    jobs: &[Job],
    dir: &Path,
    inputs: &[Input],
) -> Result<Vec<FigureFile>, ReportError> {
    refuse_inputs(jobs, dir, inputs)?;
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 4)
        .min(jobs.len().max(1));
    let mut slots: Vec<Option<Result<FigureFile, ReportError>>> =
        (0..jobs.len()).map(|_| None).collect();
    if threads <= 1 {
        for (slot, job) in slots.iter_mut().zip(jobs) {
            *slot = Some(job.draw(dir, inputs));
        }
    } else {
        let next = std::sync::atomic::AtomicUsize::new(0);
        let results = std::sync::Mutex::new(&mut slots);
        std::thread::scope(|s| {
            for _ in 0..threads {
                s.spawn(|| loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(job) = jobs.get(i) else { break };
                    let r = job.draw(dir, inputs);
                    results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(r);
                });
            }
        });
    }
    slots
        .into_iter()
        .map(|r| r.expect("every job ran"))
        .collect()
}

fn create_dir(dir: &Path) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Write {
        path: dir.into(),
        source,
    })
}

/// A report or a comparison written into `dir`: the figures of `jobs`
/// drawn, then the page `page(figures, warnings)` as its index.
pub(crate) fn write_pages(
    dir: &Path,
    jobs: &[Job],
    inputs: &[Input],
    warnings: Vec<String>,
    table: Option<Table>,
    page: impl FnOnce(&[FigureFile], &[String]) -> String,
) -> Result<ReportFiles, ReportError> {
    create_dir(dir)?;
    let figures = draw_all(jobs, dir, inputs)?;
    let index = write_index(dir, page(&figures, &warnings), inputs)?;
    Ok(ReportFiles {
        dir: dir.into(),
        index,
        figures,
        warnings,
        table,
    })
}

/// The page of a report or a comparison.
const INDEX: &str = "index.html";

fn write_index(dir: &Path, page: String, inputs: &[Input]) -> Result<PathBuf, ReportError> {
    let index = dir.join(INDEX);
    write_bytes(&index, inputs, page.as_bytes())?;
    Ok(index)
}
