//! Conversions at the edge: Python values and numpy arrays in, numpy arrays out, and the
//! batch loop that runs with the GIL released.

use fivebar_core::nalgebra::{Matrix2, Vector2};
use fivebar_core::{Assembly, Error, Shown, Sign, WorkingMode};
use numpy::ndarray::{ArrayD, ArrayViewD, IxDyn};
use numpy::{
    IntoPyArray, PyArray1, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::errors::{Site, core_error, setting_error};

/// A scalar from a Python int or float (bools are refused: they are almost always a bug).
fn plain_number(item: &Bound<'_, PyAny>) -> Option<f64> {
    if let Ok(f) = item.cast::<PyFloat>() {
        return Some(f.value());
    }
    if item.is_instance_of::<PyInt>() && !item.is_instance_of::<PyBool>() {
        return item.extract::<f64>().ok();
    }
    None
}

/// Two plain numbers from a tuple, a list or a float64 array of two: the single call's
/// fast path, with no numpy conversion.
pub(crate) fn two_numbers(obj: &Bound<'_, PyAny>) -> Option<[f64; 2]> {
    let two = |a: Option<f64>, b: Option<f64>| Some([a?, b?]);
    if let Ok(t) = obj.cast::<PyTuple>() {
        if t.len() == 2 {
            let item = |i| t.get_borrowed_item(i).ok().and_then(|x| plain_number(&x));
            return two(item(0), item(1));
        }
    } else if let Ok(l) = obj.cast::<PyList>() {
        if l.len() == 2 {
            let item = |i| l.get_item(i).ok().and_then(|x| plain_number(&x));
            return two(item(0), item(1));
        }
    } else if let Ok(a) = obj.cast::<PyArray1<f64>>()
        && a.len() == 2
    {
        return two(a.get_owned([0]), a.get_owned([1]));
    }
    None
}

static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static CONTIGUOUS: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static FLOAT64: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// `numpy.asarray(obj)` as float64, refusing what is not a real number (bool, complex,
/// strings, objects) with a TypeError. Errors name the argument.
fn float_array<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        return Ok(a.clone());
    }
    let py = obj.py();
    let arr = ASARRAY
        .import(py, "numpy", "asarray")?
        .call1((obj,))
        .map_err(|e| {
            let msg = format!(
                "{name}: cannot be read as an array of numbers: {}",
                e.value(py)
            );
            if e.is_instance_of::<PyTypeError>(py) {
                PyTypeError::new_err(msg)
            } else {
                PyValueError::new_err(msg)
            }
        })?;
    let dtype = arr.cast::<numpy::PyUntypedArray>()?.dtype();
    if !matches!(dtype.kind(), b'f' | b'i' | b'u') {
        return Err(PyTypeError::new_err(format!(
            "{name}: expected real numbers (a float array), got dtype {}",
            dtype.str()?
        )));
    }
    let float64 = FLOAT64.import(py, "numpy", "float64")?;
    Ok(arr.call_method1("astype", (float64,))?.cast_into()?)
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

fn shape_error(name: &str, expected: &str, shape: &[usize]) -> PyErr {
    PyValueError::new_err(format!(
        "{name} must {expected}, got shape {}",
        shape_text(shape)
    ))
}

/// One batchable input: a value standing for every point, or a batch of `width` numbers
/// per point, a C-contiguous float64 array borrowed (not copied) for the loop.
pub(crate) struct Input<'py> {
    name: &'static str,
    width: usize,
    one: [f64; 2],
    many: Option<PyReadonlyArrayDyn<'py, f64>>,
}

impl<'py> Input<'py> {
    fn one(name: &'static str, width: usize, one: [f64; 2]) -> Self {
        Self {
            name,
            width,
            one,
            many: None,
        }
    }

    fn many(name: &'static str, width: usize, arr: Bound<'py, PyArrayDyn<f64>>) -> PyResult<Self> {
        let arr = if arr.is_c_contiguous() {
            arr
        } else {
            let py = arr.py();
            CONTIGUOUS
                .import(py, "numpy", "ascontiguousarray")?
                .call1((arr,))?
                .cast_into()?
        };
        let many = arr
            .try_readonly()
            .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?;
        Ok(Self {
            name,
            width,
            one: [0.0; 2],
            many: Some(many),
        })
    }

    /// A pair-valued input: shape (2,) for one point, (N, 2) for a batch.
    pub(crate) fn pairs(obj: &Bound<'py, PyAny>, name: &'static str) -> PyResult<Self> {
        if let Some(v) = two_numbers(obj) {
            return Ok(Self::one(name, 2, v));
        }
        let arr = float_array(obj, name)?;
        match *arr.shape() {
            [2] => {
                let v = arr.to_owned_array();
                Ok(Self::one(name, 2, [v[0], v[1]]))
            }
            [_, 2] => Self::many(name, 2, arr),
            ref s => Err(shape_error(name, "have shape (2,) or (N, 2)", s)),
        }
    }

    /// A scalar-valued input: a number, or a 1-D array of them.
    pub(crate) fn scalars(obj: &Bound<'py, PyAny>, name: &'static str) -> PyResult<Self> {
        if let Some(x) = plain_number(obj) {
            return Ok(Self::one(name, 1, [x, 0.0]));
        }
        let arr = float_array(obj, name)?;
        match arr.shape() {
            [] => Ok(Self::one(
                name,
                1,
                [arr.to_vec()?.first().copied().unwrap_or(f64::NAN), 0.0],
            )),
            [_] => Self::many(name, 1, arr),
            s => Err(shape_error(name, "be a number or have shape (N,)", s)),
        }
    }

    /// The input as the loop reads it.
    pub(crate) fn view(&self) -> View<'_> {
        View {
            name: self.name,
            width: self.width,
            one: self.one,
            // Contiguity was ensured on construction.
            many: self.many.as_ref().map(|a| a.as_slice().unwrap_or(&[])),
        }
    }
}

/// An [`Input`] as the loop reads it: point `i` of a batch, or the single value.
#[derive(Clone, Copy)]
pub(crate) struct View<'a> {
    name: &'static str,
    width: usize,
    one: [f64; 2],
    many: Option<&'a [f64]>,
}

impl View<'_> {
    /// Point `i` of a pair input (`i` below the common length, see [`run`]).
    #[inline(always)]
    pub(crate) fn pair(&self, i: usize) -> Vector2<f64> {
        match self.many {
            Some(s) => Vector2::new(s[2 * i], s[2 * i + 1]),
            None => Vector2::new(self.one[0], self.one[1]),
        }
    }

    /// Point `i` of a scalar input.
    #[inline(always)]
    pub(crate) fn scalar(&self, i: usize) -> f64 {
        match self.many {
            Some(s) => s[i],
            None => self.one[0],
        }
    }

    fn len(&self) -> Option<usize> {
        self.many.map(|s| s.len() / self.width)
    }

    /// Whether the input is a batch (the outputs then have a leading N axis).
    pub(crate) fn is_batch(&self) -> bool {
        self.many.is_some()
    }

    fn text(&self, i: usize) -> String {
        if self.width == 1 {
            format!("{} = {}", self.name, Shown(self.scalar(i)))
        } else {
            format!("{} = {}", self.name, fmt2(&self.pair(i)))
        }
    }
}

/// What an error message adds after the inputs of the failing point.
#[derive(Clone, Copy)]
pub(crate) enum Ctx {
    /// Nothing.
    None,
    /// The assembly mode (-1 or +1).
    Assembly(i8),
    /// The working mode.
    Mode(WorkingMode),
}

/// The common batch length of the inputs (None: all single), or a ValueError naming the
/// two that disagree.
fn common_len(inputs: &[View<'_>]) -> PyResult<Option<usize>> {
    let mut found: Option<(&str, usize)> = None;
    for v in inputs {
        match (found, v.len()) {
            (None, Some(n)) => found = Some((v.name, n)),
            (Some((first, m)), Some(n)) if m != n => {
                return Err(PyValueError::new_err(format!(
                    "batch sizes differ: {first} has {m} points, {} has {n}",
                    v.name
                )));
            }
            _ => {}
        }
    }
    Ok(found.map(|(_, n)| n))
}

/// The output arrays of a single point: `row` split into parts of the given shapes.
pub(crate) fn single_outputs<'py, const K: usize, const P: usize>(
    py: Python<'py>,
    parts: [&[usize]; P],
    row: &[f64; K],
) -> [Bound<'py, PyAny>; P] {
    let mut start = 0;
    std::array::from_fn(|k| {
        let size = parts[k].iter().product::<usize>();
        let head = row.get(start..start + size).unwrap_or(&[]);
        start += size;
        match parts[k] {
            [_] => PyArray1::from_slice(py, head).into_any(),
            shape => match ArrayViewD::from_shape(IxDyn(shape), head) {
                Ok(v) => PyArrayDyn::from_array(py, &v).into_any(),
                // Not reached: the part sizes add up to K.
                Err(_) => PyArray1::from_slice(py, head).into_any(),
            },
        }
    })
}

/// Batches of at least this many points are split over threads (below, a thread's start
/// would cost more than it saves).
const PARALLEL_MIN: usize = 1 << 14;

/// Fills `outs` (one buffer per part, `sizes[k]` numbers a point) with `f` of points
/// `first..`, stopping at the first failing point.
fn fill<const K: usize, const P: usize, F>(
    f: &F,
    first: usize,
    mut outs: [&mut [f64]; P],
    sizes: [usize; P],
) -> Result<(), (usize, Error)>
where
    F: Fn(usize) -> Result<[f64; K], Error>,
{
    if P == 1 && sizes[0] == K {
        // One part: whole rows, copied at a size known to the compiler.
        let (rows, _) = outs[0].as_chunks_mut::<K>();
        for (j, out) in rows.iter_mut().enumerate() {
            *out = f(first + j).map_err(|e| (first + j, e))?;
        }
        return Ok(());
    }
    let n = outs[0].len() / sizes[0].max(1);
    for j in 0..n {
        let row = f(first + j).map_err(|e| (first + j, e))?;
        let mut rest: &[f64] = &row;
        for (out, size) in outs.iter_mut().zip(sizes) {
            let (head, tail) = rest.split_at(size.min(rest.len()));
            out[j * size..(j + 1) * size].copy_from_slice(head);
            rest = tail;
        }
    }
    Ok(())
}

/// Runs `f` on every point of the inputs (with the GIL released for batches) and builds the
/// `P` output arrays: `f` returns `K` numbers per point, split into parts of the given
/// shapes, each with a leading N axis for a batch. The first failing point stops the loop
/// and becomes an exception naming its index and inputs. Large batches are split over
/// threads, each a contiguous run of points: the results are the serial loop's, and the
/// failing point reported is still the first. The threads are scoped to the call, not a
/// pool's (rayon's): a pool started in a parent process hangs a forked child, as
/// `multiprocessing` and Dask's process workers fork.
pub(crate) fn run<'py, const K: usize, const P: usize, F>(
    py: Python<'py>,
    func: &'static str,
    inputs: &[View<'_>],
    ctx: Ctx,
    parts: [&[usize]; P],
    f: F,
) -> PyResult<[Bound<'py, PyAny>; P]>
where
    F: Fn(usize) -> Result<[f64; K], Error> + Sync,
{
    let fail = |index: Option<usize>, e: Error| {
        let mut input: Vec<String> = inputs.iter().map(|v| v.text(index.unwrap_or(0))).collect();
        match ctx {
            Ctx::None => {}
            Ctx::Assembly(a) => input.push(format!("assembly {a}")),
            Ctx::Mode(m) => input.push(fmt_mode(m)),
        }
        let input = input.join(", ");
        core_error(py, e, &Site { func, index, input })
    };
    let sizes = parts.map(|s| s.iter().product::<usize>());
    debug_assert_eq!(sizes.iter().sum::<usize>(), K);
    let Some(n) = common_len(inputs)? else {
        // A single call: the outputs straight from the one row, with no intermediate copy.
        let row = f(0).map_err(|e| fail(None, e))?;
        return Ok(single_outputs(py, parts, &row));
    };
    // A batch: each point's numbers go straight into one buffer per part, no GIL.
    let bufs = py
        .detach(|| {
            let mut bufs = sizes.map(|s| vec![0.0; n * s]);
            let threads = std::thread::available_parallelism().map_or(1, usize::from);
            if n < PARALLEL_MIN || threads < 2 {
                fill(&f, 0, bufs.each_mut().map(|b| &mut b[..]), sizes)?;
                return Ok(bufs);
            }
            let per = n.div_ceil(threads);
            let f = &f;
            std::thread::scope(|scope| {
                let mut rest = bufs.each_mut().map(|b| &mut b[..]);
                let handles: Vec<_> = (0..threads)
                    .map(|t| {
                        let count = per.min(n.saturating_sub(t * per));
                        let mut k = 0;
                        let outs = rest.each_mut().map(|r| {
                            let (head, tail) = std::mem::take(r).split_at_mut(count * sizes[k]);
                            *r = tail;
                            k += 1;
                            head
                        });
                        scope.spawn(move || fill(f, t * per, outs, sizes))
                    })
                    .collect();
                // In order: the first failing thread holds the first failing point, as
                // every thread before it ran to its end.
                handles
                    .into_iter()
                    .try_for_each(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            })?;
            Ok(bufs)
        })
        .map_err(|(i, e)| fail(Some(i), e))?;
    let mut out = Vec::with_capacity(P);
    for (shape, data) in parts.iter().zip(bufs) {
        let dims: Vec<usize> = std::iter::once(n).chain(shape.iter().copied()).collect();
        let arr = ArrayD::from_shape_vec(IxDyn(&dims), data)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        out.push(arr.into_pyarray(py).into_any());
    }
    arrays(out)
}

fn arrays<const P: usize>(v: Vec<Bound<'_, PyAny>>) -> PyResult<[Bound<'_, PyAny>; P]> {
    v.try_into()
        .map_err(|_| PyValueError::new_err("internal: wrong number of outputs"))
}

/// The outputs of a call: the one array, or a tuple of them.
pub(crate) fn one_or_tuple<'py, const P: usize>(
    py: Python<'py>,
    outs: [Bound<'py, PyAny>; P],
) -> PyResult<Bound<'py, PyAny>> {
    let mut outs = outs.into_iter();
    if P == 1
        && let Some(out) = outs.next()
    {
        return Ok(out);
    }
    Ok(PyTuple::new(py, outs)?.into_any())
}

/// The number of axes of an output array.
fn ndim(out: &Bound<'_, PyAny>) -> PyResult<usize> {
    Ok(out.cast::<numpy::PyUntypedArray>()?.ndim())
}

/// A float array as int64, a Python int for a single point (no axes): modes, counts.
pub(crate) fn to_int(out: Bound<'_, PyAny>) -> PyResult<Bound<'_, PyAny>> {
    let single = ndim(&out)? == 0;
    item_if(out.call_method1("astype", ("int64",))?, single)
}

/// A float array of 0 and 1 as bool, a Python bool for a single point (no axes).
pub(crate) fn to_bool(out: Bound<'_, PyAny>) -> PyResult<Bound<'_, PyAny>> {
    let single = ndim(&out)? == 0;
    item_if(out.call_method1("astype", ("bool",))?, single)
}

/// A float array of pairs as int64, a tuple of two ints for a single point (one axis).
pub(crate) fn int_pairs(out: Bound<'_, PyAny>) -> PyResult<Bound<'_, PyAny>> {
    let single = ndim(&out)? == 1;
    let ints = out.call_method1("astype", ("int64",))?;
    if single {
        let v: Vec<i64> = ints.extract()?;
        return Ok(PyTuple::new(out.py(), v)?.into_any());
    }
    Ok(ints)
}

/// `out.item()` for a single point (a Python scalar), else `out`.
pub(crate) fn item_if(out: Bound<'_, PyAny>, single: bool) -> PyResult<Bound<'_, PyAny>> {
    if single {
        out.call_method0("item")
    } else {
        Ok(out)
    }
}

/// A table of N rows of two numbers, shape (N, 2) (an empty sequence is zero rows): the
/// samples of a fit, where one row is not a single call.
pub(crate) fn rows2(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f64; 2]>> {
    let arr = float_array(obj, name)?;
    match arr.shape() {
        [_, 2] => Ok(arr
            .to_owned_array()
            .outer_iter()
            .map(|r| [r[[0]], r[[1]]])
            .collect()),
        [0] => Ok(Vec::new()),
        s => Err(shape_error(name, "have shape (N, 2)", s)),
    }
}

/// A column of N numbers, shape (N,).
pub(crate) fn column(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let arr = float_array(obj, name)?;
    match arr.shape() {
        [_] => Ok(arr.to_owned_array().iter().copied().collect()),
        s => Err(shape_error(name, "have shape (N,)", s)),
    }
}

/// A gain given as one number (both axes), a 2-vector (the diagonal) or a (2, 2) matrix.
pub(crate) enum Gain {
    Diagonal(Vector2<f64>),
    Matrix(Matrix2<f64>),
}

impl Gain {
    /// The gain as a matrix (a diagonal one for a vector).
    pub(crate) fn matrix(&self) -> Matrix2<f64> {
        match self {
            Self::Diagonal(v) => Matrix2::from_diagonal(v),
            Self::Matrix(m) => *m,
        }
    }
}

/// A [`Gain`] from a number, a 2-vector or a (2, 2) matrix.
pub(crate) fn gain(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Gain> {
    if let Some(x) = plain_number(obj) {
        return Ok(Gain::Diagonal(Vector2::repeat(x)));
    }
    let v = float_array(obj, name)?.to_owned_array();
    match v.shape() {
        [2] => Ok(Gain::Diagonal(Vector2::new(v[[0]], v[[1]]))),
        [2, 2] => Ok(Gain::Matrix(Matrix2::new(
            v[[0, 0]],
            v[[0, 1]],
            v[[1, 0]],
            v[[1, 1]],
        ))),
        s => Err(shape_error(
            name,
            "be a number, a 2-vector or a (2, 2) matrix",
            s,
        )),
    }
}

/// The names a string argument takes, for messages: `"a", "b" or "c"`.
pub(crate) fn choices<'a>(names: impl IntoIterator<Item = &'a str>) -> String {
    let quoted: Vec<String> = names.into_iter().map(|n| format!("{n:?}")).collect();
    match quoted.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => quoted.concat(),
    }
}

/// `[x, y]` for messages.
pub(crate) fn fmt2(v: &Vector2<f64>) -> String {
    format!("[{}, {}]", Shown(v.x), Shown(v.y))
}

/// An integer argument of `func`, refusing what is not an int with a TypeError and values
/// outside `T` with an InvalidParameterError (not the OverflowError a plain extraction
/// gives).
pub(crate) fn integer<T: TryFrom<i64>>(
    obj: &Bound<'_, PyAny>,
    func: &str,
    name: &str,
    range: &str,
) -> PyResult<T> {
    // numpy's ints too, through `__index__`; a bool or a float is refused.
    if obj.is_instance_of::<PyBool>() || !obj.hasattr("__index__")? {
        let t = obj.get_type().name()?;
        return Err(PyTypeError::new_err(format!(
            "{name} must be an int, got {t}"
        )));
    }
    obj.extract::<i64>()
        .ok()
        .and_then(|v| T::try_from(v).ok())
        .ok_or_else(|| crate::errors::out_of_range(obj, func, name, range))
}

/// An assembly mode given as the int -1 or +1 (None: the usual -1), with its value for
/// messages; refused as `func`'s parameter.
pub(crate) fn assembly(obj: Option<&Bound<'_, PyAny>>, func: &str) -> PyResult<(Assembly, i8)> {
    let Some(obj) = obj else {
        return Ok((Assembly::Negative, -1));
    };
    let (name, expected) = ("assembly", "-1 or +1");
    let s = Sign::from_i8(integer(obj, func, name, expected)?);
    let s = s.ok_or_else(|| crate::errors::out_of_range(obj, func, name, expected))?;
    Ok((Assembly::from_sign(s), s.as_i8()))
}

/// A fixed-length sequence of numbers (tuple, list or array), with ValueError for the wrong
/// length and TypeError for non-numbers.
pub(crate) fn numbers<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; N]> {
    let not_seq = |what: String| {
        PyTypeError::new_err(format!(
            "{name} must be a sequence of {N} numbers, got {what}"
        ))
    };
    if obj.is_instance_of::<PyString>() {
        return Err(not_seq("a str".into()));
    }
    let items: Vec<Bound<'_, PyAny>> = match obj.try_iter() {
        Ok(it) => it.collect::<PyResult<_>>()?,
        Err(_) => return Err(not_seq(obj.get_type().name()?.to_string())),
    };
    if items.len() != N {
        return Err(PyValueError::new_err(format!(
            "{name} must have {N} entries, got {}",
            items.len()
        )));
    }
    let mut out = [0.0; N];
    for (o, item) in out.iter_mut().zip(&items) {
        let number = plain_number(item).or_else(|| {
            item.extract::<f64>()
                .ok()
                .filter(|_| !item.is_instance_of::<PyBool>())
        });
        *o = match number {
            Some(x) => x,
            // A nested sequence is an array of the wrong shape, not a wrong type.
            None if item.try_iter().is_ok() && !item.is_instance_of::<PyString>() => {
                return Err(PyValueError::new_err(format!(
                    "{name} must be a flat sequence of {N} numbers, got a nested one"
                )));
            }
            None => {
                let t = item.get_type().name()?;
                return Err(PyTypeError::new_err(format!(
                    "{name} must contain numbers, got {t}"
                )));
            }
        };
    }
    Ok(out)
}

/// A pair of numbers, or one number meaning the same for both joints.
pub(crate) fn pair_or_scalar(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vector2<f64>> {
    if let Some(x) = plain_number(obj) {
        return Ok(Vector2::repeat(x));
    }
    numbers::<2>(obj, name).map(|[a, b]| Vector2::new(a, b))
}

/// A pair of -1/+1, the first for `sides[0]` and the second for `sides[1]` (in messages),
/// refused as the core refuses `func`'s invalid parameter.
pub(crate) fn signs(
    obj: &Bound<'_, PyAny>,
    func: &str,
    name: &'static str,
    sides: [&str; 2],
) -> PyResult<[Sign; 2]> {
    let [a, b] = numbers::<2>(obj, name)?;
    let sign = |value: f64, side: &str| {
        let sign = Sign::from_i8(value as i8).filter(|_| value.abs() == 1.0);
        sign.ok_or_else(|| {
            let (expected, v) = ("a pair of -1/+1", Shown(value));
            let given = format!("{func}: parameter {name} = {obj} is invalid");
            let msg = format!("{given}: expected {expected}, got {v} for {side}");
            setting_error(obj.py(), name, expected, value, msg)
        })
    };
    Ok([sign(a, sides[0])?, sign(b, sides[1])?])
}

/// A working mode given as the pair `(right, left)` of -1/+1 (None: elbows outward), a
/// parameter of `func`.
pub(crate) fn mode(obj: Option<&Bound<'_, PyAny>>, func: &str) -> PyResult<WorkingMode> {
    let Some(obj) = obj else {
        return Ok(WorkingMode::OUTWARD);
    };
    let [right, left] = signs(obj, func, "mode", ["the right elbow", "the left elbow"])?;
    Ok(WorkingMode { right, left })
}

/// A working mode as the Python pair.
pub(crate) fn mode_tuple(m: WorkingMode) -> (i8, i8) {
    (m.right.as_i8(), m.left.as_i8())
}

/// The mode for messages.
pub(crate) fn fmt_mode(m: WorkingMode) -> String {
    format!("mode ({}, {})", m.right.as_i8(), m.left.as_i8())
}

/// A numpy array from a vector (for small single-call outputs).
pub(crate) fn array2<'py>(py: Python<'py>, v: &Vector2<f64>) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, &[v.x, v.y]).into_any()
}

/// An (N, 2) array from rows.
pub(crate) fn table<'py>(py: Python<'py>, rows: &[[f64; 2]]) -> PyResult<Bound<'py, PyAny>> {
    let flat = PyArray1::from_slice(py, rows.as_flattened());
    Ok(flat.reshape([rows.len(), 2])?.into_any())
}

/// The rows of a matrix.
pub(crate) fn matrix_rows(m: &Matrix2<f64>) -> [[f64; 2]; 2] {
    [[m.m11, m.m12], [m.m21, m.m22]]
}

/// A pair as a Python tuple.
pub(crate) fn tuple2(v: &Vector2<f64>) -> (f64, f64) {
    (v.x, v.y)
}

/// Refuses keys of `changes` that `kwargs` (a constructor's arguments) does not have, then
/// calls `cls(**kwargs, **changes)`: every `replace(**changes)`.
pub(crate) fn replace<'py>(
    cls: &Bound<'py, PyAny>,
    kwargs: Bound<'py, PyDict>,
    changes: Option<&Bound<'py, PyDict>>,
    func: &str,
    noun: &str,
) -> PyResult<Bound<'py, PyAny>> {
    if let Some(changes) = changes {
        for key in changes.keys() {
            if !kwargs.contains(&key)? {
                return Err(PyTypeError::new_err(format!(
                    "{func}: unknown {noun} {key}"
                )));
            }
        }
        kwargs.update(changes.as_mapping())?;
    }
    cls.call((), Some(&kwargs))
}

/// `name(k=v, ...)`, each value as Python's repr.
pub(crate) fn repr_call(name: &str, keys: &[&str], args: &Bound<'_, PyTuple>) -> PyResult<String> {
    let mut parts = Vec::with_capacity(keys.len());
    for (k, v) in keys.iter().zip(args.iter()) {
        parts.push(format!("{k}={}", v.repr()?));
    }
    Ok(format!("{name}({})", parts.join(", ")))
}
