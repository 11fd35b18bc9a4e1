//! Rust errors as Python exceptions: the message is the Rust error's, whole.

use std::fmt::Display;
use std::path::{Path, PathBuf};

use pyo3::PyErr;
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};

/// A `ValueError` carrying `e`'s message.
pub(crate) fn value_error(e: impl Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The run file that `path` names: the file itself, or a run folder's `config.toml`. A
/// path that does not exist is a `FileNotFoundError` naming it.
pub(crate) fn run_file(path: &Path) -> Result<PathBuf, PyErr> {
    if path.is_dir() {
        let config = path.join("config.toml");
        if !config.is_file() {
            return Err(PyFileNotFoundError::new_err(format!(
                "{}: a folder without config.toml; give a run.toml or a run folder \
                 (runs/<name>/ with config.toml)",
                path.display()
            )));
        }
        return Ok(config);
    }
    if !path.is_file() {
        return Err(not_found(path, "a run.toml or a run folder"));
    }
    Ok(path.to_owned())
}

/// A `FileNotFoundError` for `path`, saying what was expected there.
pub(crate) fn not_found(path: &Path, expected: &str) -> PyErr {
    PyFileNotFoundError::new_err(format!(
        "{}: no such file or folder (expected {expected})",
        path.display()
    ))
}
