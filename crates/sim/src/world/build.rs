//! Building a [`SimWorld`]: the physics world and its ground, one rigid body (or extra
//! collider) per joint, the multibody's link ids, and the joints' damping.

use glam::{Quat, Vec3};
use motion::{Character, Joint, JointKind, Kinematics, Pose, PoseVel, Shape};
use rapier3d::prelude::{
    ActiveHooks, CoefficientCombineRule, ColliderBuilder, ColliderHandle, MultibodyIndex,
    RevoluteJointBuilder, RigidBodyBuilder, SharedShape, SphericalJointBuilder,
};
use rapier3d::prelude::{PhysicsWorld, Pose as RPose};

use super::contact_filter::ContactFilter;
use super::{GROUND_USER_DATA, JointSlot, RootMode, SimWorld};
use crate::config::SimConfig;
use crate::error::{Error, Result};

impl SimWorld {
    /// Builds `character` (after [`crate::prepare_character`]) standing in its rest pose.
    pub fn new(character: &Character, config: &SimConfig, root_mode: RootMode) -> Result<Self> {
        config.validate()?;
        let dt_secs = (1.0 / config.sim_hz) as f32;
        let mut w = physics_world(config, dt_secs);
        let ground = insert_ground(&mut w, config);

        let rest = Pose::rest(character);
        let mut kin = Kinematics::new(character);
        kin.compute(character, &rest);

        // The root body's frame sits at its centre of mass, not at the root joint: rapier's
        // free root integrates the frame origin with the linear velocity that its mass matrix
        // treats as the centre of mass's, so any other origin drifts by ω × offset while the
        // root turns (tests/state_velocity.rs). Everything on the root link is placed relative
        // to it.
        let root_com_m = root_link_com_m(character);
        let links = Links {
            character,
            config,
            kin: &kin,
            root_com_m,
            root_mode,
        };
        let mut slots: Vec<JointSlot> = Vec::with_capacity(character.num_joints());
        for (j, joint) in character.joints.iter().enumerate() {
            let slot = links.insert(&mut w, j, joint, &slots)?;
            slots.push(slot);
        }
        let multibody = assign_link_ids(&w, &mut slots)?;
        set_up_multibody(&mut w, multibody, &mut slots, config.tuning.self_collisions)?;
        let contact_filter = contact_filter(&mut w, character, &slots);

        let n = character.num_joints();
        let mut out = Self {
            world: w,
            slots,
            multibody,
            ground,
            root_mode,
            pd_method: config.pd_method,
            dt_secs,
            root_com_m,
            last_error: vec![Vec3::ZERO; n],
            last_scale: vec![1.0; n],
            ground_contact: vec![false; n],
            push: None,
            contact_filter,
        };
        let vel = PoseVel::zero(character);
        kin.compute_with_vel(character, &rest, &vel);
        out.set_state(&rest, &vel, &kin);
        Ok(out)
    }
}

/// An empty world with the configuration's gravity, step and solver settings.
fn physics_world(config: &SimConfig, dt_secs: f32) -> PhysicsWorld {
    let mut w = PhysicsWorld::new();
    w.gravity = Vec3::new(0.0, -super::GRAVITY_M_PER_S2, 0.0);
    let params = &mut w.integration_parameters;
    params.dt = dt_secs;
    params.num_solver_iterations = config.solver_iterations;
    let tuning = &config.tuning;
    params.num_internal_stabilization_iterations = tuning.stabilization_iterations;
    // length_unit is 1 (metres), so the normalized distance is in metres.
    params.normalized_prediction_distance = tuning.prediction_distance_m;
    params.contact_clustering = tuning.contact_clustering;
    w
}

/// The static half-space ground at y = 0 (unbounded, as Bullet's static plane).
fn insert_ground(w: &mut PhysicsWorld, config: &SimConfig) -> ColliderHandle {
    let ground_body = w.insert_body(RigidBodyBuilder::fixed());
    w.insert_collider(
        ColliderBuilder::new(SharedShape::halfspace(Vec3::Y))
            .friction(config.friction)
            .friction_combine_rule(CoefficientCombineRule::Multiply)
            .restitution(0.0)
            .user_data(GROUND_USER_DATA),
        Some(ground_body),
    )
}

fn collider_for(shape: &Shape) -> Result<ColliderBuilder> {
    Ok(match *shape {
        Shape::Sphere { radius_m } => ColliderBuilder::ball(radius_m),
        Shape::Capsule { radius_m, length_m } => {
            ColliderBuilder::capsule_y(0.5 * length_m, radius_m)
        }
        Shape::Box { size_m } => {
            ColliderBuilder::cuboid(0.5 * size_m.x, 0.5 * size_m.y, 0.5 * size_m.z)
        }
        Shape::Cylinder { radius_m, length_m } => {
            ColliderBuilder::cylinder(0.5 * length_m, radius_m)
        }
        Shape::Ellipsoid { radii_m } => ColliderBuilder::convex_hull(&ellipsoid_points(radii_m))
            .ok_or_else(|| {
                Error::Mismatch(format!(
                    "rapier refused the convex hull of the ellipsoid of radii {radii_m}"
                ))
            })?,
    })
}

/// Latitude rings (poles excluded) and points per ring of an ellipsoid's convex hull.
const ELLIPSOID_RINGS: usize = 7;
const ELLIPSOID_SEGMENTS: usize = 16;

/// Points on the ellipsoid of these radii, for its convex hull: the two poles and
/// [`ELLIPSOID_RINGS`] rings of [`ELLIPSOID_SEGMENTS`] points, evenly spaced in latitude and
/// longitude (rapier has no ellipsoid). The hull's volume is 94% of the ellipsoid's; the mass
/// is the body's either way, and its inertia is the hull's.
fn ellipsoid_points(radii_m: Vec3) -> Vec<Vec3> {
    use std::f32::consts::{PI, TAU};
    let mut out = vec![
        Vec3::new(0.0, radii_m.y, 0.0),
        Vec3::new(0.0, -radii_m.y, 0.0),
    ];
    for i in 1..=ELLIPSOID_RINGS {
        let lat = PI * i as f32 / (ELLIPSOID_RINGS + 1) as f32;
        for k in 0..ELLIPSOID_SEGMENTS {
            let lon = TAU * k as f32 / ELLIPSOID_SEGMENTS as f32;
            let unit = Vec3::new(lat.sin() * lon.cos(), lat.cos(), lat.sin() * lon.sin());
            out.push(unit * radii_m);
        }
    }
    out
}

/// The pairs of rigid bodies whose contacts are filtered out (see [`ContactFilter`]): the
/// character's exclusions, and each body with shapes and its nearest ancestor with shapes
/// where massless links lie between them. The colliders of those bodies ask the filter.
fn contact_filter(
    w: &mut PhysicsWorld,
    character: &Character,
    slots: &[JointSlot],
) -> ContactFilter {
    let massless = |j: usize| character.bodies[j].shapes.is_empty();
    let mut pairs: Vec<_> = character
        .contact_exclusions
        .iter()
        .map(|&(a, b)| (slots[a].body, slots[b].body))
        .collect();
    for (j, joint) in character.joints.iter().enumerate() {
        if massless(j) {
            continue;
        }
        let mut ancestor = joint.parent;
        let mut skipped = false;
        while let Some(a) = ancestor
            && massless(a)
        {
            skipped = true;
            ancestor = character.joints[a].parent;
        }
        if let (true, Some(a)) = (skipped, ancestor) {
            pairs.push((slots[j].body, slots[a].body));
        }
    }
    let filter = ContactFilter::new(pairs);
    if !filter.is_empty() {
        for (_, collider) in w.colliders.iter_mut() {
            if collider.parent().is_some_and(|b| filter.involves(b)) {
                collider.set_active_hooks(ActiveHooks::FILTER_CONTACT_PAIRS);
            }
        }
    }
    filter
}

/// The centre of mass (m, in the root joint's frame) of the root's body and of the bodies
/// fixed to it, which share the root's rigid body. Shapes are symmetric, so each body's centre
/// of mass is its offset.
fn root_link_com_m(character: &Character) -> Vec3 {
    let n = character.num_joints();
    // Per joint: its origin in the root joint's frame when it rides on the root link.
    let mut on_root: Vec<Option<Vec3>> = vec![None; n];
    let mut weighted = Vec3::ZERO;
    let mut mass_kg = 0.0;
    for (j, joint) in character.joints.iter().enumerate() {
        let origin = match (joint.kind, joint.parent) {
            (JointKind::Free, None) => Some(Vec3::ZERO),
            (JointKind::Fixed, Some(p)) => on_root
                .get(p)
                .copied()
                .flatten()
                .map(|o| o + joint.offset_m),
            _ => None,
        };
        on_root[j] = origin;
        if let (Some(o), Some(body)) = (origin, character.bodies.get(j)) {
            weighted += body.mass_kg * (o + body.offset_m);
            mass_kg += body.mass_kg;
        }
    }
    if mass_kg > 0.0 {
        weighted / mass_kg
    } else {
        Vec3::ZERO
    }
}

/// What every joint's rigid body and collider are built from.
struct Links<'a> {
    character: &'a Character,
    config: &'a SimConfig,
    /// Forward kinematics of the rest pose.
    kin: &'a Kinematics,
    root_com_m: Vec3,
    root_mode: RootMode,
}

impl Links<'_> {
    /// Inserts joint `j`'s body (its parent's slot is in `slots`) and returns its slot, with
    /// link and assembly ids still to be read from the finished multibody.
    fn insert(
        &self,
        w: &mut PhysicsWorld,
        j: usize,
        joint: &Joint,
        slots: &[JointSlot],
    ) -> Result<JointSlot> {
        match (joint.kind, joint.parent.and_then(|p| slots.get(p))) {
            (JointKind::Free, None) if joint.parent.is_none() => self.insert_root(w, j),
            (JointKind::Fixed, Some(parent)) => self.insert_fixed(w, j, joint, parent),
            (JointKind::Spherical | JointKind::Revolute, Some(parent)) => {
                self.insert_actuated(w, j, joint, parent)
            }
            (kind, _) => Err(Error::Mismatch(format!(
                "joint {:?}: a {} joint {} cannot be simulated",
                joint.name,
                kind.as_str(),
                if joint.parent.is_some() {
                    "with a parent"
                } else {
                    "without a parent"
                }
            ))),
        }
    }

    /// Inserts body `j`'s colliders on rigid body `rb`, the body frame at `body_local_m` in
    /// it: each shape with its mass (inertia from the shape), the ground's friction rule,
    /// tagged with `j`. A massless link has none.
    fn insert_colliders(
        &self,
        w: &mut PhysicsWorld,
        j: usize,
        rb: rapier3d::prelude::RigidBodyHandle,
        body_local_m: Vec3,
    ) -> Result<()> {
        for s in &self.character.bodies[j].shapes {
            let t = s.body_from_shape;
            let builder = collider_for(&s.shape)?
                .mass(s.mass_kg)
                .friction(self.config.friction)
                .friction_combine_rule(CoefficientCombineRule::Multiply)
                .restitution(0.0)
                .user_data(j as u128);
            // A shape centred on its body frame and not turned (DeepMimic's characters) is
            // placed exactly as it always was.
            let builder = if t.translation == Vec3::ZERO && t.rotation == Quat::IDENTITY {
                builder.translation(body_local_m)
            } else {
                builder.position(RPose::from_parts(body_local_m + t.translation, t.rotation))
            };
            w.insert_collider(builder, Some(rb));
        }
        Ok(())
    }

    /// The free root: a rigid body whose frame sits at the root link's centre of mass.
    fn insert_root(&self, w: &mut PhysicsWorld, j: usize) -> Result<JointSlot> {
        let t = self.kin.world_from_joint[j];
        let builder = match self.root_mode {
            RootMode::Free => RigidBodyBuilder::dynamic(),
            RootMode::Pinned => RigidBodyBuilder::fixed(),
        };
        let rb = w.insert_body(
            builder
                .pose(RPose::from_parts(
                    t.translation + t.rotation * self.root_com_m,
                    t.rotation,
                ))
                .can_sleep(false),
        );
        let body_local_m = self.character.bodies[j].offset_m - self.root_com_m;
        self.insert_colliders(w, j, rb, body_local_m)?;
        Ok(JointSlot {
            kind: JointKind::Free,
            body: rb,
            link_id: 0,
            assembly_id: 0,
            joint_local_m: -self.root_com_m,
            body_local_m,
            parent_body: rb,
            kp: 0.0,
            kd: 0.0,
            torque_limit_nm: None,
            axis: Vec3::Z,
            passive_stiffness_nm_per_rad: 0.0,
            armature_kg_m2: 0.0,
        })
    }

    /// A fixed joint: an extra collider on its parent's rigid body.
    fn insert_fixed(
        &self,
        w: &mut PhysicsWorld,
        j: usize,
        joint: &Joint,
        parent: &JointSlot,
    ) -> Result<JointSlot> {
        let joint_local_m = parent.joint_local_m + joint.offset_m;
        let body_local_m = joint_local_m + self.character.bodies[j].offset_m;
        self.insert_colliders(w, j, parent.body, body_local_m)?;
        Ok(JointSlot {
            kind: JointKind::Fixed,
            body: parent.body,
            link_id: parent.link_id,
            assembly_id: 0,
            joint_local_m,
            body_local_m,
            parent_body: parent.body,
            kp: 0.0,
            kd: 0.0,
            torque_limit_nm: None,
            axis: Vec3::Z,
            passive_stiffness_nm_per_rad: 0.0,
            armature_kg_m2: 0.0,
        })
    }

    /// A spherical or revolute joint: its own rigid body, linked to its parent's by a
    /// multibody joint (revolute: about the joint's axis, with the character's limits).
    fn insert_actuated(
        &self,
        w: &mut PhysicsWorld,
        j: usize,
        joint: &Joint,
        parent: &JointSlot,
    ) -> Result<JointSlot> {
        let t = self.kin.world_from_joint[j];
        let rb = w.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(RPose::from_parts(t.translation, t.rotation))
                .can_sleep(false),
        );
        let body_offset_m = self.character.bodies[j].offset_m;
        self.insert_colliders(w, j, rb, body_offset_m)?;
        let anchor1 = parent.joint_local_m + joint.offset_m;
        let handle = if joint.kind == JointKind::Spherical {
            w.insert_multibody_joint(
                parent.body,
                rb,
                SphericalJointBuilder::new()
                    .local_anchor1(anchor1)
                    .local_anchor2(Vec3::ZERO)
                    .contacts_enabled(false),
            )
        } else {
            let mut b = RevoluteJointBuilder::new(joint.axis)
                .local_anchor1(anchor1)
                .local_anchor2(Vec3::ZERO)
                .contacts_enabled(false);
            if let Some([lo, hi]) = joint.limits_rad.first().copied()
                && lo < hi
            {
                b = b.limits([lo, hi]);
            }
            w.insert_multibody_joint(parent.body, rb, b)
        };
        if handle.is_none() {
            return Err(Error::Mismatch(format!(
                "rapier refused the multibody joint {:?}",
                joint.name
            )));
        }
        Ok(JointSlot {
            kind: joint.kind,
            body: rb,
            link_id: 0,
            assembly_id: 0,
            joint_local_m: Vec3::ZERO,
            body_local_m: body_offset_m,
            parent_body: parent.body,
            kp: joint.kp_nm_per_rad,
            kd: joint.kd_nm_s_per_rad,
            torque_limit_nm: joint.torque_limit_nm,
            axis: joint.axis,
            passive_stiffness_nm_per_rad: joint.passive_stiffness_nm_per_rad,
            armature_kg_m2: joint.armature_kg_m2,
        })
    }
}

/// Reads each slot's multibody link id (fixed joints: their carrier's) and returns the one
/// multibody the character forms.
fn assign_link_ids(w: &PhysicsWorld, slots: &mut [JointSlot]) -> Result<MultibodyIndex> {
    let root_link = w
        .multibody_joints
        .rigid_body_link(slots[0].body)
        .copied()
        .ok_or_else(|| Error::Mismatch("the character has no movable joints".into()))?;
    let multibody = root_link.multibody;
    for slot in slots.iter_mut() {
        if slot.kind == JointKind::Fixed {
            continue;
        }
        let link = w
            .multibody_joints
            .rigid_body_link(slot.body)
            .copied()
            .ok_or_else(|| Error::Mismatch("a body is not part of the multibody".into()))?;
        if link.multibody != multibody {
            return Err(Error::Mismatch(
                "the character's joints form more than one tree".into(),
            ));
        }
        slot.link_id = link.id;
    }
    // Fixed joints carry their parent's link id, copied before ids were known.
    for j in 0..slots.len() {
        if slots[j].kind == JointKind::Fixed {
            let carrier = slots[j].body;
            if let Some(s) = slots
                .iter()
                .find(|s| s.body == carrier && s.kind != JointKind::Fixed)
            {
                slots[j].link_id = s.link_id;
            }
        }
    }
    Ok(multibody)
}

/// Settles the root's DoFs, reads the assembly ids, replaces rapier's default joint damping
/// (0.1 on angular DoFs) by each joint's kd, and sets each joint's armature.
fn set_up_multibody(
    w: &mut PhysicsWorld,
    multibody: MultibodyIndex,
    slots: &mut [JointSlot],
    self_collisions: bool,
) -> Result<()> {
    let mb = w
        .multibody_joints
        .get_multibody_mut(multibody)
        .ok_or_else(|| Error::Mismatch("multibody vanished".into()))?;
    if mb.root().rigid_body_handle() != slots[0].body {
        return Err(Error::Mismatch(
            "the multibody's root is not the character's root".into(),
        ));
    }
    // The root's DoFs (6 free, 0 pinned) are settled by the first forward kinematics;
    // assembly ids are read after it.
    mb.forward_kinematics(&w.bodies, true);
    mb.set_self_contacts_enabled(self_collisions);
    mb.damping_mut().fill(0.0);
    for slot in slots.iter_mut() {
        if matches!(slot.kind, JointKind::Spherical | JointKind::Revolute)
            && let Some(link) = mb.link(slot.link_id)
        {
            slot.assembly_id = link.assembly_id();
        }
    }
    for slot in slots.iter() {
        let n = match slot.kind {
            JointKind::Spherical => 3,
            JointKind::Revolute => 1,
            _ => 0,
        };
        for i in 0..n {
            mb.damping_mut()[slot.assembly_id + i] = slot.kd;
            mb.armature_mut()[slot.assembly_id + i] = slot.armature_kg_m2;
        }
    }
    Ok(())
}
