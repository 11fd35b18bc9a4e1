//! The training state's file (`state/agent.pt`) read back: a damaged file is a clear error
//! naming it, checked before libtorch reads it (libtorch's own reader can abort the process
//! on one), and the reader fuzzer's mutations of a real state file end in the state or
//! such an error, never a crash or a hang. FUZZ_SECS (default 8) sets the fuzzing time; the
//! long mode is `FUZZ_SECS=600 cargo test --release -p ppo --test agent_state --
//! --nocapture` (docs/RELIABILITY.md, "Fuzzed readers").
#![allow(clippy::unwrap_used, reason = "test code")]

use std::cell::RefCell;
use std::path::PathBuf;

use ppo::{Agent, PpoConfig, Preset, Spaces};

#[global_allocator]
static ALLOC: fuzz::CountingAlloc = fuzz::CountingAlloc;

fn agent() -> Agent {
    let cfg = PpoConfig {
        preset: Preset::Fast,
        actor_hidden: Some(vec![8, 8]),
        critic_hidden: Some(vec![8]),
        ..PpoConfig::default()
    }
    .resolve()
    .unwrap();
    let spaces = Spaces {
        obs_dim: 3,
        act_dim: 2,
        fixed_obs: vec![],
        action_offset: vec![0.0; 2],
        action_scale: vec![1.0; 2],
        bound_low: vec![-1.0; 2],
        bound_high: vec![1.0; 2],
    };
    tch::manual_seed(1);
    Agent::new(cfg, spaces).unwrap()
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ppo-agent-state-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A saved state's bytes (with the trainer's `extra` bytes), and an offset a third of the way
/// into them, which lies inside a stored entry's bytes (the test checks the error it gives).
fn saved(test: &str) -> (Vec<u8>, usize) {
    let d = temp(&format!("saved-{test}"));
    let path = d.join("agent.pt");
    agent().save_state(&path, b"{\"iteration\": 3}").unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let _ = std::fs::remove_dir_all(&d);
    let at = bytes.len() / 3;
    (bytes, at)
}

#[test]
fn a_damaged_state_file_is_an_error_naming_it_before_libtorch_reads_it() {
    let (good, mid) = saved("damaged");
    let d = temp("damaged");
    let path = d.join("agent.pt");
    let load = |bytes: &[u8]| {
        std::fs::write(&path, bytes).unwrap();
        agent().load_state(&path).map_err(|e| e.to_string())
    };
    assert_eq!(load(&good).unwrap(), Some(b"{\"iteration\": 3}".to_vec()));
    let mut flipped = good.clone();
    flipped[mid] ^= 0x40;
    for (what, bytes, says) in [
        (
            "cut in half",
            good[..good.len() / 2].to_vec(),
            "no end-of-central-directory record",
        ),
        (
            "one byte flipped inside",
            flipped,
            "do not match their CRC-32",
        ),
        ("empty", Vec::new(), "0 bytes"),
        (
            "text",
            b"not a state".to_vec(),
            "not a whole libtorch archive",
        ),
    ] {
        let err = load(&bytes).unwrap_err();
        assert!(
            err.contains(&path.display().to_string()) && err.contains(says),
            "{what}: {err}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn fuzz_agent_state() {
    let (good, _) = saved("fuzz");
    let d = temp("fuzz");
    let path = d.join("agent.pt");
    let source = path.display().to_string();
    let reader = RefCell::new(agent());
    let file = path.clone();
    let target = fuzz::Target {
        name: "agent_state",
        what: "state/agent.pt, the training state (ppo, through libtorch)",
        seeds: vec![good],
        binary: true,
        source: source.clone(),
        read: Box::new(move |b| {
            std::fs::write(&file, b).map_err(|e| format!("{source}: {e}"))?;
            reader
                .borrow_mut()
                .load_state(&file)
                .map(|_| ())
                .map_err(|e| e.to_string())
        }),
    };
    let budget = fuzz::Budget {
        secs: fuzz::short_mode_secs(),
        max_cases: u64::MAX,
        slow_secs: 5.0,
    };
    let r = fuzz::fuzz(&target, budget, 1, None, &|_| {});
    println!("{}", fuzz::table(std::slice::from_ref(&r)));
    if let Err(e) = fuzz::check_report(&r) {
        panic!("{e}");
    }
    let _ = std::fs::remove_dir_all(&d);
}
