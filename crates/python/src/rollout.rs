//! `deepmimic_rs._native.rust_rollout`: a rollout driven from Rust alone, the reference the
//! Python tests hold the gymnasium environment to (bit for bit).

use std::path::PathBuf;

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray2, PyArray3, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use sim::Done;

use crate::errors::value_error;
use crate::native_vec_env::Build;

/// The observations `(steps + 1, num_envs, obs_dim)`, rewards `(steps, num_envs)`, ends
/// `(steps, num_envs)` (0 running, 1 fail, 2 time limit, 3 success, 4 invalid) and the
/// seconds the steps took (building the environments left out) of
/// `num_envs` environments of `run_file` seeded with `seed`, stepped with `actions`
/// (float32 `(steps, num_envs, act_dim)`) by [`sim::VecEnv::step`] and read back through
/// [`sim::VecEnv::obs`], the simulator's own buffers: no NumPy array is written to while
/// stepping. `threads` as for the environment (None: one per core). The Python benchmark
/// times it as the Rust side of its comparison.
#[pyfunction]
#[pyo3(signature = (run_file, num_envs, seed, actions, time_limit_secs=None, threads=None))]
#[expect(
    clippy::type_complexity,
    reason = "a tuple of three arrays and a time for Python"
)]
pub(crate) fn rust_rollout<'py>(
    py: Python<'py>,
    run_file: PathBuf,
    num_envs: usize,
    seed: u64,
    actions: &Bound<'py, PyArray3<f32>>,
    time_limit_secs: Option<f64>,
    threads: Option<usize>,
) -> PyResult<(
    Bound<'py, PyArray3<f32>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray2<u8>>,
    f64,
)> {
    let build = Build {
        path: run_file,
        num_envs,
        threads,
        seed,
        time_limit_secs,
    };
    let (mut env, _) = build.vec_env(py)?;
    let (d, a) = (env.obs_dim(), env.act_dim());
    let shape = actions.shape().to_vec();
    if shape[1] != num_envs || shape[2] != a {
        return Err(PyValueError::new_err(format!(
            "actions: expected shape (steps, {num_envs}, {a}); got {shape:?}"
        )));
    }
    let steps = shape[0];
    let acts: Vec<f32> = actions.readonly().as_array().iter().copied().collect();
    let mut obs = Vec::with_capacity((steps + 1) * num_envs * d);
    let mut rewards = Vec::with_capacity(steps * num_envs);
    let mut ends = Vec::with_capacity(steps * num_envs);
    obs.extend_from_slice(env.obs());
    let started = std::time::Instant::now();
    for t in 0..steps {
        env.step(&acts[t * num_envs * a..(t + 1) * num_envs * a]);
        obs.extend_from_slice(env.obs());
        for info in env.infos() {
            rewards.push(info.reward.total);
            ends.push(match info.done {
                Done::Running => 0u8,
                Done::Fail => 1,
                Done::TimeLimit => 2,
                Done::Success => 3,
                Done::Invalid => 4,
            });
        }
    }
    let step_secs = started.elapsed().as_secs_f64();
    Ok((
        Array3::from_shape_vec((steps + 1, num_envs, d), obs)
            .map_err(value_error)?
            .into_pyarray(py),
        Array2::from_shape_vec((steps, num_envs), rewards)
            .map_err(value_error)?
            .into_pyarray(py),
        Array2::from_shape_vec((steps, num_envs), ends)
            .map_err(value_error)?
            .into_pyarray(py),
        step_secs,
    ))
}
