//! Reader and writer for DeepMimic motion JSON: `{"Loop": "wrap"|"none", "Frames": [[dt,
//! root_pos(3), root_quat(w,x,y,z), joint coordinates in joint order...], ...]}` with the
//! optional `VelFilterCutoff`, `RightJoints` and `LeftJoints` keys.

use std::fmt::Write as _;
use std::path::Path;

use glam::Vec3;
use serde::Deserialize;

use super::{quat_from_wxyz, quat_to_wxyz};
use crate::character::{Character, JointKind};
use crate::clip::{DEFAULT_VEL_FILTER_CUTOFF_HZ, LoopMode, MotionClip};
use crate::error::{Error, Result, read_text};
use crate::pose::{JointCoord, Pose};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ClipFile {
    #[serde(rename = "Loop")]
    loop_mode: String,
    #[serde(rename = "Frames")]
    frames: Vec<Vec<f64>>,
    #[serde(rename = "VelFilterCutoff", default)]
    vel_filter_cutoff: Option<f64>,
    #[serde(rename = "RightJoints", default)]
    right_joints: Option<Vec<usize>>,
    #[serde(rename = "LeftJoints", default)]
    left_joints: Option<Vec<usize>>,
    /// AMP-era cycle-sync flags (DeepMimic HEAD); kept so that a written clip keeps them.
    #[serde(rename = "CycleSyncRootPos", default)]
    cycle_sync_root_pos: Option<bool>,
    #[serde(rename = "CycleSyncRootRot", default)]
    cycle_sync_root_rot: Option<bool>,
    #[serde(rename = "CycleSyncRootHeight", default)]
    cycle_sync_root_height: Option<bool>,
}

/// Text layout of a written clip.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClipFormat {
    /// One frame per line, as DeepMimic's own files.
    Pretty,
    /// Everything on one line.
    Minified,
}

/// Reads a DeepMimic motion file for `character`.
pub fn load_clip(path: &Path, character: &Character) -> Result<MotionClip> {
    let text = read_text(path)?;
    parse_clip(&text, &path.display().to_string(), character)
}

/// Parses DeepMimic motion JSON for `character`. `source` names the input in errors.
pub fn parse_clip(text: &str, source: &str, character: &Character) -> Result<MotionClip> {
    let trimmed = text.trim_start();
    if !trimmed.is_empty() && !trimmed.starts_with('{') {
        let (line, column) = crate::error::line_col(text, text.len() - trimmed.len());
        return Err(Error::Json {
            source_name: source.to_owned(),
            line,
            column,
            msg: "expected a JSON object {\"Loop\": ..., \"Frames\": [...]}".to_owned(),
        });
    }
    let file: ClipFile = serde_json::from_str(text).map_err(|e| Error::json(source, &e))?;
    let loop_mode = match file.loop_mode.as_str() {
        "wrap" => LoopMode::Wrap,
        "none" => LoopMode::Clamp,
        "mirror" => {
            return Err(Error::invalid(
                source,
                "Loop",
                "Loop \"mirror\" (v2018) is not supported; use \"wrap\" or \"none\"",
            ));
        }
        other => {
            return Err(Error::invalid(
                source,
                "Loop",
                format!("expected \"wrap\" or \"none\", found \"{other}\""),
            ));
        }
    };
    if file.frames.is_empty() {
        return Err(Error::invalid(source, "Frames", "the clip has no frames"));
    }
    let expected = character.frame_len();
    let mut frames = Vec::with_capacity(file.frames.len());
    let mut dts = Vec::with_capacity(file.frames.len());
    for (i, values) in file.frames.iter().enumerate() {
        if values.len() != expected {
            return Err(Error::invalid(
                source,
                format!("frame {i}"),
                format!(
                    "expected {expected} numbers (1 dt + {} pose values for character '{}'), found {}",
                    expected - 1,
                    character.name,
                    values.len()
                ),
            ));
        }
        if let Some(k) = values
            .iter()
            .position(|v| !v.is_finite() || v.abs() >= f64::from(f32::MAX))
        {
            return Err(Error::invalid(
                source,
                format!("frame {i}, value {k}"),
                format!("expected a finite number, found {}", values[k]),
            ));
        }
        dts.push(values[0]);
        frames.push(pose_from_values(&values[1..], character, source, i)?);
    }
    let lists = match (file.right_joints, file.left_joints) {
        (Some(r), Some(l)) => {
            if r.len() != l.len() || r.iter().chain(&l).any(|&j| j >= character.num_joints()) {
                return Err(Error::invalid(
                    source,
                    "RightJoints/LeftJoints",
                    format!(
                        "expected two lists of equal length with joint indices below {}",
                        character.num_joints()
                    ),
                ));
            }
            Some((r, l))
        }
        (None, None) => None,
        _ => {
            return Err(Error::invalid(
                source,
                "RightJoints/LeftJoints",
                "give both lists or neither",
            ));
        }
    };
    Ok(MotionClip::new(
        source,
        loop_mode,
        frames,
        dts,
        file.vel_filter_cutoff
            .unwrap_or(DEFAULT_VEL_FILTER_CUTOFF_HZ),
    )?
    .with_joint_lists(lists)
    .with_cycle_sync([
        file.cycle_sync_root_pos,
        file.cycle_sync_root_rot,
        file.cycle_sync_root_height,
    ]))
}

fn pose_from_values(v: &[f64], character: &Character, source: &str, frame: usize) -> Result<Pose> {
    let f = |k: usize| v[k] as f32;
    let quat = |k: usize, what: &str| {
        let q = quat_from_wxyz(f(k), f(k + 1), f(k + 2), f(k + 3));
        if q.length_squared() < 1e-12 {
            return Err(Error::invalid(
                source,
                format!("frame {frame}, values {}..{} ({what})", k + 1, k + 5),
                "quaternion cannot be normalised (its norm is zero)",
            ));
        }
        Ok(q)
    };
    let mut pose = Pose {
        root_pos_m: Vec3::new(f(0), f(1), f(2)),
        root_rot: quat(3, "root rotation")?,
        joints: Vec::with_capacity(character.num_joints()),
    };
    let mut k = 7;
    for j in &character.joints {
        let c = match j.kind {
            JointKind::Free | JointKind::Fixed => JointCoord::None,
            JointKind::Spherical => {
                let q = quat(k, &j.name)?;
                k += 4;
                JointCoord::Rotation(q)
            }
            JointKind::Revolute => {
                let a = f(k);
                k += 1;
                JointCoord::Angle(a)
            }
        };
        pose.joints.push(c);
    }
    Ok(pose)
}

/// Appends the DeepMimic pose values (without dt) of `pose` to `out`.
pub(crate) fn pose_values(pose: &Pose, out: &mut Vec<f32>) {
    out.extend_from_slice(&pose.root_pos_m.to_array());
    out.extend_from_slice(&quat_to_wxyz(pose.root_rot));
    for c in &pose.joints {
        match *c {
            JointCoord::None => {}
            JointCoord::Rotation(q) => out.extend_from_slice(&quat_to_wxyz(q)),
            JointCoord::Angle(a) => out.push(a),
        }
    }
}

/// The clip as DeepMimic motion JSON. Numbers are written in their shortest exact form, so
/// reading the text back gives an identical clip.
pub fn clip_to_json_string(clip: &MotionClip, format: ClipFormat) -> String {
    let nl = if format == ClipFormat::Pretty {
        "\n"
    } else {
        ""
    };
    let sp = if format == ClipFormat::Pretty {
        " "
    } else {
        ""
    };
    let mut s = String::new();
    let _ = write!(
        s,
        "{{{nl}\"Loop\":{sp}\"{}\",{nl}",
        clip.loop_mode().as_str()
    );
    if clip.vel_filter_cutoff_hz() != DEFAULT_VEL_FILTER_CUTOFF_HZ {
        let _ = write!(
            s,
            "\"VelFilterCutoff\":{sp}{},{nl}",
            clip.vel_filter_cutoff_hz()
        );
    }
    for (key, value) in [
        "CycleSyncRootPos",
        "CycleSyncRootRot",
        "CycleSyncRootHeight",
    ]
    .iter()
    .zip(clip.cycle_sync())
    {
        if let Some(v) = value {
            let _ = write!(s, "\"{key}\":{sp}{v},{nl}");
        }
    }
    if let Some((r, l)) = clip.joint_lists() {
        let list = |v: &[usize]| {
            v.iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(&format!(",{sp}"))
        };
        let _ = write!(
            s,
            "\"RightJoints\":{sp}[{}],{nl}\"LeftJoints\":{sp}[{}],{nl}",
            list(r),
            list(l)
        );
    }
    let _ = write!(s, "\"Frames\":{nl}[{nl}");
    let mut values = Vec::new();
    let n = clip.num_frames();
    for (i, (pose, dt)) in clip.frames().iter().zip(clip.frame_dt_secs()).enumerate() {
        values.clear();
        pose_values(pose, &mut values);
        let _ = write!(s, "[{dt}");
        for v in &values {
            let _ = write!(s, ",{sp}{v}");
        }
        s.push(']');
        if i + 1 < n {
            s.push(',');
        }
        s.push_str(nl);
    }
    let _ = write!(s, "]{nl}}}{nl}");
    s
}

/// Writes a clip to `path` atomically.
pub fn save_clip(path: &Path, clip: &MotionClip, format: ClipFormat) -> Result<()> {
    Ok(atomic_write::write(
        path,
        clip_to_json_string(clip, format).as_bytes(),
    )?)
}
