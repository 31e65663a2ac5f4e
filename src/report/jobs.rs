//! Figures to draw, drawn in parallel, and the files of a report's directory.

use std::path::{Path, PathBuf};

use super::figures::{self, FigureError, LineChart, PlaneFigure};
use super::{FigureFile, ReportError, CHART_SIZE};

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

    pub(crate) fn draw(&self, dir: &Path) -> Result<FigureFile, FigureError> {
        let png = dir.join(format!("{}.png", self.name()));
        let svg = dir.join(format!("{}.svg", self.name()));
        match self {
            Job::Line(_, c) => figures::draw_line_chart(c, &png, &svg, self.size())?,
            Job::Plane(_, p, size) => figures::draw_plane(p, &png, &svg, *size)?,
        }
        Ok(FigureFile {
            name: self.name().to_string(),
            title: self.title().to_string(),
            png,
            svg,
            size: self.size(),
        })
    }
}

/// Draws every job, on as many threads as there are cores (at most 4), keeping the order.
pub(crate) fn draw_all(jobs: &[Job], dir: &Path) -> Result<Vec<FigureFile>, ReportError> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 4)
        .min(jobs.len().max(1));
    let mut slots: Vec<Option<Result<FigureFile, FigureError>>> =
        (0..jobs.len()).map(|_| None).collect();
    if threads <= 1 {
        for (slot, job) in slots.iter_mut().zip(jobs) {
            *slot = Some(job.draw(dir));
        }
    } else {
        let next = std::sync::atomic::AtomicUsize::new(0);
        let results = std::sync::Mutex::new(&mut slots);
        std::thread::scope(|s| {
            for _ in 0..threads {
                s.spawn(|| loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(job) = jobs.get(i) else { break };
                    let r = job.draw(dir);
                    results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(r);
                });
            }
        });
    }
    slots
        .into_iter()
        .map(|r| r.expect("every job ran").map_err(ReportError::from))
        .collect()
}

pub(crate) fn create_dir(dir: &Path) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Write {
        path: dir.into(),
        source,
    })
}

pub(crate) fn write_index(dir: &Path, page: String) -> Result<PathBuf, ReportError> {
    let index = dir.join("index.html");
    std::fs::write(&index, page).map_err(|source| ReportError::Write {
        path: index.clone(),
        source,
    })?;
    Ok(index)
}
