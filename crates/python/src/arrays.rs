//! Checks of the NumPy arrays that come in: dtype, shape, contiguity and finite values, each
//! failure a `ValueError` that names the argument, what it is and what was expected.

use numpy::{PyArray2, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// What `obj` is, for a message: "a float64 array of shape (4, 36)" or "a list".
fn describe(obj: &Bound<'_, PyAny>) -> String {
    if let Ok(arr) = obj.cast::<PyUntypedArray>() {
        let dtype = arr
            .dtype()
            .str()
            .map_or_else(|_| "?".to_owned(), |s| s.to_string());
        return format!("a {dtype} array of shape {}", shape_text(arr.shape()));
    }
    let name = obj
        .get_type()
        .name()
        .map_or_else(|_| "?".to_owned(), |n| n.to_string());
    format!("a {name}")
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Calls `f(rows, values)` with the values of `obj`, a float32 array of shape `(rows, cols)`
/// (`rows` `None`: any number), row after row: read in place when the array is C-contiguous,
/// gathered into a copy otherwise. `what` names the argument in errors and `rows_name` the
/// first dimension.
pub(crate) fn with_f32_rows<R>(
    obj: &Bound<'_, PyAny>,
    what: &str,
    (rows, rows_name): (Option<usize>, &str),
    cols: usize,
    f: impl FnOnce(usize, &[f32]) -> PyResult<R>,
) -> PyResult<R> {
    let expected = match rows {
        Some(n) => format!("a float32 array of shape ({n}, {cols})"),
        None => format!("a float32 array of shape ({rows_name}, {cols})"),
    };
    let wrong = || {
        PyValueError::new_err(format!(
            "{what}: expected {expected}; got {}",
            describe(obj)
        ))
    };
    let arr = obj.cast::<PyArray2<f32>>().map_err(|_| wrong())?;
    let shape = arr.shape();
    if shape[1] != cols || rows.is_some_and(|n| n != shape[0]) {
        return Err(wrong());
    }
    let n = shape[0];
    let ro = arr
        .try_readonly()
        .map_err(|e| PyValueError::new_err(format!("{what}: cannot be read ({e})")))?;
    match ro.as_slice() {
        Ok(values) => f(n, values),
        Err(_) => {
            let gathered: Vec<f32> = ro.as_array().iter().copied().collect();
            f(n, &gathered)
        }
    }
}

/// The first non-finite value of `values` (`cols` to a row) as an error naming its place.
pub(crate) fn check_finite(values: &[f32], cols: usize, what: &str) -> PyResult<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(PyValueError::new_err(format!(
            "{what}[{}, {}] is {}: every value must be finite (nothing was stepped)",
            i / cols,
            i % cols,
            values[i]
        ))),
    }
}
