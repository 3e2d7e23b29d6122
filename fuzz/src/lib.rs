//! Shared pieces of the fuzz targets: a reader that turns the fuzzer's bytes into numbers
//! biased toward the values that break numerics (NaN, infinities, huge, tiny, negative,
//! exact zeros), and the finiteness checks every target asserts.

use fivebar_core::nalgebra::{self, RealField, SMatrix, Vector2};
use fivebar_core::{
    Assembly, Chain, Configuration, ControlOutput, JointPoint, JointState, Link, Params, Sign,
    TaskPoint, WorkingMode,
};

/// Values that break numerics.
const SPECIAL: [f64; 28] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    f64::MAX,
    -f64::MAX,
    f64::MIN_POSITIVE,
    -f64::MIN_POSITIVE,
    5e-324,
    1e300,
    -1e300,
    1e154,
    -1e154,
    1e-300,
    1e38,
    3.5e38,
    -3.5e38,
    1e-40,
    1e16,
    -1e16,
    1.0,
    -1.0,
    core::f64::consts::PI,
    -core::f64::consts::PI,
    core::f64::consts::TAU,
    1e-6,
    0.5,
];

/// The fuzzer's bytes, read front to back. Once they run out every read returns its
/// typical value, so short inputs explore the neighbourhood of a sane rig.
pub struct Input<'a> {
    data: &'a [u8],
}

impl<'a> Input<'a> {
    /// Reads `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Self { data }
    }

    /// Whether bytes remain.
    pub fn more(&self) -> bool {
        !self.data.is_empty()
    }

    /// One byte (0 once exhausted).
    pub fn byte(&mut self) -> u8 {
        match self.data.split_first() {
            Some((b, rest)) => {
                self.data = rest;
                *b
            }
            None => 0,
        }
    }

    fn bytes<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0; N];
        for b in &mut out {
            *b = self.byte();
        }
        out
    }

    /// A boolean.
    pub fn bool(&mut self) -> bool {
        self.byte() & 1 == 1
    }

    /// A u32, raw.
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.bytes())
    }

    /// An i64, raw.
    pub fn i64(&mut self) -> i64 {
        i64::from_le_bytes(self.bytes())
    }

    /// A value near `typical` most of the time (within `±spread` relative, or `spread` absolute when
    /// `typical` is 0), sometimes a special value, raw bits, or a log-uniform jump of up to 1e±8.
    pub fn f64(&mut self, typical: f64, spread: f64) -> f64 {
        if !self.more() {
            return typical;
        }
        let tag = self.byte();
        match tag {
            0..=27 => SPECIAL[tag as usize],
            28..=47 => f64::from_bits(u64::from_le_bytes(self.bytes())),
            48..=63 => {
                let k = i8::from_le_bytes(self.bytes()) as f64 / 16.0;
                let base = if typical == 0.0 { 1.0 } else { typical };
                base * 10f64.powf(k)
            }
            64..=71 => -typical,
            72..=79 => typical,
            _ => {
                let u = i16::from_le_bytes(self.bytes()) as f64 / 32768.0;
                if typical == 0.0 {
                    u * spread
                } else {
                    typical * (1.0 + u * spread)
                }
            }
        }
    }

    /// [`Input::f64`] in the working precision.
    pub fn real<T: RealField + Copy>(&mut self, typical: f64, spread: f64) -> T {
        nalgebra::convert::<f64, T>(self.f64(typical, spread))
    }

    /// A pair of [`Input::real`]s.
    pub fn vec2<T: RealField + Copy>(&mut self, typical: [f64; 2], spread: f64) -> Vector2<T> {
        Vector2::new(self.real(typical[0], spread), self.real(typical[1], spread))
    }

    /// A sign.
    pub fn sign(&mut self) -> Sign {
        if self.bool() {
            Sign::Positive
        } else {
            Sign::Negative
        }
    }

    /// One of the four working modes.
    pub fn mode(&mut self) -> WorkingMode {
        WorkingMode::ALL[(self.byte() % 4) as usize]
    }

    /// An assembly mode (mostly the usual one).
    pub fn assembly(&mut self) -> Assembly {
        if self.byte() % 4 == 3 {
            Assembly::Positive
        } else {
            Assembly::Negative
        }
    }

    /// Every parameter of a rig around the default one (valid or not).
    pub fn params<T: RealField + Copy>(&mut self) -> Params<T> {
        let mut p = Params::<f64>::default_rig();
        p.l1 = self.f64(p.l1, 0.5);
        p.l2 = self.f64(p.l2, 0.5);
        p.l3 = self.f64(p.l3, 0.5);
        p.l4 = self.f64(p.l4, 0.5);
        p.d = self.f64(p.d, 0.9);
        for link in &mut p.links {
            *link = Link {
                mass: self.f64(link.mass, 0.9),
                com: self.f64(link.com, 1.0),
                inertia: self.f64(link.inertia, 0.9),
            };
        }
        p.rotor = Vector2::new(self.f64(1e-4, 0.9), self.f64(1e-4, 0.9));
        p.payload = self.f64(0.0, 0.3).abs();
        p.payload_chain = if self.bool() {
            Chain::Left
        } else {
            Chain::Right
        };
        p.gravity = Vector2::new(self.f64(0.0, 1.0), self.f64(-9.81, 0.5));
        p.viscous = Vector2::new(self.f64(0.01, 0.9), self.f64(0.01, 0.9));
        p.coulomb = Vector2::new(self.f64(0.02, 0.9), self.f64(0.02, 0.9));
        p.margin = self.f64(1e-6, 0.9);
        convert_params(&p)
    }

    /// Motor angles around the default rig's usual pose.
    pub fn theta_a<T: RealField + Copy>(&mut self) -> Vector2<T> {
        self.vec2([0.9, 2.2], 0.8)
    }

    /// A point of P around the default rig's workspace.
    pub fn point<T: RealField + Copy>(&mut self) -> Vector2<T> {
        self.vec2([0.0, 0.25], 0.3)
    }

    /// Rates, rad/s.
    pub fn rates<T: RealField + Copy>(&mut self) -> Vector2<T> {
        self.vec2([0.0, 0.0], 5.0)
    }

    /// A joint state near `theta`.
    pub fn joint_state<T: RealField + Copy>(&mut self, theta: [f64; 2]) -> JointState<T> {
        JointState {
            theta: self.vec2(theta, 0.2),
            omega: self.rates(),
        }
    }

    /// A desired joint point near `theta`.
    pub fn joint_point<T: RealField + Copy>(&mut self, theta: [f64; 2]) -> JointPoint<T> {
        JointPoint {
            theta: self.vec2(theta, 0.2),
            omega: self.rates(),
            alpha: self.vec2([0.0, 0.0], 50.0),
        }
    }

    /// A task-space point near the default workspace.
    pub fn task_point<T: RealField + Copy>(&mut self) -> TaskPoint<T> {
        TaskPoint {
            p: self.point(),
            v: self.vec2([0.0, 0.0], 1.0),
            a: self.vec2([0.0, 0.0], 10.0),
        }
    }

    /// `q` with some of its fields overwritten (a configuration built by hand).
    pub fn tamper<T: RealField + Copy>(&mut self, mut q: Configuration<T>) -> Configuration<T> {
        match self.byte() % 6 {
            0 => q.theta_a = self.vec2([0.0, 0.0], 3.0),
            1 => q.p = self.point(),
            2 => q.b = self.point(),
            3 => q.d = self.point(),
            4 => {
                let i = (self.byte() % 4) as usize;
                q.e[i] = self.vec2([0.6, 0.8], 1.0);
            }
            _ => {}
        }
        q
    }
}

/// `p` in the working precision.
pub fn convert_params<T: RealField + Copy>(p: &Params<f64>) -> Params<T> {
    let r = |x: f64| nalgebra::convert::<f64, T>(x);
    let v = |x: Vector2<f64>| Vector2::new(r(x.x), r(x.y));
    Params {
        l1: r(p.l1),
        l2: r(p.l2),
        l3: r(p.l3),
        l4: r(p.l4),
        d: r(p.d),
        links: p.links.map(|l| Link {
            mass: r(l.mass),
            com: r(l.com),
            inertia: r(l.inertia),
        }),
        rotor: v(p.rotor),
        payload: r(p.payload),
        payload_chain: p.payload_chain,
        gravity: v(p.gravity),
        viscous: v(p.viscous),
        coulomb: v(p.coulomb),
        margin: r(p.margin),
    }
}

/// Things whose every number must be finite when a function returns them in `Ok`.
pub trait Finite {
    /// Whether every number is finite.
    fn finite(&self) -> bool;
}

impl<T: RealField + Copy, const R: usize, const C: usize> Finite for SMatrix<T, R, C> {
    fn finite(&self) -> bool {
        self.iter().all(|x| x.is_finite())
    }
}

impl<T: RealField + Copy> Finite for Configuration<T> {
    fn finite(&self) -> bool {
        self.theta_a.finite()
            && self.p.finite()
            && self.b.finite()
            && self.d.finite()
            && self.e.iter().all(Finite::finite)
    }
}

impl<T: RealField + Copy> Finite for JointPoint<T> {
    fn finite(&self) -> bool {
        self.theta.finite() && self.omega.finite() && self.alpha.finite()
    }
}

impl<T: RealField + Copy> Finite for TaskPoint<T> {
    fn finite(&self) -> bool {
        self.p.finite() && self.v.finite() && self.a.finite()
    }
}

impl<T: RealField + Copy> Finite for JointState<T> {
    fn finite(&self) -> bool {
        self.theta.finite() && self.omega.finite()
    }
}

impl<T: RealField + Copy> Finite for Params<T> {
    fn finite(&self) -> bool {
        let s = [
            self.l1,
            self.l2,
            self.l3,
            self.l4,
            self.d,
            self.payload,
            self.margin,
        ];
        s.iter().all(|x| x.is_finite())
            && self
                .links
                .iter()
                .all(|l| l.mass.is_finite() && l.com.is_finite() && l.inertia.is_finite())
            && self.rotor.finite()
            && self.gravity.finite()
            && self.viscous.finite()
            && self.coulomb.finite()
    }
}

/// Asserts that an `Ok` result is finite, and that an error formats; returns the value.
pub fn ok<V: Finite + core::fmt::Debug>(
    what: &str,
    r: Result<V, fivebar_core::Error>,
) -> Option<V> {
    match r {
        Ok(v) => {
            assert!(
                v.finite(),
                "{what} returned Ok with a non-finite value: {v:?}"
            );
            Some(v)
        }
        Err(e) => {
            let _ = e.to_string();
            None
        }
    }
}

/// [`ok`] with the inputs in the failure message.
pub fn ok_ctx<V: Finite + core::fmt::Debug, C: core::fmt::Debug>(
    what: &str,
    ctx: impl FnOnce() -> C,
    r: Result<V, fivebar_core::Error>,
) -> Option<V> {
    match r {
        Ok(v) => {
            assert!(
                v.finite(),
                "{what} returned Ok with a non-finite value: {v:?}; inputs {:?}",
                ctx()
            );
            Some(v)
        }
        Err(e) => {
            let _ = e.to_string();
            None
        }
    }
}

/// Asserts a control step's output: finite, within `limit`, and finite demand.
pub fn check_control<T: RealField + Copy>(
    what: &str,
    out: &Result<ControlOutput<T>, fivebar_core::Error>,
    limit: &Vector2<T>,
) {
    match out {
        Ok(o) => {
            assert!(o.torque.finite(), "{what}: non-finite torque {o:?}");
            assert!(o.demanded.finite(), "{what}: non-finite demand {o:?}");
            for i in 0..2 {
                assert!(
                    o.torque[i].abs() <= limit[i],
                    "{what}: torque past the limit {limit:?}: {o:?}"
                );
            }
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
}

/// Runs `f` in f64 or f32 as the first byte says.
#[macro_export]
macro_rules! both_precisions {
    ($data:expr, $f:ident) => {{
        let mut inp = $crate::Input::new($data);
        if inp.byte() & 1 == 0 {
            $f::<f64>(&mut inp)
        } else {
            $f::<f32>(&mut inp)
        }
    }};
}
