//! Conversions at the edge: Python values and numpy arrays in, numpy arrays out, and the
//! batch loop that runs with the GIL released.

use fivebar_core::nalgebra::{Matrix2, Vector2};
use fivebar_core::{Assembly, Error, Sign, WorkingMode};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{
    IntoPyArray, PyArray1, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyTuple};

use crate::errors::{Site, core_error};

/// One input of a batchable function: a single value or one per point.
pub(crate) enum Batch<T> {
    One(T),
    Many(Vec<T>),
}

impl<T: Copy> Batch<T> {
    fn len(&self) -> Option<usize> {
        match self {
            Self::One(_) => None,
            Self::Many(v) => Some(v.len()),
        }
    }

    /// Point `i`, a single value standing for every point.
    #[inline]
    pub(crate) fn at(&self, i: usize) -> T {
        match self {
            Self::One(x) => *x,
            // `i` < the common length, which every `Many` input has (`common_len`).
            Self::Many(v) => v[i],
        }
    }
}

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

static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static FLOAT64: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// `numpy.asarray(obj)` as float64, refusing what is not a real number (bool, complex,
/// strings, objects) with a TypeError. Errors name the argument.
fn float_array<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        return Ok(a.clone());
    }
    let py = obj.py();
    let asarray = ASARRAY.import(py, "numpy", "asarray")?;
    let arr = asarray.call1((obj,)).map_err(|e| {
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
    let untyped = arr.cast::<numpy::PyUntypedArray>()?;
    let dtype = untyped.dtype();
    match dtype.kind() {
        b'f' | b'i' | b'u' => {}
        _ => {
            return Err(PyTypeError::new_err(format!(
                "{name}: expected real numbers (a float array), got dtype {}",
                dtype.str()?
            )));
        }
    }
    let float64 = FLOAT64.import(py, "numpy", "float64")?;
    let converted = arr.call_method1("astype", (float64,))?;
    Ok(converted.cast_into::<PyArrayDyn<f64>>()?)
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

/// A pair-valued input: shape (2,) for one point, (N, 2) for a batch.
pub(crate) fn pairs(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Batch<Vector2<f64>>> {
    // Fast path for the common single call with a tuple or list of two numbers.
    let seq = obj
        .cast::<PyTuple>()
        .ok()
        .map(|t| (t.len(), t.get_item(0).ok(), t.get_item(1).ok()))
        .or_else(|| {
            obj.cast::<PyList>()
                .ok()
                .map(|l| (l.len(), l.get_item(0).ok(), l.get_item(1).ok()))
        });
    if let Some((2, Some(a), Some(b))) = seq
        && let (Some(x), Some(y)) = (plain_number(&a), plain_number(&b))
    {
        return Ok(Batch::One(Vector2::new(x, y)));
    }
    // Fast path for a single point given as a float64 array of two.
    if let Ok(a) = obj.cast::<PyArray1<f64>>()
        && a.len() == 2
        && let (Some(x), Some(y)) = (a.get_owned([0]), a.get_owned([1]))
    {
        return Ok(Batch::One(Vector2::new(x, y)));
    }
    let arr = float_array(obj, name)?;
    // Copies (to_vec, to_owned_array) rather than borrows: cheaper for the small arrays
    // of single calls, and the data is copied for the GIL-free loop anyway.
    match arr.shape() {
        [2] => {
            let v = arr.to_owned_array();
            Ok(Batch::One(Vector2::new(v[[0]], v[[1]])))
        }
        // C-contiguous (the usual case): one pass over the memory in logical order.
        [_, 2] if arr.is_c_contiguous() => Ok(Batch::Many(
            arr.to_vec()
                .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?
                .chunks_exact(2)
                .map(|c| Vector2::new(c[0], c[1]))
                .collect(),
        )),
        [_, 2] => Ok(Batch::Many(
            arr.to_owned_array()
                .outer_iter()
                .map(|r| Vector2::new(r[[0]], r[[1]]))
                .collect(),
        )),
        s => Err(PyValueError::new_err(format!(
            "{name} must have shape (2,) or (N, 2), got shape {}",
            shape_text(s)
        ))),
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
        s => Err(PyValueError::new_err(format!(
            "{name} must have shape (N, 2), got shape {}",
            shape_text(s)
        ))),
    }
}

/// A column of N numbers, shape (N,).
pub(crate) fn column(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let arr = float_array(obj, name)?;
    match arr.shape() {
        [_] => Ok(arr.to_owned_array().iter().copied().collect()),
        s => Err(PyValueError::new_err(format!(
            "{name} must have shape (N,), got shape {}",
            shape_text(s)
        ))),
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
    let arr = float_array(obj, name)?;
    let v = arr.to_owned_array();
    match v.shape() {
        [2] => Ok(Gain::Diagonal(Vector2::new(v[[0]], v[[1]]))),
        [2, 2] => Ok(Gain::Matrix(Matrix2::new(
            v[[0, 0]],
            v[[0, 1]],
            v[[1, 0]],
            v[[1, 1]],
        ))),
        s => Err(PyValueError::new_err(format!(
            "{name} must be a number, a 2-vector or a (2, 2) matrix, got shape {}",
            shape_text(s)
        ))),
    }
}

/// A scalar-valued input: a number, or a 1-D array of them.
pub(crate) fn scalars(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Batch<f64>> {
    if let Some(x) = plain_number(obj) {
        return Ok(Batch::One(x));
    }
    let arr = float_array(obj, name)?;
    let view = arr.to_owned_array();
    match view.shape() {
        [] => Ok(Batch::One(view.iter().copied().next().unwrap_or(f64::NAN))),
        [_] => Ok(Batch::Many(view.iter().copied().collect())),
        s => Err(PyValueError::new_err(format!(
            "{name} must be a number or have shape (N,), got shape {}",
            shape_text(s)
        ))),
    }
}

/// The common batch length of the inputs (None: all single), or a ValueError naming the
/// two that disagree.
pub(crate) fn common_len(lens: &[(&str, Option<usize>)]) -> PyResult<Option<usize>> {
    let mut found: Option<(&str, usize)> = None;
    for &(name, len) in lens {
        if let Some(n) = len {
            match found {
                None => found = Some((name, n)),
                Some((first, m)) if m != n => {
                    return Err(PyValueError::new_err(format!(
                        "batch sizes differ: {first} has {m} points, {name} has {n}"
                    )));
                }
                Some(_) => {}
            }
        }
    }
    Ok(found.map(|(_, n)| n))
}

/// A length helper for [`common_len`].
pub(crate) fn len_of<T: Copy>(name: &'static str, b: &Batch<T>) -> (&'static str, Option<usize>) {
    (name, b.len())
}

/// Runs `f` on every point (with the GIL released for batches) and builds the output
/// arrays: `f` returns `K` numbers per point, split into parts of the given shapes, each
/// with a leading N axis for a batch. The first failing point stops the loop and becomes
/// an exception naming its index.
pub(crate) fn run_batch<'py, const K: usize, F, D>(
    py: Python<'py>,
    n: Option<usize>,
    parts: &[&[usize]],
    f: F,
    site: D,
) -> PyResult<Vec<Bound<'py, PyAny>>>
where
    F: Fn(usize) -> Result<[f64; K], Error> + Sync,
    D: FnOnce(Option<usize>) -> (&'static str, String),
{
    let sizes: Vec<usize> = parts.iter().map(|s| s.iter().product()).collect();
    debug_assert_eq!(sizes.iter().sum::<usize>(), K);
    // Each point's numbers go straight into the output buffers, one per part.
    let run = |count: usize, batch: bool| -> Result<Vec<Vec<f64>>, (Option<usize>, Error)> {
        let mut bufs: Vec<Vec<f64>> = sizes
            .iter()
            .map(|s| Vec::with_capacity(count * s))
            .collect();
        for i in 0..count {
            let row = f(i).map_err(|e| (batch.then_some(i), e))?;
            let mut rest: &[f64] = &row;
            for (buf, &size) in bufs.iter_mut().zip(&sizes) {
                let (head, tail) = rest.split_at(size.min(rest.len()));
                buf.extend_from_slice(head);
                rest = tail;
            }
        }
        Ok(bufs)
    };
    let result = match n {
        None => run(1, false),
        Some(n) => py.detach(|| run(n, true)),
    };
    let bufs = result.map_err(|(index, e)| {
        let (func, input) = site(index);
        core_error(py, e, &Site { func, index, input })
    })?;
    let mut arrays = Vec::with_capacity(parts.len());
    for (shape, data) in parts.iter().zip(bufs) {
        let full: Vec<usize> = match n {
            None => shape.to_vec(),
            Some(n) => std::iter::once(n).chain(shape.iter().copied()).collect(),
        };
        let arr = ArrayD::from_shape_vec(IxDyn(&full), data)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        arrays.push(arr.into_pyarray(py).into_any());
    }
    Ok(arrays)
}

/// The first of [`run_batch`]'s outputs.
pub(crate) fn first(v: Vec<Bound<'_, PyAny>>) -> PyResult<Bound<'_, PyAny>> {
    v.into_iter()
        .next()
        .ok_or_else(|| PyValueError::new_err("internal: no output"))
}

/// `[x, y]` for messages.
pub(crate) fn fmt2(v: &Vector2<f64>) -> String {
    format!("[{}, {}]", v.x, v.y)
}

/// An integer argument (numpy's too), refusing bools and floats with a TypeError and values
/// outside `T` with a ValueError (not the OverflowError a plain extraction gives).
pub(crate) fn integer<T: TryFrom<i64>>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    range: &str,
) -> PyResult<T> {
    if obj.is_instance_of::<PyBool>() || !obj.hasattr("__index__")? {
        return Err(PyTypeError::new_err(format!(
            "{name} must be an int, got {}",
            obj.get_type().name()?
        )));
    }
    obj.extract::<i64>()
        .ok()
        .and_then(|v| T::try_from(v).ok())
        .ok_or_else(|| PyValueError::new_err(format!("{name} must be {range}, got {obj}")))
}

/// An assembly mode given as -1 or +1 (None: the usual -1), with its value for messages.
pub(crate) fn assembly(obj: Option<&Bound<'_, PyAny>>) -> PyResult<(Assembly, i8)> {
    let Some(obj) = obj else {
        return Ok((Assembly::Negative, -1));
    };
    // Any integer (numpy's too, through __index__), but not a bool or a float.
    if obj.is_instance_of::<PyBool>() || !obj.hasattr("__index__")? {
        return Err(PyTypeError::new_err(format!(
            "assembly must be the int -1 or +1, got {}",
            obj.get_type().name()?
        )));
    }
    let s = obj
        .extract::<i64>()
        .ok()
        .and_then(|v| i8::try_from(v).ok())
        .and_then(Sign::from_i8)
        .ok_or_else(|| PyValueError::new_err(format!("assembly must be -1 or +1, got {obj}")))?;
    Ok((Assembly::from_sign(s), s.as_i8()))
}

/// A fixed-length sequence of numbers (tuple, list or array), with ValueError for the wrong
/// length and TypeError for non-numbers.
pub(crate) fn numbers<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; N]> {
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a sequence of {N} numbers, got a str"
        )));
    }
    let items: Vec<Bound<'_, PyAny>> = match obj.try_iter() {
        Ok(it) => it.collect::<PyResult<_>>()?,
        Err(_) => {
            return Err(PyTypeError::new_err(format!(
                "{name} must be a sequence of {N} numbers, got {}",
                obj.get_type().name()?
            )));
        }
    };
    if items.len() != N {
        return Err(PyValueError::new_err(format!(
            "{name} must have {N} entries, got {}",
            items.len()
        )));
    }
    let mut out = [0.0; N];
    for (o, item) in out.iter_mut().zip(&items) {
        *o = if item.is_instance_of::<PyBool>() {
            None
        } else {
            item.extract::<f64>().ok()
        }
        .ok_or_else(|| {
            PyTypeError::new_err(format!(
                "{name} must contain numbers, got {}",
                item.get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            ))
        })?;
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

/// A working mode given as the pair `(right, left)` of -1/+1.
pub(crate) fn mode(obj: &Bound<'_, PyAny>) -> PyResult<WorkingMode> {
    let [r, l] = numbers::<2>(obj, "mode")?;
    let to = |x: f64, side: &str| {
        if x == 1.0 {
            Ok(Sign::Positive)
        } else if x == -1.0 {
            Ok(Sign::Negative)
        } else {
            Err(PyValueError::new_err(format!(
                "mode must be a pair (right, left) of -1/+1, got {x} for the {side} elbow"
            )))
        }
    };
    Ok(WorkingMode {
        right: to(r, "right")?,
        left: to(l, "left")?,
    })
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
    vec![v.x, v.y].into_pyarray(py).into_any()
}

/// Refuses keys of `changes` that `kwargs` (a constructor's arguments) does not have: the
/// check of every `replace(**changes)`.
pub(crate) fn known_keys(
    kwargs: &Bound<'_, PyDict>,
    changes: &Bound<'_, PyDict>,
    func: &str,
    noun: &str,
) -> PyResult<()> {
    for key in changes.keys() {
        if !kwargs.contains(&key)? {
            return Err(PyTypeError::new_err(format!(
                "{func}: unknown {noun} {key}"
            )));
        }
    }
    Ok(())
}
