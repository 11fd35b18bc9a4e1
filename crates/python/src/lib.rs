//! The native half of the `deepmimic_rs` Python package: the simulator's vectorised
//! environment ([`sim::VecEnv`]) and a trained run's plain-Rust policy ([`policy::Policy`]),
//! with NumPy arrays in and out. The gymnasium classes around them are Python
//! (`python/deepmimic_rs/`); docs/PYTHON.md is the user's guide.
//!
//! Every argument is checked here, before anything steps: a wrong shape, dtype or a
//! non-finite action is a `ValueError`, a missing file a `FileNotFoundError`, both carrying
//! the Rust error's message. The GIL is released while the environments step.

mod arrays;
mod errors;
mod native_policy;
mod native_vec_env;
mod rollout;

use pyo3::prelude::*;

/// deepmimic-rs's simulator and policies (the native module; use the `deepmimic_rs`
/// package).
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<native_vec_env::NativeVecEnv>()?;
    m.add_class::<native_policy::NativePolicy>()?;
    m.add_function(wrap_pyfunction!(rollout::rust_rollout, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
