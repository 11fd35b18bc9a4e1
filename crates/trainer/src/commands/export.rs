//! `trainer export RUN|CHECKPOINT --out FILE.bvh|FILE.txt`: plays a policy deterministically
//! in its run's own environment and writes the simulated character's motion as a BVH take
//! (layout: `motion::mocap::bvh_write`) or a DeepMimic clip, then reads the file back and checks it
//! against the simulation. `--onnx FILE` writes the policy itself as an ONNX model
//! (`policy::onnx`), with or without `--out`.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result, bail};
use motion::mocap::bvh::Bvh;
use motion::mocap::bvh_write::{BvhUnits, save_bvh};
use motion::{Character, LoopMode, MotionClip, deepmimic};
use playback::record::{End, RecordSpec, Recording, clip_error_m, physics_steps_per_frame};
use playback::{PushSpec, TrainedRun};

/// Arguments of `trainer export`.
#[derive(clap::Args)]
pub struct Args {
    /// A run folder (its latest checkpoint) or a checkpoint file inside a run folder.
    pub target: PathBuf,
    /// Output file: `.bvh` for a BVH take, `.txt` or `.json` for a DeepMimic clip.
    #[arg(long, value_name = "FILE", required_unless_present = "onnx")]
    pub out: Option<PathBuf>,
    /// Write the policy as an ONNX model (opset 17): input `observation`, raw float32
    /// [batch, obs_dim]; output `action`, the physical mean action [batch, act_dim], the
    /// observation normaliser and the action scaling folded in (docs/USAGE.md, "ONNX").
    #[arg(long, value_name = "FILE")]
    pub onnx: Option<PathBuf>,
    /// With --onnx: the critic's value as a second output, `value` [batch, 1].
    #[arg(long, requires = "onnx")]
    pub critic: bool,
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
    if let Some(path) = &args.onnx {
        write_onnx(&args.target, path, args.critic)?;
    }
    let Some(out) = &args.out else {
        return Ok(());
    };
    let format = format_of(out)?;
    let mut run = TrainedRun::open(&args.target)?;
    let steps_per_frame =
        physics_steps_per_frame(run.model.sim.sim_hz, run.model.sim.control_hz, args.fps)?;
    let fps = run.model.sim.sim_hz / steps_per_frame as f64;
    let rec = playback::record::record(
        &mut run,
        &RecordSpec {
            secs: args.secs,
            start_phase: args.start_phase.unwrap_or(0.0),
            seed: args.seed,
            steps_per_frame,
            pushes: args.pushes.clone(),
        },
    )?;
    let c = run.model.character.clone();
    let frame_secs = 1.0 / fps;
    let units = match args.units {
        Units::M => BvhUnits::Metres,
        Units::Cm => BvhUnits::Centimetres,
    };
    match format {
        Format::Bvh => save_bvh(out, &c, &rec.poses, frame_secs, units)?,
        Format::Clip => {
            let mut dts = vec![frame_secs; rec.poses.len()];
            if let Some(d) = dts.last_mut() {
                *d = 0.0;
            }
            let clip = MotionClip::new(
                &out.display().to_string(),
                LoopMode::Clamp,
                rec.poses.clone(),
                dts,
                motion::clip::DEFAULT_VEL_FILTER_CUTOFF_HZ,
            )?;
            deepmimic::save_clip(out, &clip, deepmimic::ClipFormat::Pretty)?;
        }
    }
    if let Some(path) = &args.joint_positions {
        write_joint_positions(path, &c, fps, &rec)?;
    }
    let (err_m, frames) = read_back(&c, out, format, units, &rec)?;
    println!(
        "wrote {} ({} frames at {fps} Hz, {:.3} s{}) from {}",
        out.display(),
        rec.poses.len(),
        rec.secs,
        match rec.end {
            End::Complete => "",
            End::Fell => ": the character fell, the export ends there",
            End::Invalid => ": the simulation became invalid, the export ends at the step before",
        },
        run.checkpoint().display()
    );
    println!(
        "read back: {frames} frames, bodies within {:.4} mm of the simulation (largest error)",
        1000.0 * err_m
    );
    anyhow::ensure!(
        frames == rec.poses.len() && err_m <= READ_BACK_TOLERANCE_M,
        "{}: the file read back differs from the simulation ({frames} of {} frames, {:.3} mm): \
         please report this as a bug",
        out.display(),
        rec.poses.len(),
        1000.0 * err_m
    );
    Ok(())
}

/// Writes the checkpoint of `target` (a run folder or a checkpoint in one) as an ONNX model.
fn write_onnx(target: &Path, path: &Path, critic: bool) -> Result<()> {
    let found = playback::RunTarget::locate(target)?;
    let checkpoint = policy::Checkpoint::load(&found.checkpoint)?;
    let doc = format!(
        "deepmimic-rs policy from {} ({} samples): observation [batch, {}] raw -> action [batch, {}] physical mean{}",
        found.checkpoint.display(),
        checkpoint.samples,
        checkpoint.obs_dim(),
        checkpoint.act_dim(),
        if critic { "; value [batch, 1]" } else { "" }
    );
    let model = policy::onnx::model(&checkpoint, critic, &doc);
    atomic_write::write(path, &policy::onnx::to_bytes(&model))
        .with_context(|| format!("writing {}", path.display()))?;
    println!(
        "wrote {} (ONNX opset {}: {} [batch, {}] -> {} [batch, {}]{}) from {}",
        path.display(),
        policy::onnx::OPSET,
        policy::onnx::INPUT,
        checkpoint.obs_dim(),
        policy::onnx::ACTION,
        checkpoint.act_dim(),
        if critic { ", value [batch, 1]" } else { "" },
        found.checkpoint.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_output_name_picks_the_format() {
        assert_eq!(format_of(Path::new("a.BVH")).unwrap(), Format::Bvh);
        assert_eq!(format_of(Path::new("a.txt")).unwrap(), Format::Clip);
        assert!(format_of(Path::new("a.fbx")).is_err());
    }
}
