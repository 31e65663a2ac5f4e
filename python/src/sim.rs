//! `Simulation`: one world stepped from Python, tick by tick, with the
//! built-in controller or the caller's forces, its state as NumPy arrays,
//! and optionally logged like a run.

use std::path::PathBuf;

use nsbsim::run::Recorder;
use nsbsim::sim::{NonFinite, Simulation, Vec2};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::world::PyWorld;
use crate::{LogError, SimulationError};

/// Ticks between looks at Python's signals in `step(n)`: a few µs per look,
/// so Ctrl-C answers within a few hundred ticks of even a small world.
const SIGNAL_EVERY: u64 = 64;

#[pyclass(name = "Simulation", module = "nsbsim._nsbsim", unsendable)]
pub(crate) struct PySimulation {
    sim: Simulation,
    /// The log, while it is open.
    log: Option<Recorder>,
    /// The last tick's failure, kept: a simulation that stopped does not go on.
    failed: Option<NonFinite>,
    forces: Vec<Vec2>,
}

fn nonfinite(e: &NonFinite) -> PyErr {
    SimulationError::new_err(e.to_string())
}

fn log_error(e: nsbsim::log::LogError) -> PyErr {
    LogError::new_err(e.to_string())
}

/// An (n, 2) float64 array of these vectors.
fn vectors<'py>(
    py: Python<'py>,
    vs: impl ExactSizeIterator<Item = Vec2>,
) -> Bound<'py, PyArray2<f64>> {
    let n = vs.len();
    let flat: Vec<f64> = vs.flat_map(|v| [v.x, v.y]).collect();
    Array2::from_shape_vec((n, 2), flat)
        .expect("two numbers per vector")
        .into_pyarray(py)
}

impl PySimulation {
    fn n(&self) -> usize {
        self.sim.world().agents().len()
    }

    /// One tick, with the built-in controller or the given forces, logged when there is a log.
    fn tick(&mut self, forces: Option<&[Vec2]>) -> PyResult<()> {
        if let Some(e) = &self.failed {
            return Err(nonfinite(e));
        }
        let tick = match forces {
            Some(f) => self.sim.step_with_forces(f),
            None => self.sim.step(),
        };
        match tick {
            Ok(tick) => match &mut self.log {
                Some(log) => log.observe(&tick).map_err(log_error),
                None => Ok(()),
            },
            Err(e) => {
                let err = nonfinite(&e);
                self.failed = Some(e);
                Err(err)
            }
        }
    }

    /// The caller's forces, checked: shape (n, 2) and finite.
    fn read_forces(&mut self, forces: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        let a = forces.as_array();
        let n = self.n();
        if a.shape() != [n, 2] {
            return Err(PyValueError::new_err(format!(
                "forces must have shape ({n}, 2), one force per agent; got {:?}",
                a.shape()
            )));
        }
        self.forces.clear();
        self.forces
            .extend(a.rows().into_iter().map(|r| Vec2::new(r[0], r[1])));
        if let Some(i) = self.forces.iter().position(|f| !f.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "forces[{i}] = {:?} is not finite",
                self.forces[i]
            )));
        }
        Ok(())
    }
}

#[pymethods]
impl PySimulation {
    /// A simulation of `world` at t = 0; with `log`, every tick goes into
    /// that MCAP file as a run's would (finished by `close()`).
    #[new]
    #[pyo3(signature = (world, log = None))]
    fn new(world: &PyWorld, log: Option<PathBuf>) -> PyResult<PySimulation> {
        let sim = Simulation::new(world.world.clone());
        let log = log
            .map(|path| Recorder::create(&sim, &path, "python: nsbsim.Simulation"))
            .transpose()
            .map_err(log_error)?;
        Ok(PySimulation {
            sim,
            log,
            failed: None,
            forces: Vec::new(),
        })
    }

    /// Advances `n` ticks with the built-in controller, or one tick with
    /// `forces` (an (n_agents, 2) array of control forces τ, N) in its place.
    /// Ctrl-C stops at a tick boundary (KeyboardInterrupt).
    #[pyo3(signature = (n = 1, forces = None))]
    fn step(
        &mut self,
        py: Python<'_>,
        n: u64,
        forces: Option<PyReadonlyArray2<'_, f64>>,
    ) -> PyResult<()> {
        if let Some(f) = forces {
            if n != 1 {
                return Err(PyValueError::new_err(
                    "step(forces=...) is one tick: n must be 1",
                ));
            }
            self.read_forces(f)?;
            let forces = std::mem::take(&mut self.forces);
            let done = self.tick(Some(&forces));
            self.forces = forces;
            return done;
        }
        for i in 0..n {
            if i % SIGNAL_EVERY == SIGNAL_EVERY - 1 {
                py.check_signals()?;
            }
            self.tick(None)?;
        }
        Ok(())
    }

    /// Finishes the log (summary, closing event) and returns its summary as
    /// JSON text; None without a log. Stepping may go on, unlogged.
    fn close(&mut self) -> PyResult<Option<String>> {
        let Some(log) = self.log.take() else {
            return Ok(None);
        };
        let summary = log
            .finish(&self.sim, self.failed.clone())
            .map_err(log_error)?;
        serde_json::to_string(&summary)
            .map(Some)
            .map_err(|e| LogError::new_err(e.to_string()))
    }

    /// Time now, s: the next tick's `k·dt`.
    #[getter]
    fn t(&self) -> f64 {
        self.sim.time()
    }

    /// Ticks stepped so far.
    #[getter]
    fn k(&self) -> u64 {
        self.sim.ticks_done()
    }

    #[getter]
    fn dt(&self) -> f64 {
        self.sim.world().dt()
    }

    /// Whether the world's duration has been simulated.
    #[getter]
    fn finished(&self) -> bool {
        self.sim.finished()
    }

    #[getter]
    fn n_agents(&self) -> usize {
        self.n()
    }

    #[getter]
    fn world(&self) -> PyWorld {
        PyWorld {
            world: self.sim.world().clone(),
        }
    }

    /// Positions now, (n, 2) m: what the next tick reads.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let n = self.n();
        let (mut q, mut v) = (vec![Vec2::ZERO; n], vec![Vec2::ZERO; n]);
        self.sim.state(&mut q, &mut v);
        vectors(py, q.into_iter())
    }

    /// Velocities now, (n, 2) m/s.
    #[getter]
    fn v<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let n = self.n();
        let (mut q, mut v) = (vec![Vec2::ZERO; n], vec![Vec2::ZERO; n]);
        self.sim.state(&mut q, &mut v);
        vectors(py, v.into_iter())
    }

    /// Desired points `P_i(t)` now, (n, 2) m.
    #[getter]
    fn desired<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let mut p = vec![Vec2::ZERO; self.n()];
        self.sim.desired_points(self.sim.time(), &mut p);
        vectors(py, p.into_iter())
    }

    /// Clearance to the nearest obstacle perceived at the last tick, (n,) m;
    /// NaN without obstacles or before the first tick.
    #[getter]
    fn clearance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let c: Vec<f64> = self
            .sim
            .last_tick()
            .iter()
            .map(|a| a.near.map_or(f64::NAN, |n| n.clearance))
            .collect();
        c.into_pyarray(py)
    }

    /// The unit vectors `r̂_i` perceived at the last tick (from the nearest
    /// obstacle's nearest point towards the agent), (n, 2); NaN without one.
    #[getter]
    fn normal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let nan = Vec2::new(f64::NAN, f64::NAN);
        vectors(
            py,
            self.sim
                .last_tick()
                .iter()
                .map(|a| a.near.map_or(nan, |n| n.away)),
        )
    }

    /// The control forces `τ` of the last tick, (n, 2) N (zeros before the first).
    #[getter]
    fn force<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        vectors(py, self.sim.last_tick().iter().map(|a| a.command.force))
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation({:?}, {} agents, t = {} s of {} s)",
            self.sim.world().name(),
            self.n(),
            self.sim.time(),
            self.sim.world().duration()
        )
    }
}
