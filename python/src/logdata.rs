//! `read_log(path)`: a run's log as NumPy arrays. All knowledge of the log's
//! message types (`nsbsim::log::AgentMsg`, `MetricsMsg`, generated from
//! proto/nsbsim.proto, and `/controller`'s values by name) is in this file,
//! so a change to them is a change here alone.

use std::path::PathBuf;

use nsbsim::log::{AgentMsg, LogData, MetricsMsg};
use numpy::ndarray::{Array, ArrayD, IxDyn};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::LogError;

/// One array of `ticks × agents × width` (width 1 is dropped from the shape).
struct Series<T> {
    width: usize,
    data: Vec<T>,
}

impl<T: numpy::Element> Series<T> {
    fn new(width: usize) -> Series<T> {
        Series {
            width,
            data: Vec::new(),
        }
    }

    fn into_py<'py>(self, py: Python<'py>, lead: &[usize]) -> PyResult<Bound<'py, PyAny>> {
        let mut shape = lead.to_vec();
        if self.width > 1 {
            shape.push(self.width);
        }
        let a: ArrayD<T> = Array::from_shape_vec(IxDyn(&shape), self.data)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py).into_any())
    }
}

/// A vector of the log (f32 on the wire) in f64; a missing one as `missing`.
fn xy(v: Option<nsbsim::log::proto::Vec2>, missing: f64) -> Vec<f64> {
    v.map_or(vec![missing; 2], |v| v.xy().to_vec())
}

/// The float fields of an `/agents` entry: (name, values), in f64. Missing
/// values that mean "none" (no obstacle, no noise) are NaN; an absent moving
/// obstacle's velocity is zero (the obstacle is still).
fn agent_floats(a: &AgentMsg) -> [(&'static str, Vec<f64>); 10] {
    [
        ("q", a.q().to_vec()),
        ("v", a.v().to_vec()),
        ("force", a.force().to_vec()),
        ("clearance", vec![a.clearance_m().unwrap_or(f64::NAN)]),
        ("desired", a.desired().to_vec()),
        ("position_error", vec![a.position_error()]),
        ("measured_q", xy(a.measured_q, f64::NAN)),
        ("measured_v", xy(a.measured_v, f64::NAN)),
        ("obstacle_velocity", xy(a.obstacle_velocity, 0.0)),
        ("speed", vec![f64::from(a.speed)]),
    ]
}

/// The boolean fields of an `/agents` entry.
fn agent_flags(a: &AgentMsg) -> [(&'static str, bool); 3] {
    [
        ("avoiding", a.avoiding),
        ("saturated", a.saturated),
        ("failed", a.failed),
    ]
}

/// `/agents` as arrays of shape (ticks, agents, …), plus `t` (ticks,) and
/// `obstacle` (ticks, agents) with -1 for none.
fn agents<'py>(py: Python<'py>, data: &LogData) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let ticks = data.agents.len();
    let n = data.agents.first().map_or(0, |m| m.agents.len());
    if let Some(bad) = data.agents.iter().find(|m| m.agents.len() != n) {
        return Err(LogError::new_err(format!(
            "the tick at t = {} s logs {} agents, the first {n}",
            bad.t,
            bad.agents.len()
        )));
    }
    let template = AgentMsg::default();
    let mut floats: Vec<(&str, Series<f64>)> = agent_floats(&template)
        .into_iter()
        .map(|(name, v)| (name, Series::new(v.len())))
        .collect();
    let mut flags: Vec<(&str, Series<bool>)> = agent_flags(&template)
        .into_iter()
        .map(|(name, _)| (name, Series::new(1)))
        .collect();
    let mut obstacle = Series::<i64>::new(1);
    for a in data.agents.iter().flat_map(|m| &m.agents) {
        for ((_, s), (_, v)) in floats.iter_mut().zip(agent_floats(a)) {
            s.data.extend(v);
        }
        for ((_, s), (_, b)) in flags.iter_mut().zip(agent_flags(a)) {
            s.data.push(b);
        }
        obstacle.data.push(a.obstacle.map_or(-1, |o| o as i64));
    }
    let t: Vec<f64> = data.agents.iter().map(|m| m.t).collect();
    out.set_item("t", t.into_pyarray(py))?;
    for (name, s) in floats {
        out.set_item(name, s.into_py(py, &[ticks, n])?)?;
    }
    for (name, s) in flags {
        out.set_item(name, s.into_py(py, &[ticks, n])?)?;
    }
    out.set_item("obstacle", obstacle.into_py(py, &[ticks, n])?)?;
    Ok(out)
}

/// The fields of a `/metrics` message; a missing clearance (or λ₂, without
/// a distributed `[network]`) is NaN.
fn metric_fields(m: &MetricsMsg) -> [(&'static str, f64); 9] {
    [
        ("t", m.t),
        ("max_position_error", m.max_position_error),
        ("min_clearance", m.min_clearance.unwrap_or(f64::NAN)),
        ("max_force", m.max_force),
        ("barycenter_error", m.barycenter_error),
        (
            "window_min_clearance",
            m.window_min_clearance.unwrap_or(f64::NAN),
        ),
        ("window_max_force", m.window_max_force),
        ("max_speed", m.max_speed),
        ("connectivity", m.connectivity.unwrap_or(f64::NAN)),
    ]
}

/// `/metrics` as arrays of shape (ticks,).
fn metrics<'py>(py: Python<'py>, data: &LogData) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let names: Vec<&str> = metric_fields(&MetricsMsg::default())
        .iter()
        .map(|(n, _)| *n)
        .collect();
    for (i, name) in names.into_iter().enumerate() {
        let column: Vec<f64> = data.metrics.iter().map(|m| metric_fields(m)[i].1).collect();
        out.set_item(name, column.into_pyarray(py))?;
    }
    Ok(out)
}

/// `/controller` as arrays: `t` (ticks,) and each value the law logs by
/// its name (`sigma.x`) of shape (ticks, agents); only `t` (empty) for a law
/// that logs none.
fn controller<'py>(py: Python<'py>, data: &LogData) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let Some(c) = &data.controller else {
        out.set_item("t", Vec::<f64>::new().into_pyarray(py))?;
        return Ok(out);
    };
    let width = c.names.len();
    let ticks = c.ticks.len();
    let n = c.ticks.first().map_or(0, |t| t.values.len() / width.max(1));
    if let Some(bad) = c.ticks.iter().find(|t| t.values.len() != n * width) {
        return Err(LogError::new_err(format!(
            "the /controller tick at t = {} s logs {} values, the first {}",
            bad.t,
            bad.values.len(),
            n * width
        )));
    }
    let t: Vec<f64> = c.ticks.iter().map(|t| t.t).collect();
    out.set_item("t", t.into_pyarray(py))?;
    for (j, name) in c.names.iter().enumerate() {
        let column: Vec<f64> = c
            .ticks
            .iter()
            .flat_map(|t| t.values.iter().skip(j).step_by(width).copied())
            .collect();
        let a = Series {
            width: 1,
            data: column,
        };
        out.set_item(name, a.into_py(py, &[ticks, n])?)?;
    }
    Ok(out)
}

/// `/events` as dicts: t, level (Foxglove's name), kind, message.
fn events<'py>(py: Python<'py>, data: &LogData) -> PyResult<Bound<'py, PyList>> {
    use foxglove::messages::log::Level;
    use prost::Message;
    let out = PyList::empty(py);
    for raw in &data.events {
        let log = foxglove::messages::Log::decode(raw.data.as_slice()).map_err(|e| {
            LogError::new_err(format!("an /events message at {} ns: {e}", raw.log_time))
        })?;
        let d = PyDict::new(py);
        d.set_item("t", raw.log_time as f64 * 1e-9)?;
        let level = Level::try_from(log.level).map_or("UNKNOWN", |l| l.as_str_name());
        d.set_item("level", level)?;
        d.set_item(
            "kind",
            log.name.strip_prefix("nsbsim.").unwrap_or(&log.name),
        )?;
        d.set_item("message", log.message)?;
        out.append(d)?;
    }
    Ok(out)
}

/// Reads a log the CLI or `run` wrote, a `.partial` of a killed run
/// included. Returns a dict: `agents`, `metrics`, `controller` (dicts of
/// arrays), `controller_law`, `events`, `summary` (JSON text or None),
/// `world` (resolved TOML), `world_text`, `metadata`, `truncated`.
#[pyfunction]
pub(crate) fn read_log(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyDict>> {
    let data = py
        .detach(|| nsbsim::log::read_log(&path))
        .map_err(|e| LogError::new_err(e.to_string()))?;
    let out = PyDict::new(py);
    out.set_item("agents", agents(py, &data)?)?;
    out.set_item("metrics", metrics(py, &data)?)?;
    out.set_item("controller", controller(py, &data)?)?;
    out.set_item(
        "controller_law",
        data.controller.as_ref().map(|c| c.law.clone()),
    )?;
    out.set_item("events", events(py, &data)?)?;
    let summary = data
        .summary
        .as_ref()
        .map(serde_json::to_string)
        .transpose()
        .map_err(|e| LogError::new_err(e.to_string()))?;
    out.set_item("summary", summary)?;
    out.set_item("world", &data.resolved_text)?;
    out.set_item("world_text", &data.world_text)?;
    out.set_item("metadata", data.metadata.clone())?;
    out.set_item("truncated", &data.truncated)?;
    out.set_item("path", path)?;
    Ok(out)
}
