//! `trainer repair-motion`.

use std::path::PathBuf;

use anyhow::Result;
use motion::mocap::flight_momentum::momentum_spread;
use motion::mocap::hop_repair::{DEFAULT_TRANSITION_SECS, HopRepairOptions, repair_hop};
use motion::{airborne, deepmimic};

/// Arguments of `trainer repair-motion`.
#[derive(clap::Args)]
pub struct Args {
    /// The clip to repair (DeepMimic motion JSON): a hop whose cycle is incomplete.
    clip: PathBuf,
    /// Output clip (DeepMimic motion JSON, loop "wrap").
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Playback speed-up instead of the one gravity implies (e.g. 1 keeps the clip's timing
    /// and only makes the flight ballistic and adds the landing and stance).
    #[arg(long, value_name = "X")]
    speed: Option<f64>,
    /// Duration of the stance that blends the landing into the take-off, the repaired
    /// cycle's first frame (s, repaired time).
    #[arg(long, value_name = "SECS", default_value_t = DEFAULT_TRANSITION_SECS)]
    transition_secs: f64,
    /// Character file: our TOML format, or a DeepMimic character JSON together with --controller.
    #[arg(long, value_name = "FILE")]
    character: Option<PathBuf>,
    /// DeepMimic PD-controller JSON (only with a DeepMimic character JSON).
    #[arg(long, value_name = "FILE")]
    controller: Option<PathBuf>,
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    let character =
        crate::paths::load_character(args.character.as_deref(), args.controller.as_deref())?;
    let clip = deepmimic::load_clip(&args.clip, &character)?;
    let opts = HopRepairOptions {
        speed: args.speed,
        transition_secs: args.transition_secs,
    };
    let source = args.clip.display().to_string();
    let r = repair_hop(&character, &clip, &opts, &source)?;
    let starts = clip.frame_start_secs();
    println!("{source}: a hop repaired into a complete ballistic cycle");
    println!(
        "  take-off      frame {} ({:.3} s); apex frame {} ({:.3} s), centre of mass {:.3} m higher",
        r.take_off_frame, starts[r.take_off_frame], r.apex_frame, starts[r.apex_frame], r.rise_m
    );
    println!(
        "  speed         the rise takes {:.3} s, a ballistic one {:.3} s: x{:.2} from gravity, x{:.2} used",
        r.rise_clip_secs,
        r.rise_clip_secs / r.gravity_speed,
        r.gravity_speed,
        r.speed
    );
    println!(
        "  flight        {:.3} s from take-off to landing ({:.3} s of it falling on after the clip's end; {} clip frames after the landing dropped)",
        r.flight_secs, r.fall_after_end_secs, r.dropped_frames
    );
    let spread = momentum_spread(&r.clip_momentum, r.flight_momentum);
    println!(
        "  momentum      the flight keeps {:.2} kg·m²/s about its centre of mass (the clip's mean; the clip's own is up to {:.2} from it): the root turned {:.1}° by the landing",
        r.flight_momentum.length(),
        spread,
        r.landing_turn_deg
    );
    println!(
        "  stance        {:.3} s from the landing into the take-off (the first frame), carrying the flight's momentum: the root dips, the legs bend",
        opts.transition_secs
    );
    let before = airborne::clip_flight(&character, &clip)?;
    let after = airborne::clip_flight(&character, &r.clip)?;
    println!(
        "  cycle         {:.3} s -> {:.3} s; airborne {:.3} s -> {:.3} s per cycle; root peak {:.3} m -> {:.3} m above standing",
        clip.duration_secs(),
        r.clip.duration_secs(),
        before.airborne_secs_per_cycle,
        after.airborne_secs_per_cycle,
        before.peak_root_height_m,
        after.peak_root_height_m
    );
    deepmimic::save_clip(&args.out, &r.clip, deepmimic::ClipFormat::Pretty)?;
    println!(
        "wrote {} ({} frames)",
        args.out.display(),
        r.clip.num_frames()
    );
    print!("{}", motion::mocap::inspect::inspect(&character, &r.clip)?);
    Ok(())
}
