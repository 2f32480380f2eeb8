//! The native part of the `flathand` Python package (`flathand._native`), built by maturin from the
//! repository's `pyproject.toml`.
//!
//! A thin layer over the Rust library's public API: [`flathand::plan_and_verify`],
//! [`flathand::verify_dir`], [`flathand::output::write_plan`], [`flathand::mjcf`] and the
//! nonholonomy catalogue. Every [`flathand::Error`] becomes a Python exception carrying the error's
//! one-line message ([`to_python_error`]). Planning runs with the GIL released; [`plan_many`] plans
//! on a rayon pool.
#![forbid(unsafe_code)]

use flathand::nonholonomy::{catalogue, cli, filtration, pfaffian};
use flathand::prelude::*;
use flathand::verification::VerifySettings;
use numpy::IntoPyArray;
use pyo3::create_exception;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use rayon::prelude::*;
use std::path::PathBuf;

create_exception!(
    flathand,
    VerificationError,
    PyRuntimeError,
    "A plan failed one of its own physics checks (a figure above its documented tolerance), or its \
     kinematics could not be re-integrated: the plan is not trusted and nothing was returned or \
     written. The message names the check, its figure and its tolerance."
);
create_exception!(
    flathand,
    InfeasibleError,
    PyValueError,
    "No admissible contact force exists at some time of the plan (a finger would have to pull, or \
     leave its friction cone). A subclass of ValueError: the hand description asks for the \
     impossible. The message names the time and the contact."
);

/// The Python exception for a flathand error, with the error's one-line message (prefixed by
/// `origin`, the hand's name, for errors whose message does not name the file).
///
/// * [`Error::Verification`], [`Error::Integration`] → `flathand.VerificationError`;
/// * [`Error::Infeasible`] → `flathand.InfeasibleError` (a `ValueError`);
/// * [`Error::Read`] → `FileNotFoundError` when the file is missing, `OSError` otherwise;
/// * [`Error::Output`], [`Error::OutputIncomplete`] → `OSError`;
/// * every other error (bad input: a field, a time, a column, a refused directory) → `ValueError`.
fn to_python_error(error: Error, origin: Option<&str>) -> PyErr {
    let message = match (&error, origin) {
        (
            Error::Parse { .. }
            | Error::Read { .. }
            | Error::Output { .. }
            | Error::OutputRefused { .. }
            | Error::OutputIncomplete { .. }
            | Error::PlanDirectory { .. },
            _,
        )
        | (_, None) => error.to_string(),
        (_, Some(origin)) => format!(
            "{}: {error}",
            flathand::error::one_line(origin, flathand::error::MAX_PATH_CHARS)
        ),
    };
    match error {
        Error::Verification { .. } | Error::Integration { .. } => {
            VerificationError::new_err(message)
        }
        Error::Infeasible { .. } => InfeasibleError::new_err(message),
        Error::Read { ref source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(message)
        }
        Error::Read { .. } | Error::Output { .. } | Error::OutputIncomplete { .. } => {
            PyOSError::new_err(message)
        }
        _ => PyValueError::new_err(message),
    }
}

/// A hand description read from a Python value, with the name its errors carry.
struct HandInput {
    hand: Hand,
    origin: String,
}

/// Reads a hand from a path (`str` without `=` or a newline, or any `os.PathLike`), a TOML string
/// (a `str` with `=` or a newline) or a dict with the hand file's structure (read as `plan.json`
/// is read, [`Hand::from_json_str`]).
fn hand_from_python(value: &Bound<'_, PyAny>) -> PyResult<HandInput> {
    let py = value.py();
    if let Ok(dict) = value.cast::<PyDict>() {
        let json = py.import("json")?.call_method1("dumps", (dict,))?;
        let text: String = json.extract()?;
        let origin = "<dict>".to_string();
        let hand = Hand::from_json_str(&text, &origin).map_err(|e| to_python_error(e, None))?;
        return Ok(HandInput { hand, origin });
    }
    if let Ok(text) = value.cast::<PyString>() {
        let text: String = text.extract()?;
        let text = text.as_str();
        if text.contains('=') || text.contains('\n') {
            let origin = "<string>".to_string();
            let hand = Hand::from_toml_str(text, &origin).map_err(|e| to_python_error(e, None))?;
            return Ok(HandInput { hand, origin });
        }
        return hand_from_path(PathBuf::from(text));
    }
    match py.import("os")?.call_method1("fspath", (value,)) {
        Ok(path) => hand_from_path(PathBuf::from(path.extract::<String>()?)),
        Err(_) => Err(PyTypeError::new_err(format!(
            "hand must be a path, a TOML string or a dict, not {}",
            value.get_type().name()?
        ))),
    }
}

fn hand_from_path(path: PathBuf) -> PyResult<HandInput> {
    let hand = Hand::from_file(&path).map_err(|e| to_python_error(e, None))?;
    Ok(HandInput {
        hand,
        origin: path.display().to_string(),
    })
}

/// A path argument (`str` or `os.PathLike`).
fn path_from_python(value: &Bound<'_, PyAny>) -> PyResult<PathBuf> {
    let path = value.py().import("os")?.call_method1("fspath", (value,))?;
    Ok(PathBuf::from(path.extract::<String>()?))
}

/// `json.loads(text)`.
fn json_to_python<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// A planned and verified motion: every variable of the hand and the object at every sample time.
///
/// Returned by `flathand.plan` and `flathand.plan_many`; every physics check of its structure
/// passed (`report["passed"]` is true).
#[pyclass(module = "flathand", frozen)]
struct Plan {
    verified: VerifiedPlan,
}

impl Plan {
    fn columns_dict<'py>(
        &self,
        py: Python<'py>,
        keep: impl Fn(&str) -> bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let table = &self.verified.plan.trajectory;
        let dict = PyDict::new(py);
        for name in table.names() {
            if keep(name) {
                let values = table.column(name).unwrap_or_default();
                dict.set_item(name, values.into_pyarray(py))?;
            }
        }
        Ok(dict)
    }
}

#[pymethods]
impl Plan {
    /// Every column of `trajectory.csv` (docs/output-contract.md), `t` first: a dict of column name
    /// → 1-D numpy array of float64, one value per sample (SI units: s, m, rad, N, N·m).
    #[getter]
    fn trajectory<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.columns_dict(py, |_| true)
    }

    /// The columns of `torques.csv`: `t` and the joint torques (`tau…` columns), a dict of column
    /// name → numpy array; empty for a kinematic structure (no torques).
    #[getter]
    fn torques<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        if self.verified.plan.torque_columns().is_empty() {
            return Ok(PyDict::new(py));
        }
        self.columns_dict(py, |name| name == "t" || name.starts_with("tau"))
    }

    /// The column names of the trajectory, in order.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.verified.plan.trajectory.names().to_vec()
    }

    /// The verification report as a dict, exactly as `report.json` holds it (every check with its
    /// figure, tolerance and worst time; the contact forces' margins).
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_python(py, &self.verified.report.to_json())
    }

    /// The resolved hand description as a dict (every default written out), as `plan.json` holds
    /// it; `flathand.plan(plan.hand)` plans it again.
    #[getter]
    fn hand<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_python(py, &self.verified.plan.hand.to_json())
    }

    /// The structure's name (`special_hand`, `planar_disc`, …).
    #[getter]
    fn structure(&self) -> &'static str {
        self.verified.plan.hand.structure_name()
    }

    /// The trajectory as a `pandas.DataFrame` (one column per variable, one row per sample).
    /// Raises ImportError when pandas is not installed.
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas")?;
        let data = self.trajectory(py)?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("columns", PyList::new(py, self.columns())?)?;
        pandas.call_method("DataFrame", (data,), Some(&kwargs))
    }

    /// Writes the plan directory `dir` (trajectory.csv, torques.csv, plan.json, report.json), as
    /// `flathand plan --out DIR` does: created with its parents; an existing directory is written
    /// only if it is empty or flathand wrote it, and only the plan's files are replaced there.
    /// Raises ValueError for a refused directory, OSError when writing fails.
    fn write(&self, py: Python<'_>, dir: &Bound<'_, PyAny>) -> PyResult<()> {
        let dir = path_from_python(dir)?;
        py.detach(|| flathand::output::write_plan(&dir, &self.verified))
            .map_err(|e| to_python_error(e, None))
    }

    /// Every variable at time `t` (s) in the plan's interval, as a dict of column name → float:
    /// the flat output's polynomials evaluated at `t` and everything computed from them (at a
    /// sample time, that row of the trajectory). Raises ValueError outside the plan.
    fn at<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyDict>> {
        let row = py
            .detach(|| self.verified.plan.at(t))
            .map_err(|e| to_python_error(e, None))?;
        let dict = PyDict::new(py);
        for (name, value) in self.verified.plan.trajectory.names().iter().zip(row) {
            dict.set_item(name, value)?;
        }
        Ok(dict)
    }

    /// A MuJoCo model (MJCF XML text) of the plan's hand and object at the plan's start, as
    /// `flathand export-mjcf DIR` writes it (docs/mujoco.md).
    fn to_mjcf(&self) -> PyResult<String> {
        flathand::mjcf::to_mjcf(&self.verified.plan).map_err(|e| to_python_error(e, None))
    }

    fn __repr__(&self) -> String {
        let table = &self.verified.plan.trajectory;
        format!(
            "<flathand.Plan {}: {} samples, {} columns>",
            self.verified.plan.hand.structure_name(),
            table.rows(),
            table.columns()
        )
    }
}

/// Plans and verifies a hand: `hand` is a path to a hand file (str or os.PathLike), a TOML string
/// (a str containing `=` or a newline) or a dict with the hand file's structure
/// (docs/hand-format.md).
///
/// Returns a Plan whose every check passed. Raises ValueError naming the field or the time for bad
/// input, FileNotFoundError for a missing file, flathand.InfeasibleError when no admissible contact
/// force exists, flathand.VerificationError when the plan fails its own checks.
#[pyfunction]
fn plan(py: Python<'_>, hand: &Bound<'_, PyAny>) -> PyResult<Plan> {
    let input = hand_from_python(hand)?;
    let verified = py
        .detach(|| plan_and_verify(&input.hand))
        .map_err(|e| to_python_error(e, Some(&input.origin)))?;
    Ok(Plan { verified })
}

/// Plans many hands in parallel (on `threads` threads; all cores when None), with the GIL
/// released. `hands` is a sequence of what `plan` accepts; the plans come back in the same order.
///
/// Raises the exception `plan` would raise for the first hand (in order) that fails, its message
/// starting with `hands[i]: `.
#[pyfunction]
#[pyo3(signature = (hands, threads=None))]
fn plan_many(
    py: Python<'_>,
    hands: &Bound<'_, PyAny>,
    threads: Option<usize>,
) -> PyResult<Vec<Plan>> {
    let mut inputs = Vec::new();
    for (i, hand) in hands.try_iter()?.enumerate() {
        let hand = hand?;
        inputs.push(hand_from_python(&hand).map_err(|e| prefixed(py, e, i))?);
    }
    let pool = match threads {
        Some(0) => {
            return Err(PyValueError::new_err(
                "invalid `threads`: must be at least 1 (None uses every core)",
            ))
        }
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| PyRuntimeError::new_err(format!("cannot start {n} threads: {e}")))?,
        ),
        None => None,
    };
    let run = || -> Vec<Result<VerifiedPlan>> {
        inputs
            .par_iter()
            .map(|input| plan_and_verify(&input.hand))
            .collect()
    };
    let results = py.detach(|| match &pool {
        Some(pool) => pool.install(run),
        None => run(),
    });
    let mut plans = Vec::with_capacity(results.len());
    for (i, (result, input)) in results.into_iter().zip(&inputs).enumerate() {
        match result {
            Ok(verified) => plans.push(Plan { verified }),
            Err(e) => return Err(prefixed(py, to_python_error(e, Some(&input.origin)), i)),
        }
    }
    Ok(plans)
}

/// The same exception with its message prefixed by `hands[i]: `.
fn prefixed(py: Python<'_>, error: PyErr, i: usize) -> PyErr {
    let message = format!("hands[{i}]: {}", error.value(py));
    let kind = error.get_type(py);
    match kind.call1((message,)) {
        Ok(value) => PyErr::from_value(value),
        Err(_) => error,
    }
}

/// Re-verifies the plan directory `dir` from its files alone (trajectory.csv, torques.csv,
/// plan.json), without the planner, as `flathand verify DIR` does; `tolerance_scale` multiplies
/// every tolerance.
///
/// Returns the report dict (as report.json); its "passed" says whether every check passed (a
/// failed check is not an exception). Raises ValueError for an unusable directory (a missing or
/// malformed file, a missing column) and flathand.VerificationError when the kinematics cannot be
/// re-integrated.
#[pyfunction]
#[pyo3(signature = (dir, tolerance_scale=1.0))]
fn verify<'py>(
    py: Python<'py>,
    dir: &Bound<'py, PyAny>,
    tolerance_scale: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let dir = path_from_python(dir)?;
    let settings = VerifySettings { tolerance_scale };
    let report = py
        .detach(|| verify_dir(&dir, &settings))
        .map_err(|e| to_python_error(e, None))?;
    json_to_python(py, &report.to_json())
}

/// Nonholonomy analysis of a catalogue system at a point, as `flathand analyze` prints it
/// (docs/nonholonomy.md): `params` a dict of parameter name → value, `at` the point q (default
/// q_k = 0.1 k).
///
/// Returns a dict: system, summary, parameters, coordinates, point, dimension, fields, brackets
/// (each with name, length, independent, value), ranks (rank Δ_i for i = 1, 2, …), growth_vector,
/// relative_growth_vector, degree_of_nonholonomy, regular, rank_condition, and for Pfaffian
/// systems derived_flag (dimensions of I_0, I_1, …). Raises ValueError for an unknown system, a
/// bad parameter or point.
#[pyfunction]
#[pyo3(signature = (system, params=None, at=None))]
fn analyze<'py>(
    py: Python<'py>,
    system: &str,
    params: Option<&Bound<'py, PyDict>>,
    at: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    // The command line's names of the arguments (`--at`, `--param k`) become the Python ones.
    let error = |e: Error| match e {
        Error::InvalidField { field, reason } => {
            let field = match field.strip_prefix("--param") {
                Some("") => "params".to_string(),
                Some(key) => format!("params[{:?}]", key.trim()),
                None if field.starts_with("--at") || field == "q" => "at".to_string(),
                None => field,
            };
            to_python_error(Error::InvalidField { field, reason }, None)
        }
        other => to_python_error(other, None),
    };
    let entry = catalogue::entry(system).map_err(error)?;
    let mut raw = Vec::new();
    if let Some(params) = params {
        for (key, value) in params.iter() {
            let key: String = key.extract()?;
            let value: f64 = value.extract().map_err(|_| {
                PyValueError::new_err(format!("invalid `params[{key:?}]`: is not a number"))
            })?;
            raw.push(format!("{key}={value}"));
        }
    }
    let parsed = cli::parse_params(&raw).map_err(error)?;
    let model = catalogue::build(system, &parsed).map_err(error)?;
    let fields = model.fields();
    let n = fields.dim();
    let q = match at {
        Some(point) => {
            let text: Vec<String> = point.iter().map(f64::to_string).collect();
            cli::parse_point(&text.join(","), n).map_err(error)?
        }
        None => cli::default_point(n),
    };
    let options = filtration::FiltrationOptions::default();
    // Not detached from the interpreter: the catalogue's systems are not `Sync`, and an analysis
    // takes milliseconds.
    let (result, regular, flag) = (|| -> Result<_> {
        let result = filtration::filtration(fields, &q, &options)?;
        let regular = filtration::regularity(
            fields,
            &q,
            &options,
            cli::REGULARITY_SAMPLES,
            cli::REGULARITY_RADIUS,
        )?;
        let flag = match &model {
            catalogue::Model::Pfaffian { .. } => Some(pfaffian::derived_flag(
                fields,
                &q,
                filtration::DEFAULT_TOLERANCE,
            )?),
            catalogue::Model::Fields(_) => None,
        };
        Ok((result, regular, flag))
    })()
    .map_err(|e| match e {
        Error::InvalidField { field, reason } if field == "q" => {
            PyValueError::new_err(format!("invalid `at`: {reason}"))
        }
        other => error(other),
    })?;
    let out = PyDict::new(py);
    out.set_item("system", entry.name)?;
    out.set_item("summary", entry.summary)?;
    let values = PyDict::new(py);
    for p in entry.parameters {
        let value = parsed
            .iter()
            .rev()
            .find(|(k, _)| k == p.name)
            .map_or(p.default, |(_, v)| *v);
        values.set_item(p.name, value)?;
    }
    out.set_item("parameters", values)?;
    out.set_item("coordinates", fields.coordinate_names())?;
    out.set_item("point", q.clone())?;
    out.set_item("dimension", n)?;
    out.set_item("fields", fields.count())?;
    let brackets = PyList::empty(py);
    for b in &result.brackets {
        let item = PyDict::new(py);
        item.set_item("name", &b.name)?;
        item.set_item("length", b.length)?;
        item.set_item("independent", b.independent)?;
        item.set_item("value", b.value.clone())?;
        brackets.append(item)?;
    }
    out.set_item("brackets", brackets)?;
    out.set_item("ranks", result.ranks.clone())?;
    out.set_item("growth_vector", result.growth_vector())?;
    out.set_item("relative_growth_vector", result.relative_growth_vector())?;
    out.set_item("degree_of_nonholonomy", result.degree_of_nonholonomy())?;
    out.set_item("regular", regular.regular)?;
    out.set_item("rank_condition", result.rank_condition())?;
    if let Some(flag) = flag {
        out.set_item("derived_flag", flag.dimensions)?;
    }
    Ok(out)
}

/// The native module `flathand._native`; the package `flathand` re-exports it.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<Plan>()?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan_many, m)?)?;
    m.add_function(wrap_pyfunction!(verify, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add("VerificationError", py.get_type::<VerificationError>())?;
    m.add("InfeasibleError", py.get_type::<InfeasibleError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
