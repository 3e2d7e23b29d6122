//! The model from data: `identify`, `identify_log`, `calibrate`, `plan_calibration_poses`,
//! `excitation` and their result classes. Conversion and error reporting only: every check and default
//! is `fivebar_fit`'s (and `fivebar_sim`'s for logs).

use std::path::PathBuf;

use fivebar_core::nalgebra::Vector2;
use fivebar_core::{ExcitationCheck, FourierSeries, FourierTrajectory, JointPath, MAX_HARMONICS};
use fivebar_sim::fivebar_fit::{
    Calibration, EXCITATION_DURATION, ExcitationOptions, FitSet, Identification, IdentifyOptions,
    PosePlan, Quantity, calibrate, design_excitation, identify, plan_poses,
};
use numpy::IntoPyArray;
use numpy::ndarray::Array2;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::control::DEFAULT_LIMIT;
use crate::convert::{
    Ctx, array2, assembly as parse_assembly, column, integer, mode as parse_mode, mode_tuple, rows2,
};
use crate::errors::{calibration_error, core_error_msg, excitation_error, identify_error};
use crate::rig::PyFiveBar;
use crate::traj::{Three, sample_at, sample_task};

crate::python_class! {
PyIdentification as "Identification" (frozen) { inner: Identification }
getters {
    base_names -> Vec<&'static str> = |s| s.inner.base_names.clone();
    relative_residual -> f64 = |s| s.inner.relative_residual;
    condition -> f64 = |s| s.inner.condition;
    samples_used -> usize = |s| s.inner.samples_used;
    friction -> bool = |s| s.inner.base_set.friction();
    model -> PyResult<PyFiveBar> = |s, py| {
        s.inner
            .model
            .map(|inner| PyFiveBar { inner })
            .map_err(|e| {
                core_error_msg(
                    py,
                    e,
                    format!("Identification.model: no rig has these base parameters: {e}"),
                    None,
                )
            })
    };
    base_parameters -> Bound<'py, PyAny> = |s, py| {
        s.inner
            .base_parameters
            .clone()
            .into_pyarray(py)
            .into_any()
    };
    std -> Bound<'py, PyAny> = |s, py| s.inner.std.clone().into_pyarray(py).into_any();
    residual_std -> Bound<'py, PyAny> = |s, py| {
        let [a, c] = s.inner.residual_std;
        vec![a, c].into_pyarray(py).into_any()
    };
}

    fn __repr__(&self) -> String {
        let i = &self.inner;
        let params: Vec<String> = i
            .base_names
            .iter()
            .zip(&i.base_parameters)
            .map(|(n, v)| format!("{n}={v:.6e}"))
            .collect();
        format!(
            "Identification({}, relative_residual={:.3e}, condition={:.3e}, samples_used={})",
            params.join(", "),
            i.relative_residual,
            i.condition,
            i.samples_used
        )
    }
}

#[doc = pydoc!("identify")]
#[pyfunction]
#[pyo3(name = "identify", signature = (t, theta_a, tau, model, *, assembly = None, friction = true),
    text_signature = "(t, theta_a, tau, model, *, assembly=-1, friction=True)")]
pub(crate) fn py_identify(
    py: Python<'_>,
    t: &Bound<'_, PyAny>,
    theta_a: &Bound<'_, PyAny>,
    tau: &Bound<'_, PyAny>,
    model: PyRef<'_, PyFiveBar>,
    assembly: Option<&Bound<'_, PyAny>>,
    friction: bool,
) -> PyResult<PyIdentification> {
    let t = column(t, "t")?;
    let theta = rows2(theta_a, "theta_a")?;
    let tau = rows2(tau, "tau")?;
    let (asm, _) = parse_assembly(assembly)?;
    let rig = model.inner;
    py.detach(|| identify(&t, &theta, &tau, &rig, asm, friction))
        .map(|inner| PyIdentification { inner })
        .map_err(|e| identify_error(py, e, "identify"))
}

#[doc = pydoc!("identify_log")]
#[pyfunction]
#[pyo3(signature = (path, model, *, assembly = None, friction = true),
    text_signature = "(path, model, *, assembly=-1, friction=True)")]
pub(crate) fn identify_log(
    py: Python<'_>,
    path: PathBuf,
    model: PyRef<'_, PyFiveBar>,
    assembly: Option<&Bound<'_, PyAny>>,
    friction: bool,
) -> PyResult<PyIdentification> {
    let (asm, _) = parse_assembly(assembly)?;
    let rig = model.inner;
    let bytes = py.detach(|| std::fs::read(&path))?;
    py.detach(|| {
        fivebar_sim::identify_log(&bytes, &rig, asm, friction, &IdentifyOptions::default())
    })
    .map(|inner| PyIdentification { inner })
    .map_err(|e| crate::errors::sim_error(py, e, "identify_log"))
}

/// A dict name -> value over the fitted quantities.
fn by_name<'py>(
    py: Python<'py>,
    names: &[Quantity],
    values: &[f64],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (q, v) in names.iter().zip(values) {
        d.set_item(q.name(), v)?;
    }
    Ok(d)
}

/// An (N, 2) array from rows.
fn table<'py>(py: Python<'py>, rows: &[[f64; 2]]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    let arr = Array2::from_shape_vec((rows.len(), 2), flat)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    Ok(arr.into_pyarray(py).into_any())
}

/// The fit set from Python names (None: the Rust default, everything).
fn fit_set(py: Python<'_>, fit: Option<Vec<String>>, func: &str) -> PyResult<FitSet> {
    match fit {
        None => Ok(FitSet::default()),
        Some(names) => FitSet::from_names(&names).map_err(|e| calibration_error(py, e, func)),
    }
}

crate::python_class! {
PyCalibration as "Calibration" (frozen) { inner: Calibration }
getters {
    residual_rms -> f64 = |s| s.inner.rms;
    fitted -> Vec<&'static str> = |s| s.inner.fitted.iter().map(|q| q.name()).collect();
    condition -> f64 = |s| s.inner.condition;
    iterations -> usize = |s| s.inner.iterations;
    model -> PyFiveBar = |s| PyFiveBar { inner: s.inner.rig };
    offsets -> Bound<'py, PyAny> = |s, py| array2(py, &s.inner.offsets);
    frame -> (f64, f64, f64) = |s| {
        let f = s.inner.frame;
        (f.x0, f.y0, f.phi)
    };
    std -> PyResult<Bound<'py, PyDict>> = |s, py| by_name(py, &s.inner.fitted, &s.inner.std);
}

    fn __repr__(&self) -> String {
        let c = &self.inner;
        let f = c.frame;
        format!(
            "Calibration(offsets=[{}, {}], frame=({}, {}, {}), residual_rms={:.3e}, fitted={:?})",
            c.offsets.x,
            c.offsets.y,
            f.x0,
            f.y0,
            f.phi,
            c.rms,
            self.fitted()
        )
    }
}

#[doc = pydoc!("calibrate")]
#[pyfunction]
#[pyo3(name = "calibrate", signature = (theta_a, p, model, *, mode = None, assembly = None, fit = None),
    text_signature = "(theta_a, p, model, *, mode=(1, -1), assembly=-1, fit=('l1', 'l2', 'l3', 'l4', 'd', 'offsets', 'frame'))")]
pub(crate) fn py_calibrate(
    py: Python<'_>,
    theta_a: &Bound<'_, PyAny>,
    p: &Bound<'_, PyAny>,
    model: PyRef<'_, PyFiveBar>,
    mode: Option<&Bound<'_, PyAny>>,
    assembly: Option<&Bound<'_, PyAny>>,
    fit: Option<Vec<String>>,
) -> PyResult<PyCalibration> {
    let f = "calibrate";
    let theta = rows2(theta_a, "theta_a")?;
    let pts = rows2(p, "p")?;
    let wm = parse_mode(mode)?;
    let (asm, _) = parse_assembly(assembly)?;
    let set = fit_set(py, fit, f)?;
    let rig = model.inner;
    py.detach(|| calibrate(&theta, &pts, &rig, wm, asm, &set))
        .map(|inner| PyCalibration { inner })
        .map_err(|e| calibration_error(py, e, f))
}

crate::python_class! {
PyPosePlan as "PosePlan" (frozen) { inner: PosePlan }
getters {
    fitted -> Vec<&'static str> = |s| s.inner.fitted.iter().map(|q| q.name()).collect();
    condition -> f64 = |s| s.inner.condition;
    theta_a -> PyResult<Bound<'py, PyAny>> = |s, py| table(py, &s.inner.theta_a);
    p -> PyResult<Bound<'py, PyAny>> = |s, py| table(py, &s.inner.p);
    expected_std -> PyResult<Bound<'py, PyDict>> =
        |s, py| by_name(py, &s.inner.fitted, &s.inner.expected_std);
}

    fn __len__(&self) -> usize {
        self.inner.theta_a.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "PosePlan({} poses, condition={:.3e}, fitted={:?})",
            self.inner.theta_a.len(),
            self.inner.condition,
            self.fitted()
        )
    }
}

#[doc = pydoc!("plan_calibration_poses")]
#[pyfunction]
#[pyo3(signature = (model, n, *, margin, noise, mode = None, assembly = None, fit = None),
    text_signature = "(model, n, *, margin, noise, mode=(1, -1), assembly=-1, fit=('l1', 'l2', 'l3', 'l4', 'd', 'offsets', 'frame'))")]
#[allow(clippy::too_many_arguments)]
pub(crate) fn plan_calibration_poses(
    py: Python<'_>,
    model: PyRef<'_, PyFiveBar>,
    n: &Bound<'_, PyAny>,
    margin: f64,
    noise: f64,
    mode: Option<&Bound<'_, PyAny>>,
    assembly: Option<&Bound<'_, PyAny>>,
    fit: Option<Vec<String>>,
) -> PyResult<PyPosePlan> {
    let f = "plan_calibration_poses";
    let n: usize = integer(n, f, "n", "a count >= 0")?;
    let wm = parse_mode(mode)?;
    let (asm, _) = parse_assembly(assembly)?;
    let set = fit_set(py, fit, f)?;
    let rig = model.inner;
    py.detach(|| plan_poses(&rig, n, wm, asm, margin, noise, &set))
        .map(|inner| PyPosePlan { inner })
        .map_err(|e| calibration_error(py, e, f))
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
    sin -> PyResult<Bound<'py, PyAny>> = |s, py| {
        let rows: Vec<[f64; 2]> = s.inner.series().sin.iter().map(|v| [v.x, v.y]).collect();
        table(py, &rows)
    };
    cos -> PyResult<Bound<'py, PyAny>> = |s, py| {
        let rows: Vec<[f64; 2]> = s.inner.series().cos.iter().map(|v| [v.x, v.y]).collect();
        table(py, &rows)
    };
    rig -> PyFiveBar = |s| PyFiveBar { inner: *s.inner.rig() };
}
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

    // The series, the modes and the check; unpickling checks the path again.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (PyFiveBar, ExcitationParts))> {
        let s = self.inner.series();
        let c = self.inner.check();
        let pair = |v: &Vector2<f64>| (v.x, v.y);
        let parts = (
            (
                s.base_frequency,
                pair(&s.offset),
                s.sin.iter().map(pair).collect(),
                s.cos.iter().map(pair).collect(),
                s.duration,
                s.fade,
            ),
            mode_tuple(self.inner.mode()),
            self.inner.assembly().sign().as_i8(),
            (c.margin, pair(&c.torque_limit), c.torque_share, c.step),
        );
        let rebuild = py
            .import("fivebar._native")?
            .getattr("_excitation_from_parts")?;
        Ok((rebuild, (self.rig(), parts)))
    }

    fn __repr__(&self) -> String {
        format!(
            "Excitation(duration={}, base_frequency={}, fade={}, mode={:?}, assembly={})",
            self.duration(),
            self.base_frequency(),
            self.fade(),
            self.mode(),
            self.assembly()
        )
    }
}

/// What pickles an [`PyExcitation`]: the series (base frequency, offset, sine and cosine
/// coefficients, duration, fade), the working and assembly modes and the check (margin,
/// torque limit, torque share, step).
type ExcitationParts = (
    (f64, (f64, f64), Vec<(f64, f64)>, Vec<(f64, f64)>, f64, f64),
    (i8, i8),
    i8,
    (f64, (f64, f64), f64, f64),
);

#[doc = pydoc!("_excitation_from_parts")]
#[pyfunction]
pub(crate) fn _excitation_from_parts(
    py: Python<'_>,
    rig: PyRef<'_, PyFiveBar>,
    parts: ExcitationParts,
) -> PyResult<PyExcitation> {
    let ((base_frequency, offset, sin, cos, duration, fade), m, asm, check) = parts;
    let coefficients =
        |v: Vec<(f64, f64)>, name: &str| -> PyResult<[Vector2<f64>; MAX_HARMONICS]> {
            let mut out = [Vector2::zeros(); MAX_HARMONICS];
            if v.len() != MAX_HARMONICS {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "{name} must have {MAX_HARMONICS} rows, got {}",
                    v.len()
                )));
            }
            for (o, (a, b)) in out.iter_mut().zip(v) {
                *o = Vector2::new(a, b);
            }
            Ok(out)
        };
    let series = FourierSeries {
        base_frequency,
        offset: Vector2::new(offset.0, offset.1),
        sin: coefficients(sin, "sin")?,
        cos: coefficients(cos, "cos")?,
        duration,
        fade,
    };
    let (margin, limit, torque_share, step) = check;
    let check = ExcitationCheck {
        margin,
        torque_limit: Vector2::new(limit.0, limit.1),
        torque_share,
        step,
    };
    let mode = parse_mode(Some(&pyo3::types::PyTuple::new(py, [m.0, m.1])?.into_any()))?;
    let (assembly, _) = parse_assembly(Some(&asm.into_pyobject(py)?.into_any()))?;
    let rig = rig.inner;
    py.detach(|| FourierTrajectory::new(rig, series, mode, assembly, check))
        .map(|inner| PyExcitation { inner })
        .map_err(|e| crate::errors::simple(py, e, "Excitation"))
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
    let wm = parse_mode(mode)?;
    let (asm, _) = parse_assembly(assembly)?;
    let seed: u64 = match seed {
        Some(s) => integer(s, "excitation", "seed", "an integer >= 0")?,
        None => 0,
    };
    let rig = model.inner;
    py.detach(|| {
        design_excitation(
            &rig,
            duration,
            torque_limit,
            wm,
            asm,
            seed,
            &ExcitationOptions::default(),
        )
    })
    .map(|inner| PyExcitation { inner })
    .map_err(|e| excitation_error(py, e, "excitation"))
}
