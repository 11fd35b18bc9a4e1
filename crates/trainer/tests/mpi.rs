//! Training over MPI (issue 14), with `mpirun -n 2` on this machine (oversubscribed on 2
//! cores; as root, through OpenMPI's two ALLOW_RUN_AS_ROOT variables). Built only with the
//! trainer's `mpi` and `test-hooks` features (scripts/test.sh turns both on); every test
//! needs `mpirun` on the PATH (scripts/setup-mpi.sh installs OpenMPI).
//!
//! - Equivalence: 2 ranks of 8 environments and 1 process of 16 learn from the same first
//!   batch, byte for byte, and have the same weights after 10 iterations up to floating-point
//!   reordering; the MPI run's folder counts both ranks' samples and `trainer eval` reads it.
//! - Resume: a 2-rank run stopped at iteration 10 and resumed with `--resume` on 2 ranks
//!   ends with the checkpoint of the 2-rank run that never stopped, byte for byte.
//! - Faults: a rank that errs, panics or is killed ends the whole job within seconds with a
//!   message naming the rank; a drifted rank is caught by the checksum; ranks with different
//!   configurations, or one whose run.toml does not exist, refuse to start.
#![cfg(all(feature = "mpi", feature = "test-hooks"))]
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Instant;

/// The longest a failing job may take to end, start-up included (a smoke iteration takes
/// well under a second; a hang would run into the test's own 120 s timeout).
const FAULT_EXIT_SECS: f64 = 30.0;

/// The largest difference allowed between a weight after the first iteration on 2 ranks
/// and on 1 process. Both learn from the same batch, bit for bit, but the ranks sum
/// gradients and the advantage and normaliser statistics in another order (per rank, then
/// over ranks), so the weights may differ in their last bits: f32 rounding of weights of
/// magnitude below 1 over one update's steps. Measured here: 6.0e-8.
const FIRST_ITERATION_TOLERANCE: f32 = 1e-6;

/// After 10 iterations: the RMS difference of the weights, as a fraction of how far they
/// moved from iteration 1 to 10 (RMS). The last-bit differences do not stay there: Adam
/// divides each gradient by its running RMS, so a weight whose gradient is near zero steps
/// by about the learning rate whatever the rounding (the difference after iteration 2 is
/// already 3e-5), and the slightly different policy collects slightly different rollouts
/// that the physics pulls further apart. Measured here: 0.124 (RMS difference 1.2e-3 for a
/// movement of 9.8e-3). Ranks that learnt from other samples than one process, or in
/// another order, would differ by about as much as the weights moved (a fraction near 1).
/// The bound, 0.2, is the measured 0.124 with room for the reordering to land elsewhere.
const TEN_ITERATIONS_FRACTION: f64 = 0.2;

/// `mpirun -n 2 trainer ARGS` (or an MPMD command line when `args` holds a `:`), from the
/// repository root, with a 120 s timeout.
fn mpirun(args: &[&str], env: &[(&str, &str)]) -> (Output, f64) {
    let mut cmd = Command::new("timeout");
    cmd.args(["120", "mpirun", "--oversubscribe"])
        .current_dir(common::repo())
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1");
    if !args.contains(&":") {
        cmd.args(["-n", "2", env!("CARGO_BIN_EXE_trainer")]);
    }
    cmd.args(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let t0 = Instant::now();
    let out = cmd.output().unwrap();
    (out, t0.elapsed().as_secs_f64())
}

/// `mpirun` is there, or the test says why it skips.
fn have_mpirun(test: &str) -> bool {
    let ok = Command::new("mpirun")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        println!("SKIP {test}: no mpirun on the PATH (run scripts/setup-mpi.sh)");
    }
    ok
}

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// The smoke run with 16 environments and 1 thread per process, for `samples` samples.
fn smoke16(test: &str, samples: u64) -> Option<(PathBuf, PathBuf)> {
    if !have_mpirun(test) {
        return None;
    }
    let (dir, cfg) = common::smoke(test, samples)?;
    let body = std::fs::read_to_string(&cfg)
        .unwrap()
        .replace("num_envs = 4", "num_envs = 16\nthreads = 1")
        .replace("checkpoint_every_iters = 2", "checkpoint_every_iters = 1");
    std::fs::write(&cfg, body).unwrap();
    Some((dir, cfg))
}

/// The actor's and critic's weights of a checkpoint, flattened.
fn weights(path: &Path) -> Vec<f32> {
    let ck = policy::Checkpoint::load(path).unwrap();
    ck.actor
        .layers
        .iter()
        .chain(&ck.critic.layers)
        .flat_map(|l| l.weight.iter().chain(&l.bias).copied())
        .collect()
}

#[test]
fn two_ranks_learn_what_one_process_learns() {
    // 16 envs × 8 steps = 128 samples per iteration; the first rollout seeds the normaliser,
    // so 11 rollouts make 10 iterations.
    let Some((dir, cfg)) = smoke16("mpi_equivalence", 128 * 11) else {
        return;
    };
    let cfg_s = cfg.to_str().unwrap();
    let run = dir.join("runs/smoke");
    let (one, two) = (dir.join("one"), dir.join("two"));
    for d in [&one, &two] {
        std::fs::create_dir_all(d).unwrap();
    }
    // One process of 16 environments.
    let out = Command::new(env!("CARGO_BIN_EXE_trainer"))
        .arg(&cfg)
        .env("DEEPMIMIC_TEST_DUMP_BATCH", &one)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    std::fs::rename(&run, one.join("run")).unwrap();
    // Two ranks of 8.
    let (out, _) = mpirun(
        &[cfg_s],
        &[("DEEPMIMIC_TEST_DUMP_BATCH", two.to_str().unwrap())],
    );
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("2 ranks × 1 threads"), "{}", text(&out));
    // The first batch: rank 0's then rank 1's is the one process's, byte for byte.
    let single = std::fs::read(one.join("batch_rank0.bin")).unwrap();
    let mut ranks = std::fs::read(two.join("batch_rank0.bin")).unwrap();
    ranks.extend(std::fs::read(two.join("batch_rank1.bin")).unwrap());
    assert!(!single.is_empty());
    assert!(
        single == ranks,
        "the ranks' first batch differs from one process's"
    );
    // Weights after 1 and 10 iterations: the same up to the order in which sums are formed.
    let ck = |d: &Path, i: u32| weights(&d.join(format!("checkpoints/iter_{i:06}.safetensors")));
    let (a1, b1) = (ck(&one.join("run"), 1), ck(&run, 1));
    let (a10, b10) = (ck(&one.join("run"), 10), ck(&run, 10));
    assert_eq!(a1.len(), b1.len());
    let worst = a1
        .iter()
        .zip(&b1)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f32, f32::max);
    println!("largest weight difference after 1 iteration: {worst:.3e}");
    assert!(
        worst <= FIRST_ITERATION_TOLERANCE,
        "weights differ by {worst:.3e} after 1 iteration (tolerance {FIRST_ITERATION_TOLERANCE:.0e})"
    );
    let rms = |x: &[f32], y: &[f32]| {
        (x.iter()
            .zip(y)
            .map(|(p, q)| f64::from(p - q).powi(2))
            .sum::<f64>()
            / x.len() as f64)
            .sqrt()
    };
    let (diff, moved) = (rms(&a10, &b10), rms(&a10, &a1));
    println!(
        "after 10 iterations: RMS difference {diff:.3e}, RMS movement since iteration 1 {moved:.3e} (fraction {:.3})",
        diff / moved
    );
    assert!(
        diff <= TEN_ITERATIONS_FRACTION * moved,
        "after 10 iterations the weights differ by {diff:.3e} RMS, {:.2} of their movement {moved:.3e} (at most {TEN_ITERATIONS_FRACTION})",
        diff / moved
    );
    // The run folder counts both ranks' samples, and says how many ranks ran.
    let rows = runspec::read_metrics(&run).0;
    let last = rows.last().unwrap();
    assert_eq!((last.iteration, last.samples), (10, 128 * 11));
    assert_eq!(last.ranks, 2);
    assert!(last.allreduce_bytes > 0 && last.secs_allreduce > 0.0);
    let (ok, stdout, stderr) = common::trainer(&["eval", run.to_str().unwrap(), "--episodes", "2"]);
    assert!(ok, "{stdout}{stderr}");
}

#[test]
fn a_resumed_two_rank_run_is_bitwise_the_run_never_stopped() {
    let Some((dir, cfg)) = smoke16("mpi_resume", 128 * 21) else {
        return;
    };
    let cfg_s = cfg.to_str().unwrap();
    let run = dir.join("runs/smoke");
    // Uninterrupted: 20 iterations on 2 ranks.
    let (out, _) = mpirun(&[cfg_s], &[]);
    assert!(out.status.success(), "{}", text(&out));
    let whole = std::fs::read(run.join("checkpoints/latest.safetensors")).unwrap();
    std::fs::rename(&run, dir.join("whole")).unwrap();
    // Stopped at iteration 10 (its budget), then resumed to 20 with the full budget.
    let (out, _) = mpirun(&[cfg_s, "--set", "train.max_samples=1408"], &[]);
    assert!(out.status.success(), "{}", text(&out));
    let config = run.join("config.toml");
    let stored = std::fs::read_to_string(&config).unwrap();
    std::fs::write(
        &config,
        stored.replace("max_samples = 1408", "max_samples = 2688"),
    )
    .unwrap();
    let (out, _) = mpirun(&["--resume", run.to_str().unwrap()], &[]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("at iteration 10"), "{}", text(&out));
    let resumed = std::fs::read(run.join("checkpoints/latest.safetensors")).unwrap();
    assert!(
        whole == resumed,
        "the resumed run's final checkpoint differs"
    );
}

#[test]
fn a_failing_rank_ends_the_job_with_its_rank_named() {
    let Some((dir, cfg)) = smoke16("mpi_faults", 128 * 40) else {
        return;
    };
    let cfg_s = cfg.to_str().unwrap();
    for (fault, says) in [
        ("error:1:3", "rank 1 of 2: error: DEEPMIMIC_TEST_FAULT"),
        ("panic:1:3", "rank 1 of 2 panicked"),
        ("kill:1:3", "process rank 1 with PID"),
        (
            "perturb:1:10",
            "training states differ at iteration 10: rank(s) [1]",
        ),
    ] {
        let _ = std::fs::remove_dir_all(dir.join("runs"));
        let (out, secs) = mpirun(&[cfg_s], &[("DEEPMIMIC_TEST_FAULT", fault)]);
        let all = text(&out);
        println!("{fault}: exit {:?} after {secs:.1} s", out.status.code());
        assert!(!out.status.success(), "{fault}: the job succeeded\n{all}");
        assert_ne!(out.status.code(), Some(124), "{fault}: the job hung\n{all}");
        assert!(
            secs < FAULT_EXIT_SECS,
            "{fault}: took {secs:.1} s to end\n{all}"
        );
        assert!(all.contains(says), "{fault}: no '{says}' in\n{all}");
    }
}

#[test]
fn ranks_that_disagree_or_cannot_start_refuse_to_train() {
    let Some((dir, cfg)) = smoke16("mpi_refuse", 128 * 40) else {
        return;
    };
    let cfg_s = cfg.to_str().unwrap();
    // Rank 0 with `rank0`'s arguments, rank 1 with `rank1`'s (an MPMD command line).
    let two = |rank0: &[&str], rank1: &[&str]| {
        let bin = env!("CARGO_BIN_EXE_trainer");
        let mut args = vec!["-n", "1", bin];
        args.extend_from_slice(rank0);
        args.extend_from_slice(&[":", "-n", "1", bin]);
        args.extend_from_slice(rank1);
        mpirun(&args, &[])
    };
    // Another seed on rank 1: another configuration hash.
    let (out, secs) = two(&[cfg_s], &[cfg_s, "--set", "train.seed=2"]);
    let all = text(&out);
    assert!(!out.status.success() && secs < FAULT_EXIT_SECS, "{all}");
    assert!(
        all.contains("the ranks disagree on the configuration: rank(s) [1]"),
        "{all}"
    );
    assert!(
        !dir.join("runs/smoke").exists(),
        "a refused run wrote its folder"
    );
    // A run.toml that rank 1 cannot read.
    let missing = dir.join("no-such.toml");
    let (out, secs) = two(&[cfg_s], &[missing.to_str().unwrap()]);
    let all = text(&out);
    assert!(!out.status.success() && secs < FAULT_EXIT_SECS, "{all}");
    assert!(
        all.contains("rank 1 of 2: error") && all.contains("no-such.toml"),
        "{all}"
    );
}
