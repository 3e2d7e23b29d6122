//! `fivebar.FiveBar`: the rig, its kinematics and dynamics, batchable over points.

use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};

use fivebar_core::nalgebra::{Matrix2, Matrix4x2, Vector2};
use fivebar_core::{Error, FiveBar, Link, Params};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{
    Batch, assembly, common_len, first, fmt_mode, fmt2, len_of, mode, numbers, pairs, run_batch,
};
use crate::errors::simple;

/// The rig: geometry and dynamic parameters, validated on construction.
#[pyclass(module = "fivebar._native", name = "FiveBar", frozen)]
#[derive(Clone, Copy)]
pub(crate) struct PyFiveBar {
    pub(crate) inner: FiveBar<f64>,
}

/// Row-major entries of a 2x2 matrix.
#[inline]
fn rows2(m: &Matrix2<f64>) -> [f64; 4] {
    [m.m11, m.m12, m.m21, m.m22]
}

/// Row-major entries of a 4x2 matrix.
#[inline]
fn rows42(m: &Matrix4x2<f64>) -> [f64; 8] {
    [m.m11, m.m12, m.m21, m.m22, m.m31, m.m32, m.m41, m.m42]
}

fn tuple2(v: &Vector2<f64>) -> (f64, f64) {
    (v.x, v.y)
}

impl PyFiveBar {
    fn params(&self) -> &Params<f64> {
        self.inner.params()
    }

    fn link<F: Fn(&Link<f64>) -> f64>(&self, f: F) -> (f64, f64, f64, f64) {
        let [a, b, c, d] = &self.params().links;
        (f(a), f(b), f(c), f(d))
    }

    /// The constructor's keyword arguments that rebuild this rig.
    fn kwargs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = self.params();
        let d = PyDict::new(py);
        d.set_item("l1", p.l1)?;
        d.set_item("l2", p.l2)?;
        d.set_item("l3", p.l3)?;
        d.set_item("l4", p.l4)?;
        d.set_item("d", p.d)?;
        d.set_item("m", self.link(|l| l.mass))?;
        d.set_item("c", self.link(|l| l.com))?;
        d.set_item("J", self.link(|l| l.inertia))?;
        d.set_item("rotor", tuple2(&p.rotor))?;
        d.set_item("payload", p.payload)?;
        d.set_item("gravity", tuple2(&p.gravity))?;
        d.set_item("viscous", tuple2(&p.viscous))?;
        d.set_item("coulomb", tuple2(&p.coulomb))?;
        d.set_item("margin", p.margin)?;
        Ok(d)
    }

    /// Every parameter as one flat list, in a fixed order (equality, hashing, repr).
    fn flat(&self) -> Vec<f64> {
        let p = self.params();
        let mut v = vec![p.l1, p.l2, p.l3, p.l4, p.d];
        for l in &p.links {
            v.extend([l.mass, l.com, l.inertia]);
        }
        v.extend([
            p.rotor.x,
            p.rotor.y,
            p.payload,
            p.gravity.x,
            p.gravity.y,
            p.viscous.x,
            p.viscous.y,
            p.coulomb.x,
            p.coulomb.y,
            p.margin,
        ]);
        v
    }
}

/// Rebuilds a rig from its keyword arguments (the pickle path).
#[pyfunction]
pub(crate) fn _fivebar_from_kwargs<'py>(
    py: Python<'py>,
    kwargs: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyAny>> {
    py.get_type::<PyFiveBar>()
        .call(PyTuple::empty(py), Some(kwargs))
}

#[pymethods]
impl PyFiveBar {
    #[new]
    #[pyo3(signature = (l1, l2, l3, l4, d, *, m, c = None, J = None, rotor = None,
        payload = 0.0, gravity = None, viscous = None, coulomb = None, margin = 1e-6))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        l1: f64,
        l2: f64,
        l3: f64,
        l4: f64,
        d: f64,
        m: &Bound<'_, PyAny>,
        c: Option<&Bound<'_, PyAny>>,
        J: Option<&Bound<'_, PyAny>>,
        rotor: Option<&Bound<'_, PyAny>>,
        payload: f64,
        gravity: Option<&Bound<'_, PyAny>>,
        viscous: Option<&Bound<'_, PyAny>>,
        coulomb: Option<&Bound<'_, PyAny>>,
        margin: f64,
    ) -> PyResult<Self> {
        let l = [l1, l2, l3, l4];
        let m = numbers::<4>(m, "m")?;
        // Defaults describe uniform slender bars: centre of mass mid-link, J = m l^2 / 12.
        let c = match c {
            Some(c) => numbers::<4>(c, "c")?,
            None => l.map(|x| x / 2.0),
        };
        let j = match J {
            Some(j) => numbers::<4>(j, "J")?,
            None => {
                let mut j = [0.0; 4];
                for ((j, m), l) in j.iter_mut().zip(m).zip(l) {
                    *j = m * l * l / 12.0;
                }
                j
            }
        };
        let pair = |o: Option<&Bound<'_, PyAny>>, name: &str| -> PyResult<Vector2<f64>> {
            match o {
                Some(o) => numbers::<2>(o, name).map(|[a, b]| Vector2::new(a, b)),
                None => Ok(Vector2::zeros()),
            }
        };
        let mut links = [Link {
            mass: 0.0,
            com: 0.0,
            inertia: 0.0,
        }; 4];
        for (i, link) in links.iter_mut().enumerate() {
            *link = Link {
                mass: m[i],
                com: c[i],
                inertia: j[i],
            };
        }
        let params = Params {
            l1,
            l2,
            l3,
            l4,
            d,
            links,
            rotor: pair(rotor, "rotor")?,
            payload,
            payload_chain: Default::default(),
            gravity: pair(gravity, "gravity")?,
            viscous: pair(viscous, "viscous")?,
            coulomb: pair(coulomb, "coulomb")?,
            margin,
        };
        FiveBar::new(params)
            .map(|inner| Self { inner })
            .map_err(|e| simple(py, e, "FiveBar"))
    }

    /// The project's default rig.
    #[staticmethod]
    fn default() -> Self {
        Self {
            inner: FiveBar::default_rig(),
        }
    }

    /// A copy with some constructor arguments changed.
    #[pyo3(signature = (**changes))]
    fn replace<'py>(
        slf: &Bound<'py, Self>,
        changes: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let kw = slf.get().kwargs(py)?;
        if let Some(ch) = changes {
            crate::convert::known_keys(&kw, ch, "FiveBar.replace", "parameter")?;
            kw.update(ch.as_mapping())?;
        }
        slf.get_type().call(PyTuple::empty(py), Some(&kw))
    }

    /// The constructor's keyword arguments for this rig.
    fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.kwargs(py)
    }

    /// Length of link 1 (A to B), m.
    #[getter]
    fn l1(&self) -> f64 {
        self.params().l1
    }
    /// Length of link 2 (B to P), m.
    #[getter]
    fn l2(&self) -> f64 {
        self.params().l2
    }
    /// Length of link 3 (C to D), m.
    #[getter]
    fn l3(&self) -> f64 {
        self.params().l3
    }
    /// Length of link 4 (D to P), m.
    #[getter]
    fn l4(&self) -> f64 {
        self.params().l4
    }
    /// Distance between the motor axes A and C, m.
    #[getter]
    fn d(&self) -> f64 {
        self.params().d
    }
    /// Link masses, kg.
    #[getter]
    fn m(&self) -> (f64, f64, f64, f64) {
        self.link(|l| l.mass)
    }
    /// Centre-of-mass distances from the proximal joints, m.
    #[getter]
    fn c(&self) -> (f64, f64, f64, f64) {
        self.link(|l| l.com)
    }
    /// Link inertias about their centres of mass, kg m^2.
    #[getter(J)]
    fn inertia(&self) -> (f64, f64, f64, f64) {
        self.link(|l| l.inertia)
    }
    /// Rotor inertias at A and C, kg m^2.
    #[getter]
    fn rotor(&self) -> (f64, f64) {
        tuple2(&self.params().rotor)
    }
    /// Point mass at P, kg.
    #[getter]
    fn payload(&self) -> f64 {
        self.params().payload
    }
    /// In-plane gravity acceleration, m/s^2.
    #[getter]
    fn gravity(&self) -> (f64, f64) {
        tuple2(&self.params().gravity)
    }
    /// Viscous friction at A and C, N m s/rad.
    #[getter]
    fn viscous(&self) -> (f64, f64) {
        tuple2(&self.params().viscous)
    }
    /// Coulomb friction at A and C, N m.
    #[getter]
    fn coulomb(&self) -> (f64, f64) {
        tuple2(&self.params().coulomb)
    }
    /// Singularity margin (dimensionless).
    #[getter]
    fn margin(&self) -> f64 {
        self.params().margin
    }
    /// Motor axis A = (d/2, 0).
    #[getter]
    fn a(&self) -> (f64, f64) {
        tuple2(&self.inner.a())
    }
    /// Motor axis C = (-d/2, 0).
    #[getter(C)]
    fn axis_c(&self) -> (f64, f64) {
        tuple2(&self.inner.c())
    }

    fn __repr__(&self) -> String {
        let p = self.params();
        let q = |t: (f64, f64, f64, f64)| format!("({}, {}, {}, {})", t.0, t.1, t.2, t.3);
        let r = |v: &Vector2<f64>| format!("({}, {})", v.x, v.y);
        format!(
            "FiveBar({}, {}, {}, {}, {}, m={}, c={}, J={}, rotor={}, payload={}, gravity={}, \
             viscous={}, coulomb={}, margin={})",
            p.l1,
            p.l2,
            p.l3,
            p.l4,
            p.d,
            q(self.m()),
            q(self.c()),
            q(self.inertia()),
            r(&p.rotor),
            p.payload,
            r(&p.gravity),
            r(&p.viscous),
            r(&p.coulomb),
            p.margin
        )
    }

    fn __eq__(&self, other: PyRef<'_, Self>) -> bool {
        self.inner == other.inner
    }

    fn __hash__(&self) -> u64 {
        let mut h = DefaultHasher::new();
        // + 0.0 maps -0.0 to 0.0, which compare equal and so must hash alike.
        for x in self.flat() {
            (x + 0.0).to_bits().hash(&mut h);
        }
        h.finish()
    }

    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let rebuild = py
            .import("fivebar._native")?
            .getattr("_fivebar_from_kwargs")?;
        Ok((rebuild, (self.kwargs(py)?,)))
    }

    /// P and the passive angles for active angles theta_a.
    #[pyo3(signature = (theta_a, assembly = None), text_signature = "($self, theta_a, assembly=-1)")]
    fn forward_kinematics<'py>(
        &self,
        py: Python<'py>,
        theta_a: &Bound<'py, PyAny>,
        assembly: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (asm, assembly) = self::assembly(assembly)?;
        let th = pairs(theta_a, "theta_a")?;
        let n = common_len(&[len_of("theta_a", &th)])?;
        let rig = &self.inner;
        let mut out = run_batch::<4, _, _>(
            py,
            n,
            &[&[2], &[2]],
            |i| {
                let q = rig.forward_kinematics(th.at(i), asm)?;
                let tp = q.theta_p();
                Ok([q.p.x, q.p.y, tp.x, tp.y])
            },
            |i| {
                (
                    "FiveBar.forward_kinematics",
                    format!(
                        "theta_a = {}, assembly {assembly}",
                        fmt2(&th.at(i.unwrap_or(0)))
                    ),
                )
            },
        )?
        .into_iter();
        match (out.next(), out.next()) {
            (Some(p), Some(tp)) => Ok((p, tp)),
            _ => Err(pyo3::exceptions::PyValueError::new_err(
                "internal: no output",
            )),
        }
    }

    /// Active angles that put P at p in the working mode.
    #[pyo3(signature = (p, mode = None), text_signature = "($self, p, mode=(1, -1))")]
    fn inverse_kinematics<'py>(
        &self,
        py: Python<'py>,
        p: &Bound<'py, PyAny>,
        mode: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let wm = parse_mode(mode)?;
        let pts = pairs(p, "p")?;
        let n = common_len(&[len_of("p", &pts)])?;
        let rig = &self.inner;
        first(run_batch::<2, _, _>(
            py,
            n,
            &[&[2]],
            |i| {
                let t = rig.inverse_kinematics(pts.at(i), wm)?;
                Ok([t.x, t.y])
            },
            |i| {
                (
                    "FiveBar.inverse_kinematics",
                    format!("p = {}, {}", fmt2(&pts.at(i.unwrap_or(0))), fmt_mode(wm)),
                )
            },
        )?)
    }

    /// Whether each point is inside the workspace of the working mode (a mask; never raises
    /// for unreachable points).
    #[pyo3(signature = (p, mode = None), text_signature = "($self, p, mode=(1, -1))")]
    fn reachable<'py>(
        &self,
        py: Python<'py>,
        p: &Bound<'py, PyAny>,
        mode: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let wm = parse_mode(mode)?;
        let pts = pairs(p, "p")?;
        let n = common_len(&[len_of("p", &pts)])?;
        let rig = &self.inner;
        let out = first(run_batch::<1, _, _>(
            py,
            n,
            &[&[]],
            |i| match rig.inverse_kinematics(pts.at(i), wm) {
                Ok(_) => Ok([1.0]),
                Err(Error::Unreachable) => Ok([0.0]),
                Err(e) => Err(e),
            },
            |i| {
                (
                    "FiveBar.reachable",
                    format!("p = {}, {}", fmt2(&pts.at(i.unwrap_or(0))), fmt_mode(wm)),
                )
            },
        )?)?;
        out.call_method1("astype", ("bool",)).and_then(|a| {
            if n.is_none() {
                a.call_method0("item")
            } else {
                Ok(a)
            }
        })
    }

    /// Jacobian J (2x2): pdot = J @ theta_a_dot.
    #[pyo3(signature = (theta_a, assembly = None), text_signature = "($self, theta_a, assembly=-1)")]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        theta_a: &Bound<'py, PyAny>,
        assembly: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.matrix2(py, theta_a, assembly, "FiveBar.jacobian", |rig, q| {
            rig.jacobian(q)
        })
    }

    /// Inverse Jacobian (2x2): theta_a_dot = inverse_jacobian @ pdot.
    #[pyo3(signature = (theta_a, assembly = None), text_signature = "($self, theta_a, assembly=-1)")]
    fn inverse_jacobian<'py>(
        &self,
        py: Python<'py>,
        theta_a: &Bound<'py, PyAny>,
        assembly: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.matrix2(
            py,
            theta_a,
            assembly,
            "FiveBar.inverse_jacobian",
            |rig, q| rig.inverse_jacobian(q),
        )
    }

    /// Passive Jacobian G = d theta_p / d theta_a (2x2).
    #[pyo3(signature = (theta_a, assembly = None), text_signature = "($self, theta_a, assembly=-1)")]
    fn passive_jacobian<'py>(
        &self,
        py: Python<'py>,
        theta_a: &Bound<'py, PyAny>,
        assembly: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.matrix2(
            py,
            theta_a,
            assembly,
            "FiveBar.passive_jacobian",
            |rig, q| rig.passive_jacobian(q),
        )
    }

    /// W = [I; G] (4x2): theta_dot = W @ theta_a_dot.
    #[pyo3(signature = (theta_a, assembly = None), text_signature = "($self, theta_a, assembly=-1)")]
    fn w_matrix<'py>(
        &self,
        py: Python<'py>,
        theta_a: &Bound<'py, PyAny>,
        assembly: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (asm, assembly) = self::assembly(assembly)?;
        let th = pairs(theta_a, "theta_a")?;
        let n = common_len(&[len_of("theta_a", &th)])?;
        let rig = &self.inner;
        first(run_batch::<8, _, _>(
            py,
            n,
            &[&[4, 2]],
            |i| {
                let q = rig.forward_kinematics(th.at(i), asm)?;
                Ok(rows42(&rig.w_matrix(&q)?))
            },
            |i| site_theta("FiveBar.w_matrix", &th, i, assembly),
        )?)
    }

    /// The bias term Wdot @ theta_a_dot (4,).
    #[pyo3(signature = (theta_a, dtheta_a, assembly = None), text_signature = "($self, theta_a, dtheta_a, assembly=-1)")]
    fn w_bias<'py>(
        &self,
        py: Python<'py>,
        theta_a: &Bound<'py, PyAny>,
        dtheta_a: &Bound<'py, PyAny>,
        assembly: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (asm, assembly) = self::assembly(assembly)?;
        let th = pairs(theta_a, "theta_a")?;
        let w = pairs(dtheta_a, "dtheta_a")?;
        let n = common_len(&[len_of("theta_a", &th), len_of("dtheta_a", &w)])?;
        let rig = &self.inner;
        first(run_batch::<4, _, _>(
            py,
            n,
            &[&[4]],
            |i| {
                let q = rig.forward_kinematics(th.at(i), asm)?;
                let b = rig.w_bias(&q, w.at(i))?;
                Ok([b.x, b.y, b.z, b.w])
            },
            |i| site_rates("FiveBar.w_bias", &th, &w, "dtheta_a", i, assembly),
        )?)
    }

    /// The bias term Jdot @ theta_a_dot (2,): the acceleration of P when ddtheta_a = 0.
    #[pyo3(signature = (theta_a, dtheta_a, assembly = None), text_signature = "($self, theta_a, dtheta_a, assembly=-1)")]
    fn jacobian_bias<'py>(
        &self,
        py: Python<'py>,
        theta_a: &Bound<'py, PyAny>,
        dtheta_a: &Bound<'py, PyAny>,
        assembly: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (asm, assembly) = self::assembly(assembly)?;
        let th = pairs(theta_a, "theta_a")?;
        let w = pairs(dtheta_a, "dtheta_a")?;
        let n = common_len(&[len_of("theta_a", &th), len_of("dtheta_a", &w)])?;
        let rig = &self.inner;
        first(run_batch::<2, _, _>(
            py,
            n,
            &[&[2]],
            |i| {
                let q = rig.forward_kinematics(th.at(i), asm)?;
                let b = rig.jacobian_bias(&q, w.at(i))?;
                Ok([b.x, b.y])
            },
            |i| site_rates("FiveBar.jacobian_bias", &th, &w, "dtheta_a", i, assembly),
        )?)
    }

    /// Motor torques for the given motion (closed-chain inverse dynamics).
    #[pyo3(signature = (theta_a, dtheta_a, ddtheta_a, assembly = None), text_signature = "($self, theta_a, dtheta_a, ddtheta_a, assembly=-1)")]
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        theta_a: &Bound<'py, PyAny>,
        dtheta_a: &Bound<'py, PyAny>,
        ddtheta_a: &Bound<'py, PyAny>,
        assembly: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.dynamics(
            py,
            "FiveBar.inverse_dynamics",
            theta_a,
            dtheta_a,
            ("ddtheta_a", ddtheta_a),
            assembly,
            |rig, q, w, a| rig.inverse_dynamics(q, w, a),
        )
    }

    /// Active accelerations under the given motor torques (closed-chain forward dynamics).
    #[pyo3(signature = (theta_a, dtheta_a, tau_a, assembly = None), text_signature = "($self, theta_a, dtheta_a, tau_a, assembly=-1)")]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        theta_a: &Bound<'py, PyAny>,
        dtheta_a: &Bound<'py, PyAny>,
        tau_a: &Bound<'py, PyAny>,
        assembly: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.dynamics(
            py,
            "FiveBar.forward_dynamics",
            theta_a,
            dtheta_a,
            ("tau_a", tau_a),
            assembly,
            |rig, q, w, t| rig.forward_dynamics(q, w, t),
        )
    }

    /// The external force on P (N, world frame) from the motor torques and the motion:
    /// J^-T (inverse_dynamics - tau_a).
    #[pyo3(signature = (theta_a, dtheta_a, ddtheta_a, tau_a, assembly = None), text_signature = "($self, theta_a, dtheta_a, ddtheta_a, tau_a, assembly=-1)")]
    fn estimate_force<'py>(
        &self,
        py: Python<'py>,
        theta_a: &Bound<'py, PyAny>,
        dtheta_a: &Bound<'py, PyAny>,
        ddtheta_a: &Bound<'py, PyAny>,
        tau_a: &Bound<'py, PyAny>,
        assembly: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (asm, assembly) = self::assembly(assembly)?;
        let th = pairs(theta_a, "theta_a")?;
        let w = pairs(dtheta_a, "dtheta_a")?;
        let a = pairs(ddtheta_a, "ddtheta_a")?;
        let tau = pairs(tau_a, "tau_a")?;
        let n = common_len(&[
            len_of("theta_a", &th),
            len_of("dtheta_a", &w),
            len_of("ddtheta_a", &a),
            len_of("tau_a", &tau),
        ])?;
        let rig = &self.inner;
        first(run_batch::<2, _, _>(
            py,
            n,
            &[&[2]],
            |i| {
                let q = rig.forward_kinematics(th.at(i), asm)?;
                let f = rig.estimate_force(&q, w.at(i), a.at(i), tau.at(i))?;
                Ok([f.x, f.y])
            },
            |i| {
                let k = i.unwrap_or(0);
                (
                    "FiveBar.estimate_force",
                    format!(
                        "theta_a = {}, dtheta_a = {}, ddtheta_a = {}, tau_a = {}, assembly {assembly}",
                        fmt2(&th.at(k)),
                        fmt2(&w.at(k)),
                        fmt2(&a.at(k)),
                        fmt2(&tau.at(k))
                    ),
                )
            },
        )?)
    }

    /// The reduced model (M_a (2,2), h_a (2,)): M_a @ ddtheta_a + h_a + friction = tau_a.
    #[pyo3(signature = (theta_a, dtheta_a, assembly = None), text_signature = "($self, theta_a, dtheta_a, assembly=-1)")]
    fn reduced_model<'py>(
        &self,
        py: Python<'py>,
        theta_a: &Bound<'py, PyAny>,
        dtheta_a: &Bound<'py, PyAny>,
        assembly: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (asm, assembly) = self::assembly(assembly)?;
        let th = pairs(theta_a, "theta_a")?;
        let w = pairs(dtheta_a, "dtheta_a")?;
        let n = common_len(&[len_of("theta_a", &th), len_of("dtheta_a", &w)])?;
        let rig = &self.inner;
        let mut out = run_batch::<6, _, _>(
            py,
            n,
            &[&[2, 2], &[2]],
            |i| {
                let q = rig.forward_kinematics(th.at(i), asm)?;
                let r = rig.reduced_model(&q, w.at(i))?;
                let [a, b, c, d] = rows2(&r.ma);
                Ok([a, b, c, d, r.ha.x, r.ha.y])
            },
            |i| site_rates("FiveBar.reduced_model", &th, &w, "dtheta_a", i, assembly),
        )?
        .into_iter();
        match (out.next(), out.next()) {
            (Some(m), Some(h)) => Ok((m, h)),
            _ => Err(pyo3::exceptions::PyValueError::new_err(
                "internal: no output",
            )),
        }
    }

    /// Friction torque at the active joints, viscous * omega + coulomb * sign(omega).
    fn friction<'py>(
        &self,
        py: Python<'py>,
        dtheta_a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let w = pairs(dtheta_a, "dtheta_a")?;
        let n = common_len(&[len_of("dtheta_a", &w)])?;
        let rig = &self.inner;
        first(run_batch::<2, _, _>(
            py,
            n,
            &[&[2]],
            |i| {
                let v = w.at(i);
                if !(v.x.is_finite() && v.y.is_finite()) {
                    return Err(Error::NonFinite { what: "dtheta_a" });
                }
                let f = rig.friction(&v);
                Ok([f.x, f.y])
            },
            |i| {
                (
                    "FiveBar.friction",
                    format!("dtheta_a = {}", fmt2(&w.at(i.unwrap_or(0)))),
                )
            },
        )?)
    }

    /// Singularity measures [type1_right |sin theta2|, type1_left |sin theta4|,
    /// type2 |sin(phi4 - phi2)|] of the configuration at theta_a.
    #[pyo3(signature = (theta_a, assembly = None), text_signature = "($self, theta_a, assembly=-1)")]
    fn singularity<'py>(
        &self,
        py: Python<'py>,
        theta_a: &Bound<'py, PyAny>,
        assembly: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (asm, assembly) = self::assembly(assembly)?;
        let th = pairs(theta_a, "theta_a")?;
        let n = common_len(&[len_of("theta_a", &th)])?;
        let rig = &self.inner;
        first(run_batch::<3, _, _>(
            py,
            n,
            &[&[3]],
            |i| {
                let s = rig.forward_kinematics(th.at(i), asm)?.singularity();
                Ok([s.type1_right, s.type1_left, s.type2])
            },
            |i| site_theta("FiveBar.singularity", &th, i, assembly),
        )?)
    }

    /// Singularity measures (as `singularity`) of the configuration that puts P at p in
    /// the working mode.
    #[pyo3(signature = (p, mode = None), text_signature = "($self, p, mode=(1, -1))")]
    fn singularity_at<'py>(
        &self,
        py: Python<'py>,
        p: &Bound<'py, PyAny>,
        mode: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let wm = parse_mode(mode)?;
        let pts = pairs(p, "p")?;
        let n = common_len(&[len_of("p", &pts)])?;
        let rig = &self.inner;
        first(run_batch::<3, _, _>(
            py,
            n,
            &[&[3]],
            |i| {
                let s = rig.ik_configuration(pts.at(i), wm)?.singularity();
                Ok([s.type1_right, s.type1_left, s.type2])
            },
            |i| {
                (
                    "FiveBar.singularity_at",
                    format!("p = {}, {}", fmt2(&pts.at(i.unwrap_or(0))), fmt_mode(wm)),
                )
            },
        )?)
    }

    /// Assembly mode (-1 or +1) of the configuration that puts P at p in the working mode.
    #[pyo3(signature = (p, mode = None), text_signature = "($self, p, mode=(1, -1))")]
    fn assembly_at<'py>(
        &self,
        py: Python<'py>,
        p: &Bound<'py, PyAny>,
        mode: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let wm = parse_mode(mode)?;
        let pts = pairs(p, "p")?;
        let n = common_len(&[len_of("p", &pts)])?;
        let rig = &self.inner;
        let out = first(run_batch::<1, _, _>(
            py,
            n,
            &[&[]],
            |i| {
                let a = rig.ik_configuration(pts.at(i), wm)?.assembly();
                Ok([f64::from(a.sign().as_i8())])
            },
            |i| {
                (
                    "FiveBar.assembly_at",
                    format!("p = {}, {}", fmt2(&pts.at(i.unwrap_or(0))), fmt_mode(wm)),
                )
            },
        )?)?;
        to_int(out, n.is_none())
    }

    /// Working mode (right, left) of the configuration at theta_a.
    #[pyo3(signature = (theta_a, assembly = None), text_signature = "($self, theta_a, assembly=-1)")]
    fn working_mode<'py>(
        &self,
        py: Python<'py>,
        theta_a: &Bound<'py, PyAny>,
        assembly: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (asm, assembly) = self::assembly(assembly)?;
        let th = pairs(theta_a, "theta_a")?;
        let n = common_len(&[len_of("theta_a", &th)])?;
        let rig = &self.inner;
        let out = first(run_batch::<2, _, _>(
            py,
            n,
            &[&[2]],
            |i| {
                let m = rig.forward_kinematics(th.at(i), asm)?.working_mode();
                Ok([f64::from(m.right.as_i8()), f64::from(m.left.as_i8())])
            },
            |i| site_theta("FiveBar.working_mode", &th, i, assembly),
        )?)?;
        let ints = out.call_method1("astype", ("int64",))?;
        if n.is_none() {
            let v: Vec<i64> = ints.extract()?;
            Ok(PyTuple::new(py, v)?.into_any())
        } else {
            Ok(ints)
        }
    }
}

/// A float array of -1/+1 as int64 (a Python int for a single point).
fn to_int(out: Bound<'_, PyAny>, single: bool) -> PyResult<Bound<'_, PyAny>> {
    let ints = out.call_method1("astype", ("int64",))?;
    if single {
        ints.call_method0("item")
    } else {
        Ok(ints)
    }
}

fn parse_mode(mode: Option<&Bound<'_, PyAny>>) -> PyResult<fivebar_core::WorkingMode> {
    match mode {
        Some(m) => self::mode(m),
        None => Ok(fivebar_core::WorkingMode::OUTWARD),
    }
}

fn site_theta(
    func: &'static str,
    th: &Batch<Vector2<f64>>,
    i: Option<usize>,
    assembly: i8,
) -> (&'static str, String) {
    (
        func,
        format!(
            "theta_a = {}, assembly {assembly}",
            fmt2(&th.at(i.unwrap_or(0)))
        ),
    )
}

fn site_rates(
    func: &'static str,
    th: &Batch<Vector2<f64>>,
    w: &Batch<Vector2<f64>>,
    name: &str,
    i: Option<usize>,
    assembly: i8,
) -> (&'static str, String) {
    let k = i.unwrap_or(0);
    (
        func,
        format!(
            "theta_a = {}, {name} = {}, assembly {assembly}",
            fmt2(&th.at(k)),
            fmt2(&w.at(k))
        ),
    )
}

impl PyFiveBar {
    /// A dynamics function of (theta_a, dtheta_a, a third pair) returning a pair, over a
    /// point or a batch.
    #[allow(clippy::too_many_arguments)]
    fn dynamics<'py, F>(
        &self,
        py: Python<'py>,
        func: &'static str,
        theta_a: &Bound<'py, PyAny>,
        dtheta_a: &Bound<'py, PyAny>,
        (name, third): (&'static str, &Bound<'py, PyAny>),
        assembly: Option<&Bound<'py, PyAny>>,
        f: F,
    ) -> PyResult<Bound<'py, PyAny>>
    where
        F: Fn(
                &FiveBar<f64>,
                &fivebar_core::Configuration<f64>,
                Vector2<f64>,
                Vector2<f64>,
            ) -> Result<Vector2<f64>, fivebar_core::Error>
            + Sync,
    {
        let (asm, assembly) = self::assembly(assembly)?;
        let th = pairs(theta_a, "theta_a")?;
        let w = pairs(dtheta_a, "dtheta_a")?;
        let x = pairs(third, name)?;
        let n = common_len(&[
            len_of("theta_a", &th),
            len_of("dtheta_a", &w),
            len_of(name, &x),
        ])?;
        let rig = &self.inner;
        first(run_batch::<2, _, _>(
            py,
            n,
            &[&[2]],
            |i| {
                let q = rig.forward_kinematics(th.at(i), asm)?;
                let v = f(rig, &q, w.at(i), x.at(i))?;
                Ok([v.x, v.y])
            },
            |i| {
                let k = i.unwrap_or(0);
                (
                    func,
                    format!(
                        "theta_a = {}, dtheta_a = {}, {name} = {}, assembly {assembly}",
                        fmt2(&th.at(k)),
                        fmt2(&w.at(k)),
                        fmt2(&x.at(k))
                    ),
                )
            },
        )?)
    }

    /// A 2x2 matrix-valued function of the configuration at theta_a.
    fn matrix2<'py, F>(
        &self,
        py: Python<'py>,
        theta_a: &Bound<'py, PyAny>,
        assembly: Option<&Bound<'py, PyAny>>,
        func: &'static str,
        f: F,
    ) -> PyResult<Bound<'py, PyAny>>
    where
        F: Fn(&FiveBar<f64>, &fivebar_core::Configuration<f64>) -> Result<Matrix2<f64>, Error>
            + Sync,
    {
        let (asm, assembly) = self::assembly(assembly)?;
        let th = pairs(theta_a, "theta_a")?;
        let n = common_len(&[len_of("theta_a", &th)])?;
        let rig = &self.inner;
        first(run_batch::<4, _, _>(
            py,
            n,
            &[&[2, 2]],
            |i| {
                let q = rig.forward_kinematics(th.at(i), asm)?;
                Ok(rows2(&f(rig, &q)?))
            },
            |i| site_theta(func, &th, i, assembly),
        )?)
    }
}
