//! URDF: links, revolute / continuous / fixed joints and pybullet's `spherical` extension,
//! inertials, collision shapes (with pybullet's `<capsule>`) and limits, read into a
//! [`Model`]. The root link floats, as pybullet loads a robot without a fixed base.
//!
//! Left out with a note: `<visual>`, `<material>`, `<transmission>`, `<gazebo>`,
//! `<calibration>`, `<safety_controller>`. Refused, naming the element and its line: collision
//! meshes, prismatic, planar and floating joints, `<mimic>`, links with two parents, and
//! anything else the importer does not know.

use std::collections::HashMap;

use glam::{EulerRot, Quat, Vec3};
use roxmltree::Node;

use super::model::{Geom, GeomShape, Inertial, Link, LinkJoint, LinkJointKind, Model};
use super::xml::Source;
use crate::error::Result;
use crate::math::Transform;

/// A URDF joint before the tree is put in order.
struct JointElem<'a, 'i> {
    node: Node<'a, 'i>,
    parent: String,
    child: String,
    kind: Option<LinkJointKind>,
}

/// Reads a URDF robot.
pub fn parse(src: &Source<'_>) -> Result<Model> {
    let robot = src.doc.root_element();
    if !robot.has_tag_name("robot") {
        return Err(src.error(robot, "a URDF file's root element is <robot>"));
    }
    let mut links: Vec<Node<'_, '_>> = Vec::new();
    let mut joints: Vec<JointElem<'_, '_>> = Vec::new();
    let mut skipped = Vec::new();
    for node in Source::elements(robot) {
        match node.tag_name().name() {
            "link" => links.push(node),
            "joint" => joints.push(joint_elem(src, node)?),
            "material" | "transmission" | "gazebo" => {
                skipped.push(format!(
                    "<{}> (line {})",
                    node.tag_name().name(),
                    src.line(node)
                ));
            }
            other => {
                return Err(src.error(
                    node,
                    format!("unknown element <{other}> in <robot> (expected link, joint, material, transmission or gazebo)"),
                ));
            }
        }
    }
    let tree = Tree::of(src, robot, &links, &joints)?;
    let (by_name, parent_joint, root) = (tree.by_name, tree.parent_joint, tree.root);
    // The root, then each joint's child in the file's joint order, a joint waiting until its
    // parent is placed (so parents come first and a file listed parents-first keeps its
    // order: the order is the pose layout of the character's clips).
    let mut out: Vec<Link> = Vec::with_capacity(links.len());
    let mut placed: Vec<Option<usize>> = vec![None; links.len()];
    let mut push = |out: &mut Vec<Link>, i: usize, parent: Option<usize>| -> Result<usize> {
        let node = links[i];
        let (parent_from_link, link_joints) = match parent_joint[i] {
            None => (Transform::IDENTITY, Vec::new()),
            Some(k) => {
                let j = &joints[k];
                let joints = match j.kind {
                    None => Vec::new(),
                    Some(kind) => vec![link_joint(src, j.node, kind)?],
                };
                (origin(src, j.node)?, joints)
            }
        };
        let (inertial, geoms) = link_contents(src, node, &mut skipped)?;
        out.push(Link {
            name: src.required(node, "name")?.to_owned(),
            line: src.line(node),
            parent,
            parent_from_link,
            joints: link_joints,
            inertial,
            geoms,
        });
        Ok(out.len() - 1)
    };
    placed[root] = Some(push(&mut out, root, None)?);
    // Joints whose parent is not placed yet wait on it, in file order; placing a link places
    // its waiting children (and theirs) next.
    let mut waiting: HashMap<usize, Vec<usize>> = HashMap::new();
    for k in 0..joints.len() {
        let parent = by_name[joints[k].parent.as_str()];
        if placed[parent].is_none() {
            waiting.entry(parent).or_default().push(k);
            continue;
        }
        let mut ready = vec![k];
        while let Some(k) = ready.pop() {
            let parent = by_name[joints[k].parent.as_str()];
            let child = by_name[joints[k].child.as_str()];
            placed[child] = Some(push(&mut out, child, placed[parent])?);
            if let Some(mut next) = waiting.remove(&child) {
                next.reverse();
                ready.extend(next);
            }
        }
    }
    if out.len() != links.len() {
        let lost: Vec<&str> = links
            .iter()
            .enumerate()
            .filter(|&(i, _)| placed[i].is_none())
            .filter_map(|(_, n)| n.attribute("name"))
            .collect();
        return Err(src.error(
            robot,
            format!(
                "links {} are not reachable from the root link '{}' (their joints form a cycle)",
                lost.join(", "),
                out[0].name
            ),
        ));
    }
    Ok(Model {
        name: robot.attribute("name").unwrap_or("robot").to_owned(),
        links: out,
        root_free: true,
        excluded_pairs: Vec::new(),
        skipped,
    })
}

/// The links' tree: names, each link's joint to its parent, and the root.
struct Tree<'n> {
    by_name: HashMap<&'n str, usize>,
    parent_joint: Vec<Option<usize>>,
    root: usize,
}

impl<'n> Tree<'n> {
    fn of(
        src: &Source<'_>,
        robot: Node<'_, '_>,
        links: &[Node<'n, '_>],
        joints: &[JointElem<'_, '_>],
    ) -> Result<Self> {
        let mut by_name: HashMap<&str, usize> = HashMap::new();
        for (i, node) in links.iter().enumerate() {
            let name = src.required(*node, "name")?;
            if by_name.insert(name, i).is_some() {
                return Err(src.error(*node, format!("a second link named '{name}'")));
            }
        }
        // Each child's joint, and each link's child joints in file order.
        let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
        for (k, j) in joints.iter().enumerate() {
            let find = |name: &str, role: &str| {
                by_name.get(name).copied().ok_or_else(|| {
                    src.error(
                        j.node,
                        format!("its {role} link '{name}' is not a <link> of this robot"),
                    )
                })
            };
            find(&j.parent, "parent")?;
            let child = find(&j.child, "child")?;
            if let Some(other) = parent_joint[child] {
                return Err(src.error(
                    j.node,
                    format!(
                        "link '{}' already has a parent, through joint '{}' (line {}): a URDF robot is a tree",
                        j.child,
                        joints[other].node.attribute("name").unwrap_or("?"),
                        src.line(joints[other].node)
                    ),
                ));
            }
            parent_joint[child] = Some(k);
        }
        let roots: Vec<usize> = (0..links.len())
            .filter(|&i| parent_joint[i].is_none())
            .collect();
        let root = match roots.as_slice() {
            [root] => *root,
            [] => {
                return Err(src.error(
                    robot,
                    "no root link: every link is some joint's child (a cycle)",
                ));
            }
            many => {
                let names: Vec<&str> = many
                    .iter()
                    .map(|&i| links[i].attribute("name").unwrap_or("?"))
                    .collect();
                return Err(src.error(
                    robot,
                    format!(
                        "{} links have no parent ({}): a URDF robot is one tree",
                        names.len(),
                        names.join(", ")
                    ),
                ));
            }
        };
        Ok(Self {
            by_name,
            parent_joint,
            root,
        })
    }
}

/// A `<joint>`'s parent, child and kind (`None`: fixed).
fn joint_elem<'a, 'i>(src: &Source<'_>, node: Node<'a, 'i>) -> Result<JointElem<'a, 'i>> {
    let name = src.required(node, "name")?;
    let link_of = |tag: &str| -> Result<String> {
        let elem = Source::elements(node)
            .find(|c| c.has_tag_name(tag))
            .ok_or_else(|| src.error(node, format!("joint '{name}' has no <{tag} link=...>")))?;
        Ok(src.required(elem, "link")?.to_owned())
    };
    let parent = link_of("parent")?;
    let child = link_of("child")?;
    let kind = match src.required(node, "type")? {
        "revolute" | "continuous" => {
            let axis = match Source::elements(node).find(|c| c.has_tag_name("axis")) {
                // URDF's default axis is x.
                None => Vec3::X,
                Some(a) => {
                    let v = src.vec3(a, "xyz")?.unwrap_or(Vec3::X);
                    v.try_normalize()
                        .ok_or_else(|| src.attr_error(a, "xyz", "the axis has zero length"))?
                }
            };
            Some(LinkJointKind::Hinge { axis })
        }
        "spherical" => Some(LinkJointKind::Ball),
        "fixed" => None,
        "prismatic" | "planar" | "floating" => {
            return Err(src.error(
                node,
                format!(
                    "joint '{name}' is {}: not supported (characters have rotational joints, and only the root floats)",
                    node.attribute("type").unwrap_or("?")
                ),
            ));
        }
        other => {
            return Err(src.error(
                node,
                format!("joint '{name}': unknown type '{other}' (expected revolute, continuous, fixed or spherical)"),
            ));
        }
    };
    for c in Source::elements(node) {
        match c.tag_name().name() {
            "parent" | "child" | "origin" | "axis" | "limit" | "dynamics" | "calibration"
            | "safety_controller" => {}
            "mimic" => {
                return Err(src.error(
                    c,
                    format!("joint '{name}': <mimic> couples joints, which is not supported"),
                ));
            }
            other => {
                return Err(src.error(c, format!("joint '{name}': unknown element <{other}>")));
            }
        }
    }
    Ok(JointElem {
        node,
        parent,
        child,
        kind,
    })
}

/// The `<origin xyz rpy>` child of `node` (identity when absent).
fn origin(src: &Source<'_>, node: Node<'_, '_>) -> Result<Transform> {
    let Some(o) = Source::elements(node).find(|c| c.has_tag_name("origin")) else {
        return Ok(Transform::IDENTITY);
    };
    let xyz = src.vec3(o, "xyz")?.unwrap_or(Vec3::ZERO);
    let rpy = src.vec3(o, "rpy")?.unwrap_or(Vec3::ZERO);
    Ok(Transform::new(xyz, rotation_from_rpy(rpy)))
}

/// URDF's roll-pitch-yaw: about the fixed x, then y, then z axes (R = Rz·Ry·Rx).
pub(super) fn rotation_from_rpy(rpy: Vec3) -> Quat {
    Quat::from_euler(EulerRot::ZYX, rpy.z, rpy.y, rpy.x)
}

/// A joint's limits, passive dynamics and kind.
fn link_joint(src: &Source<'_>, node: Node<'_, '_>, kind: LinkJointKind) -> Result<LinkJoint> {
    let name = src.required(node, "name")?.to_owned();
    let mut range_rad = None;
    let mut effort_nm = None;
    if let Some(limit) = Source::elements(node).find(|c| c.has_tag_name("limit")) {
        let lower = src.number(limit, "lower")?;
        let upper = src.number(limit, "upper")?;
        let continuous = node.attribute("type") == Some("continuous");
        if !continuous && matches!(kind, LinkJointKind::Hinge { .. }) {
            let lo = lower.unwrap_or(0.0);
            let hi = upper.unwrap_or(0.0);
            if lo > hi {
                return Err(src.error(limit, format!("lower {lo} is above upper {hi}")));
            }
            range_rad = Some([lo, hi]);
        }
        effort_nm = src.number(limit, "effort")?.filter(|&e| e > 0.0);
    } else if node.attribute("type") == Some("revolute") {
        return Err(src.error(
            node,
            format!("revolute joint '{name}' needs a <limit> (URDF requires one)"),
        ));
    }
    let (damping, friction) = match Source::elements(node).find(|c| c.has_tag_name("dynamics")) {
        None => (0.0, 0.0),
        Some(d) => (
            src.number(d, "damping")?.unwrap_or(0.0),
            src.number(d, "friction")?.unwrap_or(0.0),
        ),
    };
    Ok(LinkJoint {
        name,
        line: src.line(node),
        kind,
        anchor_m: Vec3::ZERO,
        range_rad,
        effort_nm,
        gear: None,
        kp_nm_per_rad: None,
        damping_nm_s_per_rad: damping,
        stiffness_nm_per_rad: 0.0,
        armature_kg_m2: 0.0,
        friction_nm: friction,
    })
}

/// A link's inertial and collision geoms.
fn link_contents(
    src: &Source<'_>,
    node: Node<'_, '_>,
    skipped: &mut Vec<String>,
) -> Result<(Option<Inertial>, Vec<Geom>)> {
    let name = src.required(node, "name")?;
    let mut inertial = None;
    let mut geoms = Vec::new();
    for c in Source::elements(node) {
        match c.tag_name().name() {
            "inertial" => {
                let mass = Source::elements(c)
                    .find(|m| m.has_tag_name("mass"))
                    .ok_or_else(|| {
                        src.error(
                            c,
                            format!("link '{name}': an <inertial> needs <mass value=...>"),
                        )
                    })?;
                let mass_kg = src
                    .number(mass, "value")?
                    .ok_or_else(|| src.error(mass, "needs the attribute 'value'"))?;
                if mass_kg < 0.0 {
                    return Err(src.attr_error(
                        mass,
                        "value",
                        format!("a mass cannot be negative ({mass_kg})"),
                    ));
                }
                inertial = Some(Inertial {
                    mass_kg,
                    com_m: origin(src, c)?.translation,
                });
            }
            "collision" => geoms.push(geom(src, c, name, geoms.len())?),
            "visual" => skipped.push(format!("<visual> of link '{name}' (line {})", src.line(c))),
            other => {
                return Err(src.error(c, format!("link '{name}': unknown element <{other}>")));
            }
        }
    }
    Ok((inertial, geoms))
}

/// One `<collision>`.
fn geom(src: &Source<'_>, node: Node<'_, '_>, link: &str, index: usize) -> Result<Geom> {
    let geometry = Source::elements(node)
        .find(|c| c.has_tag_name("geometry"))
        .ok_or_else(|| {
            src.error(
                node,
                format!("link '{link}': a <collision> needs a <geometry>"),
            )
        })?;
    let shape_node = Source::elements(geometry).next().ok_or_else(|| {
        src.error(
            geometry,
            "is empty (expected sphere, box, cylinder or capsule)",
        )
    })?;
    let need = |attr: &str| -> Result<f32> {
        let v = src
            .number(shape_node, attr)?
            .ok_or_else(|| src.error(shape_node, format!("needs the attribute '{attr}'")))?;
        if v <= 0.0 {
            return Err(src.attr_error(
                shape_node,
                attr,
                format!("expected a positive size, found {v}"),
            ));
        }
        Ok(v)
    };
    let shape = match shape_node.tag_name().name() {
        "sphere" => GeomShape::Sphere {
            radius_m: need("radius")?,
        },
        "box" => {
            let size_m = src
                .vec3(shape_node, "size")?
                .ok_or_else(|| src.error(shape_node, "needs the attribute 'size'"))?;
            if size_m.min_element() <= 0.0 {
                return Err(src.attr_error(shape_node, "size", "every extent must be positive"));
            }
            GeomShape::Box { size_m }
        }
        "cylinder" => GeomShape::Cylinder {
            radius_m: need("radius")?,
            length_m: need("length")?,
        },
        // pybullet's extension: `length` is the part between the hemisphere centres.
        "capsule" => GeomShape::Capsule {
            radius_m: need("radius")?,
            length_m: need("length")?,
        },
        "mesh" => {
            return Err(src.error(
                shape_node,
                format!("link '{link}': collision meshes are not supported (use primitive shapes)"),
            ));
        }
        other => {
            return Err(src.error(
                shape_node,
                format!("link '{link}': unknown geometry <{other}> (expected sphere, box, cylinder or capsule)"),
            ));
        }
    };
    Ok(Geom {
        name: node
            .attribute("name")
            .map_or_else(|| format!("{link} collision {index}"), str::to_owned),
        line: src.line(node),
        shape,
        link_from_geom: origin(src, node)?,
        mass_kg: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Model> {
        parse(&Source::parse("t.urdf", text)?)
    }

    #[test]
    fn rpy_is_roll_then_pitch_then_yaw_about_fixed_axes() {
        // Roll -90° about x takes z to +y (pybullet's humanoid lays its capsules so).
        let q = rotation_from_rpy(Vec3::new(-std::f32::consts::FRAC_PI_2, 0.0, 0.0));
        assert!((q * Vec3::Z - Vec3::Y).length() < 1e-6);
        // Roll 90°, then yaw 90°: x stays x under the roll, then the yaw takes it to y.
        let q = rotation_from_rpy(Vec3::new(
            std::f32::consts::FRAC_PI_2,
            0.0,
            std::f32::consts::FRAC_PI_2,
        ));
        assert!((q * Vec3::X - Vec3::Y).length() < 1e-6);
        // ... and y goes to z under the roll, which the yaw leaves.
        assert!((q * Vec3::Y - Vec3::Z).length() < 1e-6);
    }

    const TWO_LINKS: &str = r#"<robot name="r">
  <link name="a"><inertial><origin xyz="0 0.1 0"/><mass value="2"/></inertial>
    <collision><origin xyz="0 0.1 0"/><geometry><sphere radius="0.1"/></geometry></collision>
    <visual><geometry><sphere radius="0.1"/></geometry></visual></link>
  <link name="b"><collision><geometry><box size="0.1 0.2 0.3"/></geometry></collision></link>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0.5 0"/><axis xyz="0 0 2"/><limit lower="-1" upper="0.5" effort="30" velocity="1"/>
    <dynamics damping="0.5"/></joint>
</robot>"#;

    #[test]
    fn a_two_link_robot_reads_as_written() {
        let m = read(TWO_LINKS).unwrap();
        assert_eq!(m.name, "r");
        assert_eq!(m.links.len(), 2);
        assert_eq!(m.links[0].inertial.unwrap().mass_kg, 2.0);
        assert_eq!(m.links[0].inertial.unwrap().com_m, Vec3::new(0.0, 0.1, 0.0));
        let b = &m.links[1];
        assert_eq!(b.parent, Some(0));
        assert_eq!(b.parent_from_link.translation, Vec3::new(0.0, 0.5, 0.0));
        let j = &b.joints[0];
        assert_eq!(j.kind, LinkJointKind::Hinge { axis: Vec3::Z });
        assert_eq!(j.range_rad, Some([-1.0, 0.5]));
        assert_eq!(j.effort_nm, Some(30.0));
        assert_eq!(j.damping_nm_s_per_rad, 0.5);
        assert_eq!(
            b.geoms[0].shape,
            GeomShape::Box {
                size_m: Vec3::new(0.1, 0.2, 0.3)
            }
        );
        assert_eq!(m.skipped, vec!["<visual> of link 'a' (line 4)".to_owned()]);
    }

    #[test]
    fn refusals_name_the_element_and_its_line() {
        let cases = [
            (
                TWO_LINKS.replace(
                    "<sphere radius=\"0.1\"/></geometry></collision>",
                    "<mesh filename=\"a.stl\"/></geometry></collision>",
                ),
                "t.urdf:3: <mesh>: link 'a': collision meshes are not supported",
            ),
            (
                TWO_LINKS.replace("type=\"revolute\"", "type=\"prismatic\""),
                "t.urdf:6: <joint>: joint 'j' is prismatic: not supported",
            ),
            (
                TWO_LINKS.replace("<dynamics damping=\"0.5\"/>", "<mimic joint=\"k\"/>"),
                "t.urdf:8: <mimic>: joint 'j': <mimic> couples joints",
            ),
            (
                TWO_LINKS.replace("<child link=\"b\"/>", "<child link=\"c\"/>"),
                "t.urdf:6: <joint>: its child link 'c' is not a <link> of this robot",
            ),
            (
                TWO_LINKS.replace("<child link=\"b\"/>", "<child link=\"a\"/>"),
                "t.urdf:1: <robot>: links a are not reachable from the root link 'b' (their joints form a cycle)",
            ),
            (
                TWO_LINKS.replace(
                    "<limit lower=\"-1\" upper=\"0.5\" effort=\"30\" velocity=\"1\"/>",
                    "",
                ),
                "t.urdf:6: <joint>: revolute joint 'j' needs a <limit>",
            ),
            (
                TWO_LINKS.replace("<mass value=\"2\"/>", "<mass value=\"-2\"/>"),
                "t.urdf:2: <mass>: attribute 'value': a mass cannot be negative",
            ),
        ];
        for (text, want) in cases {
            let err = read(&text).unwrap_err().to_string();
            assert!(err.starts_with(want), "expected '{want}...', got '{err}'");
        }
    }
}
