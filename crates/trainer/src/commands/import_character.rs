//! `trainer import-character`: an MJCF or URDF body as the project's character TOML, with the
//! notes of what was left out, changed or filled in by the defaults (docs/CHARACTERS.md).

use std::path::PathBuf;

use anyhow::{Context, Result};
use motion::import::{Axis, ImportOptions, import_file};
use motion::{JointKind, character_toml};

/// Arguments of `trainer import-character`.
#[derive(clap::Args)]
pub struct Args {
    /// The file to import: MJCF (.xml, .mjcf; the files it includes are read from its folder) or URDF (.urdf).
    file: PathBuf,
    /// Where to write the character (TOML, the project's format).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Multiply every length by this; masses stay as the file gives them (e.g. 0.25 for
    /// pybullet's humanoid.urdf, written at 4x scale).
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    scale: f32,
    /// The file's up axis: x, y, z, -x, -y or -z (MJCF and URDF are z-up by convention;
    /// pybullet's humanoid.urdf is y-up).
    #[arg(
        long,
        value_name = "AXIS",
        default_value = "z",
        allow_hyphen_values = true
    )]
    up: Axis,
    /// The way the character faces in the file (becomes the project's +x; dm_control's CMU
    /// humanoid faces -y).
    #[arg(
        long,
        value_name = "AXIS",
        default_value = "x",
        allow_hyphen_values = true
    )]
    forward: Axis,
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    let options = ImportOptions {
        scale: args.scale,
        up: args.up,
        forward: args.forward,
    };
    let imported = import_file(&args.file, &options)?;
    let c = &imported.character;
    let count = |k: JointKind| c.joints.iter().filter(|j| j.kind == k).count();
    let massless = c.bodies.iter().filter(|b| b.shapes.is_empty()).count();
    let links = if massless > 0 {
        format!("; {massless} massless links in chains of hinges")
    } else {
        String::new()
    };
    println!(
        "{}: {} bodies ({} spherical, {} revolute, {} fixed joints{links}), {} DoF, {:.3} kg",
        args.file.display(),
        c.joints.len(),
        count(JointKind::Spherical),
        count(JointKind::Revolute),
        count(JointKind::Fixed),
        c.dof(),
        c.total_mass_kg()
    );
    for note in &imported.notes {
        println!("  note: {note}");
    }
    let header = format!(
        "# Imported by `trainer import-character {} --scale {} --up {} --forward {}`.\n\
         # PD gains, torque limits without an effort in the file, spherical limits, pose weights,\n\
         # fall-contact bodies and end effectors come from the import's defaults\n\
         # (docs/CHARACTERS.md, \"Defaults\"); edit them here.\n\n",
        args.file.display(),
        args.scale,
        args.up,
        args.forward
    );
    let text = header + &character_toml::to_toml_string(c)?;
    // Read back what is written: the file must load as it is.
    character_toml::parse(&text, &args.out.display().to_string())
        .context("the written character does not read back")?;
    atomic_write::write(&args.out, text.as_bytes())?;
    println!("wrote {}", args.out.display());
    Ok(())
}
