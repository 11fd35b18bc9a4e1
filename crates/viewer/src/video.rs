//! Headless videos: the character (one row per compared run, stepped in lockstep) rendered at
//! a fixed frame rate into an MP4 (H.264 through the `ffmpeg` program, which
//! scripts/setup-viewer.sh installs) or an animated GIF (pure Rust, for READMEs). Neither
//! appears under its name before it is complete: ffmpeg writes a temporary file beside it
//! that is renamed at the end, the GIF is encoded in memory and written atomically.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use image::RgbaImage;

use crate::camera::OrbitCamera;
use crate::error::{Error, Result};
use crate::figure::{FigureSpec, snapshot};
use crate::gpu::headless::OffscreenUi;
use crate::stage::Stage;

/// The fastest frame rate a GIF plays at: 2 hundredths of a second per frame.
pub const MAX_GIF_FPS: f64 = 50.0;

/// The container a video is written in, from its file name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VideoFormat {
    /// H.264 in MP4, through ffmpeg.
    Mp4,
    /// Animated GIF (256 colours per frame), pure Rust.
    Gif,
}

impl VideoFormat {
    /// `.mp4` or `.gif` (any case).
    pub fn of(path: &Path) -> Result<Self> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("mp4") => Ok(Self::Mp4),
            Some("gif") => Ok(Self::Gif),
            _ => Err(Error::Path {
                path: path.to_owned(),
                msg: "--video: expected a .mp4 or .gif file name".into(),
            }),
        }
    }
}

/// What to render into a video.
#[derive(Clone, Debug, PartialEq)]
pub struct VideoSpec {
    /// Camera, size, ghost, start phase and value inset (its times are not used).
    pub figure: FigureSpec,
    /// Length (s of simulated time).
    pub secs: f64,
    /// Frames per second.
    pub fps: f64,
}

impl VideoSpec {
    /// The number of frames: one at t = 0 and one every 1/fps up to `secs`.
    pub fn frames(&self) -> usize {
        (self.secs * self.fps + 1e-9).floor() as usize + 1
    }
}

/// A byte buffer shared with the GIF encoder, which only gives its writer back by dropping.
#[derive(Clone, Default)]
struct SharedBytes(std::rc::Rc<std::cell::RefCell<Vec<u8>>>);

impl std::io::Write for SharedBytes {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.borrow_mut().extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

enum Sink {
    /// ffmpeg writes the temporary file; the rename follows its success.
    Ffmpeg { child: Child, tmp: PathBuf },
    /// The GIF is encoded in memory and written atomically at the end.
    Gif {
        encoder: image::codecs::gif::GifEncoder<SharedBytes>,
        bytes: SharedBytes,
    },
}

fn write_err(path: &Path, msg: impl std::fmt::Display) -> Error {
    Error::Write {
        path: path.to_owned(),
        msg: msg.to_string(),
    }
}

/// The temporary file ffmpeg writes before the rename.
fn temp_path(out: &Path, format: VideoFormat) -> PathBuf {
    let name = out
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let ext = match format {
        VideoFormat::Mp4 => "mp4",
        VideoFormat::Gif => "gif",
    };
    out.with_file_name(format!(".{name}.partial.{ext}"))
}

impl Sink {
    fn open(out: &Path, format: VideoFormat, size: [u32; 2], fps: f64) -> Result<Self> {
        match format {
            VideoFormat::Mp4 => {
                let found = Command::new("ffmpeg")
                    .arg("-version")
                    .stdout(Stdio::null())
                    .stderr(Stdio::null())
                    .status();
                if !found.is_ok_and(|s| s.success()) {
                    return Err(write_err(
                        out,
                        "writing an MP4 needs the ffmpeg program, which is not on PATH: run \
                         scripts/setup-viewer.sh (or install ffmpeg), or write a .gif",
                    ));
                }
                let tmp = temp_path(out, format);
                let child = Command::new("ffmpeg")
                    .args([
                        "-y",
                        "-loglevel",
                        "error",
                        "-f",
                        "rawvideo",
                        "-pix_fmt",
                        "rgba",
                        "-s",
                    ])
                    .arg(format!("{}x{}", size[0], size[1]))
                    .arg("-r")
                    .arg(format!("{fps}"))
                    .args([
                        "-i",
                        "-",
                        "-vf",
                        "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                        "-c:v",
                        "libx264",
                    ])
                    .args([
                        "-pix_fmt",
                        "yuv420p",
                        "-movflags",
                        "+faststart",
                        "-f",
                        "mp4",
                    ])
                    .arg(&tmp)
                    .stdin(Stdio::piped())
                    .stdout(Stdio::null())
                    .stderr(Stdio::piped())
                    .spawn()
                    .map_err(|e| write_err(out, format!("starting ffmpeg: {e}")))?;
                Ok(Self::Ffmpeg { child, tmp })
            }
            VideoFormat::Gif => {
                let bytes = SharedBytes::default();
                // Speed 10 of 1-30: NeuQuant's quality/speed middle ground.
                let mut encoder = image::codecs::gif::GifEncoder::new_with_speed(bytes.clone(), 10);
                encoder
                    .set_repeat(image::codecs::gif::Repeat::Infinite)
                    .map_err(|e| write_err(out, e))?;
                Ok(Self::Gif { encoder, bytes })
            }
        }
    }

    fn push(&mut self, img: &RgbaImage, fps: f64) -> Result<()> {
        match self {
            Self::Ffmpeg { child, tmp } => {
                let stdin = child
                    .stdin
                    .as_mut()
                    .ok_or_else(|| write_err(tmp, "ffmpeg has no input pipe"))?;
                stdin
                    .write_all(img.as_raw())
                    .map_err(|e| write_err(tmp, format!("ffmpeg stopped reading: {e}")))
            }
            Self::Gif { encoder, .. } => {
                // GIF delays are whole hundredths of a second: 30 fps plays at 33.3.
                let delay = image::Delay::from_numer_denom_ms(1000, fps.round().max(1.0) as u32);
                encoder
                    .encode_frame(image::Frame::from_parts(img.clone(), 0, 0, delay))
                    .map_err(|e| Error::Write {
                        path: PathBuf::from("(GIF frame)"),
                        msg: e.to_string(),
                    })
            }
        }
    }

    /// Completes the file: ffmpeg's output renamed into place, or the GIF written.
    fn finish(self, out: &Path) -> Result<()> {
        match self {
            Self::Ffmpeg { mut child, tmp } => {
                drop(child.stdin.take());
                let output = child.wait_with_output().map_err(|e| write_err(out, e))?;
                if !output.status.success() {
                    let _ = std::fs::remove_file(&tmp);
                    return Err(write_err(
                        out,
                        format!(
                            "ffmpeg failed: {}",
                            String::from_utf8_lossy(&output.stderr).trim()
                        ),
                    ));
                }
                std::fs::rename(&tmp, out).map_err(|e| write_err(out, e))
            }
            Self::Gif { encoder, bytes } => {
                // Dropping the encoder writes the GIF trailer.
                drop(encoder);
                let data = bytes.0.borrow();
                atomic_write::write(out, &data).map_err(|e| write_err(out, e.source))
            }
        }
    }

    /// Gives up after a failed frame: stops ffmpeg (whose own words say more than a broken
    /// pipe) and removes its temporary file.
    fn abort(self, out: &Path, err: Error) -> Error {
        match self {
            Self::Ffmpeg { mut child, tmp } => {
                drop(child.stdin.take());
                let said = child
                    .wait_with_output()
                    .map(|o| String::from_utf8_lossy(&o.stderr).trim().to_owned())
                    .unwrap_or_default();
                let _ = std::fs::remove_file(&tmp);
                if said.is_empty() {
                    err
                } else {
                    write_err(out, format!("ffmpeg failed: {said}"))
                }
            }
            Self::Gif { .. } => err,
        }
    }
}

/// Renders `stages` (one row each, stepped together from the spec's start phase) into the
/// video `out`, calling `progress(frame, frames)` after each frame.
pub fn render_video(
    ui: &mut OffscreenUi,
    stages: &mut [Stage],
    spec: &VideoSpec,
    out: &Path,
    mut progress: impl FnMut(usize, usize),
) -> Result<()> {
    let format = VideoFormat::of(out)?;
    if !(spec.secs > 0.0 && spec.secs.is_finite() && spec.fps > 0.0 && spec.fps <= 240.0) {
        return Err(write_err(
            out,
            "--video-secs must be positive and --video-fps from above 0 to 240",
        ));
    }
    if format == VideoFormat::Gif && spec.fps > MAX_GIF_FPS {
        return Err(write_err(
            out,
            format!(
                "--video-fps {}: a GIF's frame delays are whole hundredths of a second and \
                 browsers slow delays under 2 to 10, so a GIF plays at most {MAX_GIF_FPS} fps \
                 (write an .mp4 for more)",
                spec.fps
            ),
        ));
    }
    let [w, h] = spec.figure.size_px;
    let rows = stages.len().max(1) as u32;
    let range = crate::figure::inset_range(stages, &spec.figure, spec.secs);
    let mut cameras: Vec<OrbitCamera> = stages
        .iter_mut()
        .map(|s| {
            s.reset(Some(spec.figure.start_phase));
            OrbitCamera::preset(spec.figure.view, glam::Vec3::new(0.0, 0.9, 0.0))
        })
        .collect();
    let mut sink = Sink::open(out, format, [w, h * rows], spec.fps)?;
    let frames = spec.frames();
    let mut canvas = RgbaImage::new(w, h * rows);
    for k in 0..frames {
        let t = k as f64 / spec.fps;
        for (row, (s, camera)) in stages.iter_mut().zip(&mut cameras).enumerate() {
            let dt = s.control_dt_secs();
            while s.time_secs + 0.5 * dt < t && s.last_done == sim::Done::Running {
                s.step();
            }
            camera.follow_root(s.root_m());
            let img = match snapshot(ui, s, camera, &spec.figure, range, t) {
                Ok(img) => img,
                Err(e) => return Err(sink.abort(out, e)),
            };
            image::imageops::replace(&mut canvas, &img, 0, i64::from(row as u32 * h));
        }
        if let Err(e) = sink.push(&canvas, spec.fps) {
            return Err(sink.abort(out, e));
        }
        progress(k + 1, frames);
    }
    sink.finish(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_file_name_picks_the_format_and_frames_count_both_ends() {
        assert_eq!(
            VideoFormat::of(Path::new("a.MP4")).ok(),
            Some(VideoFormat::Mp4)
        );
        assert_eq!(
            VideoFormat::of(Path::new("a.gif")).ok(),
            Some(VideoFormat::Gif)
        );
        assert!(VideoFormat::of(Path::new("a.avi")).is_err());
        let spec = VideoSpec {
            figure: FigureSpec::default(),
            secs: 2.0,
            fps: 30.0,
        };
        // t = 0, 1/30, ..., 2 s.
        assert_eq!(spec.frames(), 61);
        assert_eq!(
            temp_path(Path::new("/x/walk.gif"), VideoFormat::Gif),
            PathBuf::from("/x/.walk.gif.partial.gif")
        );
    }
}
