//! Renders a known pose off screen (the GPU path the window and the headless figures use) and
//! checks the image against the camera's own projection: the character's pixels lie where its
//! bodies project, the offset ghost lies 1 m beside it, the ground fills the lower image and
//! the sky the top. Expected colours come from the sRGB formula and the scene's constants.
//!
//! Needs a wgpu adapter: on a machine without a GPU, Mesa's lavapipe or llvmpipe
//! (scripts/setup-viewer.sh installs them; CI runs it).
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use glam::Vec3;
use motion::Kinematics;
use sim::CharState;
use viewer::camera::{OrbitCamera, ViewPreset};
use viewer::gpu::{Gpu, SKY_RGB, SceneFrame, ScenePipelines, SceneView};
use viewer::scene::{self, CharacterStyle, GHOST_RGB};

const W: u32 = 640;
const H: u32 = 480;

fn srgb_u8(linear: f32) -> f32 {
    let c = if linear <= 0.003_130_8 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    };
    255.0 * c
}

fn standing() -> (motion::Character, CharState) {
    let (c, pose) = common::standing_pose();
    let mut kin = Kinematics::new(&c);
    kin.compute(&c, &pose);
    let mut s = CharState::new(&c);
    s.copy_from_kinematics(&kin);
    (c, s)
}

fn px(img: &image::RgbaImage, (x, y): (f32, f32)) -> [f32; 3] {
    let p = img.get_pixel(x.round() as u32, y.round() as u32);
    [f32::from(p[0]), f32::from(p[1]), f32::from(p[2])]
}

#[test]
fn known_pose_lands_where_the_camera_projects_it() {
    let gpu = Gpu::new().unwrap_or_else(|e| panic!("{e}"));
    let (c, state) = standing();
    let ghost_offset = Vec3::new(1.0, 0.0, 0.0);
    let mut items = Vec::new();
    scene::character_items(&c, &state, &CharacterStyle::default(), &mut items);
    let ghost = CharacterStyle {
        tint_rgb: Some(GHOST_RGB),
        alpha: 0.35,
        offset_m: ghost_offset,
    };
    scene::character_items(&c, &state, &ghost, &mut items);
    let mut camera = OrbitCamera::preset(ViewPreset::Side, Vec3::new(0.5, 0.9, 0.0));
    camera.pitch_rad = 0.1;
    let frame = SceneFrame {
        items,
        view_proj: camera.view_projection(W as f32 / H as f32),
        eye_m: camera.eye_m(),
        clear_rgb: SKY_RGB,
        ground: true,
    };
    let pipes = ScenePipelines::new(&gpu.device, 1);
    let mut view = SceneView::new(&gpu.device, &pipes, [W, H]);
    let mut encoder = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
    view.render(&gpu.device, &gpu.queue, &mut encoder, &pipes, &frame);
    gpu.queue.submit([encoder.finish()]);
    let img = gpu.read_rgba(view.color_texture(), [W, H]).unwrap();
    if std::env::var_os("VIEWER_TEST_SAVE").is_some() {
        img.save(std::env::temp_dir().join("viewer_known_pose.png"))
            .unwrap();
    }

    let sky = SKY_RGB.map(srgb_u8);
    let lum = |p: [f32; 3]| 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
    let near =
        |a: [f32; 3], b: [f32; 3], tol: f32| a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= tol);

    // Sky at the top centre: the clear colour, exactly as the sRGB formula gives it.
    assert!(
        near(px(&img, (W as f32 / 2.0, 2.0)), sky, 2.0),
        "{:?} vs {sky:?}",
        px(&img, (320.0, 2.0))
    );

    // The character: each torso body's centre (root, chest, neck) is a dark grey-blue pixel
    // well below the sky's luminance.
    for j in [0, 1, 2] {
        let at = camera.project_px(state.body_pos_m[j], W, H).unwrap();
        let p = px(&img, at);
        assert!(lum(p) < lum(sky) - 40.0, "body {j} at {at:?}: {p:?}");
        assert!(
            p[2] > p[0],
            "body {j}: the character's colour is bluish grey, got {p:?}"
        );
    }

    // The ghost: translucent light blue over the sky, 1 m to the right: lighter than the
    // character, darker in red than the sky, blue dominant.
    let g = px(
        &img,
        camera
            .project_px(state.body_pos_m[1] + ghost_offset, W, H)
            .unwrap(),
    );
    let ch = px(&img, camera.project_px(state.body_pos_m[1], W, H).unwrap());
    assert!(
        g[0] < sky[0] - 8.0 && lum(g) > lum(ch) + 20.0 && g[2] > g[0] + 20.0,
        "ghost {g:?}"
    );
    // Nothing drawn halfway between them at chest height, 0.5 m beside both (sky there).
    let gap = px(
        &img,
        camera
            .project_px(state.body_pos_m[1] + Vec3::new(0.5, 0.0, 0.0), W, H)
            .unwrap(),
    );
    assert!(near(gap, sky, 12.0), "between character and ghost: {gap:?}");

    // The ground: grey (channels within 25) and unlike the sky, 1 m in front of the feet.
    let ground = px(
        &img,
        camera.project_px(Vec3::new(0.5, 0.0, 1.0), W, H).unwrap(),
    );
    assert!(!near(ground, sky, 10.0), "ground {ground:?}");
    assert!(
        (ground[0] - ground[2]).abs() < 25.0,
        "ground is grey: {ground:?}"
    );
}

#[test]
fn headless_strip_through_egui_shows_the_clip_in_every_frame() {
    let Some(clip) = test_data::deepmimic_clip("headless_strip", "humanoid3d_walk.txt") else {
        return;
    };
    let gpu = Gpu::new().unwrap_or_else(|e| panic!("{e}"));
    let mut ui = viewer::gpu::headless::OffscreenUi::new(gpu);
    let mut stages = vec![viewer::Stage::open(&clip, None).unwrap()];
    let spec = viewer::figure::FigureSpec {
        times_secs: vec![0.0, 0.5, 1.0],
        size_px: [320, 240],
        ..viewer::figure::FigureSpec::default()
    };
    let strip = viewer::figure::render_strip(&mut ui, &mut stages, &spec).unwrap();
    assert_eq!((strip.width(), strip.height()), (960, 240));
    // In each snapshot the camera follows the root, so the character (dark against the sky)
    // sits on the vertical centre line, around the root's height.
    let sky = SKY_RGB.map(srgb_u8);
    for k in 0..3u32 {
        let x0 = k * 320;
        let dark = (70..170)
            .flat_map(|y| (140..180).map(move |x| (x0 + x, y)))
            .filter(|&(x, y)| {
                let p = strip.get_pixel(x, y);
                f32::from(p[0]) < sky[0] - 40.0
            })
            .count();
        assert!(
            dark > 100,
            "snapshot {k}: only {dark} character pixels near the centre"
        );
    }
}

#[test]
fn headless_videos_are_a_gif_with_every_frame_and_an_mp4_ffprobe_reads() {
    use image::AnimationDecoder as _;
    let Some(clip) = test_data::deepmimic_clip("headless_video", "humanoid3d_walk.txt") else {
        return;
    };
    let gpu = Gpu::new().unwrap_or_else(|e| panic!("{e}"));
    let mut ui = viewer::gpu::headless::OffscreenUi::new(gpu);
    let mut stages = vec![viewer::Stage::open(&clip, None).unwrap()];
    let dir = common::temp_dir("headless_video");
    // 0.5 s at 10 fps: t = 0, 0.1, ..., 0.5 s, six frames.
    let spec = viewer::video::VideoSpec {
        figure: viewer::figure::FigureSpec {
            size_px: [160, 120],
            ..viewer::figure::FigureSpec::default()
        },
        secs: 0.5,
        fps: 10.0,
    };
    let gif = dir.join("walk.gif");
    let mut seen = Vec::new();
    viewer::video::render_video(&mut ui, &mut stages, &spec, &gif, |k, n| seen.push((k, n)))
        .unwrap();
    assert_eq!(seen.last(), Some(&(6, 6)));
    let file = std::io::BufReader::new(std::fs::File::open(&gif).unwrap());
    let frames = image::codecs::gif::GifDecoder::new(file)
        .unwrap()
        .into_frames()
        .collect_frames()
        .unwrap();
    assert_eq!(frames.len(), 6);
    let (numer, denom) = frames[0].delay().numer_denom_ms();
    assert_eq!(
        f64::from(numer) / f64::from(denom),
        100.0,
        "10 fps is 100 ms a frame"
    );
    assert_eq!(frames[0].buffer().dimensions(), (160, 120));
    // The walk moves: the first and last frames differ (the camera follows the root, the
    // legs swing).
    assert_ne!(frames[0].buffer(), frames[5].buffer());

    // MP4 through ffmpeg (scripts/setup-viewer.sh installs it); ffprobe reads its length:
    // six frames at 10 fps last 0.6 s.
    let mp4 = dir.join("walk.mp4");
    viewer::video::render_video(&mut ui, &mut stages, &spec, &mp4, |_, _| {})
        .unwrap_or_else(|e| panic!("{e} (run scripts/setup-viewer.sh)"));
    let out = std::process::Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-show_entries",
            "format=duration",
            "-of",
            "csv=p=0",
        ])
        .arg(&mp4)
        .output()
        .unwrap_or_else(|e| panic!("ffprobe: {e} (run scripts/setup-viewer.sh)"));
    let secs: f64 = String::from_utf8_lossy(&out.stdout).trim().parse().unwrap();
    assert!((secs - 0.6).abs() < 0.05, "ffprobe: {secs} s");
    // No temporary file is left beside the outputs.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.contains("partial")), "{names:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_front_view_grid_marks_the_centre_of_mass_and_the_gait_width_in_every_snapshot() {
    // The jump-hop clip ships with the project. Its 1.983 s cycle in 3 poses over 2 cycles,
    // 3 columns: a 2 x 3 grid of 160 x 180 px snapshots, each with the magenta centre-of-mass
    // disc and the blue gait-width bracket drawn over it (marks.rs's colours).
    let clip =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/motions/jump_hop.txt");
    let gpu = Gpu::new().unwrap_or_else(|e| panic!("{e}"));
    let mut ui = viewer::gpu::headless::OffscreenUi::new(gpu);
    let mut stages = vec![viewer::Stage::open(&clip, None).unwrap()];
    let cycle_secs = stages[0].model.clip.duration_secs();
    let spec = viewer::figure::FigureSpec {
        times_secs: viewer::figure::cycle_times(cycle_secs, 3, 2),
        view: ViewPreset::Front,
        size_px: [160, 180],
        columns: Some(3),
        marks: true,
        ..viewer::figure::FigureSpec::default()
    };
    let grid = viewer::figure::render_strip(&mut ui, &mut stages, &spec).unwrap();
    assert_eq!((grid.width(), grid.height()), (480, 360));
    let com = viewer::figure::marks::COM_RGB;
    let gait = viewer::figure::marks::GAIT_RGB;
    for k in 0..6u32 {
        let (x0, y0) = ((k % 3) * 160, (k / 3) * 180);
        let count = |c: [u8; 3]| {
            (y0..y0 + 180)
                .flat_map(|y| (x0..x0 + 160).map(move |x| (x, y)))
                .filter(|&(x, y)| grid.get_pixel(x, y).0[..3] == c)
                .count()
        };
        assert!(count(com) > 20, "snapshot {k}: no centre-of-mass disc");
        assert!(count(gait) > 20, "snapshot {k}: no gait-width bracket");
    }
}
