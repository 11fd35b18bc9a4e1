//! `trainer eval runs/<name>|checkpoint`: the test protocol with the plain-Rust policy.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Result;

use playback::{TrainedRun, evaluate, push_test};

/// Arguments of `trainer eval`.
#[derive(clap::Args)]
pub struct Args {
    /// A run folder (its latest checkpoint) or a checkpoint file inside a run folder.
    pub target: PathBuf,
    /// Test episodes, at least 1. Default: the run's `test_episodes` (32).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Print the report as JSON (keys normalized_return, success_rate, mpjpe_mm,
    /// episode_len_mean, ...).
    #[arg(long)]
    pub json: bool,
    /// Seed of the episodes' start times. Default 12345.
    #[arg(long, default_value_t = 12345)]
    pub seed: u64,
    /// Keep the training's pose termination (`[episode] pose_termination_m`) in the test
    /// episodes, which otherwise fail only by falls: an episode also fails when a body
    /// strays that far from the reference. A diagnostic of why training episodes end early
    /// (without the exploration noise); the report's falls count those ends too, and
    /// pose_terminations says how many of them the limit caused.
    #[arg(long, conflicts_with = "push_test")]
    pub pose_termination: bool,
    /// Also list every episode: its start in the clip (as a fraction of the clip's
    /// duration), its length, its normalised return and how it ended (time_limit,
    /// clip_end, fall, pose_limit, invalid); with --json, as the report's `per_episode`.
    #[arg(long, conflicts_with = "push_test")]
    pub per_episode: bool,
    /// Instead of the test protocol, find the largest push the policy survives in each
    /// direction (forward, backward, left, right; DeepMimic's protocol: 0.2 s on the
    /// pelvis), by bisection over several push phases; a table, or JSON with --json.
    #[arg(long)]
    pub push_test: bool,
    /// Body pushed by --push-test (a joint name). Default: the root (the pelvis).
    #[arg(long, value_name = "BODY", requires = "push_test")]
    pub push_body: Option<String>,
    /// Push duration of --push-test (s).
    #[arg(
        long,
        value_name = "SECS",
        default_value_t = 0.2,
        requires = "push_test"
    )]
    pub push_secs: f64,
    /// Push phases of --push-test, spread evenly over the clip.
    #[arg(long, value_name = "N", default_value_t = 8, requires = "push_test")]
    pub push_phases: usize,
}

fn push_test(args: &Args, run: &TrainedRun) -> Result<()> {
    let c = &run.model.character;
    let body = match &args.push_body {
        None => 0,
        Some(name) => c.joint_index(name).ok_or_else(|| {
            let names: Vec<&str> = c.joints.iter().map(|j| j.name.as_str()).collect();
            anyhow::anyhow!(
                "--push-body: the character has no body '{name}' (bodies: {})",
                names.join(", ")
            )
        })?,
    };
    let cfg = push_test::PushTestConfig {
        body,
        body_name: c.joints[body].name.clone(),
        push_secs: args.push_secs,
        phases: args.push_phases,
    };
    let report = push_test::run(&run.model, &run.policy, &cfg)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("checkpoint {}", run.checkpoint().display());
        print!("{report}");
    }
    Ok(())
}

/// Runs `trainer eval`.
pub fn run(args: &Args) -> Result<()> {
    if args.episodes == Some(0) {
        anyhow::bail!("--episodes 0: expected at least 1 test episode");
    }
    let mut run = TrainedRun::open(&args.target)?;
    if args.push_test {
        return push_test(args, &run);
    }
    let test = run.test;
    let mut model = evaluate::test_model(&run.model, test.episode_secs)?;
    if args.pose_termination {
        let pose_termination_m = run.model.episode.pose_termination_m;
        if pose_termination_m <= 0.0 {
            anyhow::bail!(
                "--pose-termination: {} has [episode] pose_termination_m = 0 (off): the run's \
                 training episodes fail only by falls, as the test's do; nothing to keep",
                run.config().display()
            );
        }
        model = run.model_with(sim::EpisodeConfig {
            pose_termination_m,
            ..model.episode.clone()
        })?;
    }
    let ck_path = run.checkpoint().to_owned();
    let mut act = |obs: &[f32], rows: usize, out: &mut [f32]| run.act_rows(obs, rows, out);
    let episodes = args.episodes.unwrap_or(test.episodes);
    let (report, records) =
        evaluate::evaluate_episodes(&Arc::clone(&model), episodes, args.seed, &mut act)?;
    if args.json && args.per_episode {
        #[derive(serde::Serialize)]
        struct WithEpisodes<'a> {
            #[serde(flatten)]
            report: &'a evaluate::EvalReport,
            per_episode: &'a [evaluate::EpisodeRecord],
        }
        let out = WithEpisodes {
            report: &report,
            per_episode: &records,
        };
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("checkpoint         {}", ck_path.display());
        println!("episodes           {}", report.episodes);
        if model.clip.loop_mode() == motion::LoopMode::Wrap {
            println!(
                "normalized return  {:.4}  (mean return {:.1} of {:.0})",
                report.normalized_return,
                report.mean_return,
                test.episode_secs * model.sim.control_hz
            );
        } else {
            println!(
                "normalized return  {:.4}  (mean return {:.1}; the clip does not loop: the \
                 return over the steps each episode could last)",
                report.normalized_return, report.mean_return
            );
        }
        println!(
            "episode length     {:.1} control steps",
            report.episode_len_mean
        );
        println!(
            "falls              {}  ({} of them invalid: the simulation blew up)",
            report.falls, report.invalid_episodes
        );
        if report.pose_termination_m > 0.0 {
            println!(
                "  pose limit       {} of the falls: a body more than {} m from the reference",
                report.pose_terminations, report.pose_termination_m
            );
        }
        println!(
            "success rate       {:.3}  (no fall, mean body distance <= 0.5 m throughout)",
            report.success_rate
        );
        println!(
            "MPJPE              {:.1} mm global, {:.1} mm root-relative",
            report.mpjpe_mm, report.mpjpe_local_mm
        );
        println!(
            "airborne per cycle {:.3} s  (clip {:.3} s; no body within {} mm of the ground)",
            report.airborne_secs_per_cycle,
            report.clip_airborne_secs_per_cycle,
            1000.0 * motion::airborne::AIRBORNE_CLEARANCE_M
        );
        println!(
            "flight per cycle   {:.3} s  (clip {:.3} s; every body {} mm up, spans of {} s or more)",
            report.flight_secs_per_cycle,
            report.clip_flight_secs_per_cycle,
            1000.0 * motion::airborne::FLIGHT_CLEARANCE_M,
            motion::airborne::FLIGHT_MIN_SPAN_SECS
        );
        println!(
            "peak root height   {:.3} m above standing  (clip {:.3} m)",
            report.peak_root_height_m, report.clip_peak_root_height_m
        );
        println!(
            "COM lateral offset {:+.4} m mean, {:.4} m RMS  (from the reference's; + = right)",
            report.com_lateral_offset_m, report.com_lateral_rms_m
        );
        if args.per_episode {
            print_episodes(&records);
        }
    }
    Ok(())
}

/// The `--per-episode` table, in the order of the episodes' indices.
fn print_episodes(records: &[evaluate::EpisodeRecord]) {
    println!("episode  start phase  steps  normalized return  end");
    for r in records {
        println!(
            "{:>7}  {:>11.4}  {:>5}  {:>17.4}  {}",
            r.index,
            r.start_phase,
            r.steps,
            r.normalized_return,
            r.end.name()
        );
    }
}
