//! Task-space control: `fivebar.Impedance`, a spring and damper at P through J^T.

use fivebar_core::{Compensation, Impedance, TaskController, TaskPoint};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyString};

use crate::control::{DEFAULT_LIMIT, PyControlOutput, measured, one_pair, pair_or, tuple2};
use crate::convert::{Gain, assembly as parse_assembly, choices, gain, matrix_rows, table};
use crate::errors::OrRaise;
use crate::rig::PyFiveBar;

/// `compensate` as given: True (gravity and friction), False (none), or a name.
fn parse_compensation(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Compensation> {
    let Some(obj) = obj else {
        // The spec's default, compensate=True.
        return Ok(Compensation::GravityFriction);
    };
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(if b.is_true() {
            Compensation::GravityFriction
        } else {
            Compensation::None
        });
    }
    if let Ok(s) = obj.cast::<PyString>() {
        let s = s.to_cow()?;
        return Compensation::from_name(&s).ok_or_else(|| {
            let names = choices(Compensation::ALL.map(Compensation::name));
            PyValueError::new_err(format!(
                "compensate must be True, False, {names}, got {s:?}"
            ))
        });
    }
    Err(PyTypeError::new_err(format!(
        "compensate must be a bool or a name, got {}",
        obj.get_type().name()?
    )))
}

crate::python_class! {
PyImpedance as "Impedance" () { inner: Impedance<f64> }
getters {
    limit -> (f64, f64) = |s| tuple2(s.inner.limit());
    assembly -> i8 = |s| s.inner.assembly.sign().as_i8();
    compensation -> &'static str = |s| s.inner.compensation.name();
    guard -> f64 = |s| s.inner.guard();
    model -> PyFiveBar = |s| PyFiveBar { inner: s.inner.model };
    stiffness -> PyResult<Bound<'py, PyAny>> = |s, py| table(py, &matrix_rows(s.inner.stiffness()));
    damping -> PyResult<Bound<'py, PyAny>> = |s, py| table(py, &matrix_rows(s.inner.damping()));
}
    // The gains as rows (nested lists), which the repr writes as `eval` reads them back.
    args |s, py| [
        model, stiffness = matrix_rows(s.inner.stiffness()), damping = matrix_rows(s.inner.damping()), limit,
        assembly, compensate = s.compensation(), guard,
    ];
    #[new]
    #[pyo3(signature = (model, stiffness, damping, limit = None, assembly = None, compensate = None, guard = None),
        text_signature = "(model, stiffness, damping, limit=1.0, assembly=-1, compensate=True, guard=None)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: PyRef<'_, PyFiveBar>,
        stiffness: &Bound<'_, PyAny>,
        damping: &Bound<'_, PyAny>,
        limit: Option<&Bound<'_, PyAny>>,
        assembly: Option<&Bound<'_, PyAny>>,
        compensate: Option<&Bound<'_, PyAny>>,
        guard: Option<f64>,
    ) -> PyResult<Self> {
        let f = "Impedance";
        let k = gain(stiffness, "stiffness")?;
        let d = gain(damping, "damping")?;
        let limit = pair_or(limit, "limit", DEFAULT_LIMIT)?;
        let (asm, _) = parse_assembly(assembly, f)?;
        let compensation = parse_compensation(compensate)?;
        let rig = model.inner;
        let inner = match (&k, &d) {
            (Gain::Diagonal(k), Gain::Diagonal(d)) => Impedance::new(rig, asm, *k, *d, limit),
            _ => Impedance::with_matrices(rig, asm, k.matrix(), d.matrix(), limit),
        }
        .or_raise(f)?
        .with_compensation(compensation);
        let inner = match guard {
            Some(g) => inner.with_guard(g).or_raise(f)?,
            None => inner,
        };
        Ok(Self { inner })
    }

    #[doc = pydoc!("Impedance", step)]
    #[pyo3(signature = (theta, omega, p_d, v_d = None, a_d = None, force = None))]
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        theta: &Bound<'_, PyAny>,
        omega: &Bound<'_, PyAny>,
        p_d: &Bound<'_, PyAny>,
        v_d: Option<&Bound<'_, PyAny>>,
        a_d: Option<&Bound<'_, PyAny>>,
        force: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyControlOutput> {
        let measured = measured(theta, omega)?;
        let desired = TaskPoint {
            p: one_pair(Some(p_d), "p_d")?,
            v: one_pair(v_d, "v_d")?,
            a: one_pair(a_d, "a_d")?,
        };
        let force = one_pair(force, "force")?;
        let inner = TaskController::step(&mut self.inner, &measured, &desired, force);
        Ok(PyControlOutput { inner: inner.or_raise("Impedance.step")? })
    }

    #[doc = pydoc!("Impedance", reset)]
    fn reset(&mut self) {
        TaskController::reset(&mut self.inner);
    }
}
