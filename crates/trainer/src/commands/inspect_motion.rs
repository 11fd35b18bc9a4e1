//! `trainer inspect-motion`.

use std::path::PathBuf;

use anyhow::Result;

/// Arguments of `trainer inspect-motion`.
#[derive(clap::Args)]
pub struct Args {
    /// The clip (DeepMimic motion JSON).
    clip: PathBuf,
    /// Character file: our TOML format, or a DeepMimic character JSON together with --controller.
    #[arg(long, value_name = "FILE", default_value = None)]
    character: Option<PathBuf>,
    /// DeepMimic PD-controller JSON (only with a DeepMimic character JSON).
    #[arg(long, value_name = "FILE")]
    controller: Option<PathBuf>,
    /// Also print one line per 1/30 s of the cycle: root, centre-of-mass and lowest-point
    /// heights, the body that is lowest, and whether the character counts as airborne.
    #[arg(long)]
    frames: bool,
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    let character =
        crate::paths::load_character(args.character.as_deref(), args.controller.as_deref())?;
    let clip = motion::deepmimic::load_clip(&args.clip, &character)?;
    println!("{} (character {})", args.clip.display(), character.name);
    print!("{}", motion::mocap::inspect::inspect(&character, &clip)?);
    if args.frames {
        println!("frames (every 1/30 s; heights in m above the ground)");
        println!("  time_s  root_y   com_y  lowest_y  lowest_body     airborne");
        for s in motion::airborne::clip_flight_track(&character, &clip)? {
            println!(
                "  {:6.3}  {:6.3}  {:6.3}  {:8.3}  {:14}  {}",
                s.time_secs,
                s.root_height_m,
                s.com_height_m,
                s.lowest_point_m,
                character.joints[s.lowest_body].name,
                if s.airborne { "yes" } else { "no" }
            );
        }
    }
    Ok(())
}
