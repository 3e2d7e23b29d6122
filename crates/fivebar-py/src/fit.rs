//! The model from data: `identify`, `identify_log`, `calibrate`, `plan_calibration_poses`
//! (their results filled into the Python records of `fivebar._fit`), and `excitation` with
//! its class. Conversion and error reporting only: every check and default is
//! `fivebar_fit`'s (and `fivebar_sim`'s for logs).

use std::path::PathBuf;

use fivebar_core::{FourierTrajectory, JointPath};
use fivebar_sim::fivebar_fit::{
    Calibration, EXCITATION_DURATION, ExcitationOptions, FitSet, Identification, IdentifyOptions,
    PosePlan, Quantity, calibrate, design_excitation, identify, plan_poses,
};
use numpy::IntoPyArray;
use pyo3::IntoPyObjectExt;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use pythonize::{depythonize, pythonize};

use crate::control::DEFAULT_LIMIT;
use crate::convert::{
    Ctx, array2, assembly as parse_assembly, column, integer, mode as parse_mode, mode_tuple,
    rows2, table,
};
use crate::errors::{OrRaise, core_error_msg};
use crate::rig::PyFiveBar;
use crate::traj::{Three, sample_at, sample_task};

/// `fivebar._fit.Class(k=v, ...)`: a result as its Python record, which pickles.
macro_rules! record {
    ($py:expr, $class:literal { $($k:ident: $v:expr),+ $(,)? }) => {{
        let fields = PyDict::new($py);
        $(fields.set_item(stringify!($k), $v)?;)+
        $py.import("fivebar._fit")?.getattr($class)?.call((), Some(&fields))
    }};
}

/// An identification as `fivebar.Identification`; a model that no rig has is the error its
/// `model` raises.
fn identification(py: Python<'_>, i: Identification) -> PyResult<Bound<'_, PyAny>> {
    let model = match i.model {
        Ok(inner) => PyFiveBar { inner }.into_bound_py_any(py)?,
        Err(e) => {
            let msg = format!("Identification.model: no rig has these base parameters: {e}");
            let err = core_error_msg(py, e, msg, None);
            err.into_value(py).into_bound_py_any(py)?
        }
    };
    record!(py, "Identification" {
        base_names: i.base_names, base_parameters: i.base_parameters.into_pyarray(py),
        std: i.std.into_pyarray(py), relative_residual: i.relative_residual,
        residual_std: i.residual_std.to_vec().into_pyarray(py), condition: i.condition,
        samples_used: i.samples_used, friction: i.base_set.friction(), _model: model,
    })
}

#[doc = pydoc!("identify")]
#[pyfunction]
#[pyo3(name = "identify", signature = (t, theta_a, tau, model, *, assembly = None, friction = true),
    text_signature = "(t, theta_a, tau, model, *, assembly=-1, friction=True)")]
pub(crate) fn py_identify<'py>(
    py: Python<'py>,
    t: &Bound<'_, PyAny>,
    theta_a: &Bound<'_, PyAny>,
    tau: &Bound<'_, PyAny>,
    model: PyRef<'_, PyFiveBar>,
    assembly: Option<&Bound<'_, PyAny>>,
    friction: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let t = column(t, "t")?;
    let theta = rows2(theta_a, "theta_a")?;
    let tau = rows2(tau, "tau")?;
    let (asm, _) = parse_assembly(assembly, "identify")?;
    let rig = model.inner;
    let inner = py.detach(|| identify(&t, &theta, &tau, &rig, asm, friction));
    identification(py, inner.or_raise("identify")?)
}

#[doc = pydoc!("identify_log")]
#[pyfunction]
#[pyo3(signature = (path, model, *, assembly = None, friction = true),
    text_signature = "(path, model, *, assembly=-1, friction=True)")]
pub(crate) fn identify_log<'py>(
    py: Python<'py>,
    path: PathBuf,
    model: PyRef<'_, PyFiveBar>,
    assembly: Option<&Bound<'_, PyAny>>,
    friction: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let f = "identify_log";
    let (asm, _) = parse_assembly(assembly, f)?;
    let rig = model.inner;
    let bytes = py.detach(|| std::fs::read(&path))?;
    let options = IdentifyOptions::default();
    let inner = py.detach(|| fivebar_sim::identify_log(&bytes, &rig, asm, friction, &options));
    identification(py, inner.or_raise(f)?)
}

/// A dict name -> value (of the fitted quantities, of the base parameters).
fn by_name<'py, 'a>(
    py: Python<'py>,
    names: impl IntoIterator<Item = &'a str>,
    values: &[f64],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, v) in names.into_iter().zip(values) {
        d.set_item(name, v)?;
    }
    Ok(d)
}

/// The names of the fitted quantities.
fn names(q: &[Quantity]) -> impl Iterator<Item = &'static str> {
    q.iter().map(|q| q.name())
}

/// The fit set from Python names (None: the Rust default, everything).
fn fit_set(fit: Option<Vec<String>>, func: &str) -> PyResult<FitSet> {
    match fit {
        None => Ok(FitSet::default()),
        Some(names) => FitSet::from_names(&names).or_raise(func),
    }
}

/// A calibration as `fivebar.Calibration`.
fn calibration(py: Python<'_>, c: Calibration) -> PyResult<Bound<'_, PyAny>> {
    let f = c.frame;
    record!(py, "Calibration" {
        model: PyFiveBar { inner: c.rig }, offsets: array2(py, &c.offsets),
        frame: (f.x0, f.y0, f.phi), residual_rms: c.rms,
        std: by_name(py, names(&c.fitted), &c.std)?, fitted: names(&c.fitted).collect::<Vec<_>>(),
        condition: c.condition, iterations: c.iterations,
    })
}

#[doc = pydoc!("calibrate")]
#[pyfunction]
#[pyo3(name = "calibrate", signature = (theta_a, p, model, *, mode = None, assembly = None, fit = None),
    text_signature = "(theta_a, p, model, *, mode=(1, -1), assembly=-1, fit=('l1', 'l2', 'l3', 'l4', 'd', 'offsets', 'frame'))")]
pub(crate) fn py_calibrate<'py>(
    py: Python<'py>,
    theta_a: &Bound<'_, PyAny>,
    p: &Bound<'_, PyAny>,
    model: PyRef<'_, PyFiveBar>,
    mode: Option<&Bound<'_, PyAny>>,
    assembly: Option<&Bound<'_, PyAny>>,
    fit: Option<Vec<String>>,
) -> PyResult<Bound<'py, PyAny>> {
    let f = "calibrate";
    let theta = rows2(theta_a, "theta_a")?;
    let pts = rows2(p, "p")?;
    let wm = parse_mode(mode, f)?;
    let (asm, _) = parse_assembly(assembly, f)?;
    let set = fit_set(fit, f)?;
    let rig = model.inner;
    let inner = py.detach(|| calibrate(&theta, &pts, &rig, wm, asm, &set));
    calibration(py, inner.or_raise(f)?)
}

/// A pose plan as `fivebar.PosePlan`.
fn pose_plan(py: Python<'_>, p: PosePlan) -> PyResult<Bound<'_, PyAny>> {
    record!(py, "PosePlan" {
        theta_a: table(py, &p.theta_a)?, p: table(py, &p.p)?,
        expected_std: by_name(py, names(&p.fitted), &p.expected_std)?,
        fitted: names(&p.fitted).collect::<Vec<_>>(), condition: p.condition,
    })
}

#[doc = pydoc!("plan_calibration_poses")]
#[pyfunction]
#[pyo3(signature = (model, n, *, margin, noise, mode = None, assembly = None, fit = None),
    text_signature = "(model, n, *, margin, noise, mode=(1, -1), assembly=-1, fit=('l1', 'l2', 'l3', 'l4', 'd', 'offsets', 'frame'))")]
#[allow(clippy::too_many_arguments)]
pub(crate) fn plan_calibration_poses<'py>(
    py: Python<'py>,
    model: PyRef<'_, PyFiveBar>,
    n: &Bound<'_, PyAny>,
    margin: f64,
    noise: f64,
    mode: Option<&Bound<'_, PyAny>>,
    assembly: Option<&Bound<'_, PyAny>>,
    fit: Option<Vec<String>>,
) -> PyResult<Bound<'py, PyAny>> {
    let f = "plan_calibration_poses";
    let n: usize = integer(n, f, "n", "a count >= 0")?;
    let wm = parse_mode(mode, f)?;
    let (asm, _) = parse_assembly(assembly, f)?;
    let set = fit_set(fit, f)?;
    let rig = model.inner;
    let inner = py.detach(|| plan_poses(&rig, n, wm, asm, margin, noise, &set));
    pose_plan(py, inner.or_raise(f)?)
}

crate::python_class! {
PyExcitation as "Excitation" (frozen) { inner: FourierTrajectory<f64> }
getters {
    duration -> f64 = |s| s.inner.duration();
    base_frequency -> f64 = |s| s.inner.series().base_frequency;
    fade -> f64 = |s| s.inner.series().fade;
    mode -> (i8, i8) = |s| mode_tuple(s.inner.mode());
    assembly -> i8 = |s| s.inner.assembly().sign().as_i8();
    offset -> Bound<'py, PyAny> = |s, py| array2(py, &s.inner.series().offset);
    sin -> PyResult<Bound<'py, PyAny>> = |s, py| table(py, &s.inner.series().sin.map(Into::into));
    cos -> PyResult<Bound<'py, PyAny>> = |s, py| table(py, &s.inner.series().cos.map(Into::into));
    rig -> PyFiveBar = |s| PyFiveBar { inner: *s.inner.rig() };
}
    repr |s, py| [duration, base_frequency, fade, mode, assembly];
    #[doc = pydoc!("Excitation", sample)]
    fn sample<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Three<'py>> {
        let traj = &self.inner;
        sample_at(py, "Excitation.sample", t, Ctx::Mode(traj.mode()), |t| {
            let j = traj.sample(t)?;
            Ok([j.theta, j.omega, j.alpha])
        })
    }

    #[doc = pydoc!("Excitation", task)]
    fn task<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Three<'py>> {
        sample_task(py, "Excitation.task", t, |t| self.inner.try_task(t))
    }

    fn __eq__(&self, other: PyRef<'_, Self>) -> bool {
        self.inner == other.inner
    }

    // The series, the check and the modes; unpickling checks the path again.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let t = &self.inner;
        let parts = (pythonize(py, t.series()), pythonize(py, &t.check()));
        let parts = (parts.0?, parts.1?, mode_tuple(t.mode()), t.assembly().sign().as_i8());
        let rebuild = py.import("fivebar._native")?.getattr("_excitation_from_parts")?;
        Ok((rebuild, (self.rig(), parts).into_pyobject(py)?.into_any()))
    }
}

type Any<'py> = Bound<'py, PyAny>;

#[doc = pydoc!("_excitation_from_parts")]
#[pyfunction]
pub(crate) fn _excitation_from_parts<'py>(
    py: Python<'py>,
    rig: PyRef<'py, PyFiveBar>,
    parts: (Any<'py>, Any<'py>, Any<'py>, Any<'py>),
) -> PyResult<PyExcitation> {
    let (series, check, mode, assembly) = parts;
    let bad = |e: pythonize::PythonizeError| PyValueError::new_err(format!("Excitation: {e}"));
    let series = depythonize(&series).map_err(bad)?;
    let check = depythonize(&check).map_err(bad)?;
    let f = "Excitation";
    let mode = parse_mode(Some(&mode), f)?;
    let (assembly, _) = parse_assembly(Some(&assembly), f)?;
    let rig = rig.inner;
    let inner = py.detach(|| FourierTrajectory::new(rig, series, mode, assembly, check));
    Ok(PyExcitation {
        inner: inner.or_raise(f)?,
    })
}

#[doc = pydoc!("excitation")]
#[pyfunction]
#[pyo3(signature = (model, duration = EXCITATION_DURATION, *, torque_limit = DEFAULT_LIMIT, mode = None, assembly = None, seed = None),
    text_signature = "(model, duration=20.0, *, torque_limit=1.0, mode=(1, -1), assembly=-1, seed=0)")]
pub(crate) fn excitation(
    py: Python<'_>,
    model: PyRef<'_, PyFiveBar>,
    duration: f64,
    torque_limit: f64,
    mode: Option<&Bound<'_, PyAny>>,
    assembly: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyExcitation> {
    let f = "excitation";
    let wm = parse_mode(mode, f)?;
    let (asm, _) = parse_assembly(assembly, f)?;
    let seed: u64 = match seed {
        Some(s) => integer(s, f, "seed", "an integer >= 0")?,
        None => 0,
    };
    let (rig, options) = (model.inner, ExcitationOptions::default());
    let inner =
        py.detach(|| design_excitation(&rig, duration, torque_limit, wm, asm, seed, &options));
    Ok(PyExcitation {
        inner: inner.or_raise(f)?,
    })
}
