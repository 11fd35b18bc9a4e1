//! `deepmimic_rs._native.VecEnv`: a [`sim::VecEnv`] built from a run file, stepped with
//! NumPy arrays. Observations are written straight into an array the caller passes (no
//! copy of the simulator's buffer); the small per-environment results come back as new
//! arrays.

use std::path::PathBuf;
use std::sync::Arc;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use sim::{Done, VecEnv};

use crate::arrays::{check_finite, with_f32_rows};
use crate::errors::{run_file, value_error};

/// How the environment is built: the run file and the knobs the Python side may set.
pub(crate) struct Build {
    /// A run.toml or a run folder.
    pub path: PathBuf,
    /// Number of environments (at least 1).
    pub num_envs: usize,
    /// Threads to step in (`None`: rayon's global pool, one per core).
    pub threads: Option<usize>,
    /// The base seed (environment `i` is seeded with `seed + 41 i`).
    pub seed: u64,
    /// Episode time limit (s); `None`: the run file's `[episode] time_limit_secs`.
    pub time_limit_secs: Option<f64>,
}

impl Build {
    /// The environments, reset with `seed` (the time limit set first, so that the first
    /// episodes have it too). Errors are `ValueError`s (`FileNotFoundError` for a missing
    /// run file) with the Rust error's message.
    pub(crate) fn vec_env(&self, py: Python<'_>) -> PyResult<(VecEnv, PathBuf)> {
        if self.num_envs == 0 {
            return Err(PyValueError::new_err("num_envs must be at least 1 (got 0)"));
        }
        if self.threads == Some(0) {
            return Err(PyValueError::new_err(
                "threads must be at least 1, or None for one per core (got 0)",
            ));
        }
        if let Some(t) = self.time_limit_secs
            && (t.is_nan() || t <= 0.0)
        {
            return Err(PyValueError::new_err(format!(
                "time_limit_secs must be above 0 (got {t}); use float('inf') for no limit"
            )));
        }
        let file = run_file(&self.path)?;
        let spec = runspec::EnvSpec::load_run_file(&file).map_err(value_error)?;
        let model = Arc::new(spec.build_model().map_err(value_error)?);
        let pool = match self.threads {
            None => None,
            Some(t) => Some(Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .thread_name(|i| format!("deepmimic-env-{i}"))
                    .build()
                    .map_err(|e| value_error(format!("cannot start {t} threads: {e}")))?,
            )),
        };
        let (num_envs, seed, limit) = (self.num_envs, self.seed, self.time_limit_secs);
        let env = py.detach(move || -> sim::Result<VecEnv> {
            let mut env = VecEnv::new_slice_in(pool, model, 0, num_envs, seed)?;
            if let Some(secs) = limit {
                env.set_time_limit_secs(secs);
                env.restart(seed);
            }
            Ok(env)
        });
        Ok((env.map_err(value_error)?, file))
    }
}

/// N imitation environments of one run file, stepped side by side in Rust threads. Use
/// `deepmimic_rs.make_vec_env`, the gymnasium vector environment around it.
#[pyclass(module = "deepmimic_rs._native", name = "VecEnv")]
pub struct NativeVecEnv {
    env: VecEnv,
    run_file: PathBuf,
    /// The environments' shared model (the character, its action space, the rates).
    model: Arc<sim::EnvModel>,
}

/// What one step returns besides the observations: rewards, terminated, truncated, invalid,
/// reward terms (n × 5: pose, velocity, end effector, root, centre of mass), the phase each
/// step ended at, the indices of the environments that ended and their last observations.
type StepOut<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f32>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray2<f32>>,
);

impl NativeVecEnv {
    /// Runs `f` with `out` as a mutable slice, after checking that it is this environment's
    /// `(num_envs, obs_dim)` float32 C-contiguous observation buffer.
    fn with_out<R>(
        &mut self,
        out: &Bound<'_, PyArray2<f32>>,
        f: impl FnOnce(&mut VecEnv, &mut [f32]) -> R,
    ) -> PyResult<R> {
        let (n, d) = (self.env.num_envs(), self.env.obs_dim());
        if out.shape() != [n, d] || !out.is_c_contiguous() {
            return Err(PyValueError::new_err(format!(
                "out: expected a C-contiguous float32 array of shape ({n}, {d}); got shape {:?}",
                out.shape()
            )));
        }
        let mut rw = out
            .try_readwrite()
            .map_err(|e| PyValueError::new_err(format!("out: cannot be written ({e})")))?;
        let slice = rw
            .as_slice_mut()
            .map_err(|e| PyValueError::new_err(format!("out: {e}")))?;
        Ok(f(&mut self.env, slice))
    }
}

#[pymethods]
impl NativeVecEnv {
    /// `num_envs` environments of the run file `run_file` (a run.toml or a run folder),
    /// seeded with `seed`, stepping in `threads` threads (None: one per core), episodes
    /// limited to `time_limit_secs` (None: the run file's).
    #[new]
    #[pyo3(signature = (run_file, num_envs, threads=None, seed=0, time_limit_secs=None))]
    fn new(
        py: Python<'_>,
        run_file: PathBuf,
        num_envs: usize,
        threads: Option<usize>,
        seed: u64,
        time_limit_secs: Option<f64>,
    ) -> PyResult<Self> {
        let build = Build {
            path: run_file,
            num_envs,
            threads,
            seed,
            time_limit_secs,
        };
        let (env, run_file) = build.vec_env(py)?;
        Ok(Self {
            model: Arc::clone(env.envs()[0].model()),
            run_file,
            env,
        })
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.env.num_envs()
    }

    /// Observation size (197 for DeepMimic's humanoid).
    #[getter]
    fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }

    /// Action size (36 for DeepMimic's humanoid).
    #[getter]
    fn act_dim(&self) -> usize {
        self.env.act_dim()
    }

    /// The lower bound of each action component (physical units).
    #[getter]
    fn action_low<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.model.action_space.low)
    }

    /// The upper bound of each action component (physical units).
    #[getter]
    fn action_high<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.model.action_space.high)
    }

    /// The trainer's action normalisation: the physical action of normalised action `u` is
    /// `action_offset + action_scale * u` (its policies act in `u`; offset 0 and scale 1
    /// for an axis-angle's axis, the joint-range centre for a revolute target).
    #[getter]
    fn action_offset<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.model.action_space.offset)
    }

    /// See `action_offset`.
    #[getter]
    fn action_scale<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.model.action_space.scale)
    }

    /// The character's name.
    #[getter]
    fn character(&self) -> &str {
        &self.model.character.name
    }

    /// Control rate (Hz): one step is `1 / control_hz` seconds.
    #[getter]
    fn control_hz(&self) -> f64 {
        self.model.sim.control_hz
    }

    /// The run file the environments were built from.
    #[getter]
    fn run_file(&self) -> PathBuf {
        self.run_file.clone()
    }

    /// Starts every environment over, writing the first observations into `out`; with a
    /// `seed`, environment `i` restarts its random stream from `seed + 41 i`.
    #[pyo3(signature = (seed, out))]
    fn reset(
        &mut self,
        py: Python<'_>,
        seed: Option<u64>,
        out: &Bound<'_, PyArray2<f32>>,
    ) -> PyResult<()> {
        self.with_out(out, |env, obs| {
            py.detach(|| match seed {
                Some(s) => env.restart_into(s, obs),
                None => env.reset_all_into(obs),
            });
        })
    }

    /// Steps every environment with its row of `actions` (float32, `(num_envs, act_dim)`,
    /// physical units, finite), writing the new observations into `out`. An environment
    /// whose episode ends starts the next one in the same step (gymnasium's same-step
    /// autoreset): its row of `out` is the new episode's first observation, its last
    /// observation is returned apart.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        out: &Bound<'py, PyArray2<f32>>,
    ) -> PyResult<StepOut<'py>> {
        let (n, a) = (self.env.num_envs(), self.env.act_dim());
        with_f32_rows(actions, "actions", (Some(n), "num_envs"), a, |_, values| {
            check_finite(values, a, "actions")?;
            self.with_out(out, |env, obs| py.detach(|| env.step_into(values, obs)))
        })?;
        let d = self.env.obs_dim();
        let infos = self.env.infos();
        let ended = |i: usize| infos[i].done != Done::Running;
        let rewards: Vec<f64> = infos.iter().map(|s| f64::from(s.reward.total)).collect();
        let terminated: Vec<bool> = infos
            .iter()
            .map(|s| matches!(s.done, Done::Fail | Done::Success | Done::Invalid))
            .collect();
        let truncated: Vec<bool> = infos.iter().map(|s| s.done == Done::TimeLimit).collect();
        let invalid: Vec<bool> = infos.iter().map(|s| s.done == Done::Invalid).collect();
        let mut terms = Vec::with_capacity(n * 5);
        for s in infos {
            let r = &s.reward;
            terms.extend([r.pose, r.vel, r.end_effector, r.root, r.com]);
        }
        let done_idx: Vec<i64> = (0..n).filter(|&i| ended(i)).map(|i| i as i64).collect();
        let final_rows = self.env.final_obs();
        let mut final_obs = Vec::with_capacity(done_idx.len() * d);
        for &i in &done_idx {
            let i = i as usize;
            final_obs.extend_from_slice(&final_rows[i * d..(i + 1) * d]);
        }
        // The phase each step ended at: of the last observation for an episode that ended.
        let phase: Vec<f32> = {
            let ro = out.readonly();
            let now = ro.as_slice().map_err(value_error)?;
            (0..n)
                .map(|i| {
                    let row = if ended(i) { final_rows } else { now };
                    row[i * d + sim::obs::PHASE_INDEX]
                })
                .collect()
        };
        let shaped = |v: Vec<f32>, cols: usize| {
            Array2::from_shape_vec((v.len() / cols.max(1), cols), v).map_err(value_error)
        };
        Ok((
            rewards.into_pyarray(py),
            terminated.into_pyarray(py),
            truncated.into_pyarray(py),
            invalid.into_pyarray(py),
            shaped(terms, 5)?.into_pyarray(py),
            phase.into_pyarray(py),
            done_idx.into_pyarray(py),
            shaped(final_obs, d)?.into_pyarray(py),
        ))
    }
}
