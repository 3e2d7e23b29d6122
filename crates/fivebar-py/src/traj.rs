//! Trajectories: the paper's circle, point-to-point moves, and their checked joint-space form.

use fivebar_core::nalgebra::Vector2;
use fivebar_core::{Circle, JointPath, JointTrajectory, PointToPoint, TaskPoint, TaskTrajectory};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

use crate::convert::{Ctx, Input, mode as parse_mode, mode_tuple, numbers, run, tuple2};
use crate::errors::OrRaise;
use crate::rig::PyFiveBar;

/// The task-space paths the binding knows: the simulator's own path type.
pub(crate) use fivebar_sim::TrajectorySpec as Path;

/// The path as its Python object.
pub(crate) fn path_to_py(path: Path, py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    Ok(match path {
        Path::Circle(inner) => Bound::new(py, PyCircle { inner })?.into_any(),
        Path::PointToPoint(inner) => Bound::new(py, PyPointToPoint { inner })?.into_any(),
        Path::Excitation { .. } => {
            return Err(pyo3::exceptions::PyTypeError::new_err(
                "excitation scenarios are not exposed to Python yet",
            ));
        }
    })
}

/// A Circle or PointToPoint object as a path.
pub(crate) fn path_from_py(obj: &Bound<'_, PyAny>) -> PyResult<Path> {
    if let Ok(c) = obj.cast::<PyCircle>() {
        return Ok(Path::Circle(c.get().inner));
    }
    if let Ok(p) = obj.cast::<PyPointToPoint>() {
        return Ok(Path::PointToPoint(p.get().inner));
    }
    Err(PyTypeError::new_err(format!(
        "path must be a fivebar.Circle or a fivebar.PointToPoint, got {}",
        obj.get_type().name()?
    )))
}

/// Three outputs: (p, v, a) or (theta, omega, alpha).
pub(crate) type Three<'py> = (Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>);

/// Samples `f` (three pairs at a time) at one time or many.
pub(crate) fn sample_at<'py, F>(
    py: Python<'py>,
    func: &'static str,
    t: &Bound<'py, PyAny>,
    ctx: Ctx,
    f: F,
) -> PyResult<Three<'py>>
where
    F: Fn(f64) -> Result<[Vector2<f64>; 3], fivebar_core::Error> + Sync,
{
    let ts = Input::scalars(t, "t")?;
    let v = [ts.view()];
    let [a, b, c] = run(py, func, &v, ctx, [&[2], &[2], &[2]], |i| {
        let [a, b, c] = f(v[0].scalar(i))?;
        Ok([a.x, a.y, b.x, b.y, c.x, c.y])
    })?;
    Ok((a, b, c))
}

/// Samples a task path at one time or many, as (p, v, a).
pub(crate) fn sample_task<'py, F>(
    py: Python<'py>,
    func: &'static str,
    t: &Bound<'py, PyAny>,
    f: F,
) -> PyResult<Three<'py>>
where
    F: Fn(f64) -> Result<TaskPoint<f64>, fivebar_core::Error> + Sync,
{
    sample_at(py, func, t, Ctx::None, |t| {
        let x = f(t)?;
        Ok([x.p, x.v, x.a])
    })
}

crate::python_class! {
PyCircle as "Circle" (frozen) { pub(crate) inner: Circle<f64> }
getters {
    center -> (f64, f64) = |s| tuple2(&s.inner.center);
    diameter -> f64 = |s| s.inner.diameter;
    speed -> f64 = |s| s.inner.speed;
    duration -> f64 = |s| s.inner.duration;
    start_phase -> f64 = |s| s.inner.start_phase;
    ramp -> f64 = |s| s.inner.ramp;
    rate -> f64 = |s| s.inner.rate();
}
    hashable args |s, py| [center, diameter, speed, duration, start_phase, ramp];
    #[new]
    #[pyo3(signature = (center, diameter, speed, duration, start_phase = None, ramp = Circle::<f64>::PAPER_RAMP),
        text_signature = "(center, diameter, speed, duration, start_phase=None, ramp=0.5)")]
    fn new(
        center: &Bound<'_, PyAny>,
        diameter: f64,
        speed: f64,
        duration: f64,
        start_phase: Option<f64>,
        ramp: f64,
    ) -> PyResult<Self> {
        // Default: start where the paper's circle does, at the bottom.
        let start_phase = start_phase.unwrap_or(Circle::paper(duration).start_phase);
        let center = Vector2::from(numbers::<2>(center, "center")?);
        let inner = Circle::new(center, diameter, speed, duration, start_phase, ramp);
        Ok(Self { inner: inner.or_raise("Circle")? })
    }

    #[doc = pydoc!("Circle", paper)]
    #[staticmethod]
    fn paper(duration: f64) -> PyResult<Self> {
        Ok(Self { inner: Circle::paper(duration).checked().or_raise("Circle.paper")? })
    }

    #[doc = pydoc!("Circle", sample)]
    fn sample<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Three<'py>> {
        sample_task(py, "Circle.sample", t, |t| self.inner.try_sample(t))
    }
}

/// A move's `start` and `end` points.
pub(crate) fn endpoints(
    start: &Bound<'_, PyAny>,
    end: &Bound<'_, PyAny>,
) -> PyResult<[Vector2<f64>; 2]> {
    Ok([
        numbers::<2>(start, "start")?.into(),
        numbers::<2>(end, "end")?.into(),
    ])
}

crate::python_class! {
PyPointToPoint as "PointToPoint" (frozen) { pub(crate) inner: PointToPoint<f64> }
getters {
    start -> (f64, f64) = |s| tuple2(&s.inner.start);
    end -> (f64, f64) = |s| tuple2(&s.inner.end);
    duration -> f64 = |s| s.inner.duration;
}
    hashable args |s, py| [start, end, duration];
    #[new]
    fn new(start: &Bound<'_, PyAny>, end: &Bound<'_, PyAny>, duration: f64) -> PyResult<Self> {
        let [start, end] = endpoints(start, end)?;
        Ok(Self { inner: PointToPoint::new(start, end, duration).or_raise("PointToPoint")? })
    }

    #[doc = pydoc!("PointToPoint", sample)]
    fn sample<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Three<'py>> {
        sample_task(py, "PointToPoint.sample", t, |t| self.inner.try_sample(t))
    }
}

crate::python_class! {
PyJointTrajectory as "JointTrajectory" (frozen) {
    pub(crate) inner: JointTrajectory<f64, Path>,
    pub(crate) margin: f64,
    pub(crate) step: f64,
}
getters {
    duration -> f64 = |s| s.inner.duration();
    mode -> (i8, i8) = |s| mode_tuple(s.inner.mode());
    assembly -> i8 = |s| s.inner.assembly().sign().as_i8();
    margin -> f64 = |s| s.margin;
    step -> f64 = |s| s.step;
    rig -> PyFiveBar = |s| PyFiveBar { inner: *s.inner.rig() };
    path -> PyResult<Bound<'py, PyAny>> = |s, py| path_to_py(*s.inner.path(), py);
}
    args |s, py| [rig, path(py), mode, margin, step];
    #[new]
    #[pyo3(signature = (rig, path, mode = None, margin = fivebar_core::PATH_MARGIN, step = fivebar_core::PATH_STEP), text_signature = "(rig, path, mode=(1, -1), margin=0.05, step=1e-3)")]
    fn new(
        py: Python<'_>,
        rig: PyRef<'_, PyFiveBar>,
        path: &Bound<'_, PyAny>,
        mode: Option<&Bound<'_, PyAny>>,
        margin: f64,
        step: f64,
    ) -> PyResult<Self> {
        let f = "JointTrajectory";
        let wm = parse_mode(mode, f)?;
        let path = path_from_py(path)?;
        let rig = rig.inner;
        // The check walks the whole path: long for long paths, so without the GIL.
        let inner = py
            .detach(|| JointTrajectory::new(rig, path, wm, margin, step))
            .or_raise(f)?;
        Ok(Self {
            inner,
            margin,
            step,
        })
    }

    #[doc = pydoc!("JointTrajectory", sample)]
    fn sample<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Three<'py>> {
        let traj = &self.inner;
        sample_at(
            py,
            "JointTrajectory.sample",
            t,
            Ctx::Mode(traj.mode()),
            |t| {
                let j = traj.sample(t)?;
                Ok([j.theta, j.omega, j.alpha])
            },
        )
    }

    #[doc = pydoc!("JointTrajectory", task)]
    fn task<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Three<'py>> {
        sample_task(py, "JointTrajectory.task", t, |t| self.inner.try_task(t))
    }
}
