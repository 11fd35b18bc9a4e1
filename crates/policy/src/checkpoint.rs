//! The checkpoint format: one safetensors file.
//!
//! Tensors (all f32):
//! - `actor.l{i}.weight` `[out, in]`, `actor.l{i}.bias` `[out]`, i = 0.. (ReLU between layers,
//!   the last layer linear; its output is the action mean in normalised units);
//! - `critic.l{i}.weight`, `critic.l{i}.bias` (last layer size 1: the normalised value);
//! - `obs_norm.mean`, `obs_norm.std` `[obs_dim]`: the network sees `(obs − mean) / std`;
//! - `action.offset`, `action.scale` `[act_dim]`: the action is `offset + scale · mean`;
//! - `action.log_std` `[act_dim]`: the Gaussian's log std in normalised units;
//! - `value.offset_scale` `[2]`: the value is `offset + scale · critic output`.
//!
//! Metadata (strings): `format` = [`FORMAT`], `obs_dim`, `act_dim`, `iteration`, `samples`,
//! `config_hash`, and free entries (character, clip, rates) that [`Checkpoint::meta`] reads.

use std::collections::BTreeMap;
use std::path::Path;

use safetensors::tensor::{Dtype, SafeTensors};

use crate::error::{Error, Result};
use crate::mlp::{Linear, Mlp};

/// The value of the `format` metadata entry.
pub const FORMAT: &str = "deepmimic-rs-policy/1";

/// Everything a checkpoint holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// The policy network (normalised observation → normalised action mean).
    pub actor: Mlp,
    /// The value network (normalised observation → normalised value).
    pub critic: Mlp,
    /// Observation normaliser mean.
    pub obs_mean: Vec<f32>,
    /// Observation normaliser std.
    pub obs_std: Vec<f32>,
    /// Action offset (physical units).
    pub action_offset: Vec<f32>,
    /// Action scale (physical units per normalised unit).
    pub action_scale: Vec<f32>,
    /// Log std of the Gaussian policy, normalised units.
    pub log_std: Vec<f32>,
    /// Value de-normalisation: `V = value_offset + value_scale · critic(x)`.
    pub value_offset: f32,
    /// See `value_offset`.
    pub value_scale: f32,
    /// Training iteration the checkpoint was taken at.
    pub iteration: u64,
    /// Samples (control steps) trained on.
    pub samples: u64,
    /// Hash of the resolved run configuration.
    pub config_hash: String,
    /// Further metadata (character, clip, rates, ...).
    pub meta: BTreeMap<String, String>,
}

fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

impl Checkpoint {
    /// Observation size.
    pub fn obs_dim(&self) -> usize {
        self.obs_mean.len()
    }

    /// Action size.
    pub fn act_dim(&self) -> usize {
        self.action_offset.len()
    }

    /// A metadata entry.
    pub fn meta(&self, key: &str) -> Option<&str> {
        self.meta.get(key).map(String::as_str)
    }

    /// The file's bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let mut owned: Vec<(String, Vec<usize>, Vec<u8>)> = Vec::new();
        for (prefix, net) in [("actor", &self.actor), ("critic", &self.critic)] {
            for (i, l) in net.layers.iter().enumerate() {
                owned.push((
                    format!("{prefix}.l{i}.weight"),
                    vec![l.outputs, l.inputs],
                    f32_bytes(&l.weight),
                ));
                owned.push((
                    format!("{prefix}.l{i}.bias"),
                    vec![l.outputs],
                    f32_bytes(&l.bias),
                ));
            }
        }
        for (name, v) in [
            ("obs_norm.mean", &self.obs_mean),
            ("obs_norm.std", &self.obs_std),
            ("action.offset", &self.action_offset),
            ("action.scale", &self.action_scale),
            ("action.log_std", &self.log_std),
        ] {
            owned.push((name.to_string(), vec![v.len()], f32_bytes(v)));
        }
        owned.push((
            "value.offset_scale".into(),
            vec![2],
            f32_bytes(&[self.value_offset, self.value_scale]),
        ));
        let mut meta = self.meta.clone();
        meta.insert("format".into(), FORMAT.into());
        meta.insert("obs_dim".into(), self.obs_dim().to_string());
        meta.insert("act_dim".into(), self.act_dim().to_string());
        meta.insert("iteration".into(), self.iteration.to_string());
        meta.insert("samples".into(), self.samples.to_string());
        meta.insert("config_hash".into(), self.config_hash.clone());
        safetensors_bytes(owned, &meta)
    }

    /// Writes the checkpoint atomically (a temporary file in the same folder, then a rename).
    pub fn save(&self, path: &Path) -> Result<()> {
        let bytes = self.to_bytes()?;
        Ok(atomic_write::write(path, &bytes)?)
    }

    /// Reads a checkpoint.
    pub fn load(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_bytes(&bytes, path)
    }

    /// Parses a checkpoint's bytes; `path` names it in errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self> {
        let fmt = |e: safetensors::SafeTensorError| Error::Format {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let invalid = |field: &str, message: String| invalid(path, field, message);
        let (_, header) = SafeTensors::read_metadata(bytes).map_err(fmt)?;
        let meta: BTreeMap<String, String> = header
            .metadata()
            .clone()
            .unwrap_or_default()
            .into_iter()
            .collect();
        match meta.get("format").map(String::as_str) {
            Some(FORMAT) => {}
            other => {
                return Err(invalid(
                    "format",
                    format!("expected {FORMAT:?}, found {other:?} (not a deepmimic-rs policy)"),
                ));
            }
        }
        let r = Reader {
            st: SafeTensors::deserialize(bytes).map_err(fmt)?,
            path,
        };
        let actor = r.net("actor")?;
        let critic = r.net("critic")?;
        let obs_dim = actor.layers[0].inputs;
        let act_dim = actor.layers.last().map_or(0, |l| l.outputs);
        if critic.layers[0].inputs != obs_dim || critic.layers.last().map(|l| l.outputs) != Some(1)
        {
            return Err(invalid(
                "critic",
                format!("expected {obs_dim} inputs and 1 output"),
            ));
        }
        let num = |key: &str| -> Result<u64> {
            meta.get(key)
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| invalid(key, "missing or not a whole number".into()))
        };
        for (key, want) in [("obs_dim", obs_dim), ("act_dim", act_dim)] {
            if num(key)? != want as u64 {
                return Err(invalid(
                    key,
                    format!("says {}, the networks have {want}", num(key)?),
                ));
            }
        }
        let vs = r.vector("value.offset_scale", Some(2))?;
        let mut rest = meta.clone();
        for k in [
            "format",
            "obs_dim",
            "act_dim",
            "iteration",
            "samples",
            "config_hash",
        ] {
            rest.remove(k);
        }
        Ok(Self {
            obs_mean: r.vector("obs_norm.mean", Some(obs_dim))?,
            obs_std: r.vector("obs_norm.std", Some(obs_dim))?,
            action_offset: r.vector("action.offset", Some(act_dim))?,
            action_scale: r.vector("action.scale", Some(act_dim))?,
            log_std: r.vector("action.log_std", Some(act_dim))?,
            value_offset: vs[0],
            value_scale: vs[1],
            iteration: num("iteration")?,
            samples: num("samples")?,
            config_hash: meta.get("config_hash").cloned().unwrap_or_default(),
            meta: rest,
            actor,
            critic,
        })
    }
}

/// A checkpoint field that is there but wrong.
fn invalid(path: &Path, field: &str, message: String) -> Error {
    Error::Invalid {
        path: path.to_path_buf(),
        field: field.to_string(),
        message,
    }
}

/// The tensors of a checkpoint file being read, checked as they are taken.
struct Reader<'a> {
    st: SafeTensors<'a>,
    /// The file, for errors.
    path: &'a Path,
}

impl Reader<'_> {
    /// Tensor `name`'s shape and values; it must be F32.
    fn tensor(&self, name: &str) -> Result<(Vec<usize>, Vec<f32>)> {
        let t = self
            .st
            .tensor(name)
            .map_err(|_| invalid(self.path, name, "missing".into()))?;
        if t.dtype() != Dtype::F32 {
            return Err(invalid(
                self.path,
                name,
                format!("expected F32, found {:?}", t.dtype()),
            ));
        }
        let v = t
            .data()
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        Ok((t.shape().to_vec(), v))
    }

    /// Tensor `name` as a vector, of length `len` when given.
    fn vector(&self, name: &str, len: Option<usize>) -> Result<Vec<f32>> {
        let (shape, v) = self.tensor(name)?;
        if shape.len() != 1 || len.is_some_and(|n| n != shape[0]) {
            return Err(invalid(
                self.path,
                name,
                format!("expected shape [{len:?}], found {shape:?}"),
            ));
        }
        Ok(v)
    }

    /// The MLP stored as `{prefix}.l{i}.weight` / `.bias`, i = 0, 1, ...; at least one layer,
    /// sizes chaining.
    fn net(&self, prefix: &str) -> Result<Mlp> {
        let mut layers = Vec::new();
        while self
            .st
            .tensor(&format!("{prefix}.l{}.weight", layers.len()))
            .is_ok()
        {
            let i = layers.len();
            let wname = format!("{prefix}.l{i}.weight");
            let (shape, weight) = self.tensor(&wname)?;
            if shape.len() != 2 {
                return Err(invalid(
                    self.path,
                    &wname,
                    format!("expected [out, in], found {shape:?}"),
                ));
            }
            let bias = self.vector(&format!("{prefix}.l{i}.bias"), Some(shape[0]))?;
            layers.push(Linear {
                inputs: shape[1],
                outputs: shape[0],
                weight,
                bias,
            });
        }
        if layers.is_empty() {
            return Err(invalid(
                self.path,
                &format!("{prefix}.l0.weight"),
                "missing".into(),
            ));
        }
        for w in layers.windows(2) {
            if w[0].outputs != w[1].inputs {
                return Err(invalid(
                    self.path,
                    prefix,
                    "layer sizes do not chain".into(),
                ));
            }
        }
        Ok(Mlp { layers })
    }
}

/// The safetensors file of F32 tensors `(name, shape, little-endian bytes)` with `meta` as
/// its `__metadata__`, written here rather than by `safetensors::serialize`, whose metadata
/// is a `HashMap` and comes out in a different order in every process: the header lists the
/// metadata keys and then the tensors in name order, so that the same checkpoint is the same
/// bytes (reproducible and exactly resumed runs compare checkpoint files). The layout is the
/// format's own: an 8-byte little-endian header length, the JSON header padded with spaces
/// to a multiple of 8, then the tensors' data in header order.
fn safetensors_bytes(
    mut tensors: Vec<(String, Vec<usize>, Vec<u8>)>,
    meta: &BTreeMap<String, String>,
) -> Result<Vec<u8>> {
    tensors.sort_by(|a, b| a.0.cmp(&b.0));
    let mut header = String::from("{\"__metadata__\":{");
    for (i, (k, v)) in meta.iter().enumerate() {
        if i > 0 {
            header.push(',');
        }
        header.push_str(&format!("{}:{}", json_string(k), json_string(v)));
    }
    header.push('}');
    let mut offset = 0usize;
    for (name, shape, data) in &tensors {
        let elements: usize = shape.iter().product();
        if elements * 4 != data.len() {
            return Err(Error::Invalid {
                path: "<memory>".into(),
                field: name.clone(),
                message: format!(
                    "shape {shape:?} needs {} bytes, has {}",
                    elements * 4,
                    data.len()
                ),
            });
        }
        let dims: Vec<String> = shape.iter().map(usize::to_string).collect();
        header.push_str(&format!(
            ",{}:{{\"dtype\":\"F32\",\"shape\":[{}],\"data_offsets\":[{offset},{}]}}",
            json_string(name),
            dims.join(","),
            offset + data.len()
        ));
        offset += data.len();
    }
    header.push('}');
    while header.len() % 8 != 0 {
        header.push(' ');
    }
    let mut out = Vec::with_capacity(8 + header.len() + offset);
    out.extend_from_slice(&(header.len() as u64).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for (_, _, data) in &tensors {
        out.extend_from_slice(data);
    }
    Ok(out)
}

/// `s` as a JSON string literal.
fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}
