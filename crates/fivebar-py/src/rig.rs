//! `fivebar.FiveBar`: the rig, its kinematics and dynamics, batchable over points.

use fivebar_core::nalgebra::{Matrix2, Vector2};
use fivebar_core::{Configuration, Error, FiveBar, Link, Params, WorkingMode};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{
    Ctx, Input, assembly as parse_assembly, mode as parse_mode, numbers, run, single_outputs,
    tuple2, two_numbers,
};
use crate::errors::OrRaise;

/// Row-major entries of a 2x2 matrix.
#[inline]
fn rows2(m: &Matrix2<f64>) -> [f64; 4] {
    [m.m11, m.m12, m.m21, m.m22]
}

/// `[x, y]` of a pair result.
#[inline]
fn xy(v: Vector2<f64>) -> [f64; 2] {
    [v.x, v.y]
}

type Any<'py> = Bound<'py, PyAny>;
type Arg<'a, 'py> = &'a Bound<'py, PyAny>;
type Opt<'a, 'py> = Option<&'a Bound<'py, PyAny>>;

impl PyFiveBar {
    fn params(&self) -> &Params<f64> {
        self.inner.params()
    }

    fn link<F: Fn(&Link<f64>) -> f64>(&self, f: F) -> (f64, f64, f64, f64) {
        let [a, b, c, d] = &self.params().links;
        (f(a), f(b), f(c), f(d))
    }

    /// A function of the configuration at `theta_a` and `M` more pair inputs, over a point
    /// or a batch: the shape of every FK-based method.
    #[allow(clippy::too_many_arguments)]
    fn at_q<'py, const M: usize, const K: usize, const P: usize, F>(
        &self,
        py: Python<'py>,
        func: &'static str,
        theta_a: Arg<'_, 'py>,
        more: [(&'static str, Arg<'_, 'py>); M],
        assembly: Opt<'_, 'py>,
        parts: [&[usize]; P],
        f: F,
    ) -> PyResult<[Any<'py>; P]>
    where
        F: Fn(&FiveBar<f64>, &Configuration<f64>, [Vector2<f64>; M]) -> Result<[f64; K], Error>
            + Sync,
    {
        let (asm, a) = parse_assembly(assembly, func)?;
        let rig = &self.inner;
        // One point of plain pairs, the call's commonest form: computed straight. Anything
        // else, and a point that fails (whose message the general path words), goes on below.
        if let Some(th) = two_numbers(theta_a) {
            let mut pairs = [Vector2::zeros(); M];
            let all = pairs
                .iter_mut()
                .zip(&more)
                .all(|(v, (_, obj))| two_numbers(obj).map(|x| *v = Vector2::from(x)).is_some());
            if all
                && let Ok(row) = rig
                    .forward_kinematics(Vector2::from(th), asm)
                    .and_then(|q| f(rig, &q, pairs))
            {
                return Ok(single_outputs(py, parts, &row));
            }
        }
        let th = Input::pairs(theta_a, "theta_a")?;
        // No Vec: a single call allocates nothing but its output array.
        let mut error = None;
        let inputs = more.map(|(name, obj)| {
            Input::pairs(obj, name)
                .map_err(|e| {
                    error.get_or_insert(e);
                })
                .ok()
        });
        if let Some(e) = error {
            return Err(e);
        }
        let mut views = [th.view(); 4];
        for (v, i) in views[1..].iter_mut().zip(inputs.iter().flatten()) {
            *v = i.view();
        }
        let views = &views[..=M];
        run(py, func, views, Ctx::Assembly(a), parts, |i| {
            let q = rig.forward_kinematics(views[0].pair(i), asm)?;
            f(rig, &q, std::array::from_fn(|k| views[k + 1].pair(i)))
        })
    }

    /// A function of the point `p` in a working mode, over a point or a batch.
    fn at_p<'py, const K: usize, F>(
        &self,
        py: Python<'py>,
        func: &'static str,
        p: Arg<'_, 'py>,
        mode: Opt<'_, 'py>,
        shape: &[usize],
        f: F,
    ) -> PyResult<Any<'py>>
    where
        F: Fn(&FiveBar<f64>, Vector2<f64>, WorkingMode) -> Result<[f64; K], Error> + Sync,
    {
        let wm = parse_mode(mode, func)?;
        let rig = &self.inner;
        // One point as a plain pair: computed straight (as in `at_q`).
        if let Some(p) = two_numbers(p)
            && let Ok(row) = f(rig, Vector2::from(p), wm)
        {
            let [out] = single_outputs(py, [shape], &row);
            return Ok(out);
        }
        let pts = Input::pairs(p, "p")?;
        let v = [pts.view()];
        let [out] = run(py, func, &v, Ctx::Mode(wm), [shape], |i| {
            f(rig, v[0].pair(i), wm)
        })?;
        Ok(out)
    }
}

/// The rig's class, declared as `python_class!` declares one: its getters, then one method per
/// row of functions of the configuration at `theta_a` (and more pairs, named) through
/// [`PyFiveBar::at_q`], and of the point `p` in a working mode through [`PyFiveBar::at_p`],
/// with outputs of the shapes given (a tuple of them for more than one) and, after `as`, a
/// conversion of the output from `convert`; then the other methods as written (`settings`:
/// the arms of `pymethods_with_getters!` that follow the getters). Docstrings:
/// `pydoc!("FiveBar", name)`.
macro_rules! rig_methods {
    (
        $(#[$meta:meta])* $ty:ident as $class:tt ($($opt:ident),*) { $($field:tt)* }
        getters { $($getters:tt)* }
        settings { $($settings:tt)* }
        at_q { $(
            $name:ident $ts:literal ($($more:ident),*) -> $([$($dim:literal),*])+
                $(as $conv:ident)? = $f:expr;
        )* }
        at_p { $(
            $pname:ident -> [$($pdim:literal),*] $(as $pconv:ident)? = $pf:expr;
        )* }
        $($rest:tt)*
    ) => {
        crate::python_class! {
            $(#[$meta])* $ty as $class ($($opt),*) { $($field)* }
            getters { $($getters)* }
            $($settings)*
            $(
                #[doc = pydoc!($class, $name)]
                #[pyo3(signature = (theta_a, $($more,)* assembly = None), text_signature = $ts)]
                fn $name<'py>(
                    &self,
                    py: Python<'py>,
                    theta_a: Arg<'_, 'py>,
                    $($more: Arg<'_, 'py>,)*
                    assembly: Opt<'_, 'py>,
                ) -> PyResult<Any<'py>> {
                    let more = [$((stringify!($more), $more)),*];
                    let func = concat!($class, ".", stringify!($name));
                    let out = self.at_q(py, func, theta_a, more, assembly, [$(&[$($dim),*]),+], $f)?;
                    let out = crate::convert::one_or_tuple(py, out)?;
                    $(let out = crate::convert::$conv(out)?;)?
                    Ok(out)
                }
            )*
            $(
                #[doc = pydoc!($class, $pname)]
                #[pyo3(signature = (p, mode = None), text_signature = "($self, p, mode=(1, -1))")]
                fn $pname<'py>(
                    &self,
                    py: Python<'py>,
                    p: Arg<'_, 'py>,
                    mode: Opt<'_, 'py>,
                ) -> PyResult<Any<'py>> {
                    let func = concat!($class, ".", stringify!($pname));
                    let out = self.at_p(py, func, p, mode, &[$($pdim),*], $pf)?;
                    $(let out = crate::convert::$pconv(out)?;)?
                    Ok(out)
                }
            )*
            $($rest)*
        }
    };
}

rig_methods! {
#[derive(Clone, Copy)]
PyFiveBar as "FiveBar" (frozen) { pub(crate) inner: FiveBar<f64> }
getters {
    l1 -> f64 = |s| s.params().l1;
    l2 -> f64 = |s| s.params().l2;
    l3 -> f64 = |s| s.params().l3;
    l4 -> f64 = |s| s.params().l4;
    d -> f64 = |s| s.params().d;
    m -> (f64, f64, f64, f64) = |s| s.link(|l| l.mass);
    c -> (f64, f64, f64, f64) = |s| s.link(|l| l.com);
    rotor -> (f64, f64) = |s| tuple2(&s.params().rotor);
    payload -> f64 = |s| s.params().payload;
    gravity -> (f64, f64) = |s| tuple2(&s.params().gravity);
    viscous -> (f64, f64) = |s| tuple2(&s.params().viscous);
    coulomb -> (f64, f64) = |s| tuple2(&s.params().coulomb);
    margin -> f64 = |s| s.params().margin;
    a -> (f64, f64) = |s| tuple2(&s.inner.a());
}
settings {
    hashable kwargs |s, py| [
        l1, l2, l3, l4, d, m, c, J = s.inertia(), rotor, payload, gravity, viscous, coulomb,
        margin,
    ];
}
at_q {
    jacobian "($self, theta_a, assembly=-1)" () -> [2, 2] = |r, q, []| Ok(rows2(&r.jacobian(q)?));
    inverse_jacobian "($self, theta_a, assembly=-1)" () -> [2, 2] =
        |r, q, []| Ok(rows2(&r.inverse_jacobian(q)?));
    passive_jacobian "($self, theta_a, assembly=-1)" () -> [2, 2] =
        |r, q, []| Ok(rows2(&r.passive_jacobian(q)?));
    w_matrix "($self, theta_a, assembly=-1)" () -> [4, 2] = |r, q, []| {
        // Row-major: the transpose's column-major storage.
        let w = r.w_matrix(q)?.transpose();
        Ok::<[f64; 8], Error>(std::array::from_fn(|k| w[k]))
    };
    w_bias "($self, theta_a, dtheta_a, assembly=-1)" (dtheta_a) -> [4] =
        |r, q, [w]| Ok(r.w_bias(q, w)?.into());
    jacobian_bias "($self, theta_a, dtheta_a, assembly=-1)" (dtheta_a) -> [2] =
        |r, q, [w]| r.jacobian_bias(q, w).map(xy);
    inverse_dynamics "($self, theta_a, dtheta_a, ddtheta_a, assembly=-1)" (dtheta_a, ddtheta_a)
        -> [2] = |r, q, [w, a]| r.inverse_dynamics(q, w, a).map(xy);
    forward_dynamics "($self, theta_a, dtheta_a, tau_a, assembly=-1)" (dtheta_a, tau_a)
        -> [2] = |r, q, [w, t]| r.forward_dynamics(q, w, t).map(xy);
    estimate_force "($self, theta_a, dtheta_a, ddtheta_a, tau_a, assembly=-1)"
        (dtheta_a, ddtheta_a, tau_a) -> [2] =
        |r, q, [w, a, t]| r.estimate_force(q, w, a, t).map(xy);
    singularity "($self, theta_a, assembly=-1)" () -> [3] = |_, q, []| {
        Ok(q.singularity().measures().map(|(_, m)| m))
    };
    forward_kinematics "($self, theta_a, assembly=-1)" () -> [2] [2] = |_, q, []| {
        let tp = q.theta_p();
        Ok([q.p.x, q.p.y, tp.x, tp.y])
    };
    reduced_model "($self, theta_a, dtheta_a, assembly=-1)" (dtheta_a) -> [2, 2] [2] =
        |r, q, [w]| {
            let m = r.reduced_model(q, w)?;
            let [a, b, c, d] = rows2(&m.ma);
            Ok([a, b, c, d, m.ha.x, m.ha.y])
        };
    working_mode "($self, theta_a, assembly=-1)" () -> [2] as int_pairs = |_, q, []| {
        let m = q.working_mode();
        Ok([f64::from(m.right.as_i8()), f64::from(m.left.as_i8())])
    };
}
at_p {
    inverse_kinematics -> [2] = |r, p, m| r.inverse_kinematics(p, m).map(xy);
    reachable -> [] as to_bool = |r, p, m| match r.inverse_kinematics(p, m) {
        Ok(_) => Ok([1.0]),
        Err(Error::Unreachable) => Ok([0.0]),
        Err(e) => Err(e),
    };
    singularity_at -> [3] = |r, p, m| {
        Ok(r.ik_configuration(p, m)?.singularity().measures().map(|(_, m)| m))
    };
    assembly_at -> [] as to_int = |r, p, m| {
        let sign = r.ik_configuration(p, m)?.assembly().sign();
        Ok([f64::from(sign.as_i8())])
    };
}
    #[new]
    #[pyo3(signature = (l1, l2, l3, l4, d, *, m, c = None, J = None, rotor = None,
        payload = 0.0, gravity = None, viscous = None, coulomb = None, margin = 1e-6))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn new(
        l1: f64,
        l2: f64,
        l3: f64,
        l4: f64,
        d: f64,
        m: Arg<'_, '_>,
        c: Opt<'_, '_>,
        J: Opt<'_, '_>,
        rotor: Opt<'_, '_>,
        payload: f64,
        gravity: Opt<'_, '_>,
        viscous: Opt<'_, '_>,
        coulomb: Opt<'_, '_>,
        margin: f64,
    ) -> PyResult<Self> {
        // Unless given, the links are uniform slender bars.
        let mut params = Params::with_bars([l1, l2, l3, l4], d, numbers::<4>(m, "m")?);
        let four = |o: Opt<'_, '_>, name| o.map(|o| numbers::<4>(o, name)).transpose();
        let pair = |o: Opt<'_, '_>, name| -> PyResult<Vector2<f64>> {
            let v = o.map(|o| numbers::<2>(o, name)).transpose()?;
            Ok(v.map_or(Vector2::zeros(), Vector2::from))
        };
        if let Some(c) = four(c, "c")? {
            params.links.iter_mut().zip(c).for_each(|(l, c)| l.com = c);
        }
        if let Some(j) = four(J, "J")? {
            params.links.iter_mut().zip(j).for_each(|(l, j)| l.inertia = j);
        }
        params.rotor = pair(rotor, "rotor")?;
        params.payload = payload;
        params.gravity = pair(gravity, "gravity")?;
        params.viscous = pair(viscous, "viscous")?;
        params.coulomb = pair(coulomb, "coulomb")?;
        params.margin = margin;
        Ok(Self { inner: FiveBar::new(params).or_raise("FiveBar")? })
    }

    #[doc = pydoc!("FiveBar", default)]
    #[staticmethod]
    fn default() -> Self {
        Self {
            inner: FiveBar::default_rig(),
        }
    }

    #[doc = pydoc!("FiveBar", replace)]
    #[pyo3(signature = (**changes))]
    fn replace<'py>(
        slf: &Bound<'py, Self>,
        changes: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Any<'py>> {
        let kw = slf.get().kwargs(slf.py())?;
        crate::convert::replace(
            slf.get_type().as_any(),
            kw,
            changes,
            "FiveBar.replace",
            "parameter",
        )
    }

    #[doc = pydoc!("FiveBar", J)]
    #[getter(J)]
    fn inertia(&self) -> (f64, f64, f64, f64) {
        self.link(|l| l.inertia)
    }
    #[doc = pydoc!("FiveBar", C)]
    #[getter(C)]
    fn axis_c(&self) -> (f64, f64) {
        tuple2(&self.inner.c())
    }

    #[doc = pydoc!("FiveBar", friction)]
    fn friction<'py>(&self, py: Python<'py>, dtheta_a: Arg<'_, 'py>) -> PyResult<Any<'py>> {
        let w = Input::pairs(dtheta_a, "dtheta_a")?;
        let v = [w.view()];
        let rig = &self.inner;
        let [f] = run(py, "FiveBar.friction", &v, Ctx::None, [&[2]], |i| {
            rig.try_friction(&v[0].pair(i)).map(xy)
        })?;
        Ok(f)
    }
}
