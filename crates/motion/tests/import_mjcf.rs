//! The MJCF reader against MuJoCo's own compiler: dm_control's CMU humanoid (its includes,
//! default classes, degrees, Euler angles, quaternions, `fromto`-free capsules, ellipsoids and
//! mass from density) read by `motion::import::mjcf`, its frames composed here, must give the
//! body positions, orientations and masses and the joint axes, anchors and ranges that MuJoCo
//! 4.0.1 computes at the reference pose (fixtures/humanoid_cmu_mujoco.json, written by
//! scripts/gen_mjcf_reference.py). Built into a character (hinge chains, several shapes per
//! body, tilted capsules, ellipsoids), its forward kinematics must put every body and geom
//! where MuJoCo does, at the reference pose and at a second pose with every hinge turned. And
//! the refusals the issue names: a `<tendon>` by its line.
#![allow(clippy::unwrap_used, reason = "test code")]

use glam::Vec3;
use motion::import::mjcf;
use motion::import::model::LinkJointKind;
use serde_json::Value;

fn vec3(v: &Value) -> Vec3 {
    Vec3::new(
        v[0].as_f64().unwrap() as f32,
        v[1].as_f64().unwrap() as f32,
        v[2].as_f64().unwrap() as f32,
    )
}

/// MuJoCo's numbers for the CMU humanoid (scripts/gen_mjcf_reference.py).
fn mujoco_fixture() -> Value {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/humanoid_cmu_mujoco.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn cmu_humanoid_reads_as_mujoco_compiles_it() {
    let Some(xml) = test_data::imported_character(
        "cmu_humanoid_reads_as_mujoco_compiles_it",
        "dm_control/suite/humanoid_CMU.xml",
    ) else {
        return;
    };
    let fixture = mujoco_fixture();
    let model = mjcf::parse_file(&xml).unwrap();
    let world = model.rest_world();
    let bodies = fixture["bodies"].as_array().unwrap();
    assert_eq!(model.links.len(), bodies.len());
    assert!(model.root_free);
    let mut total = 0.0;
    for b in bodies {
        let name = b["name"].as_str().unwrap();
        let i = model.links.iter().position(|l| l.name == name).unwrap();
        let link = &model.links[i];
        let parent = link.parent.map(|p| model.links[p].name.as_str());
        assert_eq!(parent, b["parent"].as_str(), "{name}: parent");
        let pos = vec3(&b["pos_m"]);
        assert!(
            (world[i].translation - pos).length() < 1e-5,
            "{name}: position {} vs {pos}",
            world[i].translation
        );
        let q = &b["quat_wxyz"];
        let f = |k: usize| q[k].as_f64().unwrap() as f32;
        let want = motion::math::quat_from_wxyz(f(0), f(1), f(2), f(3));
        assert!(
            world[i].rotation.dot(want).abs() > 1.0 - 1e-5,
            "{name}: rotation {} vs {want}",
            world[i].rotation
        );
        let mass: f32 = link.geoms.iter().map(|g| g.mass_kg.unwrap()).sum();
        let want_mass = b["mass_kg"].as_f64().unwrap() as f32;
        assert!(
            (mass - want_mass).abs() < 1e-4 * want_mass.max(1.0),
            "{name}: mass {mass} vs {want_mass}"
        );
        total += mass;
    }
    let want_total = fixture["total_mass_kg"].as_f64().unwrap() as f32;
    assert!(
        (total - want_total).abs() < 1e-3,
        "total mass {total} vs {want_total}"
    );
    // Joints: MuJoCo lists the free joint too; the reader keeps it as `root_free`.
    let mut hinges = 0;
    for j in fixture["joints"].as_array().unwrap() {
        if j["type"] == "free" {
            continue;
        }
        assert_eq!(j["type"], "hinge");
        hinges += 1;
        let name = j["name"].as_str().unwrap();
        let (i, joint) = model
            .links
            .iter()
            .enumerate()
            .find_map(|(i, l)| l.joints.iter().find(|k| k.name == name).map(|k| (i, k)))
            .unwrap();
        assert_eq!(
            model.links[i].name,
            j["body"].as_str().unwrap(),
            "{name}: body"
        );
        // Several hinges in one body turn in order: each axis turns with the ones before it,
        // which at the reference pose (every angle 0) leaves it as the body gives it.
        let LinkJointKind::Hinge { axis } = joint.kind else {
            panic!("{name}: not a hinge");
        };
        let got = world[i].rotation * axis;
        let want = vec3(&j["axis"]);
        assert!((got - want).length() < 1e-5, "{name}: axis {got} vs {want}");
        let anchor = world[i].transform_point(joint.anchor_m);
        assert!(
            (anchor - vec3(&j["anchor_m"])).length() < 1e-5,
            "{name}: anchor"
        );
        let range = j["range_rad"].as_array().unwrap();
        let r = joint.range_rad.unwrap();
        for k in 0..2 {
            let want = range[k].as_f64().unwrap() as f32;
            assert!(
                (r[k] - want).abs() < 1e-5,
                "{name}: range {r:?} vs {range:?}"
            );
        }
    }
    assert_eq!(hinges, 56);
    // The motors' gears reached their joints: lfemurrx has gear 120, at ctrlrange ±1.
    let femur = model
        .links
        .iter()
        .flat_map(|l| &l.joints)
        .find(|j| j.name == "lfemurrx")
        .unwrap();
    assert_eq!(femur.gear, Some(120.0));
    assert_eq!(femur.effort_nm, Some(120.0));
    // Class "stiff_medium" over "main": damping 5, stiffness 10, armature .01 from main.
    assert_eq!(femur.damping_nm_s_per_rad, 5.0);
    assert_eq!(femur.stiffness_nm_per_rad, 10.0);
    assert_eq!(femur.armature_kg_m2, 0.01);
    assert_eq!(model.excluded_pairs.len(), 5);
    assert!(
        model.skipped.iter().any(|s| s.contains("<sensor>")),
        "{:?}",
        model.skipped
    );
}

fn quat(v: &Value) -> glam::Quat {
    let f = |k: usize| v[k].as_f64().unwrap() as f32;
    motion::math::quat_from_wxyz(f(0), f(1), f(2), f(3))
}

/// The CMU humanoid as a character moves as MuJoCo moves it: every body's frame and every
/// geom's centre, in our axes (MuJoCo's z-up turned y-up), relative to the root. MuJoCo's
/// numbers are the fixture's; the character's come from `motion::Kinematics`.
#[test]
fn cmu_humanoid_character_moves_as_mujoco_moves_it() {
    use motion::import::{Axis, ImportOptions, axes::ours_from_file, import_file};
    use motion::{JointCoord, JointKind, Kinematics, Pose};
    let Some(xml) = test_data::imported_character(
        "cmu_humanoid_character_moves_as_mujoco_moves_it",
        "dm_control/suite/humanoid_CMU.xml",
    ) else {
        return;
    };
    let fixture = mujoco_fixture();
    let imported = import_file(&xml, &ImportOptions::default()).unwrap();
    let c = &imported.character;
    let ours = ours_from_file(Axis::PosZ, Axis::PosX).unwrap();
    // One joint per hinge, one for each body without one (the root's free joint among them).
    let hinges_by_body = |body: &str| {
        fixture["joints"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|j| j["type"] == "hinge" && j["body"] == body)
            .map(|j| j["name"].as_str().unwrap().to_owned())
            .collect::<Vec<_>>()
    };
    let bodies = fixture["bodies"].as_array().unwrap();
    let expected_joints: usize = bodies
        .iter()
        .map(|b| hinges_by_body(b["name"].as_str().unwrap()).len().max(1))
        .sum();
    assert_eq!(c.num_joints(), expected_joints);
    let total: f32 = c.total_mass_kg();
    let want_total = fixture["total_mass_kg"].as_f64().unwrap() as f32;
    assert!((total - want_total).abs() < 1e-3, "{total} vs {want_total}");
    assert_eq!(c.contact_exclusions.len(), 5);
    assert!(
        imported.notes.iter().any(|n| n.contains("chains"))
            && imported
                .notes
                .iter()
                .any(|n| n.contains("passive stiffness")),
        "{:?}",
        imported.notes
    );
    // Class "stiff_medium" over "main" on lfemurrz: stiffness 10, damping 5, armature .01.
    let rz = &c.joints[c.joint_index("lfemurrz").unwrap()];
    assert_eq!(rz.passive_stiffness_nm_per_rad, 10.0);
    assert_eq!(rz.armature_kg_m2, 0.01);
    // Which MuJoCo hinge each revolute joint is, and the sign between their axes.
    let mut hinge_of = vec![None; c.num_joints()];
    for b in bodies {
        let name = b["name"].as_str().unwrap();
        let hinges = hinges_by_body(name);
        for (k, h) in hinges.iter().enumerate() {
            let joint_name = if k + 1 == hinges.len() { name } else { h };
            let j = c.joint_index(joint_name).unwrap();
            assert_eq!(c.joints[j].kind, JointKind::Revolute, "{joint_name}");
            let mj = fixture["joints"]
                .as_array()
                .unwrap()
                .iter()
                .find(|x| x["name"] == h.as_str())
                .unwrap();
            let want_axis = ours * vec3(&mj["axis"]);
            let dot = c.joints[j].axis.dot(want_axis);
            assert!(
                dot.abs() > 1.0 - 1e-5,
                "{h}: axis {} vs {want_axis}",
                c.joints[j].axis
            );
            hinge_of[j] = Some((h.clone(), dot.signum()));
        }
    }
    let root = &bodies[0];
    assert_eq!(root["name"], "root");
    let check = |pose: &Pose, reference: &dyn Fn(&str) -> (Vec3, glam::Quat)| {
        let mut k = Kinematics::new(c);
        k.compute(c, pose);
        let (root_pos, _) = reference("root");
        for b in bodies {
            let name = b["name"].as_str().unwrap();
            let j = c.joint_index(name).unwrap();
            let (pos, rot) = reference(name);
            let want_pos = ours * (pos - root_pos);
            let got = k.world_from_joint[j];
            assert!(
                (got.translation - want_pos).length() < 1e-4,
                "{name}: at {} vs MuJoCo's {want_pos}",
                got.translation
            );
            // Aligned frames: the body's own frame is the joint's turned by its rest rotation.
            let rest = ours * quat(&b["quat_wxyz"]);
            let want_rot = ours * rot;
            assert!(
                (got.rotation * rest).dot(want_rot).abs() > 1.0 - 1e-5,
                "{name}: rotation {} vs MuJoCo's {want_rot}",
                got.rotation * rest
            );
        }
        k
    };
    // At the reference pose, every frame and every geom centre.
    let rest = Pose::rest(c);
    let at_rest = |name: &str| {
        let b = bodies.iter().find(|b| b["name"] == name).unwrap();
        (vec3(&b["pos_m"]), quat(&b["quat_wxyz"]))
    };
    let k = check(&rest, &at_rest);
    check_geoms(c, &k, &fixture, ours, at_rest("root").0);
    // Every hinge turned: MuJoCo composes a body's hinges in the file's order.
    let angles = &fixture["posed"]["angles_rad"];
    let mut posed = Pose::rest(c);
    for (j, h) in hinge_of.iter().enumerate() {
        if let Some((name, sign)) = h {
            let a = angles[name.as_str()].as_f64().unwrap() as f32;
            posed.joints[j] = JointCoord::Angle(sign * a);
        }
    }
    let posed_bodies = &fixture["posed"]["bodies"];
    check(&posed, &|name: &str| {
        let b = &posed_bodies[name];
        (vec3(&b["pos_m"]), quat(&b["quat_wxyz"]))
    });
}

/// Dry friction on a hinge (`frictionloss`), which the simulator lacks, is refused by the
/// joint's line.
#[test]
fn dry_friction_is_refused_naming_its_line() {
    let text = "<mujoco>\n  <worldbody>\n    <body name=\"a\"><freejoint/><geom size=\"0.1\"/>\n      <body name=\"b\" pos=\"0 0 -0.2\">\n        <joint name=\"h\" axis=\"0 1 0\" frictionloss=\"0.5\"/><geom size=\"0.05\"/>\n      </body>\n    </body>\n  </worldbody>\n</mujoco>\n";
    let err = motion::import::import_text(
        motion::import::Format::Mjcf,
        ("t.xml".into(), text.into()),
        &mut |f: &str| panic!("no include: {f}"),
        &motion::import::ImportOptions::default(),
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "t.xml:5: joint 'h': dry friction (frictionloss) 0.5 N·m is not supported (the simulator has none)"
    );
}

/// Every geom's centre at rest (shapes in the file's order within their body) where MuJoCo
/// puts it, relative to the root at `root_pos` (MuJoCo's world).
fn check_geoms(
    c: &motion::Character,
    k: &motion::Kinematics,
    fixture: &Value,
    ours: glam::Quat,
    root_pos: Vec3,
) {
    let mut seen = std::collections::HashMap::new();
    for g in fixture["geoms"].as_array().unwrap() {
        let body = g["body"].as_str().unwrap();
        let j = c.joint_index(body).unwrap();
        let n = seen.entry(body.to_owned()).or_insert(0);
        let shape = &c.bodies[j].shapes[*n];
        *n += 1;
        let got = k.world_from_body[j].transform_point(shape.body_from_shape.translation);
        let want = ours * (vec3(&g["pos_m"]) - root_pos);
        assert!(
            (got - want).length() < 1e-4,
            "geom {}: at {got} vs MuJoCo's {want}",
            g["name"]
        );
    }
}

/// A small model through the whole import, with a `<tendon>` added: refused by its line.
#[test]
fn a_tendon_is_refused_naming_its_line() {
    let text = "<mujoco>\n  <worldbody>\n    <body name=\"a\"><freejoint/><geom size=\"0.1\"/></body>\n  </worldbody>\n  <tendon>\n    <fixed name=\"t\"/>\n  </tendon>\n</mujoco>\n";
    let err = mjcf::parse(("t.xml".into(), text.into()), &mut |f: &str| {
        panic!("no include: {f}")
    })
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "t.xml:5: <tendon>: tendons couple joints and bodies, which is not supported"
    );
}

/// Includes, a default class, a `fromto` capsule and a hinge become a character, by hand:
/// the capsule from (0,0,0) to (0,0,-0.4) in a z-up file hangs along our −y, 0.4 m long,
/// centred 0.2 m below its joint; its mass is density × volume.
#[test]
fn a_small_model_builds_into_a_character() {
    let main = r#"<mujoco model="m">
  <compiler angle="radian"/>
  <include file="./parts.xml"/>
  <worldbody>
    <body name="torso" pos="0 0 1"><freejoint/><geom type="sphere" size="0.1" density="500"/>
      <body name="leg" pos="0 0 -0.1">
        <joint name="knee" axis="0 -1 0" range="-1 0.5" class="legs"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.05"/>
      </body>
    </body>
  </worldbody>
</mujoco>"#;
    let parts = "<mujoco><default><default class=\"legs\"><joint damping=\"2\"/></default></default></mujoco>";
    let mut read = |f: &str| {
        assert_eq!(f, "parts.xml");
        Ok(("parts.xml".to_owned(), parts.to_owned()))
    };
    let imported = motion::import::import_text(
        motion::import::Format::Mjcf,
        ("m.xml".into(), main.into()),
        &mut read,
        &motion::import::ImportOptions::default(),
    )
    .unwrap();
    let c = &imported.character;
    assert_eq!(c.joints.len(), 2);
    let leg = &c.joints[1];
    assert_eq!(leg.kind, motion::JointKind::Revolute);
    // z-up to y-up: the file's offset (0, 0, −0.1) is our (0, −0.1, 0).
    assert!((leg.offset_m - Vec3::new(0.0, -0.1, 0.0)).length() < 1e-6);
    // The axis −y of the file is our +z: the range stays as it is.
    assert_eq!(leg.limits_rad, vec![[-1.0, 0.5]]);
    let body = &c.bodies[1];
    assert!((body.offset_m - Vec3::new(0.0, -0.2, 0.0)).length() < 1e-6);
    let [shape] = body.shapes.as_slice() else {
        panic!("one shape expected: {:?}", body.shapes);
    };
    // Along our y, so placed without a turn.
    assert_eq!(shape.body_from_shape, motion::math::Transform::IDENTITY);
    match shape.shape {
        motion::Shape::Capsule { radius_m, length_m } => {
            assert!((radius_m - 0.05).abs() < 1e-7 && (length_m - 0.4).abs() < 1e-6);
        }
        other => panic!("not a capsule: {other:?}"),
    }
    let volume = std::f32::consts::PI * 0.05 * 0.05 * 0.4
        + 4.0 / 3.0 * std::f32::consts::PI * 0.05f32.powi(3);
    assert!((body.mass_kg - 1000.0 * volume).abs() < 1e-4);
    let torso_mass = 500.0 * 4.0 / 3.0 * std::f32::consts::PI * 0.001;
    assert!((c.bodies[0].mass_kg - torso_mass).abs() < 1e-4);
    // The class's passive damping adds to the PD damping the defaults give.
    let kd_default = 2.0 * 20.0 * motion::import::defaults::subtree_inertias_kg_m2(c)[1];
    assert!(
        (leg.kd_nm_s_per_rad - (kd_default + 2.0)).abs() < 1e-4,
        "{}",
        leg.kd_nm_s_per_rad
    );
    assert!(
        imported.notes.iter().any(|n| n.contains("passive damping")),
        "{:?}",
        imported.notes
    );
}
