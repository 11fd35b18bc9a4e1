//! Exact resume (issue 12, point 4): the smoke run of 25 iterations, once without a stop and
//! once killed with SIGKILL after iteration 15 and resumed with `--resume` (from its save at
//! iteration 10), give bitwise-identical weights (the final checkpoint file, byte for byte),
//! optimiser state (every tensor of state/agent.pt: Adam moments and step counts, normaliser
//! sums, adapted learning rate) and metrics rows (every field but the wall-clock ones).
//! What makes it exact is the training loop's (src/train/iteration.rs) restart of the environments at every state save.
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use std::path::Path;

/// Fields that measure time, not training.
fn timing(key: &str) -> bool {
    key == "wall_secs" || key == "samples_per_s" || key.starts_with("secs_")
}

fn metrics_rows(run: &Path) -> Vec<serde_json::Map<String, serde_json::Value>> {
    std::fs::read_to_string(run.join("metrics.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let serde_json::Value::Object(mut m) = serde_json::from_str(l).unwrap() else {
                panic!("not an object: {l}");
            };
            m.retain(|k, _| !timing(k));
            m
        })
        .collect()
}

/// Every tensor of state/agent.pt but `extra` (the trainer's counters, with the clock).
fn agent_state(run: &Path) -> Vec<(String, Vec<u8>)> {
    let mut named = tch::Tensor::load_multi(run.join("state/agent.pt")).unwrap();
    named.sort_by(|a, b| a.0.cmp(&b.0));
    named
        .into_iter()
        .filter(|(n, _)| n != "extra")
        .map(|(n, t)| {
            let t = t.contiguous().view(-1).to_kind(tch::Kind::Double);
            let v: Vec<f64> = Vec::try_from(&t).unwrap();
            (
                n,
                v.iter().flat_map(|x| x.to_bits().to_le_bytes()).collect(),
            )
        })
        .collect()
}

#[test]
fn a_run_killed_and_resumed_is_bitwise_the_run_never_stopped() {
    killed_and_resumed("exact", "");
}

/// With fall-weighted starts the draw depends on the fall rates so far, which the state
/// carries: the resumed run draws the starts the uninterrupted one does.
#[test]
fn a_run_with_fall_weighted_starts_resumes_bitwise() {
    let rates = killed_and_resumed(
        "exact_fall_weighted",
        "\n[episode]\nstart_fall_boost = 4.0\nstart_bins = 4\n",
    );
    let Some(rates) = rates else { return };
    let starts = rates["starts"].as_array().unwrap();
    assert_eq!(starts.len(), 4, "{rates}");
    assert!(
        starts.iter().any(|s| s.as_f64().unwrap() > 0.0),
        "no start outcome was recorded: {rates}"
    );
}

/// Trains the smoke run (with `extra` appended to its config) once without a stop and once
/// killed and resumed, and checks that both give the same bits. Returns the final
/// `start_fall_rates` of state/trainer.json (`None` when the test data is absent).
fn killed_and_resumed(test: &str, extra: &str) -> Option<serde_json::Value> {
    let iterations = 25u64;
    let (dir_a, cfg_a) = common::smoke(test, 32 * (iterations + 1))?;
    if !extra.is_empty() {
        let mut text = std::fs::read_to_string(&cfg_a).unwrap();
        text.push_str(extra);
        std::fs::write(&cfg_a, text).unwrap();
    }
    // Both runs use the one config file and folder (the config hash, inside every checkpoint,
    // covers the runs folder): the first is moved aside when done.
    let run_b = dir_a.join("runs/smoke");
    let run_a = dir_a.join("runs/uninterrupted");
    let cfg_b = cfg_a.clone();

    let (ok, out, err) = common::trainer(&[cfg_a.to_str().unwrap()]);
    assert!(ok, "{out}\n{err}");
    std::fs::rename(&run_b, &run_a).unwrap();

    let mut child = common::train_until_lines(&cfg_b, &run_b, 15);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let killed_at = common::whole_metrics_lines(&run_b);
    assert!(killed_at < iterations as usize, "killed after the end");
    let (ok, out, err) = common::trainer(&["--resume", run_b.to_str().unwrap()]);
    assert!(ok, "{out}\n{err}");
    assert!(
        out.contains("at iteration 10,") || out.contains("at iteration 20,"),
        "resumed from a state save: {out}"
    );

    let (ma, mb) = (metrics_rows(&run_a), metrics_rows(&run_b));
    assert_eq!(ma.len(), iterations as usize);
    for (i, (a, b)) in ma.iter().zip(&mb).enumerate() {
        assert_eq!(
            a,
            b,
            "metrics row {} differs (killed after {killed_at})",
            i + 1
        );
    }
    assert_eq!(ma.len(), mb.len());
    let ck = |run: &Path| std::fs::read(run.join("checkpoints/latest.safetensors")).unwrap();
    assert!(ck(&run_a) == ck(&run_b), "final checkpoints differ");
    let (sa, sb) = (agent_state(&run_a), agent_state(&run_b));
    assert_eq!(sa.len(), sb.len());
    assert!(
        sa.iter().any(|(n, _)| n.starts_with("opt.actor.m")),
        "no Adam moments saved"
    );
    for ((na, a), (nb, b)) in sa.iter().zip(&sb) {
        assert_eq!(na, nb);
        assert!(a == b, "state tensor {na} differs");
    }
    // A control: the restart is what makes it exact, not a run that ignores its history.
    assert_ne!(
        ma[9], ma[10],
        "rows 10 and 11 are alike: nothing is being learnt"
    );
    let state: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run_b.join("state/trainer.json")).unwrap())
            .unwrap();
    let _ = std::fs::remove_dir_all(&dir_a);
    Some(state["start_fall_rates"].clone())
}
