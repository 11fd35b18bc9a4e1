//! `trainer export RUN --onnx FILE [--critic]`, checked by an independent runtime: the shipped
//! walk policy's ONNX model passes ONNX's own checker, and run by onnxruntime
//! (scripts/check-onnx.py, from the .venv that scripts/setup-onnx.sh fills) on 1,000
//! observations it gives the physical mean actions and the values of the project's
//! plain-Rust forward pass (`policy::Policy::act` and `value`) within |diff| <= 1e-5 ·
//! max(1, |expected|) where the observations are as the policy meets them (its normaliser's
//! mean and std), and within 5e-5 on raw standard-normal ones.
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use common::{repo, temp_dir, trainer};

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

fn write_f32(path: &std::path::Path, values: &[f32]) {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(path, bytes).unwrap();
}

/// Runs the walk policy's ONNX model in onnxruntime on `obs` (batch × obs_dim, raw) and
/// returns scripts/check-onnx.py's report against the plain-Rust forward pass, at relative
/// tolerance `tol`.
fn check(
    dir: &std::path::Path,
    model: &std::path::Path,
    obs: &[f32],
    tol: f64,
) -> serde_json::Value {
    let mut policy =
        policy::Policy::load(&repo().join("data/study/walk/checkpoints/latest.safetensors"))
            .unwrap();
    let (obs_dim, act_dim) = (policy.obs_dim(), policy.act_dim());
    let batch = obs.len() / obs_dim;
    let mut actions = vec![0.0f32; batch * act_dim];
    let mut values = vec![0.0f32; batch];
    for r in 0..batch {
        let o = &obs[r * obs_dim..(r + 1) * obs_dim];
        policy.act(o, &mut actions[r * act_dim..(r + 1) * act_dim]);
        values[r] = policy.value(o);
    }
    let (obs_file, act_file, value_file) = (
        dir.join("obs.f32"),
        dir.join("act.f32"),
        dir.join("value.f32"),
    );
    write_f32(&obs_file, obs);
    write_f32(&act_file, &actions);
    write_f32(&value_file, &values);
    let python = repo().join(".venv/bin/python");
    let out = std::process::Command::new(&python)
        .arg(repo().join("scripts/check-onnx.py"))
        .args([
            model,
            obs_file.as_path(),
            act_file.as_path(),
            value_file.as_path(),
        ])
        .args(["--tol", &tol.to_string()])
        .output()
        .unwrap_or_else(|e| panic!("{}: {e} (run scripts/setup-onnx.sh)", python.display()));
    let report = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{report}{} (run scripts/setup-onnx.sh)",
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{report}");
    serde_json::from_str(report.trim()).unwrap()
}

#[test]
fn the_walk_policy_runs_in_onnxruntime_as_in_rust() {
    let test = "the_walk_policy_runs_in_onnxruntime_as_in_rust";
    let dir = temp_dir(test);
    let model = dir.join("walk.onnx");
    let (ok, stdout, stderr) = trainer(&[
        "export",
        "data/study/walk",
        "--onnx",
        model.to_str().unwrap(),
        "--critic",
    ]);
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains("observation [batch, 197] -> action [batch, 36]"),
        "{stdout}"
    );
    let ck =
        policy::Checkpoint::load(&repo().join("data/study/walk/checkpoints/latest.safetensors"))
            .unwrap();
    let obs_dim = ck.obs_dim();
    // Observations as the policy meets them: each dimension at its normaliser's mean plus
    // a standard normal times its std. Within 1e-5 of the magnitude.
    let z = normals(1000 * obs_dim, 20261224);
    let typical: Vec<f32> = z
        .iter()
        .enumerate()
        .map(|(k, z)| ck.obs_mean[k % obs_dim] + ck.obs_std[k % obs_dim] * z)
        .collect();
    let v = check(&dir, &model, &typical, 1e-5);
    assert_eq!(v["ok"], true, "{v}");
    assert_eq!(v["batch"], 1000);
    assert_eq!(v["opset"], 17);
    // The batch dimension is dynamic: named, not a number.
    assert_eq!(v["input_shape"][0], "batch", "{v}");
    // Raw standard-normal observations: far outside the policy's inputs (a dimension whose
    // std is 0.006 sees 174 of them after the normaliser), so f32 sums of large terms
    // cancel: onnxruntime's actions are then 1.4e-5 of their magnitude from an f64
    // evaluation of the same network, the plain-Rust pass's 0.6e-5, and the two agree within
    // 1.5e-5 on the actions and 3.4e-5 on the values (measured); asked here: 5e-5.
    let v = check(&dir, &model, &z, 5e-5);
    assert_eq!(v["ok"], true, "{v}");
}
