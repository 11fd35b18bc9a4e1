//! `deepmimic_rs._native.Policy`: a trained run's policy (its observation normaliser, actor
//! and critic) in plain Rust, as `trainer eval` and the viewer play it.

use std::path::PathBuf;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::arrays::with_f32_rows;
use crate::errors::{not_found, value_error};

/// The deterministic policy of one checkpoint of a run: `act` gives the Gaussian's mean in
/// physical units (`offset + scale · mean`), as `trainer eval` and the ONNX export do. Use
/// `deepmimic_rs.load_policy`.
#[pyclass(module = "deepmimic_rs._native", name = "Policy")]
pub struct NativePolicy {
    run: playback::TrainedRun,
}

#[pymethods]
impl NativePolicy {
    /// The policy of `path`: a run folder (its `checkpoints/latest.safetensors`) or a
    /// checkpoint file inside a run folder's `checkpoints/`. The run's config.toml must
    /// build its environment (the character and clip it names), so that the sizes and the
    /// character are checked against the checkpoint.
    #[new]
    fn new(path: PathBuf) -> PyResult<Self> {
        if !path.exists() {
            return Err(not_found(
                &path,
                "a run folder or a checkpoint in its checkpoints/",
            ));
        }
        let run = playback::TrainedRun::open(&path).map_err(value_error)?;
        Ok(Self { run })
    }

    /// Observation size.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.run.policy.obs_dim()
    }

    /// Action size.
    #[getter]
    fn act_dim(&self) -> usize {
        self.run.policy.act_dim()
    }

    /// The checkpoint file.
    #[getter]
    fn checkpoint(&self) -> PathBuf {
        self.run.checkpoint().to_owned()
    }

    /// The run folder.
    #[getter]
    fn run_dir(&self) -> PathBuf {
        self.run.target.run_dir.clone()
    }

    /// The samples (control steps) the policy was trained on.
    #[getter]
    fn samples(&self) -> u64 {
        self.run.policy.checkpoint.samples
    }

    /// The training iteration the checkpoint was taken at.
    #[getter]
    fn iteration(&self) -> u64 {
        self.run.policy.checkpoint.iteration
    }

    /// The character the policy was trained for.
    #[getter]
    fn character(&self) -> String {
        self.run.model.character.name.clone()
    }

    /// The mean actions (physical units, float32 `(batch, act_dim)`) for raw observations
    /// (float32 `(batch, obs_dim)`).
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        observations: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let (d, a) = (self.run.policy.obs_dim(), self.run.policy.act_dim());
        let policy = &mut self.run.policy;
        let out = with_f32_rows(
            observations,
            "observations",
            (None, "batch"),
            d,
            |n, obs| {
                let mut out = vec![0.0f32; n * a];
                py.detach(|| playback::run::act_rows(policy, obs, n, &mut out));
                Ok((n, out))
            },
        )?;
        let (n, out) = out;
        Ok(Array2::from_shape_vec((n, a), out)
            .map_err(value_error)?
            .into_pyarray(py))
    }

    /// The critic's values (float32 `(batch,)`) of raw observations (float32
    /// `(batch, obs_dim)`).
    fn value<'py>(
        &mut self,
        py: Python<'py>,
        observations: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let d = self.run.policy.obs_dim();
        let policy = &mut self.run.policy;
        let values = with_f32_rows(
            observations,
            "observations",
            (None, "batch"),
            d,
            |n, obs| {
                Ok(py.detach(|| {
                    (0..n)
                        .map(|r| policy.value(&obs[r * d..(r + 1) * d]))
                        .collect::<Vec<f32>>()
                }))
            },
        )?;
        Ok(values.into_pyarray(py))
    }
}
