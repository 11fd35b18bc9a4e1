//! URDF import on a known body: pybullet's humanoid.urdf is DeepMimic's humanoid at 4x scale
//! with placeholder inertias and a massless base link, in DeepMimic's own axes (y up, facing
//! +x). Imported at scale 0.25 with the base dropped, its masses, shapes, joint frames and
//! revolute limits must equal data/characters/humanoid3d.toml, which was written from
//! DeepMimic's published character file independently of pybullet's copy.
#![allow(clippy::unwrap_used, reason = "test code")]

use motion::import::{Axis, ImportOptions, import_file};
use motion::{JointKind, Shape, character_toml};

const TOLERANCE: f32 = 1e-6;

fn close(a: glam::Vec3, b: glam::Vec3) -> bool {
    (a - b).abs().max_element() <= TOLERANCE
}

#[test]
fn pybullet_humanoid_matches_humanoid3d() {
    let Some(urdf) = test_data::imported_character(
        "pybullet_humanoid_matches_humanoid3d",
        "pybullet/humanoid.urdf",
    ) else {
        return;
    };
    let options = ImportOptions {
        scale: 0.25,
        up: Axis::PosY,
        forward: Axis::PosX,
    };
    let imported = import_file(&urdf, &options).unwrap();
    let ours = character_toml::load(&test_data::humanoid_file()).unwrap();
    let got = &imported.character;
    assert!(
        imported
            .notes
            .iter()
            .any(|n| n.contains("dropped the placeholder base link 'base'")),
        "{:?}",
        imported.notes
    );
    let names = |c: &motion::Character| c.joints.iter().map(|j| j.name.clone()).collect::<Vec<_>>();
    // The same joints in the same order: the order is the pose layout of every clip.
    assert_eq!(names(got), names(&ours));
    for (w, wb) in ours.joints.iter().zip(&ours.bodies) {
        let i = got.joint_index(&w.name).unwrap();
        let (g, gb) = (&got.joints[i], &got.bodies[i]);
        let at = &w.name;
        assert_eq!(g.kind, w.kind, "{at}: kind");
        let parent = |c: &motion::Character, p: Option<usize>| p.map(|p| c.joints[p].name.clone());
        assert_eq!(
            parent(got, g.parent),
            parent(&ours, w.parent),
            "{at}: parent"
        );
        assert!(
            close(g.offset_m, w.offset_m),
            "{at}: joint offset {} vs {}",
            g.offset_m,
            w.offset_m
        );
        assert!(
            close(gb.offset_m, wb.offset_m),
            "{at}: body offset {} vs {}",
            gb.offset_m,
            wb.offset_m
        );
        assert!(
            (gb.mass_kg - wb.mass_kg).abs() <= TOLERANCE,
            "{at}: mass {} vs {}",
            gb.mass_kg,
            wb.mass_kg
        );
        // One shape each, centred on the body and not turned, as humanoid3d's.
        let ([gs], [ws]) = (gb.shapes.as_slice(), wb.shapes.as_slice()) else {
            panic!("{at}: shapes {:?} vs {:?}", gb.shapes, wb.shapes);
        };
        assert_eq!(
            gs.body_from_shape, ws.body_from_shape,
            "{at}: shape placement"
        );
        let same_shape = match (gs.shape, ws.shape) {
            (Shape::Sphere { radius_m: a }, Shape::Sphere { radius_m: b }) => {
                (a - b).abs() <= TOLERANCE
            }
            (
                Shape::Capsule {
                    radius_m: a,
                    length_m: la,
                },
                Shape::Capsule {
                    radius_m: b,
                    length_m: lb,
                },
            ) => (a - b).abs() <= TOLERANCE && (la - lb).abs() <= TOLERANCE,
            (Shape::Box { size_m: a }, Shape::Box { size_m: b }) => close(a, b),
            _ => false,
        };
        assert!(same_shape, "{at}: shape {:?} vs {:?}", gs.shape, ws.shape);
        // The pybullet file's hinges turn about ±z: exactly humanoid3d's z.
        assert_eq!(g.axis, w.axis, "{at}: axis");
        if w.kind == JointKind::Revolute {
            assert_eq!(g.limits_rad.len(), 1, "{at}: limits");
            for k in 0..2 {
                assert!(
                    (g.limits_rad[0][k] - w.limits_rad[0][k]).abs() <= TOLERANCE,
                    "{at}: limits {:?} vs {:?}",
                    g.limits_rad,
                    w.limits_rad
                );
            }
        }
    }
    // The defaults' roles: the unpaired bodies (trunk and head) are DeepMimic's fall bodies;
    // the paired leaves (ankles and wrists) are its end effectors.
    for (w, wb) in ours.joints.iter().zip(&ours.bodies) {
        let i = got.joint_index(&w.name).unwrap();
        assert_eq!(
            got.bodies[i].fall_contact, wb.fall_contact,
            "{}: fall contact",
            w.name
        );
        assert_eq!(
            got.joints[i].end_effector, w.end_effector,
            "{}: end effector",
            w.name
        );
    }
    assert_eq!(got.mirror_pairs.len(), ours.mirror_pairs.len());
}
