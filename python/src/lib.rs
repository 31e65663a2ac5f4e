//! `nsbsim._nsbsim`: the Rust side of the Python package. A thin layer over
//! the nsbsim library (a second front door, not a second implementation):
//! it converts between Python and the library's types and does nothing else.
//! The Python-facing API is shaped in `nsbsim/__init__.py`.

mod convert;
mod logdata;
mod run;
mod sim;
mod world;

use pyo3::prelude::*;

pyo3::create_exception!(
    _nsbsim,
    WorldError,
    pyo3::exceptions::PyValueError,
    "A world that does not load or validate; `file`, `line`, `column`, `key` locate the first problem, `errors` lists them all."
);
pyo3::create_exception!(
    _nsbsim,
    LogError,
    pyo3::exceptions::PyOSError,
    "A log that cannot be written or read."
);
pyo3::create_exception!(
    _nsbsim,
    SimulationError,
    pyo3::exceptions::PyRuntimeError,
    "A simulation that cannot go on (a quantity stopped being finite)."
);

#[pymodule]
fn _nsbsim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // An illegal instruction would kill the interpreter: refuse at import.
    nsbsim::check_cpu().map_err(pyo3::exceptions::PyImportError::new_err)?;
    let py = m.py();
    m.add("WorldError", py.get_type::<WorldError>())?;
    m.add("LogError", py.get_type::<LogError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add_class::<world::PyWorld>()?;
    m.add_class::<sim::PySimulation>()?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(logdata::read_log, m)?)?;
    Ok(())
}
