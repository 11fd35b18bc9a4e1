//! [`Agent::save_state`] and [`Agent::load_state`]: everything needed to continue training
//! exactly, in one file.

use std::collections::BTreeMap;
use std::path::Path;

use tch::Tensor;

use super::Agent;
use crate::error::{Error, Result};

impl Agent {
    /// Saves everything needed to continue training exactly: weights, optimiser moments and
    /// step counts, the normaliser's sums and the adapted learning rate, plus the caller's
    /// `extra` bytes (the trainer's own state), in one file (libtorch format, written
    /// atomically), so that the agent and the caller's state can never be of different
    /// iterations after a hard kill.
    pub fn save_state(&self, path: &Path, extra: &[u8]) -> Result<()> {
        let mut named: Vec<(String, Tensor)> = Vec::new();
        for (name, t) in self.vs.variables() {
            named.push((format!("var.{name}"), t));
        }
        for (tag, opt) in [("actor", &self.actor_opt), ("critic", &self.critic_opt)] {
            let (m, v) = opt.moments();
            for (i, t) in m.iter().enumerate() {
                named.push((format!("opt.{tag}.m{i}"), t.shallow_clone()));
            }
            for (i, t) in v.iter().enumerate() {
                named.push((format!("opt.{tag}.v{i}"), t.shallow_clone()));
            }
            named.push((format!("opt.{tag}.steps"), Tensor::from_slice(&[opt.steps])));
        }
        let (count, sum, sum_sq) = self.norm.raw();
        named.push(("norm.count".into(), Tensor::from_slice(&[count])));
        named.push(("norm.sum".into(), Tensor::from_slice(sum)));
        named.push(("norm.sum_sq".into(), Tensor::from_slice(sum_sq)));
        named.push(("actor_lr".into(), Tensor::from_slice(&[self.actor_lr])));
        named.push(("extra".into(), Tensor::from_slice(extra)));
        let named: Vec<(&str, &Tensor)> = named.iter().map(|(n, t)| (n.as_str(), t)).collect();
        atomic_write::write_with(path, |tmp| {
            Tensor::save_multi(&named, tmp).map_err(std::io::Error::other)
        })
        .map_err(|e| Error::State {
            path: path.display().to_string(),
            message: e.source.to_string(),
        })
    }

    /// Restores a state written by [`Agent::save_state`] for an agent of the same shape, and
    /// returns its `extra` bytes (`None` for a state written before they were saved).
    pub fn load_state(&mut self, path: &Path) -> Result<Option<Vec<u8>>> {
        let bad = |message: String| Error::State {
            path: path.display().to_string(),
            message,
        };
        // libtorch's reader trusts the file (a damaged one can abort the process): check the
        // archive's structure and every entry's CRC-32 first.
        let bytes = std::fs::read(path).map_err(|e| bad(format!("cannot read: {e}")))?;
        super::archive::check(&bytes).map_err(bad)?;
        let named: BTreeMap<String, Tensor> = Tensor::load_multi(path)
            .map_err(|e| bad(format!("libtorch cannot read it: {e}")))?
            .into_iter()
            .collect();
        let get = |k: &str| named.get(k).ok_or_else(|| bad(format!("missing {k}")));
        tch::no_grad(|| -> Result<()> {
            for (name, mut t) in self.vs.variables() {
                let src = get(&format!("var.{name}"))?;
                if src.size() != t.size() {
                    return Err(bad(format!(
                        "{name}: shape {:?}, this agent has {:?}",
                        src.size(),
                        t.size()
                    )));
                }
                t.copy_(&src.to_device(self.device));
            }
            Ok(())
        })?;
        for (tag, opt) in [
            ("actor", &mut self.actor_opt),
            ("critic", &mut self.critic_opt),
        ] {
            let (nm, nv) = (opt.moments().0.len(), opt.moments().1.len());
            let m: Vec<Tensor> = (0..nm)
                .map(|i| get(&format!("opt.{tag}.m{i}")).map(|t| t.to_device(self.device)))
                .collect::<Result<_>>()?;
            let v: Vec<Tensor> = (0..nv)
                .map(|i| get(&format!("opt.{tag}.v{i}")).map(|t| t.to_device(self.device)))
                .collect::<Result<_>>()?;
            let steps =
                i64::try_from(get(&format!("opt.{tag}.steps"))?).map_err(|e| bad(e.to_string()))?;
            if !opt.set_moments(&m, &v, steps) {
                return Err(bad(format!("optimiser {tag}: shapes differ")));
            }
        }
        let count = f64::try_from(get("norm.count")?).map_err(|e| bad(e.to_string()))?;
        let sum = Vec::<f64>::try_from(get("norm.sum")?).map_err(|e| bad(e.to_string()))?;
        let sum_sq = Vec::<f64>::try_from(get("norm.sum_sq")?).map_err(|e| bad(e.to_string()))?;
        if !self.norm.set_raw(count, &sum, &sum_sq) {
            return Err(bad("normaliser size differs".into()));
        }
        self.actor_lr = f64::try_from(get("actor_lr")?).map_err(|e| bad(e.to_string()))?;
        self.refresh_norm();
        named
            .get("extra")
            .map(|t| Vec::<u8>::try_from(t).map_err(|e| bad(e.to_string())))
            .transpose()
    }
}
