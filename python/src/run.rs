//! `run(world, log)`: a whole run into a log, through the library's run
//! layer, stoppable from Python (Ctrl-C) at a tick boundary.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use nsbsim::run::{checks, Ending, RunOptions};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::world::PyWorld;
use crate::LogError;

/// How often the waiting thread looks for a signal: Ctrl-C answers within this.
const SIGNAL_POLL: Duration = Duration::from_millis(20);

fn ending_name(e: &Ending) -> &'static str {
    match e {
        Ending::Completed => "completed",
        Ending::Stopped(_) => "stopped",
        Ending::NonFinite(_) => "non-finite",
    }
}

/// Runs `world` into the log `log` on a thread of its own while this one
/// waits for it and watches Python's signals: on KeyboardInterrupt (or any
/// signal handler's exception) the run is asked to stop at the end of its
/// tick and finishes its log; then the exception is raised. Returns a dict:
/// `summary` and `checks` as JSON text, `ending`, `stop_reason`, `log`.
#[pyfunction]
#[pyo3(signature = (world, log, threads = None, command_line = None))]
pub(crate) fn run<'py>(
    py: Python<'py>,
    world: &PyWorld,
    log: PathBuf,
    threads: Option<usize>,
    command_line: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let stop = Arc::new(AtomicBool::new(false));
    let reason = Arc::new(Mutex::new(String::new()));
    let opts = RunOptions {
        output: log,
        command_line: command_line.unwrap_or_else(|| "python: nsbsim.run".into()),
        stop: Some(stop.clone()),
        stop_reason: Some(reason.clone()),
        threads,
        ..RunOptions::default()
    };
    let w = world.world.clone();
    let thread_opts = opts.clone();
    let handle = std::thread::spawn(move || nsbsim::run::run(w, &thread_opts));
    let mut interrupted = None;
    while !handle.is_finished() {
        py.detach(|| std::thread::sleep(SIGNAL_POLL));
        if interrupted.is_none() {
            if let Err(e) = py.check_signals() {
                *reason.lock().expect("not poisoned") = "KeyboardInterrupt (SIGINT)".into();
                stop.store(true, Ordering::SeqCst);
                interrupted = Some(e);
            }
        }
    }
    let outcome = handle
        .join()
        .map_err(|_| pyo3::exceptions::PyRuntimeError::new_err("the run panicked"))?
        .map_err(|e| LogError::new_err(e.to_string()))?;
    let results = checks::evaluate(&outcome.world, &outcome.summary);
    let json = |e: serde_json::Error| pyo3::exceptions::PyRuntimeError::new_err(e.to_string());
    let d = PyDict::new(py);
    d.set_item(
        "summary",
        serde_json::to_string(&outcome.summary).map_err(json)?,
    )?;
    d.set_item("checks", serde_json::to_string(&results).map_err(json)?)?;
    d.set_item("ending", ending_name(&outcome.ending))?;
    d.set_item("stop_reason", outcome.summary.stop_reason.clone())?;
    d.set_item("log", outcome.output)?;
    d.set_item("interrupted", interrupted.is_some())?;
    Ok(d)
}
