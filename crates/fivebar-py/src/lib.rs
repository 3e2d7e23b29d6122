//! Python bindings (module `fivebar._native`, re-exported by the `fivebar` package).
//!
//! A thin layer: numpy arrays in, numpy arrays out, every batch looped in Rust with the GIL
//! released, and the core's errors turned into exceptions in one place (`errors`).

// `pydoc!`: the docstrings of the type stub, the one place they are written (build.rs).
include!(concat!(env!("OUT_DIR"), "/pydoc.rs"));

/// A Python class, its name written once: `RustType as "Class" (pyclass options) { fields }`
/// declares the struct, with the docstring `pydoc!("Class")`; then `getters { ... }` and the
/// class's other methods, as [`pymethods_with_getters!`] takes them.
#[macro_export]
macro_rules! python_class {
    ($(#[$meta:meta])* $ty:ident as $class:tt ($($opt:ident),*) { $($field:tt)* }
        getters { $($getters:tt)* } $($rest:tt)*) => {
        #[doc = pydoc!($class)]
        #[pyo3::pyclass(module = "fivebar._native", name = $class $(, $opt)*)]
        $(#[$meta])*
        pub(crate) struct $ty { $($field)* }

        $crate::pymethods_with_getters! { $ty as $class { $($getters)* } $($rest)* }
    };
}

/// A `#[pymethods]` block, written `RustType as "Class" { getters } ...`: the getters are
/// one line each, `name -> Type = |s| expr;` or `|s, py|` for one that builds a Python
/// object, each with the docstring `pydoc!("Class", name)`, followed by the block's other
/// items as written.
#[macro_export]
macro_rules! pymethods_with_getters {
    // An object of settings, rebuilt from its constructor's arguments: `args |s, py| [k =
    // expr, ...];` lists them in the constructor's order (`k` or `k(py)` alone: the getter
    // `k`, see `setting!`), and pickling, equality, the repr (`Class(k=..., ...)`) and, with
    // `hashable`, the hash all come from that one list.
    ($ty:ident as $class:tt { $($getters:tt)* } hashable $($rest:tt)*) => {
        $crate::pymethods_with_getters! {
        $ty as $class { $($getters)* } $($rest)*
            fn __hash__(slf: &Bound<'_, Self>) -> PyResult<isize> {
                slf.borrow().settings(slf.py())?.hash()
            }
        }
    };
    // The same from keyword arguments, for constructors that take them (`kwargs |s, py|
    // [k = expr, ...];`): `as_dict()` gives them, and pickling calls the constructor with
    // them.
    ($ty:ident as $class:tt { $($getters:tt)* }
        kwargs |$s:ident, $py:ident|
            [$($k:ident $(($a:ident))? $(= $v:expr)?),+ $(,)?];
        $($rest:tt)*) => {
        impl $ty {
            /// The constructor's keyword arguments that rebuild this object, in order.
            fn kwargs<'py>(&self, $py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
                let $s = self;
                let d = pyo3::types::PyDict::new($py);
                $(d.set_item(stringify!($k), $crate::setting!($s, $k $(($a))? $(= $v)?))?;)+
                Ok(d)
            }

            /// The values of [`Self::kwargs`], which equality and the hash compare.
            fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
                Ok(self.kwargs(py)?.values().to_tuple())
            }
        }
        $crate::pymethods_with_getters! {
        $ty as $class { $($getters)* } $($rest)*
            #[doc = pydoc!($class, as_dict)]
            fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
                self.kwargs(py)
            }
            // `copyreg.__newobj_ex__(cls, (), kwargs)`: the constructor, with its checks.
            fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
                let py = slf.py();
                let newobj = py.import("copyreg")?.getattr("__newobj_ex__")?;
                let args = (slf.get_type(), (), slf.borrow().kwargs(py)?);
                pyo3::types::PyTuple::new(py, [newobj, args.into_pyobject(py)?.into_any()])
            }
            fn __eq__(slf: &Bound<'_, Self>, other: &Bound<'_, Self>) -> PyResult<bool> {
                let py = slf.py();
                slf.borrow().settings(py)?.eq(other.borrow().settings(py)?)
            }
            fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
                let keys = [$(stringify!($k)),+];
                $crate::convert::repr_call($class, &keys, &self.settings(py)?)
            }
        }
    };
    // `args [...] state |s| expr;`: the pickle also carries `expr`, the state that the
    // class's own `__setstate__` restores (a controller's learnt estimate).
    ($ty:ident as $class:tt { $($getters:tt)* }
        args |$s:ident, $py:ident| [$($k:ident $(($a:ident))? $(= $v:expr)?),+ $(,)?]
        $(state |$ss:ident| $state:expr)?;
        $($rest:tt)*) => {
        impl $ty {
            /// The constructor's arguments that rebuild this object, in order (which equality
            /// and the hash compare).
            fn settings<'py>(
                &self,
                $py: Python<'py>,
            ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
                $crate::settings_tuple!(self, $s, $py; $($k $(($a))? $(= $v)?),+)
            }
        }
        $crate::pymethods_with_getters! {
        $ty as $class { $($getters)* } $($rest)*
            fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
                let py = slf.py();
                let me = slf.borrow();
                pyo3::types::PyTuple::new(py, [
                    slf.get_type().into_any(),
                    me.settings(py)?.into_any(),
                    $({
                        use pyo3::IntoPyObjectExt;
                        let $ss = &*me;
                        ($state).into_bound_py_any(py)?
                    },)?
                ])
            }
            fn __eq__(slf: &Bound<'_, Self>, other: &Bound<'_, Self>) -> PyResult<bool> {
                let py = slf.py();
                slf.borrow().settings(py)?.eq(other.borrow().settings(py)?)
            }
            fn __repr__(slf: &Bound<'_, Self>) -> PyResult<String> {
                let args = slf.borrow().settings(slf.py())?;
                let keys = [$(stringify!($k)),+];
                $crate::convert::repr_call($class, &keys, &args)
            }
        }
    };
    // `repr |s, py| [k = expr, ...];` (items as in `args`): the repr `Class(k=..., ...)` of
    // a result, which no constructor call rebuilds.
    ($ty:ident as $class:tt { $($getters:tt)* }
        repr |$s:ident, $py:ident| [$($k:ident $(($a:ident))? $(= $v:expr)?),+ $(,)?];
        $($rest:tt)*) => {
        $crate::pymethods_with_getters! {
        $ty as $class { $($getters)* } $($rest)*
            fn __repr__(&self, $py: Python<'_>) -> PyResult<String> {
                let values = $crate::settings_tuple!(self, $s, $py; $($k $(($a))? $(= $v)?),+)?;
                $crate::convert::repr_call($class, &[$(stringify!($k)),+], &values)
            }
        }
    };
    // A joint-space controller: `step` and `reset` delegate to the core's `Controller`, then
    // the rest as below.
    ($ty:ident as $class:tt { $($getters:tt)* } controller; $($rest:tt)*) => {
        $crate::pymethods_with_getters! {
        $ty as $class { $($getters)* }
            #[doc = pydoc!($class, step)]
            #[pyo3(signature = (theta, omega, theta_d, omega_d = None, alpha_d = None))]
            fn step(
                &mut self,
                theta: &Bound<'_, PyAny>,
                omega: &Bound<'_, PyAny>,
                theta_d: &Bound<'_, PyAny>,
                omega_d: Option<&Bound<'_, PyAny>>,
                alpha_d: Option<&Bound<'_, PyAny>>,
            ) -> PyResult<$crate::control::PyControlOutput> {
                let func = concat!($class, ".step");
                let c = &mut self.inner;
                $crate::control::step(c, func, theta, omega, theta_d, omega_d, alpha_d)
            }

            #[doc = pydoc!($class, reset)]
            fn reset(&mut self) {
                fivebar_core::Controller::reset(&mut self.inner);
            }
            $($rest)*
        }
    };
    ($ty:ident as $class:tt {
        $($name:ident -> $ret:ty = |$s:ident $(, $py:ident)?| $e:expr;)*
    } $($rest:tt)*) => {
        #[pyo3::pymethods]
        impl $ty {
            $(
                #[doc = pydoc!($class, $name)]
                #[getter]
                // `'py` is for the `|s, py|` form's return type.
                #[allow(clippy::extra_unused_lifetimes)]
                fn $name<'py>(&self $(, $py: Python<'py>)?) -> $ret {
                    let $s = self;
                    $e
                }
            )*
            $($rest)*
        }
    };
}

/// The values of a settings list (`args`, `repr`) as a Python tuple.
#[macro_export]
macro_rules! settings_tuple {
    ($me:expr, $s:ident, $py:ident; $($k:ident $(($a:ident))? $(= $v:expr)?),+) => {{
        use pyo3::IntoPyObjectExt;
        let $s = $me;
        pyo3::types::PyTuple::new($py, [
            $(($crate::setting!($s, $k $(($a))? $(= $v)?)).into_bound_py_any($py)?),+
        ])
    }};
}

/// One constructor argument of a settings list: `k = expr` is `expr`, `k` alone the getter
/// `k`, `k(py)` the getter that takes `py` (and may fail).
#[macro_export]
macro_rules! setting {
    ($s:ident, $k:ident) => {
        $s.$k()
    };
    ($s:ident, $k:ident($a:ident)) => {
        $s.$k($a)?
    };
    ($s:ident, $k:ident = $v:expr) => {
        $v
    };
}

mod control;
mod convert;
mod errors;
mod fit;
mod homing;
mod rig;
mod sim;
mod task;
mod traj;

use pyo3::prelude::*;

#[doc = pydoc!("wrap_angle")]
#[pyfunction]
fn wrap_angle<'py>(py: Python<'py>, angle: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let a = convert::Input::scalars(angle, "angle")?;
    let v = [a.view()];
    let [out] = convert::run(py, "wrap_angle", &v, convert::Ctx::None, [&[]], |i| {
        fivebar_core::try_wrap_angle(v[0].scalar(i)).map(|w| [w])
    })?;
    convert::item_if(out, !v[0].is_batch())
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<rig::PyFiveBar>()?;
    m.add_class::<traj::PyCircle>()?;
    m.add_class::<traj::PyPointToPoint>()?;
    m.add_class::<traj::PyJointTrajectory>()?;
    m.add_class::<control::PyPd>()?;
    m.add_class::<control::PyComputedTorque>()?;
    m.add_class::<control::PyControlOutput>()?;
    m.add_class::<control::PyEncoder>()?;
    m.add_class::<control::PyTrackingObserver>()?;
    m.add_class::<sim::PyScenario>()?;
    m.add_class::<sim::PyPdGains>()?;
    m.add_class::<sim::PyCtGains>()?;
    m.add_function(wrap_pyfunction!(sim::_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sim::_read_log, m)?)?;
    m.add_function(wrap_pyfunction!(sim::_as_logged, m)?)?;
    m.add("SERIES_COLUMNS", sim::series_columns(m.py())?)?;
    let kinds = fivebar_core::SingularityKind::ALL.map(|k| k.name());
    m.add(
        "SINGULARITY_KINDS",
        pyo3::types::PyTuple::new(m.py(), kinds)?,
    )?;
    // In the paper's order (its Table 1, Mode 1..4).
    let modes = fivebar_core::WorkingMode::ALL.map(convert::mode_tuple);
    m.add("WORKING_MODES", pyo3::types::PyTuple::new(m.py(), modes)?)?;
    m.add_function(wrap_pyfunction!(wrap_angle, m)?)?;
    m.add_function(wrap_pyfunction!(fit::py_identify, m)?)?;
    m.add_function(wrap_pyfunction!(fit::identify_log, m)?)?;
    m.add_function(wrap_pyfunction!(fit::py_calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(fit::plan_calibration_poses, m)?)?;
    m.add_class::<fit::PyExcitation>()?;
    m.add_function(wrap_pyfunction!(fit::excitation, m)?)?;
    m.add_function(wrap_pyfunction!(fit::_excitation_from_parts, m)?)?;
    m.add_class::<task::PyImpedance>()?;
    m.add_class::<control::PyAdaptiveComputedTorque>()?;
    m.add_class::<homing::PyHoming>()?;
    m.add_class::<homing::PyHomingOutput>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
