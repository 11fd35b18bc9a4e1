//! The ONNX export run by tract (a pure-Rust ONNX runtime, independent of this crate and of
//! onnxruntime): the shipped walk policy's model gives the physical mean actions and the
//! values of the plain-Rust forward pass (`Policy::act`, `Policy::value`) on 1,000
//! observations, within |diff| <= 1e-5 · max(1, |expected|) where the observations are as
//! the policy meets them (its normaliser's mean plus its std times a standard normal), and
//! within 5e-5 on raw standard-normal ones, which the normaliser turns into inputs of up to
//! 174 standard deviations where f32 sums of large terms cancel. Measured: 1.3e-6 (actions)
//! and 5.7e-6 (values) in distribution, 1.3e-5 and 2.5e-5 raw (docs/USAGE.md, "ONNX", has
//! onnxruntime's figures beside them). The batch dimension is dynamic: the same model runs
//! batches of 1,000 and of 3.
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

use std::sync::Arc;

use policy::{Checkpoint, Policy, onnx};
use tract_onnx::prelude::*;

/// Standard-normal samples (xorshift64* and Box–Muller; the values only need to be spread).
fn normals(n: usize, seed: u64) -> Vec<f32> {
    let mut state = seed.max(1);
    let mut uniform = || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        let bits = state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
        (bits as f64 + 0.5) / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let (u, v) = (uniform(), uniform());
            ((-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()) as f32
        })
        .collect()
}

fn walk() -> Checkpoint {
    let path = test_data::repo_root().join("data/study/walk/checkpoints/latest.safetensors");
    Checkpoint::load(&path).unwrap()
}

/// The largest |tract − plain Rust| / max(1, |plain Rust|) over the actions and over the
/// values of the rows of `obs`.
fn worst_relative(model: &Arc<TypedRunnableModel>, ckpt: &Checkpoint, obs: &[f32]) -> (f64, f64) {
    let mut policy = Policy::new(ckpt.clone());
    let (d, a) = (policy.obs_dim(), policy.act_dim());
    let batch = obs.len() / d;
    let input = Tensor::from_shape(&[batch, d], obs).unwrap();
    let out = model.run(tvec!(input.into())).unwrap();
    let actions: Vec<f32> = out[0]
        .to_plain_array_view::<f32>()
        .unwrap()
        .iter()
        .copied()
        .collect();
    let values: Vec<f32> = out[1]
        .to_plain_array_view::<f32>()
        .unwrap()
        .iter()
        .copied()
        .collect();
    assert_eq!(out[0].shape(), &[batch, a]);
    assert_eq!(out[1].shape(), &[batch, 1]);
    let rel = |got: f32, want: f32| f64::from((got - want).abs()) / f64::from(want.abs().max(1.0));
    let (mut worst_a, mut worst_v) = (0.0f64, 0.0f64);
    let mut want = vec![0.0f32; a];
    for r in 0..batch {
        let o = &obs[r * d..(r + 1) * d];
        policy.act(o, &mut want);
        for (g, w) in actions[r * a..(r + 1) * a].iter().zip(&want) {
            worst_a = worst_a.max(rel(*g, *w));
        }
        worst_v = worst_v.max(rel(values[r], policy.value(o)));
    }
    (worst_a, worst_v)
}

fn runnable(ckpt: &Checkpoint) -> Arc<TypedRunnableModel> {
    let bytes = onnx::to_bytes(&onnx::model(ckpt, true, "tract test"));
    tract_onnx::onnx()
        .model_for_read(&mut bytes.as_slice())
        .unwrap()
        .into_optimized()
        .unwrap()
        .into_runnable()
        .unwrap()
}

#[test]
fn tract_runs_the_export_as_the_plain_rust_policy() {
    let ckpt = walk();
    let model = runnable(&ckpt);
    let d = ckpt.obs_dim();
    // As the policy meets them: the normaliser's mean plus its std times N(0, 1).
    let z = normals(1000 * d, 7);
    let met: Vec<f32> = z
        .iter()
        .enumerate()
        .map(|(i, n)| ckpt.obs_mean[i % d] + ckpt.obs_std[i % d] * n)
        .collect();
    let (a, v) = worst_relative(&model, &ckpt, &met);
    println!("tract, in distribution: actions {a:.2e}, values {v:.2e}");
    assert!(a <= 1e-5 && v <= 1e-5, "actions {a:e}, values {v:e}");
    // Raw standard-normal observations.
    let raw = normals(1000 * d, 11);
    let (a, v) = worst_relative(&model, &ckpt, &raw);
    println!("tract, raw N(0, 1): actions {a:.2e}, values {v:.2e}");
    assert!(a <= 5e-5 && v <= 5e-5, "actions {a:e}, values {v:e}");
    // The batch dimension is dynamic: a batch of 3 runs on the same model.
    let (a, v) = worst_relative(&model, &ckpt, &met[..3 * d]);
    assert!(
        a <= 1e-5 && v <= 1e-5,
        "batch of 3: actions {a:e}, values {v:e}"
    );
}
