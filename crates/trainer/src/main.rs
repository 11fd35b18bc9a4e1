//! `trainer`: the deepmimic-rs command line. It trains a character to imitate a clip
//! (`trainer run.toml`), evaluates checkpoints, imports BVH takes, inspects clips and repairs them.

mod adapter;
mod cluster;
mod commands;
mod config;
mod paths;
mod run_name;
mod test_hooks;
mod train;

use std::path::PathBuf;

// The unit tests' reader fuzzing (config.rs) measures allocations.
#[cfg(test)]
#[global_allocator]
static ALLOC: fuzz::CountingAlloc = fuzz::CountingAlloc;

use clap::{Parser, Subcommand};

/// deepmimic-rs: physically simulated characters that learn to imitate motion capture.
#[derive(Parser)]
#[command(
    name = "trainer",
    version,
    about,
    long_about = "deepmimic-rs: physically simulated characters that learn to imitate motion capture.\n\n\
        Train:     trainer data/runs/walk.toml          (writes runs/walk/)\n\
        Continue:  trainer --resume runs/walk\n\
        Evaluate:  trainer eval runs/walk [--json]\n\
        Export:    trainer export runs/walk --out walk.bvh\n\
        Plot:      trainer plot runs/walk --out curve.png",
    arg_required_else_help = true,
    args_conflicts_with_subcommands = true
)]
struct Cli {
    /// A run.toml to train (see data/runs/ for examples).
    config: Option<PathBuf>,
    /// Continue the run in this folder (runs/NAME) where it stopped.
    #[arg(long, value_name = "RUN_DIR")]
    resume: Option<PathBuf>,
    /// Only check the run.toml (configuration, character, clip, environment) and print what
    /// it would train; no run folder is written.
    #[arg(long, requires = "config")]
    check: bool,
    /// Override one run.toml key for this run: `section.key=value`, the value in TOML syntax
    /// (e.g. `--set train.seed=2 --set train.name=walk_seed2`). A value that is not TOML is
    /// taken as a string; quote a string that reads as a number or boolean
    /// (`'train.name="2"'`). Repeatable.
    #[arg(long, value_name = "KEY=VALUE", requires = "config")]
    set: Vec<String>,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Retarget a BVH take onto a character and write a DeepMimic-format clip, with a quality
    /// report (bone-direction error, foot contact height, ground penetration, loop closure).
    ImportBvh(commands::import_bvh::Args),
    /// Import a character from MJCF or URDF into the project's character TOML, with notes on
    /// what was left out, changed or filled in by the defaults (docs/CHARACTERS.md).
    ImportCharacter(commands::import_character::Args),
    /// Print what a motion clip contains: duration, frames, loop mode, root displacement,
    /// loop closure (with a warning when it is not a complete cycle), foot penetration and the
    /// fastest joints.
    InspectMotion(commands::inspect_motion::Args),
    /// Repair a hop clip whose cycle is incomplete: play it at the speed gravity implies, make
    /// its flight ballistic, land it and carry it through a stance back into its take-off (docs/STUDY.md).
    RepairMotion(commands::repair_motion::Args),
    /// Evaluate a checkpoint with the test protocol: normalized return, episode length,
    /// falls, success rate and MPJPE (deterministic policy, plain-Rust forward); or, with
    /// --push-test, the largest push it survives in four directions.
    Eval(commands::eval::Args),
    /// Play a policy in its run's environment and write the simulated motion as a BVH take
    /// or a DeepMimic clip (optionally with pushes), checked by reading it back.
    Export(commands::export::Args),
    /// Draw a run's learning curve (normalized return and episode length against samples
    /// and wall-clock minutes) from its metrics.jsonl into a PNG.
    Plot(commands::plot::Args),
}

/// Exit status of a command whose reader went away (`trainer inspect-motion … | head`):
/// 128 + SIGPIPE, what a shell reports for a program the signal ended.
const EXIT_BROKEN_PIPE: i32 = 141;

/// `println!` panics when stdout is a pipe whose reader has closed it; end quietly instead,
/// as command-line tools do, and leave every other panic to the default hook.
fn quiet_on_broken_pipe() {
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.contains("Broken pipe") {
            std::process::exit(EXIT_BROKEN_PIPE);
        }
        default_hook(info);
    }));
}

fn main() -> std::process::ExitCode {
    quiet_on_broken_pipe();
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::ImportBvh(args)) => commands::import_bvh::run(&args),
        Some(Command::ImportCharacter(args)) => commands::import_character::run(&args),
        Some(Command::InspectMotion(args)) => commands::inspect_motion::run(&args),
        Some(Command::RepairMotion(args)) => commands::repair_motion::run(&args),
        Some(Command::Eval(args)) => commands::eval::run(&args),
        Some(Command::Export(args)) => commands::export::run(&args),
        Some(Command::Plot(args)) => commands::plot::run(&args),
        None if cli.check => train::check(cli.config.as_deref(), &cli.set),
        None => train::run(cli.config.as_deref(), cli.resume.as_deref(), &cli.set),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
