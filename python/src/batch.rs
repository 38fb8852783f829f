//! NumPy arrays in and out: a batch of states as rows, its evaluation across the cores with
//! the GIL released, and the results as arrays of the shapes asked for.

use numpy::{AllowTypeChange, PyArray, PyArrayLikeDyn, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::shared::SingularError;

/// The fewest states a thread is given: below this, starting a thread costs more than it saves.
const MIN_CHUNK: usize = 256;

/// The cores the system reports, asked once: `available_parallelism` reads the cgroup files
/// on every call, which would cost a single-state call more than its evaluation.
fn cores() -> usize {
    static CORES: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *CORES.get_or_init(|| wmr::parallel::available_threads().get())
}

/// One state, or a batch of them: `rows` rows of `width` numbers each, row-major.
pub struct Rows {
    data: Vec<f64>,
    width: usize,
    /// The number of rows: 1 for a single state.
    pub rows: usize,
    /// True when the input had a leading batch dimension.
    pub batched: bool,
}

impl Rows {
    /// Row `k`; a single state serves every row of a batch it is combined with.
    pub fn row(&self, k: usize) -> &[f64] {
        let k = if self.batched { k } else { 0 };
        &self.data[k * self.width..(k + 1) * self.width]
    }

    /// Row `k` as three numbers (the width is 3).
    pub fn row3(&self, k: usize) -> [f64; 3] {
        let r = self.row(k);
        [r[0], r[1], r[2]]
    }

    /// Row `k` as two numbers (the width is 2).
    pub fn row2(&self, k: usize) -> [f64; 2] {
        let r = self.row(k);
        [r[0], r[1]]
    }

    /// A single state of zeros.
    pub fn zeros(width: usize) -> Rows {
        Rows {
            data: vec![0.0; width],
            width,
            rows: 1,
            batched: false,
        }
    }
}

/// `obj` as a state of `width` numbers, shape `(width,)`, or a batch, shape `(N, width)`.
/// Any array-like of numbers is taken (lists, integer arrays); anything else is a ValueError
/// naming `what`, and so is a number that is not finite (NaN, inf).
pub fn rows(obj: &Bound<'_, PyAny>, what: &str, width: usize) -> PyResult<Rows> {
    let array: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{what}: expected an array of numbers of shape ({width},) or (N, {width})"
        ))
    })?;
    let view = array.as_array();
    let shape = view.shape().to_vec();
    let batched = match shape.as_slice() {
        [w] if *w == width => false,
        [_, w] if *w == width => true,
        _ => {
            return Err(PyValueError::new_err(format!(
                "{what}: expected shape ({width},) or (N, {width}), got {}",
                shape_text(&shape)
            )))
        }
    };
    let rows = if batched { shape[0] } else { 1 };
    // A C-contiguous array is one copy; any other layout goes element by element (slow for
    // the dynamic dimension of the view, about 20 ns a number).
    let data: Vec<f64> = match view.as_slice() {
        Some(contiguous) => contiguous.to_vec(),
        None => view.iter().copied().collect(),
    };
    if let Some(i) = data.iter().position(|x| !x.is_finite()) {
        let at = if batched {
            format!("[{}, {}]", i / width, i % width)
        } else {
            format!("[{i}]")
        };
        return Err(PyValueError::new_err(format!(
            "{what}{at} = {} is not a finite number",
            data[i]
        )));
    }
    Ok(Rows {
        data,
        width,
        rows,
        batched,
    })
}

/// A shape as Python writes it: `(3,)`, `(2, 4)`.
fn shape_text(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => {
            let parts: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
            format!("({})", parts.join(", "))
        }
    }
}

/// A number (one state) or a 1-D array of N numbers (a batch), each a row of width 1.
pub fn numbers(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Rows> {
    let data = match obj.extract::<f64>() {
        Ok(x) => vec![x],
        Err(_) => crate::table::series(obj, what)?,
    };
    if let Some(i) = data.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}[{i}] = {} is not a finite number",
            data[i]
        )));
    }
    let batched = obj.extract::<f64>().is_err();
    Ok(Rows {
        rows: data.len(),
        data,
        width: 1,
        batched,
    })
}

/// The number of states of inputs evaluated together, and whether the result is batched:
/// every batched input must have the same N; a single state goes with any batch.
pub fn count(inputs: &[(&str, &Rows)]) -> PyResult<(usize, bool)> {
    let mut n: Option<(&str, usize)> = None;
    for (what, r) in inputs {
        if !r.batched {
            continue;
        }
        match n {
            Some((first, m)) if m != r.rows => {
                return Err(PyValueError::new_err(format!(
                    "{first} has {m} states but {what} has {}: batched inputs need the same N",
                    r.rows
                )))
            }
            Some(_) => {}
            None => n = Some((what, r.rows)),
        }
    }
    Ok(match n {
        Some((_, m)) => (m, true),
        None => (1, false),
    })
}

/// Why one state could not be evaluated: its message and whether the state is singular.
pub struct Failure {
    /// The library's message.
    pub message: String,
    /// A singular or ill-conditioned state ([`SingularError`]) rather than bad input.
    pub singular: bool,
}

impl Failure {
    /// Bad input or an overflow: a ValueError.
    pub fn value(message: impl Into<String>) -> Failure {
        Failure {
            message: message.into(),
            singular: false,
        }
    }

    /// A singular or ill-conditioned state: a SingularError.
    pub fn singular(message: impl Into<String>) -> Failure {
        Failure {
            message: message.into(),
            singular: true,
        }
    }

    /// The Python exception, with the state's index in a batch.
    pub fn into_err(self, index: Option<usize>) -> PyErr {
        let message = match index {
            Some(k) => format!("state {k}: {}", self.message),
            None => self.message,
        };
        if self.singular {
            SingularError::new_err(message)
        } else {
            PyValueError::new_err(message)
        }
    }
}

impl From<wmr_model::ModelError> for Failure {
    fn from(e: wmr_model::ModelError) -> Self {
        use wmr_model::ModelError;
        match e {
            ModelError::Singular(_) | ModelError::IllConditioned { .. } => {
                Failure::singular(format!("singular or ill-conditioned state: {e}"))
            }
            other => Failure::value(other.to_string()),
        }
    }
}

impl From<wmr::sim::SimError> for Failure {
    fn from(e: wmr::sim::SimError) -> Self {
        use wmr::sim::SimError;
        match e {
            SimError::Model(m) => m.into(),
            SimError::Singular(_) | SimError::NotPositiveDefinite { .. } => {
                Failure::singular(format!("singular or ill-conditioned state: {e}"))
            }
            other => Failure::value(other.to_string()),
        }
    }
}

impl From<wmr::controller::InputError> for Failure {
    fn from(e: wmr::controller::InputError) -> Self {
        Failure::value(e.to_string())
    }
}

/// `f(state, k, out)` for every state k in 0..count, `out` the `width` numbers of state k's
/// result, on every core with the GIL released: contiguous chunks, one per thread, each
/// thread with buffers of its own from `init`. The first failing state (lowest k) is the
/// error. The result is the same whatever the number of threads.
pub fn evaluate<S>(
    py: Python<'_>,
    count: usize,
    width: usize,
    batched: bool,
    init: impl Fn() -> S + Sync,
    f: impl Fn(&mut S, usize, &mut [f64]) -> Result<(), Failure> + Sync,
) -> PyResult<Vec<f64>> {
    let mut out = evaluate_fields(py, count, &[width], batched, init, f)?;
    Ok(out.pop().unwrap_or_default())
}

/// [`evaluate`] for results of several fields: `f` writes a state's fields one after another
/// (`sizes` numbers each) into `out`, and each field lands in a buffer of its own (row-major,
/// `count * size` numbers), so that each becomes an array without another copy.
pub fn evaluate_fields<S>(
    py: Python<'_>,
    count: usize,
    sizes: &[usize],
    batched: bool,
    init: impl Fn() -> S + Sync,
    f: impl Fn(&mut S, usize, &mut [f64]) -> Result<(), Failure> + Sync,
) -> PyResult<Vec<Vec<f64>>> {
    let width: usize = sizes.iter().sum();
    let mut out: Vec<Vec<f64>> = sizes.iter().map(|s| vec![0.0; count * s]).collect();
    let failure = py.detach(|| {
        let threads = if count <= MIN_CHUNK {
            1
        } else {
            cores().min(count.div_ceil(MIN_CHUNK))
        };
        let chunk = count.div_ceil(threads.max(1)).max(1);
        // The states start..start + len into the fields' parts of the same states.
        let run = |start: usize, mut parts: Vec<&mut [f64]>| -> Option<(usize, Failure)> {
            let mut state = init();
            let len = sizes
                .iter()
                .zip(&parts)
                .find(|(s, _)| **s > 0)
                .map_or(0, |(s, p)| p.len() / s);
            if let [single] = parts.as_mut_slice() {
                for (i, slot) in single.chunks_mut(width.max(1)).enumerate() {
                    if let Err(e) = f(&mut state, start + i, slot) {
                        return Some((start + i, e));
                    }
                }
                return None;
            }
            let mut scratch = vec![0.0; width];
            for i in 0..len {
                if let Err(e) = f(&mut state, start + i, &mut scratch) {
                    return Some((start + i, e));
                }
                let mut at = 0;
                for (part, &size) in parts.iter_mut().zip(sizes) {
                    part[i * size..(i + 1) * size].copy_from_slice(&scratch[at..at + size]);
                    at += size;
                }
            }
            None
        };
        // Each field's buffer cut into the same chunks of states.
        let mut chunks: Vec<Vec<&mut [f64]>> =
            (0..count.div_ceil(chunk)).map(|_| Vec::new()).collect();
        for (buffer, &size) in out.iter_mut().zip(sizes) {
            if size == 0 {
                for c in chunks.iter_mut() {
                    c.push(&mut []);
                }
                continue;
            }
            for (c, part) in chunks.iter_mut().zip(buffer.chunks_mut(chunk * size)) {
                c.push(part);
            }
        }
        if chunks.len() <= 1 || width == 0 {
            return chunks.pop().and_then(|parts| run(0, parts));
        }
        let run = &run;
        std::thread::scope(|scope| {
            let handles: Vec<_> = chunks
                .into_iter()
                .enumerate()
                .map(|(c, parts)| scope.spawn(move || run(c * chunk, parts)))
                .collect();
            handles
                .into_iter()
                .filter_map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
                .min_by_key(|(k, _)| *k)
        })
    });
    match failure {
        Some((k, e)) => Err(e.into_err(batched.then_some(k))),
        None => Ok(out),
    }
}

/// One result of a batch: its name and the shape of one state's value.
pub struct Field {
    /// The key (the name `wmr eval` gives it).
    pub name: &'static str,
    /// The shape of one state's value; `[]` for a number.
    pub shape: Vec<usize>,
}

impl Field {
    /// A field of this name and shape.
    pub fn new(name: &'static str, shape: &[usize]) -> Field {
        Field {
            name,
            shape: shape.to_vec(),
        }
    }

    /// The numbers one state's value holds.
    pub fn size(&self) -> usize {
        self.shape.iter().product()
    }
}

/// A flat row-major buffer of `count` states as an array of shape `(count, *shape)`, or
/// `shape` alone for a single state.
pub fn array<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    count: usize,
    shape: &[usize],
    batched: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let mut dims = Vec::with_capacity(shape.len() + 1);
    if batched {
        dims.push(count);
    }
    dims.extend_from_slice(shape);
    Ok(PyArray::from_vec(py, data)
        .reshape(dims.as_slice())?
        .into_any())
}

/// Every field of a batch as an array, from [`evaluate_fields`]'s buffers (one per field).
pub fn split<'py>(
    py: Python<'py>,
    fields: &[Field],
    buffers: Vec<Vec<f64>>,
    count: usize,
    batched: bool,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    fields
        .iter()
        .zip(buffers)
        .map(|(field, data)| array(py, data, count, &field.shape, batched))
        .collect()
}

/// The fields of a batch as a dict of arrays, keyed by the fields' names.
pub fn dict<'py>(
    py: Python<'py>,
    fields: &[Field],
    buffers: Vec<Vec<f64>>,
    count: usize,
    batched: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (field, a) in fields
        .iter()
        .zip(split(py, fields, buffers, count, batched)?)
    {
        d.set_item(field.name, a)?;
    }
    Ok(d)
}

/// The sizes of the fields, for [`evaluate_fields`].
pub fn sizes(fields: &[Field]) -> Vec<usize> {
    fields.iter().map(Field::size).collect()
}

/// Writes numbers into a state's result slot, field after field.
pub struct Writer<'a> {
    out: &'a mut [f64],
    at: usize,
}

impl<'a> Writer<'a> {
    /// A writer at the start of `out`.
    pub fn new(out: &'a mut [f64]) -> Self {
        Writer { out, at: 0 }
    }

    /// One number.
    pub fn number(&mut self, x: f64) {
        self.out[self.at] = x;
        self.at += 1;
    }

    /// Numbers in order.
    pub fn numbers<'b>(&mut self, xs: impl IntoIterator<Item = &'b f64>) {
        for &x in xs {
            self.number(x);
        }
    }

    /// A matrix, row by row.
    pub fn matrix<R: nalgebra::Dim, C: nalgebra::Dim, S>(
        &mut self,
        m: &nalgebra::Matrix<f64, R, C, S>,
    ) where
        S: nalgebra::RawStorage<f64, R, C> + nalgebra::IsContiguous,
    {
        let (rows, columns) = m.shape();
        let dst = &mut self.out[self.at..self.at + rows * columns];
        // nalgebra stores columns one after another: transpose into rows.
        for (c, column) in m.as_slice().chunks_exact(rows.max(1)).enumerate() {
            for (r, &x) in column.iter().enumerate() {
                dst[r * columns + c] = x;
            }
        }
        self.at += rows * columns;
    }
}
