//! `trainer`: the deepmimic-rs command line. It imports BVH takes onto a character and inspects
//! motion clips; training arrives with the ppo crate.

mod import_bvh;
mod inspect_motion;
mod paths;

use clap::{Parser, Subcommand};

/// deepmimic-rs: physically simulated characters that learn to imitate motion capture.
#[derive(Parser)]
#[command(name = "trainer", version, about, long_about = None, arg_required_else_help = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Retarget a BVH take onto a character and write a DeepMimic-format clip, with a quality
    /// report (bone-direction error, foot contact height, ground penetration, loop closure).
    ImportBvh(import_bvh::Args),
    /// Print what a motion clip contains: duration, frames, loop mode, root displacement,
    /// loop closure (with a warning when it is not a complete cycle), foot penetration and the
    /// fastest joints.
    InspectMotion(inspect_motion::Args),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::ImportBvh(args) => import_bvh::run(&args),
        Command::InspectMotion(args) => inspect_motion::run(&args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
