//! BVH (Biovision hierarchy) parser: HIERARCHY with ROOT/JOINT/End Site, OFFSET and CHANNELS in
//! any order (3 rotation channels, or 3 position + 3 rotation channels), and the MOTION block.
//!
//! Rotation channels are applied in the order they are listed: `Zrotation Yrotation Xrotation`
//! means `R = Rz · Ry · Rx` (angles in degrees in the file, radians here). A joint's local
//! transform is `translate(offset + position channels) · R`. Lengths stay in the file's units
//! and axes; [`crate::mocap::retarget`] converts them.

use std::path::Path;

use glam::{Quat, Vec3};

use crate::error::{Error, Result, read_text};
use crate::math::Transform;

/// One channel of a BVH joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// Translation along x.
    Xposition,
    /// Translation along y.
    Yposition,
    /// Translation along z.
    Zposition,
    /// Rotation about x (degrees in the file).
    Xrotation,
    /// Rotation about y.
    Yrotation,
    /// Rotation about z.
    Zrotation,
}

impl Channel {
    fn parse(s: &str) -> Option<Self> {
        Some(match s.to_ascii_lowercase().as_str() {
            "xposition" => Self::Xposition,
            "yposition" => Self::Yposition,
            "zposition" => Self::Zposition,
            "xrotation" => Self::Xrotation,
            "yrotation" => Self::Yrotation,
            "zrotation" => Self::Zrotation,
            _ => return None,
        })
    }

    fn is_rotation(self) -> bool {
        matches!(self, Self::Xrotation | Self::Yrotation | Self::Zrotation)
    }
}

/// A joint of the BVH hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct BvhJoint {
    /// Name (unique in the file).
    pub name: String,
    /// Parent joint index; `None` for the root.
    pub parent: Option<usize>,
    /// Offset from the parent joint, in file units.
    pub offset: Vec3,
    /// Channels in file order.
    pub channels: Vec<Channel>,
    /// Index of this joint's first channel in a frame.
    pub first_channel: usize,
    /// Offset of the End Site below this joint, if it has one.
    pub end_site: Option<Vec3>,
}

/// A parsed BVH file.
#[derive(Clone, Debug, PartialEq)]
pub struct Bvh {
    /// Joints in file order (parents before children).
    pub joints: Vec<BvhJoint>,
    /// Seconds per frame.
    pub frame_time_secs: f64,
    /// Channel values per frame (file units and degrees), `num_channels` each.
    pub frames: Vec<Vec<f32>>,
}

struct Lines<'a> {
    source: &'a str,
    lines: Vec<(usize, Vec<&'a str>)>,
    pos: usize,
}

impl<'a> Lines<'a> {
    fn new(text: &'a str, source: &'a str) -> Self {
        let mut lines = Vec::new();
        for (i, l) in text.lines().enumerate() {
            let mut tokens: Vec<&str> = l.split_whitespace().collect();
            // `ROOT Hips {` and `End Site {`: some exporters open the brace on the same line.
            let brace = tokens.len() > 1 && tokens.last() == Some(&"{");
            if brace {
                tokens.pop();
            }
            if !tokens.is_empty() {
                lines.push((i + 1, tokens));
            }
            if brace {
                lines.push((i + 1, vec!["{"]));
            }
        }
        Self {
            source,
            lines,
            pos: 0,
        }
    }

    fn err(&self, line: usize, msg: impl Into<String>) -> Error {
        Error::Bvh {
            source_name: self.source.to_owned(),
            line,
            msg: msg.into(),
        }
    }

    fn last_line(&self) -> usize {
        self.lines.last().map_or(1, |(n, _)| *n)
    }

    fn next(&mut self, expected: &str) -> Result<(usize, Vec<&'a str>)> {
        let item = self.lines.get(self.pos).cloned().ok_or_else(|| {
            self.err(
                self.last_line(),
                format!("unexpected end of file; expected {expected}"),
            )
        })?;
        self.pos += 1;
        Ok(item)
    }

    fn peek(&self) -> Option<&(usize, Vec<&'a str>)> {
        self.lines.get(self.pos)
    }
}

fn parse_f32(lines: &Lines<'_>, line: usize, tok: &str, what: &str) -> Result<f32> {
    tok.parse::<f32>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| lines.err(line, format!("expected a number for {what}, found '{tok}'")))
}

fn parse_offset(lines: &mut Lines<'_>) -> Result<Vec3> {
    let (n, t) = lines.next("OFFSET x y z")?;
    if !t[0].eq_ignore_ascii_case("OFFSET") {
        return Err(lines.err(n, format!("expected OFFSET x y z, found '{}'", t.join(" "))));
    }
    if t.len() != 4 {
        return Err(lines.err(n, format!("OFFSET takes 3 numbers, found {}", t.len() - 1)));
    }
    Ok(Vec3::new(
        parse_f32(lines, n, t[1], "OFFSET x")?,
        parse_f32(lines, n, t[2], "OFFSET y")?,
        parse_f32(lines, n, t[3], "OFFSET z")?,
    ))
}

fn expect_open(lines: &mut Lines<'_>, after: &str) -> Result<()> {
    let (n, t) = lines.next("{")?;
    if t != ["{"] {
        return Err(lines.err(
            n,
            format!("expected '{{' after {after}, found '{}'", t.join(" ")),
        ));
    }
    Ok(())
}

fn parse_channels(lines: &mut Lines<'_>, joint: &str) -> Result<Vec<Channel>> {
    let (n, t) = lines.next("CHANNELS")?;
    if !t[0].eq_ignore_ascii_case("CHANNELS") {
        return Err(lines.err(
            n,
            format!(
                "expected CHANNELS for joint '{joint}', found '{}'",
                t.join(" ")
            ),
        ));
    }
    let count: usize = t
        .get(1)
        .and_then(|c| c.parse().ok())
        .ok_or_else(|| lines.err(n, "expected CHANNELS <count> <names...>"))?;
    if t.len() - 2 != count {
        return Err(lines.err(
            n,
            format!("CHANNELS says {count} but lists {} names", t.len() - 2),
        ));
    }
    let mut channels = Vec::with_capacity(count);
    for name in &t[2..] {
        let c = Channel::parse(name).ok_or_else(|| {
            lines.err(
                n,
                format!("unknown channel '{name}'; expected X/Y/Z position or rotation"),
            )
        })?;
        if channels.contains(&c) {
            return Err(lines.err(n, format!("channel '{name}' is listed twice")));
        }
        channels.push(c);
    }
    let rotations = channels.iter().filter(|c| c.is_rotation()).count();
    let ok = match count {
        3 => rotations == 3,
        6 => rotations == 3,
        _ => false,
    };
    if !ok {
        return Err(lines.err(n, format!("joint '{joint}': expected 3 rotation channels, or 3 position and 3 rotation channels; found {count} channels")));
    }
    Ok(channels)
}

/// The HIERARCHY block: the joints in file order and the number of channels per frame.
fn parse_hierarchy(lines: &mut Lines<'_>) -> Result<(Vec<BvhJoint>, usize)> {
    let (n, t) = lines.next("HIERARCHY")?;
    if !t[0].eq_ignore_ascii_case("HIERARCHY") {
        return Err(lines.err(n, format!("expected HIERARCHY, found '{}'", t.join(" "))));
    }
    let (n, t) = lines.next("ROOT <name>")?;
    if !t[0].eq_ignore_ascii_case("ROOT") || t.len() < 2 {
        return Err(lines.err(n, format!("expected ROOT <name>, found '{}'", t.join(" "))));
    }
    let mut joints: Vec<BvhJoint> = Vec::new();
    let mut num_channels = 0;
    // Stack of open joints (index) whose '}' is still to come.
    let mut pending = vec![(t[1..].join(" "), None::<usize>, n)];
    let mut stack: Vec<usize> = Vec::new();
    loop {
        if let Some((name, parent, line)) = pending.pop() {
            if joints.iter().any(|j| j.name == name) {
                return Err(lines.err(line, format!("duplicate joint name '{name}'")));
            }
            expect_open(lines, &format!("joint '{name}'"))?;
            let offset = parse_offset(lines)?;
            let channels = parse_channels(lines, &name)?;
            let first_channel = num_channels;
            num_channels += channels.len();
            joints.push(BvhJoint {
                name,
                parent,
                offset,
                channels,
                first_channel,
                end_site: None,
            });
            stack.push(joints.len() - 1);
        }
        let Some(&current) = stack.last() else { break };
        let (n, t) = lines.next("JOINT, End Site or '}'")?;
        match t[0] {
            "}" if t.len() == 1 => {
                stack.pop();
                if stack.is_empty() {
                    break;
                }
            }
            kw if kw.eq_ignore_ascii_case("JOINT") && t.len() >= 2 => {
                pending.push((t[1..].join(" "), Some(current), n));
            }
            kw if kw.eq_ignore_ascii_case("End")
                && t.get(1).is_some_and(|s| s.eq_ignore_ascii_case("Site")) =>
            {
                parse_end_site(lines, &mut joints[current], n)?;
            }
            _ => {
                return Err(lines.err(
                    n,
                    format!(
                        "expected JOINT, End Site or '}}' inside joint '{}', found '{}'",
                        joints[current].name,
                        t.join(" ")
                    ),
                ));
            }
        }
    }
    Ok((joints, num_channels))
}

/// An End Site's block (after its `End Site` line, `n`) for `joint`.
fn parse_end_site(lines: &mut Lines<'_>, joint: &mut BvhJoint, n: usize) -> Result<()> {
    expect_open(lines, "End Site")?;
    let offset = parse_offset(lines)?;
    let (n2, t2) = lines.next("'}' closing End Site")?;
    if t2 != ["}"] {
        return Err(lines.err(
            n2,
            format!("expected '}}' closing End Site, found '{}'", t2.join(" ")),
        ));
    }
    if joint.end_site.is_some() {
        return Err(lines.err(n, format!("joint '{}' has two End Sites", joint.name)));
    }
    joint.end_site = Some(offset);
    Ok(())
}

/// `MOTION`, `Frames: <count>` and `Frame Time: <seconds>`.
fn parse_motion_header(lines: &mut Lines<'_>) -> Result<(usize, f64)> {
    let (n, t) = lines.next("MOTION")?;
    if !t[0].eq_ignore_ascii_case("MOTION") {
        return Err(lines.err(
            n,
            format!(
                "expected MOTION after the hierarchy, found '{}'",
                t.join(" ")
            ),
        ));
    }
    let (n, t) = lines.next("Frames: <count>")?;
    let num_frames: usize = match t.as_slice() {
        [kw, v] if kw.eq_ignore_ascii_case("Frames:") => v
            .parse()
            .map_err(|_| lines.err(n, format!("expected a frame count, found '{v}'")))?,
        _ => {
            return Err(lines.err(
                n,
                format!("expected 'Frames: <count>', found '{}'", t.join(" ")),
            ));
        }
    };
    let (n, t) = lines.next("Frame Time: <seconds>")?;
    let frame_time_secs: f64 = match t.as_slice() {
        [a, b, v] if a.eq_ignore_ascii_case("Frame") && b.eq_ignore_ascii_case("Time:") => v
            .parse()
            .ok()
            .filter(|x: &f64| x.is_finite() && *x > 0.0)
            .ok_or_else(|| {
                lines.err(
                    n,
                    format!("expected a positive frame time (s), found '{v}'"),
                )
            })?,
        _ => {
            return Err(lines.err(
                n,
                format!("expected 'Frame Time: <seconds>', found '{}'", t.join(" ")),
            ));
        }
    };
    if num_frames == 0 {
        return Err(lines.err(n, "the file has no frames (Frames: 0)"));
    }
    Ok((num_frames, frame_time_secs))
}

/// The frame lines: exactly `num_frames` of `num_channels` numbers each.
fn parse_frames(
    lines: &mut Lines<'_>,
    num_frames: usize,
    num_channels: usize,
) -> Result<Vec<Vec<f32>>> {
    // Room for the frame lines the file has, not for what its header claims: a header of
    // 'Frames: 1000000000' asked for 24 GB here before a line was read (found by the
    // fuzzer, tests/corpus/bvh/frames_claim_a_billion.bvh).
    let mut frames = Vec::with_capacity(num_frames.min(lines.lines.len() - lines.pos));
    while let Some((n, t)) = lines.peek().cloned() {
        lines.pos += 1;
        if frames.len() == num_frames {
            return Err(lines.err(n, format!("more frame lines than 'Frames: {num_frames}'")));
        }
        if t.len() != num_channels {
            return Err(lines.err(
                n,
                format!(
                    "expected {num_channels} numbers in a frame (one per channel), found {}",
                    t.len()
                ),
            ));
        }
        let mut values = Vec::with_capacity(num_channels);
        for tok in &t {
            values.push(parse_f32(lines, n, tok, "a channel value")?);
        }
        frames.push(values);
    }
    if frames.len() != num_frames {
        return Err(lines.err(
            lines.last_line(),
            format!(
                "'Frames: {num_frames}' but the file has {} frame lines",
                frames.len()
            ),
        ));
    }
    Ok(frames)
}

impl Bvh {
    /// Reads a BVH file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = read_text(path)?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Parses BVH text. `source` names the input in errors.
    pub fn parse(text: &str, source: &str) -> Result<Self> {
        let mut lines = Lines::new(text, source);
        let (joints, num_channels) = parse_hierarchy(&mut lines)?;
        let (num_frames, frame_time_secs) = parse_motion_header(&mut lines)?;
        let frames = parse_frames(&mut lines, num_frames, num_channels)?;
        Ok(Self {
            joints,
            frame_time_secs,
            frames,
        })
    }

    /// Channels per frame.
    pub fn num_channels(&self) -> usize {
        self.joints.iter().map(|j| j.channels.len()).sum()
    }

    /// Index of the joint with this name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Duration of the take (s): (frames − 1) · frame time.
    pub fn duration_secs(&self) -> f64 {
        self.frame_time_secs * self.frames.len().saturating_sub(1) as f64
    }

    /// Local transform of `joint` in `frame` (file units; rotation from the channels).
    pub fn local_transform(&self, frame: usize, joint: usize) -> Transform {
        let j = &self.joints[joint];
        let values = &self.frames[frame][j.first_channel..j.first_channel + j.channels.len()];
        let mut translation = j.offset;
        let mut rotation = Quat::IDENTITY;
        for (c, &v) in j.channels.iter().zip(values) {
            match c {
                Channel::Xposition => translation.x += v,
                Channel::Yposition => translation.y += v,
                Channel::Zposition => translation.z += v,
                Channel::Xrotation => rotation *= Quat::from_rotation_x(v.to_radians()),
                Channel::Yrotation => rotation *= Quat::from_rotation_y(v.to_radians()),
                Channel::Zrotation => rotation *= Quat::from_rotation_z(v.to_radians()),
            }
        }
        Transform::new(translation, rotation)
    }

    /// World transform of every joint in `frame` (file units and axes), written into `out`.
    pub fn world_transforms(&self, frame: usize, out: &mut Vec<Transform>) {
        out.clear();
        for (i, j) in self.joints.iter().enumerate() {
            let local = self.local_transform(frame, i);
            let world = match j.parent {
                None => local,
                Some(p) => out[p].mul(&local),
            };
            out.push(world);
        }
    }

    /// World positions of every joint in the rest pose (all channels zero, root at its offset).
    pub fn rest_positions(&self) -> Vec<Vec3> {
        let mut out: Vec<Vec3> = Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            let p = j.parent.map_or(Vec3::ZERO, |p| out[p]) + j.offset;
            out.push(p);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: &str = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n JOINT Knee\n {\n  OFFSET 0 -10 0\n  CHANNELS 3 Xrotation Yrotation Zrotation\n  End Site\n  {\n   OFFSET 0 -10 0\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.5\n1 2 3 90 0 0 0 0 0\n0 0 0 0 0 0 90 0 0\n";

    #[test]
    fn parses_channels_and_offsets() {
        let bvh = Bvh::parse(TINY, "tiny").unwrap();
        assert_eq!(bvh.joints.len(), 2);
        assert_eq!(bvh.num_channels(), 9);
        assert_eq!(bvh.joints[1].first_channel, 6);
        assert_eq!(bvh.joints[1].end_site, Some(Vec3::new(0.0, -10.0, 0.0)));
        assert_eq!(bvh.frames.len(), 2);
        assert!((bvh.duration_secs() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn rotation_order_follows_the_file() {
        let bvh = Bvh::parse(TINY, "tiny").unwrap();
        // Frame 0: root at (1,2,3) rotated +90° about z; the knee offset (0,−10,0) becomes
        // Rz(90°)·(0,−10,0) = (10, 0, 0), so the knee sits at (11, 2, 3).
        let mut w = Vec::new();
        bvh.world_transforms(0, &mut w);
        assert!((w[1].translation - Vec3::new(11.0, 2.0, 3.0)).length() < 1e-4);
        // Frame 1: the knee turns +90° about x, which maps its End Site (0,−10,0) to (0,0,−10).
        bvh.world_transforms(1, &mut w);
        let tip = w[1].transform_point(Vec3::new(0.0, -10.0, 0.0));
        assert!((tip - Vec3::new(0.0, -10.0, -10.0)).length() < 1e-4);
    }

    #[test]
    fn braces_may_open_on_the_joint_line() {
        let same_line = TINY
            .replace("ROOT Hips\n{", "ROOT Hips {")
            .replace("End Site\n  {", "End Site {");
        assert_eq!(
            Bvh::parse(&same_line, "tiny").unwrap(),
            Bvh::parse(TINY, "tiny").unwrap()
        );
    }

    #[test]
    fn errors_carry_line_numbers() {
        let bad = TINY.replace("OFFSET 0 -10 0\n  CHANNELS", "OFFSET 0 -10\n  CHANNELS");
        let err = Bvh::parse(&bad, "tiny").unwrap_err().to_string();
        assert!(err.starts_with("tiny:8:"), "{err}");
        let bad = TINY.replace("0 0 0 0 0 0 90 0 0\n", "0 0 0 0 0 0 90 0\n");
        let err = Bvh::parse(&bad, "tiny").unwrap_err().to_string();
        assert!(
            err.starts_with("tiny:20:") && err.contains("expected 9 numbers"),
            "{err}"
        );
    }
}
