//! Closed-loop runs on the rapier plant: scenarios, and `simulate` with its MCAP log.

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::PathBuf;

use fivebar_core::FiveBar;
use fivebar_sim::log::read_log;
use fivebar_sim::record::{COLUMNS, Kind, Stored, Values};
use fivebar_sim::{
    ControllerSpec, CtGains, CtLaw, ImpedanceGains, PdGains, Scenario, ScoreWindow, Series,
    VelocityEstimate,
};
use numpy::IntoPyArray;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{choices, integer, mode as parse_mode, mode_tuple, numbers};
use crate::errors::OrRaise;
use crate::rig::PyFiveBar;
use crate::traj::{path_from_py, path_to_py};

crate::python_class! {
#[derive(Clone, Copy)]
PyPdGains as "PdGains" (frozen) { gains: PdGains }
getters {
    kp -> f64 = |s| s.gains.kp;
    kd -> f64 = |s| s.gains.kd;
    ki -> f64 = |s| s.gains.ki;
    name -> &'static str = |s| ControllerSpec::Pd(s.gains).name();
}
    hashable args |s, py| [kp, kd, ki];
    #[new]
    #[pyo3(signature = (kp = None, kd = None, ki = None))]
    fn new(kp: Option<f64>, kd: Option<f64>, ki: Option<f64>) -> PyResult<Self> {
        let d = PdGains::TUNED;
        let gains = PdGains::new(kp.unwrap_or(d.kp), kd.unwrap_or(d.kd), ki.unwrap_or(d.ki));
        Ok(Self { gains: gains.or_raise("PdGains")? })
    }
}

crate::python_class! {
#[derive(Clone, Copy)]
PyCtGains as "ComputedTorqueGains" (frozen) {
    gains: CtGains,
    law: CtLaw,
}
getters {
    natural_frequency -> f64 = |s| s.gains.natural_frequency;
    damping -> f64 = |s| s.gains.damping;
    kp -> f64 = |s| s.law.outer_gains(s.gains).0;
    kd -> f64 = |s| s.law.outer_gains(s.gains).1;
    law -> &'static str = |s| s.law.name();
    name -> &'static str = |s| s.law.spec(s.gains).name();
}
    hashable args |s, py| [natural_frequency, damping, law];
    #[new]
    #[pyo3(signature = (natural_frequency = None, damping = None, law = "computed_torque"))]
    fn new(natural_frequency: Option<f64>, damping: Option<f64>, law: &str) -> PyResult<Self> {
        let law = CtLaw::from_name(law).ok_or_else(|| {
            let names = choices(CtLaw::ALL.map(CtLaw::name));
            PyValueError::new_err(format!("law must be {names}, got {law:?}"))
        })?;
        let tuned = law.tuned();
        let wn = natural_frequency.unwrap_or(tuned.natural_frequency);
        let gains = law.gains(wn, damping.unwrap_or(tuned.damping));
        let gains = gains.or_raise("ComputedTorqueGains")?;
        Ok(Self { gains, law })
    }
}

fn controller_spec(obj: Option<&Bound<'_, PyAny>>) -> PyResult<ControllerSpec> {
    let Some(obj) = obj else {
        return Ok(ControllerSpec::COMPUTED_TORQUE);
    };
    if let Ok(g) = obj.cast::<PyPdGains>() {
        return Ok(ControllerSpec::Pd(g.get().gains));
    }
    if let Ok(g) = obj.cast::<PyCtGains>() {
        let g = g.get();
        return Ok(g.law.spec(g.gains));
    }
    let kinds = || {
        let names = ControllerSpec::TUNED.map(|(name, _)| format!("{name:?}"));
        names.join(", ")
    };
    if let Ok(s) = obj.extract::<String>() {
        return ControllerSpec::tuned(&s).ok_or_else(|| {
            PyValueError::new_err(format!(
                "controller must be one of {}, a PdGains or a ComputedTorqueGains, got {s:?}",
                kinds()
            ))
        });
    }
    Err(PyTypeError::new_err(format!(
        "controller must be a PdGains or a ComputedTorqueGains (or one of {}), got {}",
        kinds(),
        obj.get_type().name()?
    )))
}

fn controller_py<'py>(py: Python<'py>, c: ControllerSpec) -> PyResult<Bound<'py, PyAny>> {
    if let Some((law, gains)) = c.computed_torque() {
        return Ok(Bound::new(py, PyCtGains { gains, law })?.into_any());
    }
    Ok(match c {
        ControllerSpec::Pd(gains) => Bound::new(py, PyPdGains { gains })?.into_any(),
        // Python builds impedance scenarios from the string only, with the stiff gains.
        ControllerSpec::Impedance(g) if g == ImpedanceGains::STIFF => {
            pyo3::types::PyString::new(py, "impedance").into_any()
        }
        other => {
            return Err(PyTypeError::new_err(format!(
                "impedance gains other than the stiff default are not exposed to Python: {other}"
            )));
        }
    })
}

crate::python_class! {
#[derive(Clone, Copy)]
PyScenario as "Scenario" (frozen) { pub(crate) inner: Scenario }
getters {
    mode -> (i8, i8) = |s| mode_tuple(s.inner.mode);
    path_margin -> f64 = |s| s.inner.path_margin;
    torque_limit -> f64 = |s| s.inner.torque_limit;
    control_rate -> f64 = |s| s.inner.control_rate;
    substeps -> u32 = |s| s.inner.substeps;
    solver_iterations -> usize = |s| s.inner.solver_iterations;
    encoder_counts -> u32 = |s| s.inner.encoder_counts;
    feedforward_lead -> f64 = |s| s.inner.feedforward_lead;
    scene_rate -> f64 = |s| s.inner.scene_rate;
    duration -> f64 = |s| s.inner.duration;
    score -> (f64, f64) = |s| (s.inner.score.start, s.inner.score.end);
    control_period -> f64 = |s| s.inner.control_period();
    physics_step -> f64 = |s| s.inner.physics_step();
    steps -> usize = |s| s.inner.steps();
    plant -> PyResult<PyFiveBar> = |s| rig(&s.inner.plant);
    model -> PyResult<PyFiveBar> = |s| rig(&s.inner.model);
    trajectory -> PyResult<Bound<'py, PyAny>> = |s, py| path_to_py(s.inner.trajectory, py);
    controller -> PyResult<Bound<'py, PyAny>> = |s, py| controller_py(py, s.inner.controller);
    velocity -> &'static str = |s| s.inner.velocity.kind();
    observer_bandwidth_hz -> Option<f64> = |s| s.inner.velocity.bandwidth_hz();
}
    kwargs |s, py| [
        plant = s.plant()?, model = s.model()?, trajectory(py), mode, path_margin, controller(py),
        torque_limit, control_rate, substeps, solver_iterations, encoder_counts, velocity,
        observer_bandwidth_hz, feedforward_lead, scene_rate, duration, score,
    ];
    #[new]
    #[pyo3(signature = (*, plant = None, model = None, trajectory = None, mode = None,
        path_margin = None, controller = None, torque_limit = None, control_rate = None,
        substeps = None, solver_iterations = None, encoder_counts = None, velocity = None,
        observer_bandwidth_hz = None, feedforward_lead = None, scene_rate = None, duration = None,
        score = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        plant: Option<PyRef<'_, PyFiveBar>>,
        model: Option<PyRef<'_, PyFiveBar>>,
        trajectory: Option<&Bound<'_, PyAny>>,
        mode: Option<&Bound<'_, PyAny>>,
        path_margin: Option<f64>,
        controller: Option<&Bound<'_, PyAny>>,
        torque_limit: Option<f64>,
        control_rate: Option<f64>,
        substeps: Option<&Bound<'_, PyAny>>,
        solver_iterations: Option<&Bound<'_, PyAny>>,
        encoder_counts: Option<&Bound<'_, PyAny>>,
        velocity: Option<&str>,
        observer_bandwidth_hz: Option<f64>,
        feedforward_lead: Option<f64>,
        scene_rate: Option<f64>,
        duration: Option<f64>,
        score: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let f = "Scenario";
        let mut s = Scenario::paper(controller_spec(controller)?);
        if let Some(p) = &plant {
            s.plant = *p.inner.params();
            s.model = s.plant;
        }
        if let Some(m) = &model {
            s.model = *m.inner.params();
        }
        if let Some(t) = trajectory {
            s = s.with_trajectory(path_from_py(t)?);
        }
        if let Some(d) = duration {
            s = s.with_duration(d);
        }
        if let Some(w) = score {
            let [start, end] = numbers::<2>(w, "score")?;
            s.score = ScoreWindow { start, end };
        }
        if mode.is_some() {
            s.mode = parse_mode(mode, f)?;
        }
        let count = |v, name| integer::<u32>(v, f, name, "an integer in [0, 2^32)");
        // The plain numbers, each left at the paper's value when not given.
        macro_rules! set {
            ($($field:ident),+) => { $(if let Some(v) = $field { s.$field = v; })+ };
        }
        set!(path_margin, torque_limit, control_rate, feedforward_lead, scene_rate);
        if let Some(v) = substeps {
            s.substeps = count(v, "substeps")?;
        }
        if let Some(v) = solver_iterations {
            s.solver_iterations = count(v, "solver_iterations")? as usize;
        }
        if let Some(v) = encoder_counts {
            s.encoder_counts = count(v, "encoder_counts")?;
        }
        let bandwidth = s.velocity.bandwidth_hz();
        let bandwidth = observer_bandwidth_hz
            .or(bandwidth)
            .unwrap_or(VelocityEstimate::OBSERVER_BANDWIDTH_HZ);
        let kind = velocity.unwrap_or(s.velocity.kind());
        s.velocity = VelocityEstimate::from_kind(kind, bandwidth).ok_or_else(|| {
            let kinds = choices(VelocityEstimate::all(bandwidth).map(|v| v.kind()));
            PyValueError::new_err(format!("velocity must be {kinds}, got {kind:?}"))
        })?;
        s.validate().or_raise(f)?;
        Ok(Self { inner: s })
    }

    #[doc = pydoc!("Scenario", paper)]
    #[staticmethod]
    #[pyo3(signature = (controller = None))]
    fn paper(controller: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        Ok(Self {
            inner: Scenario::paper(controller_spec(controller)?),
        })
    }

    #[doc = pydoc!("Scenario", circle)]
    #[staticmethod]
    #[pyo3(signature = (controller = None, scored_turns = None))]
    fn circle(
        controller: Option<&Bound<'_, PyAny>>,
        scored_turns: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let turns: u32 = match scored_turns {
            Some(n) => integer(n, "Scenario.circle", "scored_turns", "an integer in [1, 2^32)")?,
            None => Scenario::PAPER_SCORED_TURNS,
        };
        Ok(Self {
            inner: Scenario::circle(controller_spec(controller)?, turns),
        })
    }

    #[doc = pydoc!("Scenario", point_to_point)]
    #[staticmethod]
    #[pyo3(signature = (start, end, move_time, hold = 0.5, controller = None))]
    fn point_to_point(
        start: &Bound<'_, PyAny>,
        end: &Bound<'_, PyAny>,
        move_time: f64,
        hold: f64,
        controller: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let [start, end] = crate::traj::endpoints(start, end)?;
        let c = controller_spec(controller)?;
        let inner = Scenario::point_to_point(c, start, end, move_time, hold);
        Ok(Self { inner: inner.or_raise("Scenario.point_to_point")? })
    }

    #[doc = pydoc!("Scenario", replace)]
    #[pyo3(signature = (**changes))]
    fn replace<'py>(
        slf: &Bound<'py, Self>,
        changes: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let kw = slf.get().kwargs(slf.py())?;
        if let Some(ch) = changes
            && ch.contains("trajectory")?
        {
            for k in ["duration", "score"] {
                if !ch.contains(k)? {
                    kw.del_item(k)?;
                }
            }
        }
        crate::convert::replace(
            slf.get_type().as_any(),
            kw,
            changes,
            "Scenario.replace",
            "setting",
        )
    }
}

fn rig(p: &fivebar_core::Params<f64>) -> PyResult<PyFiveBar> {
    let inner = FiveBar::new(*p).or_raise("Scenario")?;
    Ok(PyFiveBar { inner })
}

/// Ticks between checks for Ctrl-C during a run (about a quarter second of simulated time).
const SIGNAL_CHECK_TICKS: usize = 100;

#[doc = pydoc!("_simulate")]
#[pyfunction]
#[pyo3(signature = (scenario, log = None))]
pub(crate) fn _simulate<'py>(
    py: Python<'py>,
    scenario: PyRef<'py, PyScenario>,
    log: Option<PathBuf>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let s = scenario.inner;
    let mut interrupt: Option<PyErr> = None;
    let result = py.detach(|| {
        fivebar_sim::run_with(&s, log.as_deref(), &mut |p| {
            if p.step % SIGNAL_CHECK_TICKS != 0 {
                return ControlFlow::Continue(());
            }
            match Python::attach(|py| py.check_signals()) {
                Ok(()) => ControlFlow::Continue(()),
                Err(e) => {
                    interrupt = Some(e);
                    ControlFlow::Break(())
                }
            }
        })
    });
    if let Some(e) = interrupt {
        return Err(e);
    }
    let r = result.or_raise("simulate")?;
    let series = series_dict(py, r.series)?;
    let summary = pythonize::pythonize(py, &r.summary)?.cast_into()?;
    Ok((series, summary))
}

/// A series as a dict of numpy arrays, one per record column, in the record's order.
fn series_dict(py: Python<'_>, series: Series) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for (column, values) in series.into_columns() {
        match values {
            Values::F64(v) => d.set_item(column.name, v.into_pyarray(py))?,
            Values::Bool(v) => d.set_item(column.name, v.into_pyarray(py))?,
        }
    }
    Ok(d)
}

/// The record's columns as (name, unit, doc, dtype, stored, resolution) tuples: `stored`
/// says how the log holds a column (`float64`, `counts` or `bool`), `resolution` the step a
/// value column is rounded to there (None: exactly).
pub(crate) fn series_columns(py: Python<'_>) -> PyResult<Bound<'_, PyTuple>> {
    let rows = COLUMNS.iter().map(|c| {
        let dtype = match c.kind {
            Kind::F64 => "float64",
            Kind::Bool => "bool",
        };
        let stored = match c.stored {
            Stored::F64 | Stored::LogTime | Stored::Rounded { .. } => "float64",
            Stored::Counts => "counts",
            Stored::Bool => "bool",
        };
        (c.name, c.unit, c.doc, dtype, stored, c.stored.resolution())
    });
    PyTuple::new(py, rows)
}

#[doc = pydoc!("_as_logged")]
#[pyfunction]
pub(crate) fn _as_logged<'py>(
    py: Python<'py>,
    name: &str,
    values: numpy::PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
    let c = COLUMNS
        .iter()
        .find(|c| c.name == name)
        .ok_or_else(|| PyValueError::new_err(format!("no record column {name:?}")))?;
    let stored = c.stored;
    Ok(values
        .as_array()
        .mapv(|x| stored.logged(x))
        .into_pyarray(py))
}

#[doc = pydoc!("_read_log")]
#[pyfunction]
#[allow(clippy::type_complexity)]
pub(crate) fn _read_log<'py>(
    py: Python<'py>,
    path: PathBuf,
) -> PyResult<(
    Bound<'py, PyDict>,
    BTreeMap<String, usize>,
    BTreeMap<String, String>,
    bool,
    u32,
)> {
    let bytes = py.detach(|| std::fs::read(&path))?;
    let log = py.detach(|| read_log(&bytes)).or_raise("read_run")?;
    Ok((
        series_dict(py, log.series)?,
        log.message_counts,
        log.metadata,
        log.complete,
        log.format,
    ))
}
