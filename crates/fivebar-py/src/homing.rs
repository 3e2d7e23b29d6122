//! `fivebar.Homing`: the homing state machine against hard stops, one step a tick.

use fivebar_core::nalgebra::Vector2;
use fivebar_core::{Homing, HomingConfig, HomingOutput};
use pyo3::prelude::*;

use crate::control::{one_pair, tuple2};
use crate::convert::{array2, integer, numbers, signs};
use crate::errors::OrRaise;

crate::python_class! {
PyHomingOutput as "HomingOutput" (frozen) { inner: HomingOutput<f64> }
getters {
    phase -> &'static str = |s| s.inner.phase.name();
    torque -> Bound<'py, PyAny> = |s, py| array2(py, &s.inner.torque);
    offsets -> Option<Bound<'py, PyAny>> = |s, py| s.inner.offsets.map(|o| array2(py, &o));
}

    repr |s, py| [
        torque = tuple2(&s.inner.torque), phase, offsets = s.inner.offsets.as_ref().map(tuple2),
    ];
}

crate::python_class! {
PyHoming as "Homing" () { inner: Homing<f64>, config: HomingConfig<f64> }
getters {
    phase -> &'static str = |s| s.inner.phase().name();
    stop_angle -> (f64, f64) = |s| tuple2(&s.config.stop_angle);
    torque_bound -> f64 = |s| s.config.torque_bound;
    speed -> f64 = |s| s.config.speed;
    stall_ticks -> u32 = |s| s.config.stall_ticks;
    timeout -> f64 = |s| s.config.timeout;
    offsets -> Option<Bound<'py, PyAny>> = |s, py| s.inner.offsets().map(|o| array2(py, &o));
    direction -> (i8, i8) = |s| (s.config.direction[0].as_i8(), s.config.direction[1].as_i8());
}
    #[new]
    #[pyo3(signature = (stop_angle, direction, torque_bound, *, speed = None, kp = None, kd = None,
        stall_ticks = None, still_tolerance = None, backoff = None, timeout = None, compliance = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        stop_angle: &Bound<'_, PyAny>,
        direction: &Bound<'_, PyAny>,
        torque_bound: f64,
        speed: Option<f64>,
        kp: Option<f64>,
        kd: Option<f64>,
        stall_ticks: Option<&Bound<'_, PyAny>>,
        still_tolerance: Option<f64>,
        backoff: Option<f64>,
        timeout: Option<f64>,
        compliance: Option<f64>,
    ) -> PyResult<Self> {
        let [a, c] = numbers::<2>(stop_angle, "stop_angle")?;
        let sides = [0, 1].map(|m| format!("motor {}", fivebar_core::motor_name(m)));
        let direction = signs(direction, "Homing", "direction", [&sides[0], &sides[1]])?;
        // None keeps HomingConfig::new's typical value.
        let mut config = HomingConfig::new(Vector2::new(a, c), direction, torque_bound);
        for (slot, v) in [
            (&mut config.speed, speed),
            (&mut config.kp, kp),
            (&mut config.kd, kd),
            (&mut config.still_tolerance, still_tolerance),
            (&mut config.backoff, backoff),
            (&mut config.timeout, timeout),
            (&mut config.compliance, compliance),
        ] {
            if let Some(v) = v {
                *slot = v;
            }
        }
        if let Some(n) = stall_ticks {
            config.stall_ticks = integer(n, "Homing", "stall_ticks", "a count >= 0")?;
        }
        let inner = Homing::new(config).or_raise("Homing")?;
        Ok(Self { inner, config })
    }

    #[doc = pydoc!("Homing", step)]
    fn step(&mut self, reading: &Bound<'_, PyAny>, dt: f64) -> PyResult<PyHomingOutput> {
        let r = one_pair(Some(reading), "reading")?;
        Ok(PyHomingOutput { inner: self.inner.step(r, dt).or_raise("Homing.step")? })
    }
}
