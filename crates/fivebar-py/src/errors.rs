//! The exception classes and the one place where core errors become Python exceptions.

use fivebar_core::{Error, PathCause, SingularityKind};
use fivebar_sim::SimError;
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

create_exception!(
    fivebar,
    FiveBarError,
    PyValueError,
    "Base class of every error the 5-bar model raises (a ValueError)."
);
create_exception!(
    fivebar,
    NonFiniteError,
    FiveBarError,
    "An input was NaN or infinite."
);
create_exception!(
    fivebar,
    InvalidParameterError,
    FiveBarError,
    "A parameter is outside its valid range."
);
create_exception!(
    fivebar,
    ImpossibleGeometryError,
    InvalidParameterError,
    "The link lengths can never close the loop, whatever the motor angles."
);
create_exception!(
    fivebar,
    UnreachableError,
    FiveBarError,
    "A point is outside the workspace, or the chains cannot meet for these motor angles."
);
create_exception!(
    fivebar,
    SingularError,
    FiveBarError,
    "A configuration is closer to a singularity than the margin allows."
);
create_exception!(
    fivebar,
    PathRefusedError,
    FiveBarError,
    "A trajectory was refused up front (first offending time and cause)."
);
create_exception!(
    fivebar,
    SimulationError,
    FiveBarError,
    "A simulation could not be set up or run."
);

/// Where an error happened, for the message and the exception's attributes.
pub(crate) struct Site<'a> {
    /// The Python-facing function or method, e.g. `"FiveBar.inverse_kinematics"`.
    pub func: &'a str,
    /// The point of a batch (None for a single call).
    pub index: Option<usize>,
    /// The offending input, already formatted (e.g. `"p = [0.5, 0.9], mode (1, -1)"`).
    pub input: String,
}

/// Python name of a singularity kind (also used in `Singularity` results).
pub(crate) fn kind_name(kind: SingularityKind) -> &'static str {
    match kind {
        SingularityKind::TypeIRight => "type1_right",
        SingularityKind::TypeILeft => "type1_left",
        SingularityKind::TypeII => "type2",
    }
}

fn set(err: &PyErr, py: Python<'_>, name: &str, value: impl for<'py> IntoPyObject<'py>) {
    // Attributes are a convenience on top of the message: failing to set one must not hide
    // the error itself.
    let _ = err.value(py).setattr(name, value);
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
    let err = match e {
        Error::NonFinite { .. } => NonFiniteError::new_err(msg),
        Error::InvalidParameter { .. } => InvalidParameterError::new_err(msg),
        Error::ImpossibleGeometry => ImpossibleGeometryError::new_err(msg),
        Error::Unreachable => UnreachableError::new_err(msg),
        Error::Singular { .. } => SingularError::new_err(msg),
        Error::PathRefused { .. } => PathRefusedError::new_err(msg),
        _ => FiveBarError::new_err(msg),
    };
    set(&err, py, "index", site.index);
    match e {
        Error::NonFinite { what } => set(&err, py, "what", what),
        Error::InvalidParameter {
            name,
            expected,
            value,
        } => {
            set(&err, py, "name", name);
            set(&err, py, "expected", expected);
            set(&err, py, "value", value);
        }
        Error::Singular {
            kind,
            measure,
            margin,
        } => {
            set(&err, py, "kind", kind_name(kind));
            set(&err, py, "measure", measure);
            set(&err, py, "margin", margin);
        }
        Error::PathRefused { time, cause } => {
            set(&err, py, "time", time);
            let (name, kind, measure, margin) = match cause {
                PathCause::Unreachable => ("unreachable", None, None, None),
                PathCause::Singular {
                    kind,
                    measure,
                    margin,
                } => (
                    "singular",
                    Some(kind_name(kind)),
                    Some(measure),
                    Some(margin),
                ),
                PathCause::AssemblyChange => ("assembly_change", None, None, None),
                PathCause::NonFinite => ("non_finite", None, None, None),
                _ => ("other", None, None, None),
            };
            set(&err, py, "cause", name);
            set(&err, py, "kind", kind);
            set(&err, py, "measure", measure);
            set(&err, py, "margin", margin);
        }
        _ => {}
    }
    err
}

/// A core error from a single call with no extra context.
pub(crate) fn simple(py: Python<'_>, e: Error, func: &str) -> PyErr {
    core_error(
        py,
        e,
        &Site {
            func,
            index: None,
            input: String::new(),
        },
    )
}

/// An invalid parameter detected by the binding itself (the core has no constructor check
/// for it), raised like the core's own.
pub(crate) fn invalid(
    py: Python<'_>,
    func: &str,
    name: &'static str,
    expected: &'static str,
    value: f64,
) -> PyErr {
    simple(
        py,
        Error::InvalidParameter {
            name,
            expected,
            value,
        },
        func,
    )
}

/// The one conversion from a simulator error: core errors as above, bad settings as
/// `InvalidParameterError`, the rest as `SimulationError`, each with its fields as attributes.
pub(crate) fn sim_error(py: Python<'_>, e: SimError, func: &str) -> PyErr {
    let err = match e {
        SimError::Core(c) => return simple(py, c, func),
        SimError::InvalidScenario {
            name,
            expected,
            value,
        } => {
            let err = InvalidParameterError::new_err(format!("{func}: {e}"));
            set(&err, py, "name", name);
            set(&err, py, "expected", expected);
            set(&err, py, "value", value);
            err
        }
        SimError::Log { ref path, .. } => {
            let err = SimulationError::new_err(format!("{func}: {e}"));
            set(&err, py, "path", path.clone());
            err
        }
        SimError::PlantDiverged { time, gap } => {
            let err = SimulationError::new_err(format!("{func}: {e}"));
            set(&err, py, "time", time);
            set(&err, py, "gap", gap);
            err
        }
        _ => SimulationError::new_err(format!("{func}: {e}")),
    };
    set(&err, py, "index", None::<usize>);
    err
}

/// Registers the exception classes on the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("FiveBarError", py.get_type::<FiveBarError>())?;
    m.add("NonFiniteError", py.get_type::<NonFiniteError>())?;
    m.add(
        "InvalidParameterError",
        py.get_type::<InvalidParameterError>(),
    )?;
    m.add(
        "ImpossibleGeometryError",
        py.get_type::<ImpossibleGeometryError>(),
    )?;
    m.add("UnreachableError", py.get_type::<UnreachableError>())?;
    m.add("SingularError", py.get_type::<SingularError>())?;
    m.add("PathRefusedError", py.get_type::<PathRefusedError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    Ok(())
}
