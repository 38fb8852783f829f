//! Tables as the program writes them, as dicts of arrays: a CSV text's columns under their
//! header's names, and a summary's JSON as Python objects.

use numpy::PyArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// A number, or a 1-D array of numbers, as a vector; not-finite numbers are a ValueError.
pub fn series(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    let array: numpy::PyArrayLike1<'_, f64, numpy::AllowTypeChange> =
        obj.extract().map_err(|_| {
            PyValueError::new_err(format!(
                "{what}: expected a number or a 1-D array of numbers"
            ))
        })?;
    let view = array.as_array();
    let v: Vec<f64> = match view.as_slice() {
        Some(contiguous) => contiguous.to_vec(),
        None => view.iter().copied().collect(),
    };
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}[{i}] = {} is not a finite number",
            v[i]
        )));
    }
    Ok(v)
}

/// The columns of a CSV text (a header line, then rows) into `out`, keyed by the header's
/// names: a column of numbers as a float array (an empty cell is NaN, `inf` infinite), any
/// column named in `text_columns` as a list of strings. Every number the program writes is its shortest
/// round-trip form, so the arrays hold the program's values exactly.
pub fn csv_columns(
    py: Python<'_>,
    text: &str,
    text_columns: &[&str],
    out: &Bound<'_, PyDict>,
) -> PyResult<()> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let mut cells: Vec<Vec<&str>> = vec![Vec::new(); header.len()];
    for line in lines {
        for (column, cell) in cells.iter_mut().zip(line.split(',')) {
            column.push(cell);
        }
    }
    for (name, column) in header.iter().zip(cells) {
        if text_columns.contains(name) {
            out.set_item(*name, PyList::new(py, column)?)?;
            continue;
        }
        let numbers: Option<Vec<f64>> = column
            .iter()
            .map(|c| {
                if c.is_empty() {
                    Some(f64::NAN)
                } else {
                    c.parse::<f64>().ok()
                }
            })
            .collect();
        match numbers {
            Some(v) => out.set_item(*name, PyArray::from_vec(py, v))?,
            None => {
                return Err(PyValueError::new_err(format!(
                    "column {name} holds a cell that is not a number"
                )))
            }
        }
    }
    Ok(())
}

/// A serializable summary as Python objects, through its JSON (the `summary.json` the
/// program writes): the same keys, and `"inf"` / `"nan"` strings where JSON has no number.
pub fn json<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| PyValueError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}
