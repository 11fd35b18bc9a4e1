//! `trainer export RUN|CHECKPOINT --out FILE.bvh|FILE.txt`: plays a policy deterministically
//! in its run's own environment and writes the simulated character's motion as a BVH take
//! (layout: `motion::bvh_write`) or a DeepMimic clip, then reads the file back and checks it
//! against the simulation.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result, bail};
use motion::bvh::Bvh;
use motion::bvh_write::{BvhUnits, save_bvh};
use motion::{Character, Kinematics, LoopMode, MotionClip, Pose, deepmimic};
use sim::{CharState, Done, ImitationEnv};

use crate::push_spec::PushSpec;
use crate::run_policy::RunPolicy;

/// Arguments of `trainer export`.
#[derive(clap::Args)]
pub struct Args {
    /// A run folder (its latest checkpoint) or a checkpoint file inside a run folder.
    pub target: PathBuf,
    /// Output file: `.bvh` for a BVH take, `.txt` or `.json` for a DeepMimic clip.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Seconds of motion to export (fewer when the character falls: the export ends there).
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    pub secs: f64,
    /// Start at this phase of the clip, 0 to 1. Default 0, or the start of test episode 0 of
    /// `trainer eval --seed N` when --seed is given.
    #[arg(long, value_name = "P", conflicts_with = "seed")]
    pub start_phase: Option<f64>,
    /// Start where test episode 0 of `trainer eval --seed N` starts (a random clip time).
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Frames per second of the output; must divide the run's physics rate (`[sim] sim_hz`,
    /// e.g. 30, 60 or 120 for 120 Hz). Default: the control rate (30).
    #[arg(long, value_name = "F")]
    pub fps: Option<f64>,
    /// Length unit of a BVH (`m`, the character's own, or `cm`, what MotionBuilder, Maya
    /// and Unreal expect).
    #[arg(long, value_enum, default_value_t = Units::M)]
    pub units: Units,
    /// Push a body during the export: BODY:FORCE:SECS@T, the force in newtons either one
    /// number (along the character's facing at T) or FX,FY,FZ in its heading frame (x
    /// forward, y up, z right), for SECS seconds from the first control step at or after T
    /// (e.g. `--push root:300:0.2@2` or `--push chest:0,0,-250:0.2@1.5`). Repeatable.
    #[arg(long = "push", value_name = "BODY:FORCE:SECS@T")]
    pub pushes: Vec<PushSpec>,
    /// Also write the simulated joint positions (m, world frame, frame by frame) as JSON,
    /// for checking the export in other tools.
    #[arg(long, value_name = "FILE")]
    pub joint_positions: Option<PathBuf>,
}

/// Length unit of a BVH export.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum Units {
    /// Metres.
    M,
    /// Centimetres.
    Cm,
}

/// What the output file's name asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Bvh,
    Clip,
}

fn format_of(out: &Path) -> Result<Format> {
    match out.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("bvh") => Ok(Format::Bvh),
        Some(e) if e.eq_ignore_ascii_case("txt") || e.eq_ignore_ascii_case("json") => {
            Ok(Format::Clip)
        }
        _ => bail!(
            "--out {}: expected a .bvh (BVH take) or a .txt/.json (DeepMimic clip) file name",
            out.display()
        ),
    }
}

/// The simulated motion, one entry per output frame.
struct Recording {
    poses: Vec<Pose>,
    /// Body centres (m) and joint origins (m) of the simulation at each frame.
    body_pos_m: Vec<Vec<glam::Vec3>>,
    joint_pos_m: Vec<Vec<glam::Vec3>>,
    /// Seconds recorded and why the export stopped.
    secs: f64,
    end: End,
}

/// Why an export ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum End {
    /// After `--secs`.
    Complete,
    /// The character fell.
    Fell,
    /// The simulation became invalid (non-finite or exploding); its last step is dropped.
    Invalid,
}

impl Recording {
    fn add(&mut self, c: &Character, state: &CharState) {
        let mut pose = Pose::rest(c);
        state.pose_into(c, &mut pose);
        self.poses.push(pose);
        self.body_pos_m.push(state.body_pos_m.clone());
        self.joint_pos_m.push(state.joint_pos_m.clone());
    }

    fn truncate(&mut self, frames: usize) {
        self.poses.truncate(frames);
        self.body_pos_m.truncate(frames);
        self.joint_pos_m.truncate(frames);
    }
}

/// Physics steps per output frame: `sim_hz / fps`, which must be a whole number.
fn physics_steps_per_frame(sim_hz: f64, control_hz: f64, fps: Option<f64>) -> Result<u64> {
    let fps = fps.unwrap_or(control_hz);
    let k = sim_hz / fps;
    anyhow::ensure!(
        fps > 0.0 && fps.is_finite() && (k - k.round()).abs() < 1e-9 && k.round() >= 1.0,
        "--fps {fps}: the frame rate must divide the run's physics rate ({sim_hz} Hz), \
         e.g. {control_hz} (the control rate) or {sim_hz}"
    );
    Ok(k.round() as u64)
}

/// Runs the policy and records the motion.
fn record(run: &mut RunPolicy, args: &Args, steps_per_frame: u64) -> Result<Recording> {
    anyhow::ensure!(
        args.secs > 0.0 && args.secs.is_finite(),
        "--secs {}: expected a positive number of seconds",
        args.secs
    );
    if let Some(p) = args.start_phase {
        anyhow::ensure!(
            (0.0..=1.0).contains(&p),
            "--start-phase {p}: expected a phase from 0 to 1"
        );
    }
    let c = run.model.character.clone();
    let pushes = crate::push_spec::resolve_all(&args.pushes, &c)?;
    let episode = sim::EpisodeConfig {
        time_limit_secs: args.secs,
        random_start: args.seed.is_some(),
        start_time_secs: args.start_phase.unwrap_or(0.0) * run.model.clip.duration_secs(),
        pose_termination_m: 0.0,
        ..run.model.episode.clone()
    };
    let model = run.model_with(episode)?;
    let seed = sim::vec_env::env_seed(args.seed.unwrap_or(0), 0);
    let mut env = ImitationEnv::new(model.clone(), seed).context("building the environment")?;
    let mut obs = vec![0.0f32; model.obs_dim()];
    let mut action = vec![0.0f32; model.act_dim()];
    env.reset(&mut obs);
    let mut rec = Recording {
        poses: Vec::new(),
        body_pos_m: Vec::new(),
        joint_pos_m: Vec::new(),
        secs: 0.0,
        end: End::Complete,
    };
    rec.add(&c, env.state());
    let mut physics_steps = 0u64;
    let mut scratch = CharState::new(&c);
    // In start order and never overlapping (resolve_all checks), so each push is given in
    // full before the next replaces it.
    let mut pending = pushes.into_iter().peekable();
    let frame_secs = steps_per_frame as f64 / model.sim.sim_hz;
    loop {
        let t = env.elapsed_secs();
        if let Some(p) = pending.next_if(|p| p.at_secs <= t + 1e-9) {
            env.push_heading(p.body, p.force_heading_n, p.secs);
        }
        run.act_rows(&obs, 1, &mut action);
        let frames_before = rec.poses.len();
        let info = env.step_observed(&action, &mut obs, &mut |world| {
            physics_steps += 1;
            if physics_steps.is_multiple_of(steps_per_frame) {
                world.read_state(&mut scratch);
                rec.add(&c, &scratch);
            }
        });
        match info.done {
            Done::Running => {}
            Done::Fail => {
                rec.end = End::Fell;
                break;
            }
            Done::Invalid => {
                // The step's frames may hold non-finite numbers: keep the motion up to it.
                rec.truncate(frames_before);
                rec.end = End::Invalid;
                break;
            }
            _ => break,
        }
    }
    // A fall ends its control step at the physics step where it happens: the frames say
    // how long the motion is.
    rec.secs = (rec.poses.len() - 1) as f64 * frame_secs;
    Ok(rec)
}

/// Largest distance (m) between the bodies of `poses` (forward kinematics) and `bodies`.
fn clip_error_m(c: &Character, poses: &[Pose], bodies: &[Vec<glam::Vec3>]) -> f32 {
    let mut k = Kinematics::new(c);
    let mut worst = 0.0f32;
    for (pose, want) in poses.iter().zip(bodies) {
        k.compute(c, pose);
        for (t, w) in k.world_from_body.iter().zip(want) {
            worst = worst.max(t.translation.distance(*w));
        }
    }
    worst
}

/// Reads the written file back and returns the largest distance (m) between its bodies and
/// the simulation's, and the frames it holds. A BVH goes through our BVH reader's own
/// kinematics (its joint transforms), not the character's.
fn read_back(
    c: &Character,
    out: &Path,
    format: Format,
    units: BvhUnits,
    rec: &Recording,
) -> Result<(f32, usize)> {
    match format {
        Format::Clip => {
            let clip = deepmimic::load_clip(out, c)?;
            Ok((
                clip_error_m(c, clip.frames(), &rec.body_pos_m),
                clip.num_frames(),
            ))
        }
        Format::Bvh => {
            let bvh = Bvh::load(out)?;
            let per_m = units.per_metre();
            let index: Vec<usize> = c
                .joints
                .iter()
                .map(|j| {
                    bvh.joint_index(&j.name)
                        .with_context(|| format!("{}: no joint '{}'", out.display(), j.name))
                })
                .collect::<Result<_>>()?;
            let mut world = Vec::new();
            let mut worst = 0.0f32;
            for (f, want) in rec.body_pos_m.iter().enumerate().take(bvh.frames.len()) {
                bvh.world_transforms(f, &mut world);
                for ((&b, body), w) in index.iter().zip(&c.bodies).zip(want) {
                    let p = world[b].transform_point(body.offset_m * per_m) / per_m;
                    worst = worst.max(p.distance(*w));
                }
            }
            Ok((worst, bvh.frames.len()))
        }
    }
}

fn write_joint_positions(path: &Path, c: &Character, fps: f64, rec: &Recording) -> Result<()> {
    let doc = serde_json::json!({
        "fps": fps,
        "units": "m",
        "frame": "world: y up, the character starting towards +x, +z its right",
        "joints": c.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>(),
        "frames": rec
            .joint_pos_m
            .iter()
            .map(|f| f.iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>())
            .collect::<Vec<_>>(),
    });
    atomic_write::write(path, serde_json::to_string(&doc)?.as_bytes())?;
    Ok(())
}

/// Largest body-position error (m) a read-back file may show: what the file's number
/// formats lose is far below it (1 µm positions, 1e-6° angles).
const READ_BACK_TOLERANCE_M: f32 = 0.001;

/// Runs `trainer export`.
pub fn run(args: &Args) -> Result<()> {
    let format = format_of(&args.out)?;
    let mut run = RunPolicy::open(&args.target)?;
    let steps_per_frame =
        physics_steps_per_frame(run.model.sim.sim_hz, run.model.sim.control_hz, args.fps)?;
    let fps = run.model.sim.sim_hz / steps_per_frame as f64;
    let rec = record(&mut run, args, steps_per_frame)?;
    let c = run.model.character.clone();
    let frame_secs = 1.0 / fps;
    let units = match args.units {
        Units::M => BvhUnits::Metres,
        Units::Cm => BvhUnits::Centimetres,
    };
    match format {
        Format::Bvh => save_bvh(&args.out, &c, &rec.poses, frame_secs, units)?,
        Format::Clip => {
            let mut dts = vec![frame_secs; rec.poses.len()];
            if let Some(d) = dts.last_mut() {
                *d = 0.0;
            }
            let clip = MotionClip::new(
                &args.out.display().to_string(),
                LoopMode::Clamp,
                rec.poses.clone(),
                dts,
                motion::clip::DEFAULT_VEL_FILTER_CUTOFF_HZ,
            )?;
            deepmimic::save_clip(&args.out, &clip, deepmimic::ClipFormat::Pretty)?;
        }
    }
    if let Some(path) = &args.joint_positions {
        write_joint_positions(path, &c, fps, &rec)?;
    }
    let (err_m, frames) = read_back(&c, &args.out, format, units, &rec)?;
    println!(
        "wrote {} ({} frames at {fps} Hz, {:.3} s{}) from {}",
        args.out.display(),
        rec.poses.len(),
        rec.secs,
        match rec.end {
            End::Complete => "",
            End::Fell => ": the character fell, the export ends there",
            End::Invalid => ": the simulation became invalid, the export ends at the step before",
        },
        run.checkpoint.display()
    );
    println!(
        "read back: {frames} frames, bodies within {:.4} mm of the simulation (largest error)",
        1000.0 * err_m
    );
    anyhow::ensure!(
        frames == rec.poses.len() && err_m <= READ_BACK_TOLERANCE_M,
        "{}: the file read back differs from the simulation ({frames} of {} frames, {:.3} mm): \
         please report this as a bug",
        args.out.display(),
        rec.poses.len(),
        1000.0 * err_m
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frame_rate_must_divide_the_physics_rate() {
        assert_eq!(physics_steps_per_frame(120.0, 30.0, None).unwrap(), 4);
        assert_eq!(
            physics_steps_per_frame(120.0, 30.0, Some(120.0)).unwrap(),
            1
        );
        assert_eq!(
            physics_steps_per_frame(1200.0, 30.0, Some(60.0)).unwrap(),
            20
        );
        for bad in [25.0, 240.0, 0.0, -30.0, f64::NAN] {
            let err = physics_steps_per_frame(120.0, 30.0, Some(bad)).unwrap_err();
            assert!(err.to_string().contains("must divide"), "{err}");
        }
    }

    #[test]
    fn the_output_name_picks_the_format() {
        assert_eq!(format_of(Path::new("a.BVH")).unwrap(), Format::Bvh);
        assert_eq!(format_of(Path::new("a.txt")).unwrap(), Format::Clip);
        assert!(format_of(Path::new("a.fbx")).is_err());
    }
}
