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
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    let character =
        crate::paths::load_character(args.character.as_deref(), args.controller.as_deref())?;
    let clip = motion::deepmimic::load_clip(&args.clip, &character)?;
    println!("{} (character {})", args.clip.display(), character.name);
    print!("{}", motion::inspect::inspect(&character, &clip)?);
    Ok(())
}
