//! `World`: a validated world, loaded from a file, TOML text or a dict, and
//! changed by the dotted overrides that sweeps use.

use std::path::PathBuf;

use nsbsim::world::{DottedProblem, World, WorldError as Located, WorldErrors};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{to_table, to_toml};
use crate::WorldError;

/// What a dict-made world is called in messages.
const DICT_FILE: &str = "<dict>";

#[pyclass(name = "World", module = "nsbsim._nsbsim", frozen)]
pub(crate) struct PyWorld {
    pub(crate) world: World,
}

/// One problem as the exception's attributes: (file, line, column, key, message).
type Problem = (String, Option<usize>, Option<usize>, Option<String>, String);

/// `nsbsim.WorldError` for these problems: its message is every problem,
/// located; its attributes locate the first.
fn world_error(py: Python<'_>, problems: Vec<Problem>) -> PyErr {
    let text = problems
        .iter()
        .map(|(file, line, column, key, message)| {
            let at = match (line, column) {
                (Some(l), Some(c)) => format!("{file}:{l}:{c}: "),
                _ => format!("{file}: "),
            };
            let key = key.as_ref().map_or(String::new(), |k| format!("`{k}`: "));
            format!("{at}{key}{message}")
        })
        .collect::<Vec<_>>()
        .join("\n");
    let err = WorldError::new_err(text);
    let value = err.value(py);
    let set = || -> PyResult<()> {
        let first = &problems[0];
        value.setattr("file", &first.0)?;
        value.setattr("line", first.1)?;
        value.setattr("column", first.2)?;
        value.setattr("key", &first.3)?;
        value.setattr("message", &first.4)?;
        let all = PyList::empty(py);
        for p in &problems {
            let d = PyDict::new(py);
            d.set_item("file", &p.0)?;
            d.set_item("line", p.1)?;
            d.set_item("column", p.2)?;
            d.set_item("key", &p.3)?;
            d.set_item("message", &p.4)?;
            all.append(d)?;
        }
        value.setattr("errors", all)
    };
    match set() {
        Ok(()) => err,
        Err(e) => e,
    }
}

/// A file's problems; line 0 (a file that cannot be read) is no location.
fn located(py: Python<'_>, errors: WorldErrors) -> PyErr {
    let problem = |e: Located| -> Problem {
        let at = (e.line > 0).then_some((e.line, e.column));
        (e.file, at.map(|a| a.0), at.map(|a| a.1), e.key, e.message)
    };
    world_error(py, errors.0.into_iter().map(problem).collect())
}

/// Override problems name the override's key (given in Python, so no line).
fn of_overrides(
    py: Python<'_>,
    file: &str,
    overrides: &[(String, toml::Value)],
    problems: Vec<DottedProblem>,
) -> PyErr {
    let problem = |p: DottedProblem| -> Problem {
        let key = p.override_index.map(|i| overrides[i].0.clone()).or(p.key);
        (file.to_string(), None, None, key, p.message)
    };
    world_error(py, problems.into_iter().map(problem).collect())
}

#[pymethods]
impl PyWorld {
    /// Reads and validates a world file.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<PyWorld> {
        let world = py.detach(|| World::load(&path));
        world
            .map(|world| PyWorld { world })
            .map_err(|e| located(py, e))
    }

    /// Validates world-file text; `file` names it in messages.
    #[staticmethod]
    #[pyo3(signature = (text, file = "<string>"))]
    fn from_toml(py: Python<'_>, text: &str, file: &str) -> PyResult<PyWorld> {
        World::parse(text, file)
            .map(|world| PyWorld { world })
            .map_err(|e| located(py, e))
    }

    /// A world from a dict shaped like the file (`{"simulation": {"dt": ...}, "agents": [...]}`).
    /// Lines in messages count in the TOML text the dict is written as.
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyDict>) -> PyResult<PyWorld> {
        let text = toml::to_string(&to_table(d, "")?).map_err(|e| {
            world_error(
                py,
                vec![(DICT_FILE.into(), None, None, None, e.to_string())],
            )
        })?;
        PyWorld::from_toml(py, &text, DICT_FILE)
    }

    /// The shipped default world (the paper's obstacle example).
    #[staticmethod]
    fn default() -> PyWorld {
        PyWorld {
            world: World::default_world(),
        }
    }

    /// This world with dotted keys set (`{"controller.c_s": 2.0,
    /// "agents[2].mass": 1.5}`), validated again like the file.
    fn with_overrides(&self, py: Python<'_>, overrides: &Bound<'_, PyDict>) -> PyResult<PyWorld> {
        let pairs = overrides
            .iter()
            .map(|(k, v)| {
                let key: String = k.extract()?;
                let value = to_toml(&v, &key)?;
                Ok((key, value))
            })
            .collect::<PyResult<Vec<_>>>()?;
        let w = &self.world;
        World::with_dotted(w.source(), w.file(), &pairs)
            .map(|world| PyWorld { world })
            .map_err(|p| of_overrides(py, w.file(), &pairs, p))
    }

    /// The world with every default filled in, as TOML.
    fn to_toml(&self) -> String {
        self.world.to_toml()
    }

    #[getter]
    fn name(&self) -> &str {
        self.world.name()
    }

    /// Where it came from (a path, `<string>`, `<dict>`).
    #[getter]
    fn file(&self) -> &str {
        self.world.file()
    }

    /// The text it was read from.
    #[getter]
    fn source(&self) -> &str {
        self.world.source()
    }

    #[getter]
    fn n_agents(&self) -> usize {
        self.world.agents().len()
    }

    #[getter]
    fn dt(&self) -> f64 {
        self.world.dt()
    }

    #[getter]
    fn duration(&self) -> f64 {
        self.world.duration()
    }

    /// `[controller] kind`.
    #[getter]
    fn controller(&self) -> String {
        self.world.controller_kind().to_string()
    }

    /// The warnings validation found (valid, but unlikely to work as written).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.world
            .warnings()
            .iter()
            .map(|w| w.to_string())
            .collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "World({:?}, {} agents, {} obstacles, {} s at dt = {} s, controller {})",
            self.world.name(),
            self.world.agents().len(),
            self.world.obstacles().len(),
            self.world.duration(),
            self.world.dt(),
            self.world.controller_kind()
        )
    }
}
