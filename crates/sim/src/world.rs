//! [`SimWorld`]: one character in its own rapier3d world. This is the only module that names
//! rapier types; everything it hands out is plain data ([`CharState`], joint targets, contact
//! flags).
//!
//! Model (docs/PEERS.md §1 and docs/PERFORMANCE.md have the measurements behind each choice):
//! - the character is one reduced-coordinate multibody: a free root, spherical and revolute
//!   joints; a fixed joint becomes an extra collider on its parent's link;
//! - each rigid body's frame is its joint frame (the root's: its centre of mass, see
//!   `root_link_com_m`); its colliders sit at the body offset (each shape where the body puts
//!   it) and carry the shapes' masses (inertia from the shapes); a massless link between two
//!   hinges of an imported body has none;
//! - revolute joints turn about their axis (z for DeepMimic's characters) with hard limits;
//!   spherical joints have none;
//! - friction pairs multiply (0.9 × 0.9 = 0.81, as Bullet), restitution 0, no sleeping,
//!   parent–child contacts off (across massless links too) and the character's contact
//!   exclusions, other self-contacts on, a static half-space ground at y = 0;
//! - rapier's default joint damping (0.1 on angular DoFs) is zeroed; PD sets its own.

use glam::{Quat, Vec3};
use motion::math::quat_to_rotvec;
use motion::{JointKind, Kinematics, Pose, PoseVel};
use rapier3d::prelude::{ColliderHandle, MultibodyIndex, RigidBodyHandle};
use rapier3d::prelude::{PhysicsWorld, Pose as RPose};

use crate::config::PdMethod;
use crate::pd::{self, JointTarget};
use crate::state::CharState;

/// Gravity (m/s²), DeepMimic's value; defined with the clip tools that assume it.
pub use motion::airborne::GRAVITY_M_PER_S2;

/// A body counts as touching the ground when a contact point is this close (m), as Bullet's
/// contact manager in DeepMimic.
pub const CONTACT_DIST_M: f32 = 0.001;

const GROUND_USER_DATA: u128 = u128::MAX;

#[derive(Clone, Debug)]
struct JointSlot {
    kind: JointKind,
    /// The rigid body carrying this joint's body (the parent's, for fixed joints).
    body: RigidBodyHandle,
    /// The joint's multibody link id (the carrier's, for fixed joints).
    link_id: usize,
    /// First generalized DoF of this joint in the multibody.
    assembly_id: usize,
    /// Joint origin in the carrier's frame (zero unless fixed or the root, whose body frame
    /// sits at its centre of mass).
    joint_local_m: Vec3,
    /// Body centre in the carrier's frame.
    body_local_m: Vec3,
    /// The parent joint's carrier body (root: itself).
    parent_body: RigidBodyHandle,
    kp: f32,
    kd: f32,
    torque_limit_nm: Option<f32>,
    /// A revolute joint's axis, in its parent's frame as in its own (z otherwise).
    axis: Vec3,
    /// A revolute joint's passive spring toward angle 0 (N·m/rad).
    passive_stiffness_nm_per_rad: f32,
    /// Rotor inertia on each DoF (kg·m²).
    armature_kg_m2: f32,
}

/// The implicit spring of a joint's DoF for this step: the PD's (stiffness `kp · scale`,
/// rest at `target`), joined with a revolute joint's passive spring toward angle 0 into one
/// spring of both stiffnesses whose rest angle is their weighted mean (exactly the sum of the
/// two linear springs).
fn spring(slot: &JointSlot, scale: f32, target: f32) -> (f32, f32) {
    let kp = slot.kp * scale;
    if slot.passive_stiffness_nm_per_rad == 0.0 {
        return (kp, target);
    }
    let k = kp + slot.passive_stiffness_nm_per_rad;
    (k, kp * target / k)
}

/// Torques of the last physics step, for diagnostics and the torque-limit measurement.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TorqueReport {
    /// Per joint, the norm of the PD torque of the last step (N·m), from the end-of-step
    /// velocity; 0 for unactuated joints.
    pub torque_nm: Vec<f32>,
}

/// The joint-space dynamics of a character at one state, as the physics engine computes
/// them ([`SimWorld::joint_space_dynamics`]); test support, not part of the API.
#[doc(hidden)]
#[derive(Clone, Debug)]
pub struct JointSpaceDynamics {
    /// Number of generalized DoFs.
    pub ndofs: usize,
    /// The mass matrix, column-major (`ndofs × ndofs`).
    pub mass: Vec<f32>,
    /// The generalized forces of the motion (velocity products) and of gravity; no PD,
    /// damping or contacts.
    pub bias: Vec<f32>,
    /// The generalized velocities.
    pub velocity: Vec<f32>,
    /// Per joint: its first generalized DoF (`None` for fixed joints and a pinned root).
    pub first_dof: Vec<Option<usize>>,
    /// Per joint with its own rigid body (`None` for fixed joints): that body's inertia.
    pub body: Vec<Option<BodyInertia>>,
    /// Gravity (m/s²).
    pub gravity_m_per_s2: Vec3,
}

/// One rigid body's mass properties in the world ([`JointSpaceDynamics`]).
#[doc(hidden)]
#[derive(Clone, Copy, Debug)]
pub struct BodyInertia {
    /// Mass (kg).
    pub mass_kg: f32,
    /// Centre of mass in the world (m).
    pub com_m: Vec3,
    /// Principal moments of inertia about the centre of mass (kg m²).
    pub principal_kg_m2: Vec3,
    /// Orientation of the principal axes in the world.
    pub principal_axes: Quat,
    /// The body frame's origin in the world (m): its joint's position, except for a free
    /// root, whose frame sits at its centre of mass.
    pub frame_origin_m: Vec3,
    /// The body frame's orientation in the world: its joint's frame.
    pub frame_rotation: Quat,
}

/// Whether the root moves freely or is held in place.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RootMode {
    /// A free-floating root (6 DoF), the normal case.
    Free,
    /// The root body is fixed where [`SimWorld::set_state`] puts it (28 DoF for humanoid3d);
    /// used to measure PD tracking without balance.
    Pinned,
}

/// One simulated character.
pub struct SimWorld {
    world: PhysicsWorld,
    slots: Vec<JointSlot>,
    multibody: MultibodyIndex,
    ground: ColliderHandle,
    root_mode: RootMode,
    pd_method: PdMethod,
    dt_secs: f32,
    /// The root link's centre of mass in the root joint's frame: where the root body's frame
    /// origin sits.
    root_com_m: Vec3,
    /// Per joint: PD error and gain scale of the last [`SimWorld::apply_pd`] (scratch).
    last_error: Vec<Vec3>,
    last_scale: Vec<f32>,
    /// Per joint: ground contact after the last step.
    ground_contact: Vec<bool>,
    /// An external force (N) on a body's centre for the next steps: (joint, force).
    push: Option<(usize, Vec3)>,
    /// Contacts turned off beyond parent and child.
    contact_filter: contact_filter::ContactFilter,
}

mod build;
mod contact_filter;

impl SimWorld {
    /// The character's mass (kg) as rapier sees it: the sum over its rigid bodies.
    pub fn total_mass_kg(&self) -> f32 {
        let mut seen: Vec<RigidBodyHandle> = Vec::with_capacity(self.slots.len());
        let mut m = 0.0;
        for s in &self.slots {
            if !seen.contains(&s.body) {
                seen.push(s.body);
                m += self.world.bodies.get(s.body).map_or(0.0, |rb| rb.mass());
            }
        }
        m
    }

    /// Physics step length (s).
    pub fn dt_secs(&self) -> f32 {
        self.dt_secs
    }

    /// Total generalized DoF of the multibody (34 for humanoid3d with a free root).
    pub fn dof(&self) -> usize {
        self.world
            .multibody_joints
            .get_multibody(self.multibody)
            .map_or(0, |mb| mb.ndofs())
    }

    /// Sets the character to `pose` moving with `vel`; `kin` must hold
    /// [`Kinematics::compute_with_vel`] of exactly that pose and velocity.
    ///
    /// # Panics
    /// When `pose`, `vel` or `kin` belong to a character with another number of joints.
    pub fn set_state(&mut self, pose: &Pose, vel: &PoseVel, kin: &Kinematics) {
        let n = self.slots.len();
        assert!(
            pose.joints.len() == n && vel.joints.len() == n && kin.world_from_joint.len() == n,
            "pose, velocity or kinematics of another character"
        );
        let w = &mut self.world;
        let root = &self.slots[0];
        if let Some(rb) = w.bodies.get_mut(root.body) {
            rb.set_position(
                RPose::from_parts(
                    pose.root_pos_m + pose.root_rot * self.root_com_m,
                    pose.root_rot,
                ),
                true,
            );
        }
        let Some(mb) = w.multibody_joints.get_multibody_mut(self.multibody) else {
            return;
        };
        mb.forward_kinematics(&w.bodies, true);
        for (j, slot) in self.slots.iter().enumerate() {
            let Some(link) = mb.link_mut(slot.link_id) else {
                continue;
            };
            match (slot.kind, pose.joints[j]) {
                (JointKind::Spherical, motion::JointCoord::Rotation(q)) => {
                    let d = quat_to_rotvec(q * link.joint.joint_rot().conjugate());
                    link.joint.apply_displacement(&[d.x, d.y, d.z]);
                }
                (JointKind::Revolute, motion::JointCoord::Angle(a)) => {
                    let d = a - link.joint.coords()[3];
                    link.joint.apply_displacement(&[d]);
                }
                _ => {}
            }
        }
        mb.forward_kinematics(&w.bodies, true);
        mb.update_rigid_bodies(&mut w.bodies, true);

        // Generalized velocities: root = (COM linear, angular) in the world; spherical = the
        // angular velocity in the parent joint frame; revolute = the angle rate.
        let root_com = w
            .bodies
            .get(root.body)
            .map_or(Vec3::ZERO, |rb| rb.center_of_mass());
        let v_root = kin.joint_lin_vel_m_per_s[0]
            + kin.ang_vel_rad_per_s[0].cross(root_com - kin.world_from_joint[0].translation);
        {
            let mut gv = mb.generalized_velocity_mut();
            if self.root_mode == RootMode::Free {
                let w0 = vel.root_ang_rad_per_s;
                for (i, x) in [v_root.x, v_root.y, v_root.z, w0.x, w0.y, w0.z]
                    .into_iter()
                    .enumerate()
                {
                    gv[i] = x;
                }
            }
            for (j, slot) in self.slots.iter().enumerate() {
                match (slot.kind, pose.joints[j], vel.joints[j]) {
                    (
                        JointKind::Spherical,
                        motion::JointCoord::Rotation(q),
                        motion::JointRate::Angular(wl),
                    ) => {
                        let wp = q * wl;
                        gv[slot.assembly_id] = wp.x;
                        gv[slot.assembly_id + 1] = wp.y;
                        gv[slot.assembly_id + 2] = wp.z;
                    }
                    (JointKind::Revolute, _, motion::JointRate::Angle(r)) => {
                        gv[slot.assembly_id] = r;
                    }
                    _ => {}
                }
            }
        }
        // Body velocities, so that a state read right away sees them too.
        for (j, slot) in self.slots.iter().enumerate() {
            if slot.kind == JointKind::Fixed || (j == 0 && self.root_mode == RootMode::Pinned) {
                continue;
            }
            if let Some(rb) = w.bodies.get_mut(slot.body) {
                let com = rb.center_of_mass();
                let wj = kin.ang_vel_rad_per_s[j];
                let v = kin.joint_lin_vel_m_per_s[j]
                    + wj.cross(com - kin.world_from_joint[j].translation);
                rb.set_linvel(v, true);
                rb.set_angvel(wj, true);
                rb.reset_forces(true);
                rb.reset_torques(true);
            }
        }
        self.ground_contact.fill(false);
    }

    /// Reads the character's state into `out` (sized by [`CharState::new`]).
    ///
    /// Velocities come from the multibody's generalized velocities through each link's body
    /// Jacobian (`[v_com; ω] = J·q̇`), so they belong to the same instant as the positions:
    /// rapier copies link velocities into the rigid bodies only at the start of the next step,
    /// and reading `RigidBody::linvel` after a step would lag the positions by one physics step.
    pub fn read_state(&self, out: &mut CharState) {
        let mb = self.world.multibody_joints.get_multibody(self.multibody);
        for (j, slot) in self.slots.iter().enumerate() {
            let Some(rb) = self.world.bodies.get(slot.body) else {
                continue;
            };
            let p = rb.position();
            let joint_pos = p.transform_point(slot.joint_local_m);
            let body_pos = p.transform_point(slot.body_local_m);
            let (com_vel, ang_vel) = match mb.filter(|_| rb.is_dynamic()) {
                Some(mb) if slot.link_id < mb.num_links() => {
                    let v = mb.body_jacobian(slot.link_id) * mb.generalized_velocity();
                    (Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]))
                }
                _ => (rb.linvel(), rb.angvel()),
            };
            let com = p.transform_point(rb.local_center_of_mass());
            out.joint_pos_m[j] = joint_pos;
            out.joint_lin_vel_m_per_s[j] = com_vel + ang_vel.cross(joint_pos - com);
            out.body_pos_m[j] = body_pos;
            out.body_rot[j] = p.rotation;
            out.body_lin_vel_m_per_s[j] = com_vel + ang_vel.cross(body_pos - com);
            out.body_ang_vel_rad_per_s[j] = ang_vel;
        }
    }

    /// Sets this physics step's PD forces toward `targets` (one per joint). Call before every
    /// [`SimWorld::step`].
    pub fn apply_pd(&mut self, targets: &[JointTarget]) {
        let w = &mut self.world;
        let Some(mb) = w.multibody_joints.get_multibody_mut(self.multibody) else {
            return;
        };
        let dt = self.dt_secs;
        let explicit = self.pd_method == PdMethod::ExplicitPImplicitD;
        if explicit {
            for slot in &self.slots {
                if let Some(rb) = w.bodies.get_mut(slot.body) {
                    rb.reset_torques(false);
                }
            }
        }
        for (j, slot) in self.slots.iter().enumerate() {
            let (error, vel, dofs) = {
                let Some(link) = mb.link(slot.link_id) else {
                    continue;
                };
                let gv = mb.generalized_velocity();
                match (slot.kind, targets.get(j).copied()) {
                    (JointKind::Spherical, Some(JointTarget::Rotation(q))) => (
                        pd::spherical_error(q, link.joint.joint_rot()),
                        Vec3::new(
                            gv[slot.assembly_id],
                            gv[slot.assembly_id + 1],
                            gv[slot.assembly_id + 2],
                        ),
                        3,
                    ),
                    (JointKind::Revolute, Some(JointTarget::Angle(a))) => (
                        Vec3::new(a - link.joint.coords()[3], 0.0, 0.0),
                        Vec3::new(gv[slot.assembly_id], 0.0, 0.0),
                        1,
                    ),
                    _ => continue,
                }
            };
            let scale = match self.pd_method {
                PdMethod::Spring => 1.0,
                PdMethod::SpringLimited => {
                    let t = pd::predicted_torque(slot.kp, slot.kd, error, vel, dt);
                    pd::limit_scale(t.length(), slot.torque_limit_nm)
                }
                PdMethod::ExplicitPImplicitD => {
                    pd::limit_scale(slot.kp * error.length(), slot.torque_limit_nm)
                }
            };
            self.last_error[j] = error;
            self.last_scale[j] = scale;
            let Some(link) = mb.link_mut(slot.link_id) else {
                continue;
            };
            let coords = link.joint.coords();
            if explicit {
                // The P torque acts on the joint as a couple: +τ on the child, −τ on the
                // parent, in the world frame (the joint's DoFs live in the parent frame).
                let tau_local = if dofs == 3 {
                    slot.kp * scale * error
                } else {
                    // The passive spring pulls toward angle 0, beside the clamped P torque.
                    let passive = slot.passive_stiffness_nm_per_rad * coords[3];
                    motion::math::hinge_ang_vel(slot.axis, slot.kp * scale * error.x - passive)
                };
                let parent_rot = w
                    .bodies
                    .get(slot.parent_body)
                    .map_or(Quat::IDENTITY, |rb| *rb.rotation());
                let tau_world = parent_rot * tau_local;
                if let Some(rb) = w.bodies.get_mut(slot.body) {
                    rb.add_torque(tau_world, false);
                }
                if let Some(rb) = w.bodies.get_mut(slot.parent_body) {
                    rb.add_torque(-tau_world, false);
                }
            } else {
                for i in 0..dofs {
                    let (k, rest) = spring(slot, scale, coords[3 + i] + error[i]);
                    link.joint.set_spring(3 + i, k, rest);
                }
                let damping = mb.damping_mut();
                for i in 0..dofs {
                    damping[slot.assembly_id + i] = slot.kd * scale;
                }
            }
        }
    }

    /// Sets (or with `None` removes) an external force `force_n` (N, world frame) on body
    /// `joint`'s centre, applied at every following [`SimWorld::step`] until removed: a
    /// push. A joint out of range is ignored.
    pub fn set_push(&mut self, push: Option<(usize, Vec3)>) {
        self.push = push.filter(|(j, f)| *j < self.slots.len() && f.is_finite());
    }

    /// The push in effect, if any.
    pub fn push(&self) -> Option<(usize, Vec3)> {
        self.push
    }

    /// Advances one physics step and refreshes the ground-contact flags.
    pub fn step(&mut self) {
        let pushed = self.push.and_then(|(j, force)| {
            let slot = &self.slots[j];
            let rb = self.world.bodies.get_mut(slot.body)?;
            let point = rb.position().transform_point(slot.body_local_m);
            rb.add_force_at_point(force, point, true);
            Some(slot.body)
        });
        if self.contact_filter.is_empty() {
            self.world.step();
        } else {
            self.world.step_with_events(&self.contact_filter, &());
        }
        // User forces persist in rapier until reset; the PD never uses forces, and explicit
        // P torques are re-set before every step, so clearing both here is safe.
        if let Some(body) = pushed
            && let Some(rb) = self.world.bodies.get_mut(body)
        {
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        self.ground_contact.fill(false);
        for pair in self.world.narrow_phase.contact_pairs_with(self.ground) {
            let other = if pair.collider1 == self.ground {
                pair.collider2
            } else {
                pair.collider1
            };
            let touching = pair
                .manifolds()
                .iter()
                .any(|m| m.points.iter().any(|p| p.dist <= CONTACT_DIST_M));
            if !touching {
                continue;
            }
            if let Some(c) = self.world.colliders.get(other) {
                let j = c.user_data as usize;
                if let Some(flag) = self.ground_contact.get_mut(j) {
                    *flag = true;
                }
            }
        }
    }

    /// The joint-space dynamics at the current state, from the engine's own code (test
    /// support: `tests/joint_space_dynamics.rs` compares them with an independent
    /// computation). Leaves the mass matrix factored for [`SimWorld::solve_mass_matrix`].
    #[doc(hidden)]
    pub fn joint_space_dynamics(&mut self) -> Option<JointSpaceDynamics> {
        let gravity = self.world.gravity;
        let w = &mut self.world;
        let mb = w.multibody_joints.get_multibody_mut(self.multibody)?;
        let (mass, bias) = mb.debug_joint_space_dynamics(&mut w.bodies, gravity);
        let velocity = mb.generalized_velocity().iter().copied().collect();
        let ndofs = mb.ndofs();
        let mut first_dof = Vec::with_capacity(self.slots.len());
        let mut body = Vec::with_capacity(self.slots.len());
        for (j, slot) in self.slots.iter().enumerate() {
            let own = slot.kind != JointKind::Fixed;
            let moving = own && !(j == 0 && self.root_mode == RootMode::Pinned);
            first_dof.push(moving.then_some(slot.assembly_id));
            body.push(w.bodies.get(slot.body).filter(|_| own).map(|rb| {
                BodyInertia {
                    mass_kg: rb.mass(),
                    com_m: rb.center_of_mass(),
                    principal_kg_m2: rb.mass_properties().local_mprops.principal_inertia(),
                    principal_axes: rb.rotation()
                        * rb.mass_properties()
                            .local_mprops
                            .principal_inertia_local_frame,
                    frame_origin_m: rb.translation(),
                    frame_rotation: *rb.rotation(),
                }
            }));
        }
        Some(JointSpaceDynamics {
            ndofs,
            mass: mass.as_slice().to_vec(),
            bias: bias.as_slice().to_vec(),
            velocity,
            first_dof,
            body,
            gravity_m_per_s2: gravity,
        })
    }

    /// Solves `M x = rhs` in place with the engine's factorisation of the mass matrix of the
    /// last [`SimWorld::joint_space_dynamics`] (test support).
    #[doc(hidden)]
    pub fn solve_mass_matrix(&self, rhs: &mut [f32]) {
        let Some(mb) = self.world.multibody_joints.get_multibody(self.multibody) else {
            return;
        };
        let mut b = rapier3d::na::DVector::from_column_slice(rhs);
        mb.solve_augmented_mass(&mut b);
        rhs.copy_from_slice(b.as_slice());
    }

    /// Per joint: whether its body touched the ground in the last step.
    pub fn ground_contact(&self) -> &[bool] {
        &self.ground_contact
    }

    /// PD torque norms of the last step, computed from the end-of-step joint velocities
    /// (`τ = s·kp·(e − dt·v⁺) − s·kd·v⁺` for the implicit methods; explicit P + implicit D for
    /// the other).
    pub fn torque_report(&self, out: &mut TorqueReport) {
        out.torque_nm.resize(self.slots.len(), 0.0);
        let Some(mb) = self.world.multibody_joints.get_multibody(self.multibody) else {
            return;
        };
        let gv = mb.generalized_velocity();
        for (j, slot) in self.slots.iter().enumerate() {
            let v = match slot.kind {
                JointKind::Spherical => Vec3::new(
                    gv[slot.assembly_id],
                    gv[slot.assembly_id + 1],
                    gv[slot.assembly_id + 2],
                ),
                JointKind::Revolute => Vec3::new(gv[slot.assembly_id], 0.0, 0.0),
                _ => {
                    out.torque_nm[j] = 0.0;
                    continue;
                }
            };
            let s = self.last_scale[j];
            let e = self.last_error[j];
            let t = match self.pd_method {
                PdMethod::ExplicitPImplicitD => slot.kp * s * e - slot.kd * v,
                _ => s * pd::predicted_torque(slot.kp, slot.kd, e, v, self.dt_secs),
            };
            out.torque_nm[j] = t.length();
        }
    }
}
