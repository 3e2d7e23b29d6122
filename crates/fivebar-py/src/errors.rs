//! The exception classes and the one place where core errors become Python exceptions.

use fivebar_core::Error;
use fivebar_sim::SimError;
use fivebar_sim::fivebar_fit::{CalibrationError as CalError, ExcitationError, IdentifyError};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The exception classes (name, base), declared with their docstrings (`pydoc!`) and
/// registered on the module from this one list.
macro_rules! exceptions {
    ($($name:ident($base:ident))+) => {
        $(create_exception!(fivebar, $name, $base, pydoc!($name));)+

        /// Registers the exception classes on the module.
        pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
            $(m.add(stringify!($name), m.py().get_type::<$name>())?;)+
            Ok(())
        }
    };
}

exceptions! {
    FiveBarError(PyValueError)
    NonFiniteError(FiveBarError)
    InvalidParameterError(FiveBarError)
    ImpossibleGeometryError(InvalidParameterError)
    UnreachableError(FiveBarError)
    SingularError(FiveBarError)
    PathRefusedError(FiveBarError)
    SimulationError(FiveBarError)
    IdentificationError(FiveBarError)
    CalibrationError(FiveBarError)
}

/// Where an error happened, for the message and the exception's attributes.
pub(crate) struct Site<'a> {
    /// The Python-facing function or method, e.g. `"FiveBar.inverse_kinematics"`.
    pub func: &'a str,
    /// The point of a batch (None for a single call).
    pub index: Option<usize>,
    /// The offending input, already formatted (e.g. `"p = [0.5, 0.9], mode (1, -1)"`).
    pub input: String,
}

/// Sets attributes named as the variables that hold them.
macro_rules! attrs {
    ($err:expr, $py:expr; $($name:ident),+) => {
        $(set(&$err, $py, stringify!($name), $name);)+
    };
}

fn set(err: &PyErr, py: Python<'_>, name: &str, value: impl for<'py> IntoPyObject<'py>) {
    // Attributes are a convenience on top of the message: failing to set one must not hide
    // the error itself.
    let _ = err.value(py).setattr(name, value);
}

/// Sets the fields of an error's variant as attributes of its exception, read from the
/// error's serde form, `{variant: {field: value}}` (a unit variant has none): a field that
/// is itself a variant with fields (a path's cause) adds those, and a `row` is the `index`.
fn set_fields(err: &PyErr, py: Python<'_>, e: &impl serde::Serialize) {
    fn set_all(err: &PyErr, py: Python<'_>, fields: &Bound<'_, PyAny>) {
        let Ok(fields) = fields.cast::<PyDict>() else {
            return;
        };
        for (k, v) in fields {
            if v.is_instance_of::<PyDict>() {
                set_all(err, py, &v);
            } else if let Ok(k) = k.extract::<&str>() {
                let _ = err
                    .value(py)
                    .setattr(if k == "row" { "index" } else { k }, v);
            }
        }
    }
    if let Ok(form) = pythonize::pythonize(py, e)
        && let Ok(variant) = form.cast::<PyDict>()
    {
        variant
            .values()
            .iter()
            .for_each(|fields| set_all(err, py, &fields));
    }
}

/// The one conversion from a core error to a Python exception, with the site in the message
/// and as attributes (`index`, and the variant's fields).
pub(crate) fn core_error(py: Python<'_>, e: Error, site: &Site<'_>) -> PyErr {
    let at = match site.index {
        Some(i) => format!("point {i}: "),
        None => String::new(),
    };
    let input = if site.input.is_empty() {
        String::new()
    } else {
        format!(" [{}]", site.input)
    };
    let msg = format!("{}: {at}{e}{input}", site.func);
    core_error_msg(py, e, msg, site.index)
}

/// A core error as its exception class, with a message of the caller's and `index`.
pub(crate) fn core_error_msg(py: Python<'_>, e: Error, msg: String, index: Option<usize>) -> PyErr {
    let err = match e {
        Error::NonFinite { .. } => NonFiniteError::new_err(msg),
        Error::InvalidParameter { .. } => InvalidParameterError::new_err(msg),
        Error::ImpossibleGeometry => ImpossibleGeometryError::new_err(msg),
        Error::Unreachable => UnreachableError::new_err(msg),
        Error::Singular { .. } => SingularError::new_err(msg),
        Error::PathRefused { .. } => PathRefusedError::new_err(msg),
        _ => FiveBarError::new_err(msg),
    };
    set(&err, py, "index", index);
    if let Error::PathRefused { .. } = e {
        // A cause that is no singularity has none of these.
        for k in ["kind", "measure", "margin"] {
            set(&err, py, k, None::<f64>);
        }
    }
    set_fields(&err, py, &e);
    err
}

/// A setting refused outside the core (a scenario's, a fit's, the binding's own reading of
/// an argument), raised as the core's invalid parameters are, with that message.
pub(crate) fn setting_error(
    py: Python<'_>,
    name: &'static str,
    expected: &'static str,
    value: f64,
    msg: String,
) -> PyErr {
    let e = Error::InvalidParameter {
        name,
        expected,
        value,
    };
    core_error_msg(py, e, msg, None)
}

/// An integer argument of `func` outside its range, raised like the core's invalid
/// parameters (the message's form, an InvalidParameterError with `name`, `expected` and
/// `value`, the int itself).
pub(crate) fn out_of_range(obj: &Bound<'_, PyAny>, func: &str, name: &str, range: &str) -> PyErr {
    let py = obj.py();
    let msg = format!("{func}: parameter {name} = {obj} is invalid: expected {range}");
    let err = InvalidParameterError::new_err(msg);
    set(&err, py, "index", None::<usize>);
    set(&err, py, "name", name.to_string());
    set(&err, py, "expected", range.to_string());
    set(&err, py, "value", obj.clone().unbind());
    err
}

/// An error of the Rust crates as its Python exception, raised as `func`'s: each `impl` is
/// the one conversion of its type.
pub(crate) trait Raise {
    fn raise(self, py: Python<'_>, func: &str) -> PyErr;
}

/// A result of the Rust crates as the binding returns it: `.or_raise(func)`.
pub(crate) trait OrRaise<T> {
    fn or_raise(self, func: &str) -> PyResult<T>;
}

impl<T, E: Raise> OrRaise<T> for Result<T, E> {
    fn or_raise(self, func: &str) -> PyResult<T> {
        // The GIL is held (taking it again is a counter's increment), or taken for the error.
        self.map_err(|e| Python::attach(|py| e.raise(py, func)))
    }
}

/// A core error from a single call with no extra context.
impl Raise for Error {
    fn raise(self, py: Python<'_>, func: &str) -> PyErr {
        let input = String::new();
        core_error(
            py,
            self,
            &Site {
                func,
                index: None,
                input,
            },
        )
    }
}

/// A simulator error: core errors as above, bad settings as `InvalidParameterError`, the
/// rest as `SimulationError`, each with its fields as attributes.
impl Raise for SimError {
    fn raise(self, py: Python<'_>, func: &str) -> PyErr {
        let e = self;
        let msg = format!("{func}: {e}");
        let err = match e {
            SimError::Core(c) => return c.raise(py, func),
            SimError::Identify(ie) => return ie.raise(py, func),
            SimError::InvalidScenario {
                name,
                expected,
                value,
            } => return setting_error(py, name, expected, value, msg),
            SimError::Log { ref path, .. } => {
                let err = SimulationError::new_err(msg);
                set(&err, py, "path", path.clone());
                err
            }
            SimError::PlantDiverged { time, gap } => {
                let err = SimulationError::new_err(msg);
                attrs!(err, py; time, gap);
                err
            }
            _ => SimulationError::new_err(msg),
        };
        set(&err, py, "index", None::<usize>);
        err
    }
}

/// A fit's refusal of its data: `cause` and the variant's fields as attributes.
fn with_cause(py: Python<'_>, err: PyErr, cause: &str, e: &impl serde::Serialize) -> PyErr {
    set(&err, py, "index", None::<usize>);
    set(&err, py, "cause", cause);
    set_fields(&err, py, e);
    err
}

/// An identification error: the core's refusal of a sample as the core's class (with
/// `index` the row), the rest as `IdentificationError` with `cause` and the variant's
/// fields as attributes.
impl Raise for IdentifyError {
    fn raise(self, py: Python<'_>, func: &str) -> PyErr {
        let e = self;
        let msg = format!("{func}: {e}");
        if let IdentifyError::Core { row, source } = e {
            return core_error_msg(py, source, msg, Some(row));
        }
        with_cause(py, IdentificationError::new_err(msg), e.cause(), &e)
    }
}

/// A calibration error: bad arguments as `InvalidParameterError`, the core's refusals as the
/// core's classes, the rest as `CalibrationError` with `cause` and the variant's fields as
/// attributes.
impl Raise for CalError {
    fn raise(self, py: Python<'_>, func: &str) -> PyErr {
        let e = self;
        let msg = format!("{func}: {e}");
        match e {
            CalError::ForwardKinematics { row, source } => {
                return core_error_msg(py, source, msg, Some(row));
            }
            CalError::InvalidRig(source) => return core_error_msg(py, source, msg, None),
            CalError::InvalidArgument {
                name,
                expected,
                value,
            } => return setting_error(py, name, expected, value, msg),
            _ => {}
        }
        with_cause(py, CalibrationError::new_err(msg), e.cause(), &e)
    }
}

/// An excitation design error: bad arguments as `InvalidParameterError`, a rest point or a
/// last candidate the model refused as the model's class (for a candidate,
/// `PathRefusedError` with its time and cause).
impl Raise for ExcitationError {
    fn raise(self, py: Python<'_>, func: &str) -> PyErr {
        let msg = format!("{func}: {self}");
        match self {
            ExcitationError::InvalidOption {
                name,
                expected,
                value,
            } => setting_error(py, name, expected, value, msg),
            ExcitationError::NoRestPoint(source) => core_error_msg(py, source, msg, None),
            ExcitationError::NoFeasibleTrajectory { last, .. } => {
                core_error_msg(py, last, msg, None)
            }
            _ => FiveBarError::new_err(msg),
        }
    }
}
