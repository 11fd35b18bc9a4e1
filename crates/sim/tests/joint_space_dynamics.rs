//! The physics engine's joint-space dynamics of the humanoid against an independent
//! computation: the mass matrix by the composite rigid body algorithm and the bias forces
//! (velocity products and gravity) by recursive Newton-Euler, both written here in plain f64
//! spatial algebra (world axes, about the world origin; Featherstone, *Rigid Body Dynamics
//! Algorithms*, §6.2 and §5.3), on random poses and velocities. The reference reads only the
//! bodies' masses, inertias and frames (where the engine put them) and the generalized
//! velocities; it shares no code with rapier's multibody. rapier computes in f32: the mass
//! matrix agrees within 1e-5 relative in the Frobenius norm, and entry by entry within 2e-5 of
//! √(M_ii·M_jj) (the worst entry over these states, 1.14e-5, comes from products that are
//! bit-identical to stock rapier's); the bias forces within 1e-5 of their largest entry.
//!
//! The generalized coordinates are the simulation's (see `SimWorld::set_state`): a free root's
//! DoFs are its centre of mass's linear velocity and its angular velocity, in world axes; a
//! spherical joint's are the child's angular velocity relative to its parent, in the parent's
//! frame; a revolute joint's is the angle rate about its axis in the parent's frame (z for the
//! humanoid). The same checks run on dm_control's CMU humanoid as imported (hinges about
//! tilted axes, chains of hinges through massless links, several shapes per body, an
//! ellipsoid's hull, armature on every hinge, which adds to the mass matrix's diagonal).
#![allow(clippy::unwrap_used, clippy::expect_used, reason = "test code")]
#![allow(
    clippy::needless_range_loop,
    reason = "index loops follow the algorithms' notation"
)]

mod common;

use glam::{DMat3, DVec3, Quat, Vec3};
use motion::{Character, JointCoord, JointKind, JointRate, Kinematics, Pose, PoseVel};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use sim::{JointSpaceDynamics, RootMode, SimConfig, SimWorld};

/// A spatial vector in world axes about the world origin: angular part first.
#[derive(Clone, Copy, Debug, Default)]
struct Spatial {
    ang: DVec3,
    lin: DVec3,
}

impl Spatial {
    fn add(self, o: Spatial) -> Spatial {
        Spatial {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
    fn scale(self, s: f64) -> Spatial {
        Spatial {
            ang: self.ang * s,
            lin: self.lin * s,
        }
    }
    /// Motion × motion (Featherstone's crm): the rate of a motion vector carried by `self`.
    fn cross_motion(self, m: Spatial) -> Spatial {
        Spatial {
            ang: self.ang.cross(m.ang),
            lin: self.ang.cross(m.lin) + self.lin.cross(m.ang),
        }
    }
    /// Motion × force (Featherstone's crf).
    fn cross_force(self, f: Spatial) -> Spatial {
        Spatial {
            ang: self.ang.cross(f.ang) + self.lin.cross(f.lin),
            lin: self.ang.cross(f.lin),
        }
    }
    /// Motion · force: power.
    fn dot(self, f: Spatial) -> f64 {
        self.ang.dot(f.ang) + self.lin.dot(f.lin)
    }
}

/// A rigid body's spatial inertia about the world origin, from mass `m`, centre of mass `c`
/// and rotational inertia about the centre `i_c`: momentum (L_O, p) of motion (ω, v_O) is
/// p = m (v_O + ω × c), L_O = I_c ω + c × p.
#[derive(Clone, Copy, Debug, Default)]
struct SpatialInertia {
    m: f64,
    /// First moment m·c.
    h: DVec3,
    /// Rotational inertia about the origin: I_c − m [c]×².
    i_o: DMat3,
}

fn skew(v: DVec3) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(0.0, v.z, -v.y),
        DVec3::new(-v.z, 0.0, v.x),
        DVec3::new(v.y, -v.x, 0.0),
    )
}

impl SpatialInertia {
    fn new(m: f64, c: DVec3, i_c: DMat3) -> Self {
        let cx = skew(c);
        Self {
            m,
            h: c * m,
            i_o: i_c - cx * cx * m,
        }
    }
    fn add(self, o: Self) -> Self {
        Self {
            m: self.m + o.m,
            h: self.h + o.h,
            i_o: self.i_o + o.i_o,
        }
    }
    /// Momentum of motion `v`.
    fn apply(&self, v: Spatial) -> Spatial {
        Spatial {
            ang: self.i_o * v.ang + self.h.cross(v.lin),
            lin: v.lin * self.m - self.h.cross(v.ang),
        }
    }
}

fn d(v: Vec3) -> DVec3 {
    v.as_dvec3()
}

/// The reference model of one state: per moving body, its parent body, its DoFs' motion
/// subspaces and their rates' carriers.
struct Reference {
    /// Per body (a joint with its own rigid body), in joint order: parent body.
    parent: Vec<Option<usize>>,
    inertia: Vec<SpatialInertia>,
    /// Per body: (DoF index, motion subspace S, whether S is fixed in the parent body).
    dofs: Vec<Vec<(usize, Spatial, SubspaceRate)>>,
}

#[derive(Clone, Copy, Debug)]
enum SubspaceRate {
    /// Fixed in the world (the free root's linear DoFs).
    Constant,
    /// Fixed in the parent body: Ṡ = V_parent × S.
    ParentBody,
    /// The free root's angular DoF about its moving centre of mass: S = (e, c × e), so
    /// Ṡ = (0, ċ × e).
    RootAngular(DVec3),
}

impl Reference {
    fn new(character: &Character, dyn_: &JointSpaceDynamics) -> Self {
        let n = character.num_joints();
        // Each joint's carrier body: its own, or (fixed joints) its parent's carrier.
        let mut carrier = vec![0usize; n];
        let mut body_of_joint = vec![None; n];
        let mut parent = Vec::new();
        let mut inertia = Vec::new();
        let mut dofs = Vec::new();
        for (j, joint) in character.joints.iter().enumerate() {
            if joint.kind == JointKind::Fixed {
                carrier[j] = carrier[joint.parent.expect("a fixed root")];
                continue;
            }
            let b = parent.len();
            carrier[j] = j;
            body_of_joint[j] = Some(b);
            let parent_body = joint.parent.map(|p| body_of_joint[carrier[p]].unwrap());
            parent.push(parent_body);
            let bi = dyn_.body[j].expect("a moving joint's body");
            let r = DMat3::from_quat(bi.principal_axes.as_dquat());
            let i_c = r * DMat3::from_diagonal(d(bi.principal_kg_m2)) * r.transpose();
            let c = d(bi.com_m);
            inertia.push(SpatialInertia::new(f64::from(bi.mass_kg), c, i_c));

            let mut list = Vec::new();
            if let Some(first) = dyn_.first_dof[j] {
                match joint.kind {
                    JointKind::Free => {
                        let v_com = DVec3::new(
                            f64::from(dyn_.velocity[first]),
                            f64::from(dyn_.velocity[first + 1]),
                            f64::from(dyn_.velocity[first + 2]),
                        );
                        for (k, e) in [DVec3::X, DVec3::Y, DVec3::Z].into_iter().enumerate() {
                            list.push((
                                first + k,
                                Spatial {
                                    ang: DVec3::ZERO,
                                    lin: e,
                                },
                                SubspaceRate::Constant,
                            ));
                        }
                        for (k, e) in [DVec3::X, DVec3::Y, DVec3::Z].into_iter().enumerate() {
                            list.push((
                                first + 3 + k,
                                Spatial {
                                    ang: e,
                                    lin: c.cross(e),
                                },
                                SubspaceRate::RootAngular(v_com.cross(e)),
                            ));
                        }
                    }
                    JointKind::Spherical | JointKind::Revolute => {
                        let p = joint.parent.expect("a jointed root");
                        let parent_frame = dyn_.body[carrier[p]].expect("a parent body");
                        let r_parent = DMat3::from_quat(parent_frame.frame_rotation.as_dquat());
                        let anchor = d(bi.frame_origin_m);
                        let axes: Vec<DVec3> = if joint.kind == JointKind::Spherical {
                            vec![r_parent.x_axis, r_parent.y_axis, r_parent.z_axis]
                        } else {
                            // The hinge's axis is the same in the parent's frame as in its own
                            // (frames are aligned at rest).
                            vec![r_parent * d(joint.axis)]
                        };
                        for (k, a) in axes.into_iter().enumerate() {
                            list.push((
                                first + k,
                                Spatial {
                                    ang: a,
                                    lin: anchor.cross(a),
                                },
                                SubspaceRate::ParentBody,
                            ));
                        }
                    }
                    JointKind::Fixed => {}
                }
            }
            dofs.push(list);
        }
        Self {
            parent,
            inertia,
            dofs,
        }
    }

    fn is_ancestor_or_self(&self, a: usize, mut b: usize) -> bool {
        loop {
            if a == b {
                return true;
            }
            match self.parent[b] {
                Some(p) => b = p,
                None => return false,
            }
        }
    }

    /// The mass matrix by composite rigid bodies: M[a, b] = S_aᵀ · I^c_body(b) · S_b for a
    /// DoF a on an ancestor of (or the same body as) b's body, zero between branches.
    fn mass_matrix(&self, ndofs: usize) -> Vec<f64> {
        let nb = self.parent.len();
        let mut composite = self.inertia.clone();
        for b in (0..nb).rev() {
            if let Some(p) = self.parent[b] {
                composite[p] = composite[p].add(composite[b]);
            }
        }
        let mut m = vec![0.0; ndofs * ndofs];
        for bb in 0..nb {
            for &(kb, sb, _) in &self.dofs[bb] {
                let f = composite[bb].apply(sb);
                for ba in 0..nb {
                    if !self.is_ancestor_or_self(ba, bb) {
                        continue;
                    }
                    for &(ka, sa, _) in &self.dofs[ba] {
                        let v = sa.dot(f);
                        m[ka + kb * ndofs] = v;
                        m[kb + ka * ndofs] = v;
                    }
                }
            }
        }
        m
    }

    /// The generalized bias forces by recursive Newton-Euler at zero generalized
    /// acceleration, negated to rapier's sign: Σ Sᵀ (gravity) − C(q, q̇) q̇.
    fn bias(&self, ndofs: usize, qdot: &[f64], gravity: DVec3) -> Vec<f64> {
        let nb = self.parent.len();
        let mut vel = vec![Spatial::default(); nb];
        let mut acc = vec![Spatial::default(); nb];
        let mut force = vec![Spatial::default(); nb];
        for b in 0..nb {
            let (v_parent, a_parent) = self.parent[b].map_or_else(
                || (Spatial::default(), Spatial::default()),
                |p| (vel[p], acc[p]),
            );
            let mut v = v_parent;
            let mut a = a_parent;
            for &(k, s, rate) in &self.dofs[b] {
                v = v.add(s.scale(qdot[k]));
                let s_dot = match rate {
                    SubspaceRate::Constant => Spatial::default(),
                    SubspaceRate::ParentBody => v_parent.cross_motion(s),
                    SubspaceRate::RootAngular(lin) => Spatial {
                        ang: DVec3::ZERO,
                        lin,
                    },
                };
                a = a.add(s_dot.scale(qdot[k]));
            }
            vel[b] = v;
            acc[b] = a;
            let i = &self.inertia[b];
            let weight = Spatial {
                ang: i.h.cross(gravity),
                lin: gravity * i.m,
            };
            force[b] = i
                .apply(a)
                .add(v.cross_force(i.apply(v)))
                .add(weight.scale(-1.0));
        }
        for b in (0..nb).rev() {
            if let Some(p) = self.parent[b] {
                force[p] = force[p].add(force[b]);
            }
        }
        let mut tau = vec![0.0; ndofs];
        for b in 0..nb {
            for &(k, s, _) in &self.dofs[b] {
                tau[k] = -s.dot(force[b]);
            }
        }
        tau
    }
}

/// About N(0, s²): the sum of 12 uniforms, close enough to a normal for test inputs.
fn normal(rng: &mut Pcg64Mcg, s: f32) -> f32 {
    let u: f32 = (0..12).map(|_| rng.random_range(0.0..1.0f32)).sum();
    (u - 6.0) * s
}

/// A uniformly random rotation (a normalised 4-D Gaussian).
fn random_quat(rng: &mut Pcg64Mcg) -> Quat {
    let v = glam::Vec4::new(
        normal(rng, 1.0),
        normal(rng, 1.0),
        normal(rng, 1.0),
        normal(rng, 1.0),
    );
    Quat::from_vec4(v.normalize())
}

/// A random pose (uniform joint rotations, revolute angles uniform within their limits) and
/// velocity (angular rates about N(0, 2²) rad/s, the root's linear velocity N(0, 1) m/s).
fn random_state(c: &Character, rng: &mut Pcg64Mcg) -> (Pose, PoseVel) {
    let mut pose = Pose::rest(c);
    let mut vel = PoseVel::zero(c);
    pose.root_pos_m = Vec3::new(0.3, 1.0, -0.2);
    pose.root_rot = random_quat(rng);
    vel.root_lin_m_per_s = Vec3::new(normal(rng, 1.0), normal(rng, 1.0), normal(rng, 1.0));
    vel.root_ang_rad_per_s = Vec3::new(normal(rng, 2.0), normal(rng, 2.0), normal(rng, 2.0));
    for (j, joint) in c.joints.iter().enumerate() {
        match joint.kind {
            JointKind::Spherical => {
                pose.joints[j] = JointCoord::Rotation(random_quat(rng));
                let w = Vec3::new(normal(rng, 2.0), normal(rng, 2.0), normal(rng, 2.0));
                vel.joints[j] = JointRate::Angular(w);
            }
            JointKind::Revolute => {
                let [lo, hi] = joint.limits_rad.first().copied().unwrap_or([-1.0, 1.0]);
                pose.joints[j] = JointCoord::Angle(rng.random_range(lo..hi));
                vel.joints[j] = JointRate::Angle(normal(rng, 2.0));
            }
            JointKind::Free | JointKind::Fixed => {}
        }
    }
    (pose, vel)
}

fn check(c: &Character, root_mode: RootMode, cases: usize) {
    let c = c.clone();
    let mut world = SimWorld::new(&c, &SimConfig::default(), root_mode).unwrap();
    let mut kin = Kinematics::new(&c);
    let mut rng = Pcg64Mcg::seed_from_u64(20261224);
    let (mut worst_m, mut worst_b, mut worst_solve) = (0.0f64, 0.0f64, 0.0f64);
    let mut worst_frobenius = 0.0f64;
    for case in 0..cases {
        let (pose, vel) = random_state(&c, &mut rng);
        kin.compute_with_vel(&c, &pose, &vel);
        world.set_state(&pose, &vel, &kin);
        let dyn_ = world.joint_space_dynamics().unwrap();
        let n = dyn_.ndofs;
        let reference = Reference::new(&c, &dyn_);
        let mut m_ref = reference.mass_matrix(n);
        // Armature (rotor inertia) adds to its DoFs' diagonal entries (MuJoCo's definition).
        for (j, joint) in c.joints.iter().enumerate() {
            if let (Some(first), JointKind::Spherical | JointKind::Revolute) =
                (dyn_.first_dof[j], joint.kind)
            {
                for k in first..first + joint.kind.dof() {
                    m_ref[k + k * n] += f64::from(joint.armature_kg_m2);
                }
            }
        }
        let qdot: Vec<f64> = dyn_.velocity.iter().map(|&x| f64::from(x)).collect();
        let b_ref = reference.bias(n, &qdot, d(dyn_.gravity_m_per_s2));

        // Mass matrix: as a whole, and entry by entry against the scale of its row and column.
        let (mut diff2, mut norm2) = (0.0f64, 0.0f64);
        for (a, b) in dyn_.mass.iter().zip(&m_ref) {
            diff2 += (f64::from(*a) - b).powi(2);
            norm2 += b * b;
        }
        let frobenius = (diff2 / norm2).sqrt();
        worst_frobenius = worst_frobenius.max(frobenius);
        assert!(
            frobenius <= 1e-5,
            "{root_mode:?} case {case}: |ΔM| / |M| = {frobenius:.2e}"
        );
        for i in 0..n {
            for j in 0..n {
                let scale = (m_ref[i + i * n] * m_ref[j + j * n]).sqrt();
                let err = (f64::from(dyn_.mass[i + j * n]) - m_ref[i + j * n]).abs() / scale;
                worst_m = worst_m.max(err);
                assert!(
                    err <= 2e-5,
                    "{root_mode:?} case {case}: M[{i},{j}] = {} against {} (relative {err:.2e})",
                    dyn_.mass[i + j * n],
                    m_ref[i + j * n]
                );
            }
        }
        // Bias forces, against the largest of them and of the weights' scale per DoF
        // (√M_ii · |g| · 1 m).
        let b_scale = b_ref.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
        let g_scale = (0..n).fold(0.0f64, |a, i| a.max(m_ref[i + i * n].sqrt()))
            * d(dyn_.gravity_m_per_s2).length();
        for i in 0..n {
            let err = (f64::from(dyn_.bias[i]) - b_ref[i]).abs() / (b_scale + g_scale);
            worst_b = worst_b.max(err);
            assert!(
                err <= 1e-5,
                "{root_mode:?} case {case}: bias[{i}] = {} against {} (relative {err:.2e})",
                dyn_.bias[i],
                b_ref[i]
            );
        }
        // The engine's factorisation solves M x = b with a small backward error.
        let mut x = dyn_.bias.clone();
        world.solve_mass_matrix(&mut x);
        let m_norm = (0..n).fold(0.0f64, |a, i| {
            a.max((0..n).map(|j| f64::from(dyn_.mass[i + j * n]).abs()).sum())
        });
        let x_norm = x.iter().fold(0.0f64, |a, &v| a.max(f64::from(v).abs()));
        for i in 0..n {
            let mx: f64 = (0..n)
                .map(|j| f64::from(dyn_.mass[i + j * n]) * f64::from(x[j]))
                .sum();
            let err = (mx - f64::from(dyn_.bias[i])).abs() / (m_norm * x_norm);
            worst_solve = worst_solve.max(err);
            assert!(
                err <= 1e-5,
                "{root_mode:?} case {case}: (M x - b)[{i}] = {} (relative {err:.2e})",
                mx - f64::from(dyn_.bias[i])
            );
        }
    }
    println!(
        "{root_mode:?}: {cases} states, worst relative error: mass matrix {worst_frobenius:.2e} (entries {worst_m:.2e}), bias {worst_b:.2e}, solve residual {worst_solve:.2e}"
    );
}

#[test]
fn free_root_matches_composite_rigid_body_and_newton_euler() {
    check(&common::humanoid(), RootMode::Free, 200);
}

#[test]
fn pinned_root_matches_composite_rigid_body_and_newton_euler() {
    check(&common::humanoid(), RootMode::Pinned, 100);
}

#[test]
fn imported_cmu_humanoid_matches_composite_rigid_body_and_newton_euler() {
    let Some(c) =
        common::cmu_humanoid("imported_cmu_humanoid_matches_composite_rigid_body_and_newton_euler")
    else {
        return;
    };
    check(&c, RootMode::Free, 100);
    check(&c, RootMode::Pinned, 50);
}
