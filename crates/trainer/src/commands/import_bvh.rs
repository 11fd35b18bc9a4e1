//! `trainer import-bvh`.

use std::path::PathBuf;

use anyhow::{Context as _, Result, bail};
use motion::mocap::retarget::{JointMap, RetargetOptions, UpAxis, retarget};
use motion::{LoopMode, deepmimic, mocap::bvh::Bvh};

/// Arguments of `trainer import-bvh`.
#[derive(clap::Args)]
pub struct Args {
    /// The BVH take.
    #[arg(long, value_name = "FILE")]
    bvh: PathBuf,
    /// Joint map: a TOML file (`[joints]` character_joint = "BvhJoint"), or `auto` to guess it:
    /// the character's own joint names (a `trainer export` take), else common naming schemes
    /// (CMU, Mixamo, plain LeftHip/LeftKnee/LeftAnkle).
    #[arg(long, value_name = "FILE|auto")]
    map: String,
    /// Output clip (DeepMimic motion JSON).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Start of the excerpt (s).
    #[arg(long, value_name = "SECS", default_value_t = 0.0)]
    start: f64,
    /// End of the excerpt (s); default: the end of the take.
    #[arg(long, value_name = "SECS")]
    end: Option<f64>,
    /// Output frame rate (Hz).
    #[arg(long, value_name = "N", default_value_t = 30.0)]
    fps: f64,
    /// The BVH's up axis.
    #[arg(long, value_enum, default_value_t = Up::Y)]
    up: Up,
    /// Loop mode written to the clip (`wrap` only for takes that are a complete cycle).
    #[arg(long = "loop", value_enum, default_value_t = Loop::None)]
    loop_mode: Loop,
    /// With `--loop wrap`: spread the difference between the excerpt's last frame and its
    /// first over the frames, so that the cycle closes (joint angles, root rotation and
    /// heading, root height); the report's loop closure is then measured on the closed clip.
    #[arg(long)]
    close_loop: bool,
    /// Keep the take where it is in the world instead of starting at x = z = 0 facing +x.
    #[arg(long)]
    no_align: bool,
    /// Keep the take's height instead of shifting it so that the feet's lowest point touches
    /// the ground (for a take that is grounded already, such as `trainer export`'s).
    #[arg(long)]
    no_ground: bool,
    /// Also write the joint map that was used (TOML) to this file.
    #[arg(long, value_name = "FILE")]
    save_map: Option<PathBuf>,
    /// Character file (default: data/characters/humanoid3d.toml).
    #[arg(long, value_name = "FILE")]
    character: Option<PathBuf>,
    /// DeepMimic PD-controller JSON (only with a DeepMimic character JSON).
    #[arg(long, value_name = "FILE")]
    controller: Option<PathBuf>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Up {
    Y,
    Z,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Loop {
    Wrap,
    None,
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    if args.end.is_some_and(|e| e <= args.start) {
        bail!(
            "--end ({}) must be after --start ({})",
            args.end.unwrap_or_default(),
            args.start
        );
    }
    let character =
        crate::paths::load_character(args.character.as_deref(), args.controller.as_deref())?;
    let bvh = Bvh::load(&args.bvh)?;
    let map = if args.map == "auto" {
        let map = JointMap::auto(&character, &bvh)
            .with_context(|| format!("guessing a joint map for {}", args.bvh.display()))?;
        println!(
            "joint map guessed from {} names:",
            map.scheme.unwrap_or("common")
        );
        print!("{}", map.to_toml(&character, &bvh));
        map
    } else {
        JointMap::load(std::path::Path::new(&args.map), &character, &bvh)?
    };
    if let Some(path) = &args.save_map {
        atomic_write::write(path, map.to_toml(&character, &bvh).as_bytes())?;
    }
    let opts = RetargetOptions {
        start_secs: args.start,
        end_secs: args.end,
        fps: args.fps,
        up: match args.up {
            Up::Y => UpAxis::Y,
            Up::Z => UpAxis::Z,
        },
        align_start: !args.no_align,
        ground: !args.no_ground,
        loop_mode: match args.loop_mode {
            Loop::Wrap => LoopMode::Wrap,
            Loop::None => LoopMode::Clamp,
        },
    };
    if args.close_loop && !matches!(args.loop_mode, Loop::Wrap) {
        bail!("--close-loop closes a cycle: it needs --loop wrap");
    }
    let mut out = retarget(&character, &bvh, &map, &opts)?;
    if args.close_loop {
        let (closed, seam) = motion::mocap::loop_close::close_loop(&out.clip)?;
        println!(
            "closed the loop: the last frame moved {:.1} deg at most in a joint, the root {:.1} deg ({:.1} of heading) and {:.3} m in height",
            seam.joint_rad.to_degrees(),
            seam.root_rad.to_degrees(),
            seam.heading_rad.to_degrees(),
            seam.height_m
        );
        out.report.remeasure(&character, &closed)?;
        out.clip = closed;
    }
    deepmimic::save_clip(&args.out, &out.clip, deepmimic::ClipFormat::Pretty)?;
    println!(
        "wrote {} ({} frames at {} Hz, {:.3} s)",
        args.out.display(),
        out.clip.num_frames(),
        args.fps,
        out.clip.duration_secs()
    );
    print!("{}", out.report);
    Ok(())
}
