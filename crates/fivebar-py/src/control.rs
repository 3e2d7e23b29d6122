//! Controllers (PD and computed torque, one `step` per control tick) and sensor helpers.

use fivebar_core::nalgebra::Vector2;
use fivebar_core::{
    AdaptiveComputedTorque, BaseVector, ComputedTorque, ControlOutput, Controller, Encoder,
    JointPoint, JointState, Pd, TrackingObserver,
};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pub(crate) use crate::convert::tuple2;
use crate::convert::{
    Ctx, Input, array2, assembly as parse_assembly, item_if, pair_or_scalar, run, to_int,
};
use crate::errors::OrRaise;
use crate::rig::PyFiveBar;
use fivebar_sim::{CtGains, Scenario};

/// The controllers' defaults in the Python API (its spec), the simulator's: the paper's
/// torque limit (1 N m) and control period (1/400 s), and the tuned computed-torque outer
/// loop (Kp = 2500, Kd = 100). The Rust constructors take them explicitly.
pub(crate) const DEFAULT_LIMIT: f64 = Scenario::PAPER_TORQUE_LIMIT;
/// See [`DEFAULT_LIMIT`].
pub(crate) const DEFAULT_KP: f64 = CtGains::TUNED.kp();
/// See [`DEFAULT_LIMIT`].
pub(crate) const DEFAULT_KD: f64 = CtGains::TUNED.kd();
/// See [`DEFAULT_LIMIT`].
pub(crate) const DEFAULT_DT: f64 = fivebar_core::paper::CONTROL_PERIOD;
/// The computed-torque laws' singularity guard.
const DEFAULT_GUARD: f64 = ComputedTorque::<f64>::DEFAULT_GUARD;

/// An optional number or pair (`name` in errors), `default` on both joints when absent.
pub(crate) fn pair_or(
    o: Option<&Bound<'_, PyAny>>,
    name: &str,
    default: f64,
) -> PyResult<Vector2<f64>> {
    Ok(match o {
        Some(v) => pair_or_scalar(v, name)?,
        None => Vector2::repeat(default),
    })
}

/// 2^63: the counts an i64 holds are those in [-2^63, 2^63).
const I64_BOUND: f64 = 9_223_372_036_854_775_808.0;

/// One state pair (shape (2,)); batches make no sense for a stateful step.
pub(crate) fn one_pair(
    obj: Option<&Bound<'_, PyAny>>,
    name: &'static str,
) -> PyResult<Vector2<f64>> {
    let Some(obj) = obj else {
        return Ok(Vector2::zeros());
    };
    let v = Input::pairs(obj, name)?;
    let v = v.view();
    if v.is_batch() {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (2,): a control step takes one state"
        )));
    }
    Ok(v.pair(0))
}

/// The measured state of a control step, one pair each.
pub(crate) fn measured(
    theta: &Bound<'_, PyAny>,
    omega: &Bound<'_, PyAny>,
) -> PyResult<JointState<f64>> {
    let (theta, omega) = (
        one_pair(Some(theta), "theta")?,
        one_pair(Some(omega), "omega")?,
    );
    Ok(JointState { theta, omega })
}

crate::python_class! {
PyControlOutput as "ControlOutput" (frozen) { pub(crate) inner: ControlOutput<f64> }
getters {
    saturated -> (bool, bool) = |s| (s.inner.saturated[0], s.inner.saturated[1]);
    degraded -> bool = |s| s.inner.degraded;
    torque -> Bound<'py, PyAny> = |s, py| array2(py, &s.inner.torque);
    demanded -> Bound<'py, PyAny> = |s, py| array2(py, &s.inner.demanded);
}

    repr |s, py| [
        torque = tuple2(&s.inner.torque), demanded = tuple2(&s.inner.demanded), saturated,
        degraded,
    ];
}

/// Runs one step of any controller.
#[allow(clippy::too_many_arguments)]
pub(crate) fn step<C: Controller<f64>>(
    c: &mut C,
    func: &str,
    theta: &Bound<'_, PyAny>,
    omega: &Bound<'_, PyAny>,
    theta_d: &Bound<'_, PyAny>,
    omega_d: Option<&Bound<'_, PyAny>>,
    alpha_d: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyControlOutput> {
    let measured = measured(theta, omega)?;
    let desired = JointPoint {
        theta: one_pair(Some(theta_d), "theta_d")?,
        omega: one_pair(omega_d, "omega_d")?,
        alpha: one_pair(alpha_d, "alpha_d")?,
    };
    let inner = c.step(&measured, &desired).or_raise(func)?;
    Ok(PyControlOutput { inner })
}

crate::python_class! {
PyPd as "Pd" () { pub(crate) inner: Pd<f64> }
getters {
    kp -> (f64, f64) = |s| tuple2(&s.inner.kp);
    kd -> (f64, f64) = |s| tuple2(&s.inner.kd);
    ki -> (f64, f64) = |s| tuple2(&s.inner.ki);
    limit -> (f64, f64) = |s| tuple2(&s.inner.limit);
    dt -> f64 = |s| s.inner.dt;
}
    args |s, py| [kp, kd, ki, limit, dt];
    controller;
    #[new]
    #[pyo3(signature = (kp, kd, ki = None, limit = None, dt = DEFAULT_DT), text_signature = "(kp, kd, ki=None, limit=None, dt=0.0025)")]
    fn new(
        kp: &Bound<'_, PyAny>,
        kd: &Bound<'_, PyAny>,
        ki: Option<&Bound<'_, PyAny>>,
        limit: Option<&Bound<'_, PyAny>>,
        dt: f64,
    ) -> PyResult<Self> {
        let kp = pair_or_scalar(kp, "kp")?;
        let kd = pair_or_scalar(kd, "kd")?;
        let ki = pair_or(ki, "ki", 0.0)?;
        let limit = pair_or(limit, "limit", DEFAULT_LIMIT)?;
        let inner = Pd::with_gains(kp, kd, ki, limit, dt).or_raise("Pd")?;
        Ok(Self { inner })
    }
}

crate::python_class! {
PyComputedTorque as "ComputedTorque" () { pub(crate) inner: ComputedTorque<f64> }
getters {
    kp -> (f64, f64) = |s| tuple2(&s.inner.kp);
    kd -> (f64, f64) = |s| tuple2(&s.inner.kd);
    limit -> (f64, f64) = |s| tuple2(&s.inner.limit);
    assembly -> i8 = |s| s.inner.assembly.sign().as_i8();
    guard -> f64 = |s| s.inner.guard;
    model -> PyFiveBar = |s| PyFiveBar { inner: s.inner.model };
}
    args |s, py| [model, kp, kd, limit, assembly, guard];
    controller;
    #[new]
    #[pyo3(signature = (model, kp = None, kd = None, limit = None, assembly = None, guard = DEFAULT_GUARD), text_signature = "(model, kp=None, kd=None, limit=None, assembly=-1, guard=0.02)")]
    fn new(
        model: PyRef<'_, PyFiveBar>,
        kp: Option<&Bound<'_, PyAny>>,
        kd: Option<&Bound<'_, PyAny>>,
        limit: Option<&Bound<'_, PyAny>>,
        assembly: Option<&Bound<'_, PyAny>>,
        guard: f64,
    ) -> PyResult<Self> {
        let f = "ComputedTorque";
        let kp = pair_or(kp, "kp", DEFAULT_KP)?;
        let kd = pair_or(kd, "kd", DEFAULT_KD)?;
        let limit = pair_or(limit, "limit", DEFAULT_LIMIT)?;
        let asm = parse_assembly(assembly, f)?.0;
        let inner = ComputedTorque::with_gains(model.inner, asm, kp, kd, limit)
            .and_then(|c| c.with_guard(guard))
            .or_raise(f)?;
        Ok(Self { inner })
    }

    #[doc = pydoc!("ComputedTorque", critically_damped)]
    #[staticmethod]
    #[pyo3(signature = (model, natural_frequency, damping = 1.0, limit = DEFAULT_LIMIT, assembly = None, guard = DEFAULT_GUARD), text_signature = "(model, natural_frequency, damping=1.0, limit=1.0, assembly=-1, guard=0.02)")]
    fn critically_damped(
        model: PyRef<'_, PyFiveBar>,
        natural_frequency: f64,
        damping: f64,
        limit: f64,
        assembly: Option<&Bound<'_, PyAny>>,
        guard: f64,
    ) -> PyResult<Self> {
        let f = "ComputedTorque.critically_damped";
        let asm = parse_assembly(assembly, f)?.0;
        let inner = ComputedTorque::new(model.inner, asm, natural_frequency, damping, limit)
            .and_then(|c| c.with_guard(guard))
            .or_raise(f)?;
        Ok(Self { inner })
    }
}

crate::python_class! {
PyEncoder as "Encoder" (frozen) { pub(crate) inner: Encoder }
getters {
    counts_per_rev -> u32 = |s| s.inner.counts_per_rev;
    resolution -> f64 = |s| s.inner.resolution();
}
    hashable args |s, py| [counts_per_rev];
    #[new]
    #[pyo3(signature = (counts_per_rev = None))]
    fn new(counts_per_rev: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let n = match counts_per_rev {
            Some(n) => crate::convert::integer(n, "Encoder", "counts_per_rev", "an integer in [1, 2^32)")?,
            None => Encoder::default().counts_per_rev,
        };
        Ok(Self { inner: Encoder::new(n).or_raise("Encoder")? })
    }

    #[doc = pydoc!("Encoder", counts)]
    fn counts<'py>(
        &self,
        py: Python<'py>,
        angle: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let a = Input::scalars(angle, "angle")?;
        let v = [a.view()];
        let enc = self.inner;
        let [out] = run(py, "Encoder.counts", &v, Ctx::None, [&[]], |i| {
            enc.counts(v[0].scalar(i)).map(|c| [c as f64])
        })?;
        to_int(out)
    }

    #[doc = pydoc!("Encoder", angle)]
    fn angle<'py>(
        &self,
        py: Python<'py>,
        counts: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let c = Input::scalars(counts, "counts")?;
        let v = [c.view()];
        let enc = self.inner;
        let [out] = run(py, "Encoder.angle", &v, Ctx::None, [&[]], |i| {
            let k = v[0].scalar(i);
            // Whole numbers that an i64 holds (`as` would saturate 1e300 to i64::MAX).
            if k.fract() == 0.0 && (-I64_BOUND..I64_BOUND).contains(&k) {
                Ok([enc.angle::<f64>(k as i64)])
            } else {
                Err(fivebar_core::Error::InvalidParameter {
                    name: "counts",
                    expected: "whole numbers within the range of a 64-bit integer",
                    value: k,
                })
            }
        })?;
        item_if(out, !v[0].is_batch())
    }
}

crate::python_class! {
PyTrackingObserver as "TrackingObserver" () { inner: TrackingObserver<f64> }
getters {
    acceleration -> Bound<'py, PyAny> = |s, py| array2(py, &s.inner.acceleration());
}
    #[new]
    #[pyo3(signature = (dt = DEFAULT_DT, bandwidth_hz = fivebar_sim::VelocityEstimate::OBSERVER_BANDWIDTH_HZ), text_signature = "(dt=0.0025, bandwidth_hz=100.0)")]
    fn new(dt: f64, bandwidth_hz: f64) -> PyResult<Self> {
        let inner = TrackingObserver::new(dt, bandwidth_hz).or_raise("TrackingObserver")?;
        Ok(Self { inner })
    }

    #[doc = pydoc!("TrackingObserver", update)]
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let th = one_pair(Some(theta), "theta")?;
        let s = self.inner.update(th).or_raise("TrackingObserver.update")?;
        Ok((array2(py, &s.theta), array2(py, &s.omega)))
    }

    #[doc = pydoc!("TrackingObserver", reset_to)]
    fn reset_to(&mut self, theta: &Bound<'_, PyAny>, omega: &Bound<'_, PyAny>) -> PyResult<()> {
        let th = one_pair(Some(theta), "theta")?;
        let om = one_pair(Some(omega), "omega")?;
        self.inner.reset_to(th, om).or_raise("TrackingObserver.reset_to")
    }
}

/// The first `k` entries of a base-parameter vector (the set's own).
fn first(v: &BaseVector<f64>, k: usize) -> &[f64] {
    v.as_slice().get(..k).unwrap_or_default()
}

impl PyAdaptiveComputedTorque {
    /// The current estimate of the K base parameters.
    fn estimate(&self) -> Vec<f64> {
        first(&self.inner.base_parameters(), self.inner.set.k()).to_vec()
    }
}

crate::python_class! {
PyAdaptiveComputedTorque as "AdaptiveComputedTorque" () {
    pub(crate) inner: AdaptiveComputedTorque<f64>
}
getters {
    base_names -> Vec<&'static str> = |s| s.inner.set.names().to_vec();
    friction -> bool = |s| s.inner.set.friction();
    kp -> (f64, f64) = |s| tuple2(&s.inner.ct.kp);
    kd -> (f64, f64) = |s| tuple2(&s.inner.ct.kd);
    limit -> (f64, f64) = |s| tuple2(&s.inner.ct.limit);
    assembly -> i8 = |s| s.inner.ct.assembly.sign().as_i8();
    dt -> f64 = |s| s.inner.dt;
    base_parameters -> Bound<'py, PyAny> =
        |s, py| PyArray1::from_slice(py, first(&s.inner.base_parameters(), s.inner.set.k())).into_any();
    prior_parameters -> Bound<'py, PyAny> =
        |s, py| PyArray1::from_slice(py, first(&s.inner.prior_parameters(), s.inner.set.k())).into_any();
    model -> PyFiveBar = |s| PyFiveBar { inner: s.inner.ct.model };
}
    // The pickle carries the estimate too, which `__setstate__` restores: a learnt law
    // resumes where it was.
    args |s, py| [model, kp, kd, limit, assembly, dt, friction]
        state |s| s.estimate();
    controller;
    #[new]
    #[pyo3(signature = (model, kp = None, kd = None, limit = None, assembly = None, dt = DEFAULT_DT, friction = false),
        text_signature = "(model, kp=2500.0, kd=100.0, limit=1.0, assembly=-1, dt=0.0025, friction=False)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: PyRef<'_, PyFiveBar>,
        kp: Option<&Bound<'_, PyAny>>,
        kd: Option<&Bound<'_, PyAny>>,
        limit: Option<&Bound<'_, PyAny>>,
        assembly: Option<&Bound<'_, PyAny>>,
        dt: f64,
        friction: bool,
    ) -> PyResult<Self> {
        let kp = pair_or(kp, "kp", DEFAULT_KP)?;
        let kd = pair_or(kd, "kd", DEFAULT_KD)?;
        let limit = pair_or(limit, "limit", DEFAULT_LIMIT)?;
        let f = "AdaptiveComputedTorque";
        let asm = parse_assembly(assembly, f)?.0;
        let rig = model.inner;
        let inner = AdaptiveComputedTorque::with_gains(rig, asm, kp, kd, limit, dt, friction);
        Ok(Self { inner: inner.or_raise(f)? })
    }

    #[doc = pydoc!("AdaptiveComputedTorque", __setstate__)]
    fn __setstate__(&mut self, state: Vec<f64>) -> PyResult<()> {
        let k = self.inner.set.k();
        if state.len() != k {
            return Err(PyValueError::new_err(format!(
                "AdaptiveComputedTorque state: expected {k} base parameters, got {}",
                state.len()
            )));
        }
        let mut phi = fivebar_core::BaseVector::zeros();
        phi.iter_mut().zip(&state).for_each(|(x, v)| *x = *v);
        self.inner
            .set_base_parameters(&phi)
            .or_raise("AdaptiveComputedTorque state")
    }
}
