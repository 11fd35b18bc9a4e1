//! Every malformed file under tests/corpus gives an error that names the file — never a panic,
//! never acceptance. The expected fragment of each message is listed next to its file; the
//! defects are described in tests/corpus/README.md.
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

use std::path::Path;

use e2e::{files, humanoid, repo_root};
use motion::{character_toml, deepmimic, mocap::bvh::Bvh};

fn corpus(kind: &str) -> std::path::PathBuf {
    repo_root().join("tests/corpus").join(kind)
}

/// Runs `load` on every `suffix` file of `kind`, checks the valid ones load and every other one
/// fails with a message that starts with its path and contains its expected fragment.
fn check<T>(
    kind: &str,
    suffix: &str,
    valid: &[&str],
    expected: &[(&str, &str)],
    load: impl Fn(&Path) -> motion::Result<T>,
) {
    let mut seen = 0;
    for path in files(&corpus(kind), suffix) {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if suffix == ".json" && name.ends_with(".ctrl.json") {
            continue;
        }
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| load(&path)));
        let result = result.unwrap_or_else(|_| panic!("{name}: the parser panicked"));
        if valid.contains(&name.as_str()) {
            if let Err(e) = result {
                panic!("{name} is valid but was rejected: {e}");
            }
            continue;
        }
        let msg = match result {
            Ok(_) => panic!("{name} was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            msg.starts_with(&path.display().to_string()),
            "{name}: the error does not name the file: {msg}"
        );
        let fragment = expected
            .iter()
            .find(|(f, _)| *f == name)
            .unwrap_or_else(|| panic!("{name}: no expected message listed; it gave: {msg}"))
            .1;
        assert!(
            msg.contains(fragment),
            "{name}: expected '{fragment}' in: {msg}"
        );
        seen += 1;
    }
    assert_eq!(seen, expected.len(), "{kind}: every listed file must exist");
}

#[test]
fn malformed_motion_clips_are_rejected() {
    let c = humanoid();
    check(
        "motion",
        ".txt",
        &["valid_walk_3frames.txt"],
        &[
            (
                "chest_quat_zero.txt",
                "frame 1, values 8..12 (chest): quaternion cannot be normalised",
            ),
            (
                "dt_negative.txt",
                "frame 1, value 0 (dt): expected a positive",
            ),
            (
                "dt_zero_first_frame.txt",
                "frame 0, value 0 (dt): expected a positive",
            ),
            ("empty.txt", ":1:0: malformed JSON: EOF"),
            ("frame_43_numbers.txt", "frame 1: expected 44 numbers"),
            ("frame_45_numbers.txt", "frame 1: expected 44 numbers"),
            ("frames_empty.txt", "Frames: the clip has no frames"),
            ("frames_missing.txt", "missing field `Frames`"),
            ("frames_not_array.txt", "invalid type: integer"),
            ("huge_number_1e999.txt", "number out of range"),
            ("just_brackets.txt", "expected a JSON object"),
            (
                "loop_bounce.txt",
                "Loop: expected \"wrap\" or \"none\", found \"bounce\"",
            ),
            ("loop_missing.txt", "missing field `Loop`"),
            ("nan_bare_token.txt", "malformed JSON: expected value"),
            ("non_utf8.txt", "cannot read"),
            (
                "right_joints_index_99.txt",
                "RightJoints/LeftJoints: expected two lists of equal length",
            ),
            (
                "right_joints_without_left.txt",
                "RightJoints/LeftJoints: give both lists or neither",
            ),
            (
                "root_quat_zero.txt",
                "(root rotation): quaternion cannot be normalised",
            ),
            (
                "single_frame.txt",
                "a clip needs at least 2 frames, found 1",
            ),
            ("string_in_frame.txt", "invalid type: string"),
            ("trailing_garbage.txt", "trailing characters"),
            ("truncated_mid_array.txt", "EOF while parsing"),
            ("unknown_key_extra.txt", "unknown field `Frmes`"),
            ("unknown_key_frmes_typo.txt", "unknown field `Frmes`"),
        ],
        |p| deepmimic::load_clip(p, &c),
    );
}

#[test]
fn malformed_toml_characters_are_rejected() {
    check(
        "character",
        ".toml",
        &["small_valid.toml"],
        &[
            (
                "axis_on_spherical.toml",
                "only revolute joints take an axis",
            ),
            ("box_with_radius.toml", "a box takes no radius_m"),
            ("capsule_without_length.toml", "a capsule needs length_m"),
            ("duplicate_joint_name.toml", "duplicate joint name 'root'"),
            ("first_joint_not_free.toml", "joint 0 must be the free root"),
            ("joint_type_ball.toml", "unknown joint type 'ball'"),
            ("joints_empty.toml", "a character needs at least one joint"),
            ("limit_low_above_high.toml", "expected finite low <= high"),
            (
                "mirror_pair_kind_mismatch.toml",
                "a pair needs two different joints of the same kind",
            ),
            (
                "mirror_pair_unknown_joint.toml",
                "mirror_pairs[0]: no joint named",
            ),
            ("missing_body.toml", "missing field `body`"),
            ("nan_offset.toml", ".offset_m: not finite"),
            (
                "massless_leaf.toml",
                "a body without shapes needs a body with mass after it",
            ),
            ("negative_mass.toml", "expected a positive mass"),
            ("offset_wrong_type.toml", "invalid type: string \"up\""),
            ("parent_defined_later.toml", "listed before this one"),
            ("parent_unknown.toml", "listed before this one"),
            (
                "spherical_two_limit_pairs.toml",
                "a spherical joint takes 3 [low, high] pairs, found 2",
            ),
            ("toml_syntax_error.toml", ":"),
            (
                "torque_on_fixed_joint.toml",
                "free and fixed joints are not actuated",
            ),
            ("two_free_joints.toml", "only joint 0 may be a free joint"),
            ("unknown_key_mass.toml", "unknown field `mass`"),
            (
                "shape_and_shapes.toml",
                "a body with a list of shapes takes no shape of its own",
            ),
            (
                "stiffness_on_spherical.toml",
                "only revolute joints take a passive stiffness",
            ),
            ("zero_radius.toml", "shape sizes must be positive"),
        ],
        character_toml::load,
    );
}

#[test]
fn malformed_deepmimic_characters_are_rejected() {
    let dir = corpus("character");
    let ctrl = dir.join("ctrl_small.ctrl.json");
    check(
        "character",
        ".json",
        &["small_valid.json"],
        &[
            ("attach_theta_nonzero.json", "AttachTheta*: rotated"),
            (
                "bodydefs_count_mismatch.json",
                "BodyDefs: expected one body per joint",
            ),
            ("id_out_of_order.json", ".ID: expected ID"),
            ("joint_type_ball.json", "unknown joint type 'ball'"),
            ("malformed.json", "malformed JSON"),
            ("parent_forward.json", ".Parent: parent"),
            ("shape_cone.json", "unknown shape 'cone'"),
        ],
        |p| deepmimic::load_character(p, &ctrl),
    );
    let character = dir.join("small_valid.json");
    for (name, fragment) in [
        (
            "ctrl_pd_count_wrong.ctrl.json",
            "PDControllers: expected one entry per joint",
        ),
        ("ctrl_name_mismatch.ctrl.json", "expected joint"),
        (
            "ctrl_use_world_coord.ctrl.json",
            "UseWorldCoord: world-frame PD targets are not supported",
        ),
    ] {
        let path = dir.join(name);
        let msg = deepmimic::load_character(&character, &path)
            .unwrap_err()
            .to_string();
        assert!(
            msg.starts_with(&path.display().to_string()) && msg.contains(fragment),
            "{name}: {msg}"
        );
    }
}

#[test]
fn malformed_bvh_files_are_rejected() {
    check(
        "bvh",
        ".bvh",
        &["valid_tiny.bvh"],
        &[
            (
                "channels_4.bvh",
                "expected 3 rotation channels, or 3 position and 3 rotation channels",
            ),
            (
                "channels_count_3_names_2.bvh",
                "CHANNELS says 3 but lists 2 names",
            ),
            ("duplicate_joint_name.bvh", "duplicate joint name"),
            (
                "empty.bvh",
                ":1: unexpected end of file; expected HIERARCHY",
            ),
            ("end_site_no_offset.bvh", "expected OFFSET x y z"),
            (
                "frame_non_number.bvh",
                "expected a number for a channel value",
            ),
            ("frame_time_missing.bvh", "expected 'Frame Time: <seconds>'"),
            ("frame_time_negative.bvh", "expected a positive frame time"),
            ("frame_time_zero.bvh", "expected a positive frame time"),
            (
                "frame_too_few_numbers.bvh",
                "numbers in a frame (one per channel)",
            ),
            (
                "frame_too_many_numbers.bvh",
                "numbers in a frame (one per channel)",
            ),
            (
                "frames_claim_a_billion.bvh",
                "'Frames: 1000000000' but the file has 3 frame lines",
            ),
            (
                "frames_3_but_2_lines.bvh",
                "'Frames: 3' but the file has 2 frame lines",
            ),
            ("joint_without_open_brace.bvh", "expected '{' after joint"),
            ("missing_hierarchy_keyword.bvh", "expected HIERARCHY"),
            ("missing_motion_section.bvh", "expected MOTION"),
            ("offset_non_number.bvh", "expected a number for OFFSET"),
            ("offset_two_numbers.bvh", "OFFSET takes 3 numbers, found 2"),
            (
                "only_hierarchy.bvh",
                "unexpected end of file; expected ROOT",
            ),
            ("root_no_channels.bvh", "expected CHANNELS"),
            (
                "unbalanced_braces.bvh",
                "inside joint 'Hips', found 'MOTION'",
            ),
            (
                "unknown_channel_wrotation.bvh",
                "unknown channel 'Wrotation'",
            ),
        ],
        Bvh::load,
    );
}

#[test]
fn malformed_mjcf_and_urdf_characters_are_rejected() {
    let import =
        |path: &Path| motion::import::import_file(path, &motion::import::ImportOptions::default());
    let refused = [
        (
            "bad_number.urdf",
            ":8: <origin>: attribute 'xyz': 'x' is not a finite number",
        ),
        (
            "euler_and_quat.xml",
            ":8: <body>: gives its orientation twice (quat and euler)",
        ),
        (
            "ball_and_hinge.xml",
            ":8: body 'leg': has a ball joint beside other joints",
        ),
        ("exclude_unknown.xml", ":15: <exclude>: no body named 'arm'"),
        (
            "frictionloss.xml",
            ":9: joint 'knee': dry friction (frictionloss) 0.5 N·m is not supported",
        ),
        ("include_missing.xml", ":2: <include>: "),
        (
            "mesh_collision.urdf",
            ":8: <mesh>: link 'leg': collision meshes are not supported",
        ),
        (
            "mesh_geom.xml",
            ":10: <geom>: geom 'leg geom (line 10)' is a mesh: not supported",
        ),
        (
            "prismatic.urdf",
            ":10: <joint>: joint 'hip' is prismatic: not supported",
        ),
        (
            "slide_joint.xml",
            ":9: <joint>: joint 'knee' slides: not supported",
        ),
        (
            "tendon.xml",
            ":14: <tendon>: tendons couple joints and bodies, which is not supported",
        ),
        (
            "two_parents.urdf",
            ":15: <joint>: link 'leg' already has a parent, through joint 'hip' (line 10)",
        ),
        (
            "unknown_class.xml",
            ":9: <joint>: attribute 'class': no default class 'arms'",
        ),
    ];
    check(
        "import",
        ".xml",
        &["small.xml", "two_geoms.xml"],
        &refused
            .iter()
            .copied()
            .filter(|(f, _)| f.ends_with(".xml"))
            .collect::<Vec<_>>(),
        import,
    );
    check(
        "import",
        ".urdf",
        &["two_links.urdf", "hinge_off_axis.urdf"],
        &refused
            .iter()
            .copied()
            .filter(|(f, _)| f.ends_with(".urdf"))
            .collect::<Vec<_>>(),
        import,
    );
}
