//! The rapier3d model of the wearer in the exoskeleton, built from the URDF in `sim/models/`.
//!
//! Reduced-coordinate (multibody) joints throughout: impulse joints drift and load the legs
//! unevenly (DESIGN.md, "Measured here"). The trunk hangs from a fixed anchor by a planar
//! multibody joint (forward and vertical translation, pitch), which keeps the whole model in the
//! sagittal plane; hips and knees are chained revolutes. Links joined by URDF `fixed` joints
//! (trunk to pelvis, each exoskeleton link to its segment, foot to shank) are merged into one
//! rigid body, their inertias summed, so the solver sees five bodies.
//!
//! Joint dynamics are set deliberately, never left at rapier's defaults: every multibody DOF
//! gets rapier's default damping of 0.1, which made torques act 5.8 % low, so all damping is
//! zeroed and each joint gets exactly the exoskeleton's viscous coefficient (URDF `<dynamics
//! damping>`) plus the wearer's passive damping; the exoskeleton's Coulomb friction (URDF
//! `<dynamics friction>`) is rapier's per-DOF dry friction; the actuator's reflected rotor inertia
//! is the DOF armature. Joint torques are applied exactly as a torque pair on the two bodies of
//! the joint.

use anyhow::{Context, Result, anyhow, bail};
use exo_frames::{JOINTS, Joint, LEGS, Leg};
use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::prelude::*;
use std::collections::{BTreeMap, HashMap};

/// The simulation step, s (1 kHz, the controller's tick).
pub const DT: f32 = 0.001;
/// Solver iterations per step.
pub const SOLVER_ITERATIONS: usize = 2;
/// Gravity, m/s².
pub const G: f32 = 9.81;

/// The URDF shipped with the simulator.
pub const URDF: &str = include_str!("../models/exo_wearer.urdf");

/// URDF joint names of the four actuated joints, in [`Joint::ALL`] order.
pub const JOINT_NAMES: [&str; JOINTS] = ["left_hip", "left_knee", "right_hip", "right_knee"];

/// Reflected rotor inertia of each actuator, kg m² (URDF has no field for it). For the knee it
/// completes seed 000 Table 1: link inertia about the knee 0.1238 + 0.0462 = I = 0.17 kg m².
/// The hip actuator is assumed to be the same drive.
pub const ARMATURE: [f32; JOINTS] = [0.0462; JOINTS];

/// A box in the world: a chair seat or a stair step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Block {
    /// Centre, m (x forward, z up).
    pub center: [f32; 2],
    /// Half extents, m (x, z).
    pub half: [f32; 2],
}

/// What the world contains besides the floor, and the initial posture.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldSpec {
    /// Chair seat and stair steps.
    pub blocks: Vec<Block>,
    /// Initial pelvis position (x, z), m.
    pub pelvis: [f32; 2],
    /// Initial trunk pitch, rad (forward lean positive).
    pub pitch: f32,
    /// Initial joint angles, rad.
    pub angles: [f32; JOINTS],
    /// Whether the exoskeleton is worn: without it the exo links' inertia, friction and
    /// armature are left out (seed 002's UNCOUPLED condition).
    pub exo_attached: bool,
    /// Wearer passive joint damping added to the exoskeleton's, N m s/rad (seed 002 §7.3 b_h).
    pub passive_damping: [f32; JOINTS],
    /// Friction coefficient of the feet.
    pub foot_friction: f32,
}

/// The state of the model read after a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct State {
    /// Joint angles, rad (conventions.md signs).
    pub angle: [f32; JOINTS],
    /// Joint velocities, rad/s.
    pub velocity: [f32; JOINTS],
    /// Pelvis (x, z), m.
    pub pelvis: [f32; 2],
    /// Pelvis velocity (x, z), m/s.
    pub pelvis_velocity: [f32; 2],
    /// Trunk pitch, rad, forward lean positive.
    pub pitch: f32,
    /// Trunk pitch rate, rad/s.
    pub pitch_rate: f32,
    /// Heel normal contact force per foot, N.
    pub heel: [f32; LEGS],
    /// Toe normal contact force per foot, N.
    pub toe: [f32; LEGS],
    /// Gravity moment of the exoskeleton links distal to each joint, N m (positive in the
    /// positive-angle direction).
    pub exo_gravity: [f32; JOINTS],
}

/// Exoskeleton link mass properties used for the exo gravity moment.
#[derive(Clone, Copy, Debug)]
struct ExoMass {
    /// Body the exo link is merged into.
    body: RigidBodyHandle,
    /// Exo link COM in that body's frame.
    com: Vector,
    mass: f32,
}

/// The model: the rapier world and the handles the simulator needs.
pub struct Model {
    world: PhysicsWorld,
    pelvis: RigidBodyHandle,
    /// Child body of each actuated joint.
    child: [RigidBodyHandle; JOINTS],
    /// Parent body of each actuated joint.
    parent: [RigidBodyHandle; JOINTS],
    /// Joint axis in world coordinates (the model stays planar, so it is constant).
    axis: [Vector; JOINTS],
    /// Multibody link id of each actuated joint, and of the planar root joint.
    link: [usize; JOINTS],
    root_link: usize,
    multibody: MultibodyJointHandle,
    /// Where the planar root's coordinates are zero (the initial pelvis position).
    origin: [f32; 2],
    heel: [ColliderHandle; LEGS],
    toe: [ColliderHandle; LEGS],
    exo: Vec<(usize, ExoMass)>,
    /// Joint anchor (proximal end) per joint: child body and anchor in its frame is the origin.
    total_mass: f32,
    /// Viscous coefficient per joint (exo + wearer), N m s/rad.
    damping: [f32; JOINTS],
    /// Coulomb friction per joint, N m.
    coulomb: [f32; JOINTS],
    /// Every URDF link: its name, the body it is merged into and its pose in that body.
    links: Vec<(String, RigidBodyHandle, Pose)>,
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("total_mass", &self.total_mass)
            .finish_non_exhaustive()
    }
}

fn v3(v: &urdf_rs::Vec3) -> Vector {
    Vector::new(v.0[0] as f32, v.0[1] as f32, v.0[2] as f32)
}

fn pose(p: &urdf_rs::Pose) -> Pose {
    let [r, pch, y] = p.rpy.0;
    let rot = Rotation::from_euler(
        rapier3d::glamx::EulerRot::ZYX,
        y as f32,
        pch as f32,
        r as f32,
    );
    Pose::from_parts(v3(&p.xyz), rot)
}

fn mass_properties(i: &urdf_rs::Inertial) -> MassProperties {
    let t = &i.inertia;
    let m = rapier3d::glamx::Mat3::from_cols_array(&[
        t.ixx as f32,
        t.ixy as f32,
        t.ixz as f32,
        t.ixy as f32,
        t.iyy as f32,
        t.iyz as f32,
        t.ixz as f32,
        t.iyz as f32,
        t.izz as f32,
    ]);
    MassProperties::with_inertia_matrix(Vector::ZERO, i.mass.value as f32, m)
        .transform_by(&pose(&i.origin))
}

fn shape(g: &urdf_rs::Geometry) -> Result<SharedShape> {
    Ok(match g {
        urdf_rs::Geometry::Sphere { radius } => SharedShape::ball(*radius as f32),
        urdf_rs::Geometry::Box { size } => SharedShape::cuboid(
            size.0[0] as f32 / 2.0,
            size.0[1] as f32 / 2.0,
            size.0[2] as f32 / 2.0,
        ),
        urdf_rs::Geometry::Capsule { radius, length } => {
            SharedShape::capsule_z(*length as f32 / 2.0, *radius as f32)
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            SharedShape::cylinder(*length as f32 / 2.0, *radius as f32)
        }
        urdf_rs::Geometry::Mesh { filename, .. } => {
            bail!("mesh collision {filename} is not supported by the exo simulator")
        }
    })
}

/// Collision groups: the body touches the floor, steps and chair, never itself.
fn body_groups() -> InteractionGroups {
    InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And)
}
fn world_groups() -> InteractionGroups {
    InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And)
}

impl Model {
    /// Builds the model from URDF text and a world description.
    pub fn new(urdf: &str, spec: &WorldSpec) -> Result<Self> {
        let robot = urdf_rs::read_from_string(urdf).context("parsing the model URDF")?;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -G);
        world.integration_parameters.dt = DT;
        // Two solver iterations instead of rapier's four: at dt = 1 ms the contacts and joint
        // limits converge well with two, and the step costs half (89 → 41 µs, bench/physics).
        world.integration_parameters.num_solver_iterations = SOLVER_ITERATIONS;

        // Which links are children of which joints.
        let joint_of: HashMap<&str, &urdf_rs::Joint> = robot
            .joints
            .iter()
            .map(|j| (j.child.link.as_str(), j))
            .collect();
        let roots: Vec<&urdf_rs::Link> = robot
            .links
            .iter()
            .filter(|l| !joint_of.contains_key(l.name.as_str()))
            .collect();
        if roots.len() != 1 {
            bail!(
                "the URDF must have exactly one root link, found {}",
                roots.len()
            );
        }
        let root_name = roots[0].name.as_str();

        // Each link's body (the nearest ancestor reached through non-fixed joints) and its pose
        // in that body's frame (link frames are at rest with all joints at zero).
        fn body_of<'a>(
            name: &'a str,
            joint_of: &HashMap<&str, &'a urdf_rs::Joint>,
        ) -> Result<(&'a str, Pose)> {
            let mut pose_in_body = Pose::IDENTITY;
            let mut cur = name;
            for _ in 0..64 {
                match joint_of.get(cur) {
                    Some(j) if matches!(j.joint_type, urdf_rs::JointType::Fixed) => {
                        pose_in_body = pose(&j.origin) * pose_in_body;
                        cur = j.parent.link.as_str();
                    }
                    _ => return Ok((cur, pose_in_body)),
                }
            }
            bail!("the URDF's joint tree has a cycle at {name}")
        }
        // World pose of each body link at zero joint angles, for the initial placement.
        fn world_pose(
            name: &str,
            joint_of: &HashMap<&str, &urdf_rs::Joint>,
            root_pose: Pose,
        ) -> Pose {
            let mut chain = Pose::IDENTITY;
            let mut cur = name;
            for _ in 0..64 {
                match joint_of.get(cur) {
                    Some(j) => {
                        chain = pose(&j.origin) * chain;
                        cur = j.parent.link.as_str();
                    }
                    None => break,
                }
            }
            root_pose * chain
        }

        let root_pose = Pose::from_translation(Vector::new(spec.pelvis[0], 0.0, spec.pelvis[1]));
        let mut group_mass: BTreeMap<&str, MassProperties> = BTreeMap::new();
        let mut exo_links: Vec<(&str, Pose, &urdf_rs::Inertial)> = Vec::new();
        for link in &robot.links {
            let (body, p) = body_of(&link.name, &joint_of)?;
            let is_exo = link.name.contains("exo");
            if is_exo {
                exo_links.push((body, p, &link.inertial));
                if !spec.exo_attached {
                    continue;
                }
            }
            let mp = mass_properties(&link.inertial).transform_by(&p);
            *group_mass.entry(body).or_default() += mp;
        }
        let mut bodies: BTreeMap<&str, RigidBodyHandle> = BTreeMap::new();
        for (name, mp) in &group_mass {
            let rb = RigidBodyBuilder::dynamic()
                .pose(world_pose(name, &joint_of, root_pose))
                .additional_mass_properties(*mp)
                .build();
            bodies.insert(name, world.insert_body(rb));
        }
        let body = |name: &str| -> Result<RigidBodyHandle> {
            bodies
                .get(name)
                .copied()
                .ok_or_else(|| anyhow!("URDF link {name} has no mass"))
        };

        // Colliders, each attached to its link's body; named ones are remembered.
        let mut named: HashMap<String, ColliderHandle> = HashMap::new();
        for link in &robot.links {
            let (b, p) = body_of(&link.name, &joint_of)?;
            for c in &link.collision {
                let col = ColliderBuilder::new(shape(&c.geometry)?)
                    .position(p * pose(&c.origin))
                    .density(0.0)
                    .friction(spec.foot_friction)
                    .collision_groups(body_groups())
                    .build();
                let h = world.insert_collider(col, Some(body(b)?));
                if let Some(n) = &c.name {
                    named.insert(n.clone(), h);
                }
            }
        }
        let collider = |n: &str| -> Result<ColliderHandle> {
            named
                .get(n)
                .copied()
                .ok_or_else(|| anyhow!("the URDF has no collision named {n}"))
        };

        // Ground and blocks.
        let ground = world.insert_body(RigidBodyBuilder::fixed().build());
        world.insert_collider(
            ColliderBuilder::cuboid(50.0, 2.0, 0.5)
                .translation(Vector::new(0.0, 0.0, -0.5))
                .friction(1.0)
                .collision_groups(world_groups())
                .build(),
            Some(ground),
        );
        for b in &spec.blocks {
            world.insert_collider(
                ColliderBuilder::cuboid(b.half[0], 2.0, b.half[1])
                    .translation(Vector::new(b.center[0], 0.0, b.center[1]))
                    .friction(1.0)
                    .collision_groups(world_groups())
                    .build(),
                Some(ground),
            );
        }

        // The planar root: forward and vertical translation and pitch of the pelvis.
        let anchor = world.insert_body(RigidBodyBuilder::fixed().build());
        let pelvis = body(root_name)?;
        let planar = GenericJointBuilder::new(
            JointAxesMask::LIN_Y | JointAxesMask::ANG_X | JointAxesMask::ANG_Z,
        )
        .local_anchor1(Vector::new(spec.pelvis[0], 0.0, spec.pelvis[1]))
        .local_anchor2(Vector::ZERO)
        .build();
        let multibody = world
            .multibody_joints
            .insert(anchor, pelvis, planar, true)
            .ok_or_else(|| anyhow!("cannot attach the pelvis to the planar root"))?;

        // Actuated joints, chained parent to child, in URDF order (parents first).
        let mut handles: HashMap<&str, (MultibodyJointHandle, RigidBodyHandle, RigidBodyHandle)> =
            HashMap::new();
        let mut joint_dynamics: HashMap<&str, (f32, f32)> = HashMap::new();
        let mut pending: Vec<&urdf_rs::Joint> = robot
            .joints
            .iter()
            .filter(|j| !matches!(j.joint_type, urdf_rs::JointType::Fixed))
            .collect();
        let mut inserted: Vec<&str> = vec![root_name];
        while !pending.is_empty() {
            let before = pending.len();
            let mut i = 0;
            while i < pending.len() {
                let j = pending[i];
                let (pb, pp) = body_of(&j.parent.link, &joint_of)?;
                if !inserted.contains(&pb) {
                    i += 1;
                    continue;
                }
                if !matches!(
                    j.joint_type,
                    urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous
                ) {
                    bail!(
                        "joint {} has a type the exo simulator does not model",
                        j.name
                    );
                }
                let origin = pp * pose(&j.origin);
                let axis = origin.rotation * v3(&j.axis.xyz);
                let mut builder = RevoluteJointBuilder::new(axis.normalize())
                    .local_anchor1(origin.translation)
                    .local_anchor2(Vector::ZERO)
                    .contacts_enabled(false);
                if matches!(j.joint_type, urdf_rs::JointType::Revolute) {
                    builder = builder.limits([j.limit.lower as f32, j.limit.upper as f32]);
                }
                let parent = body(pb)?;
                let child = body(&j.child.link)?;
                let h = world
                    .multibody_joints
                    .insert(parent, child, builder.build(), true)
                    .ok_or_else(|| anyhow!("cannot insert joint {}", j.name))?;
                handles.insert(j.name.as_str(), (h, parent, child));
                let (d, f) = j
                    .dynamics
                    .as_ref()
                    .map(|d| (d.damping as f32, d.friction as f32))
                    .unwrap_or((0.0, 0.0));
                joint_dynamics.insert(j.name.as_str(), (d, f));
                inserted.push(j.child.link.as_str());
                pending.remove(i);
            }
            if pending.len() == before {
                bail!("the URDF's joints do not form a tree from {root_name}");
            }
        }

        let mut child = [pelvis; JOINTS];
        let mut parent = [pelvis; JOINTS];
        let mut axis = [Vector::Y; JOINTS];
        let mut link = [0usize; JOINTS];
        let mut damping = [0.0f32; JOINTS];
        let mut coulomb = [0.0f32; JOINTS];
        for (j, name) in JOINT_NAMES.iter().enumerate() {
            let (h, p, c) = handles
                .get(name)
                .copied()
                .ok_or_else(|| anyhow!("the URDF has no joint named {name}"))?;
            let (_, l) = world
                .multibody_joints
                .get(h)
                .ok_or_else(|| anyhow!("joint {name} is not in a multibody"))?;
            child[j] = c;
            parent[j] = p;
            link[j] = l;
            let jd = robot
                .joints
                .iter()
                .find(|x| x.name == *name)
                .map(|x| v3(&x.axis.xyz))
                .unwrap_or(Vector::Y);
            axis[j] = jd.normalize();
            let (d, f) = joint_dynamics.get(name).copied().unwrap_or((0.0, 0.0));
            let (d, f) = if spec.exo_attached {
                (d, f)
            } else {
                (0.0, 0.0)
            };
            damping[j] = d + spec.passive_damping[j];
            coulomb[j] = f;
        }
        let (_, root_link) = world
            .multibody_joints
            .get(multibody)
            .ok_or_else(|| anyhow!("the planar root is not in a multibody"))?;

        let exo = if spec.exo_attached {
            let mut v = Vec::new();
            for (b, p, i) in &exo_links {
                let m = ExoMass {
                    body: body(b)?,
                    com: p.transform_point(v3(&i.origin.xyz)),
                    mass: i.mass.value as f32,
                };
                // The joints that carry this link: every actuated joint whose child is this
                // body or an ancestor of it.
                for (j, c) in child.iter().enumerate() {
                    let carries =
                        *c == m.body || (Joint::ALL[j].is_hip() && child[j + 1] == m.body);
                    if carries {
                        v.push((j, m));
                    }
                }
            }
            v
        } else {
            Vec::new()
        };

        let mut links = Vec::new();
        for link in &robot.links {
            let (b, p) = body_of(&link.name, &joint_of)?;
            links.push((link.name.clone(), body(b)?, p));
        }

        let heel = [collider("left_heel")?, collider("right_heel")?];
        let toe = [collider("left_toe")?, collider("right_toe")?];
        let total_mass = group_mass.values().map(|m| m.mass()).sum();
        let mut model = Self {
            world,
            pelvis,
            child,
            parent,
            axis,
            link,
            root_link,
            multibody,
            origin: spec.pelvis,
            heel,
            toe,
            exo,
            total_mass,
            damping,
            coulomb,
            links,
        };
        model.set_dof_dynamics(spec)?;
        Ok(model)
    }

    /// Zeroes rapier's default DOF damping, then sets ours, the dry friction and the armature;
    /// and places the model in its initial posture.
    fn set_dof_dynamics(&mut self, spec: &WorldSpec) -> Result<()> {
        let (mb, _) = self
            .world
            .multibody_joints
            .get_mut(self.multibody)
            .ok_or_else(|| anyhow!("multibody vanished"))?;
        let n = mb.ndofs();
        for i in 0..n {
            mb.damping_mut()[i] = 0.0;
            mb.armature_mut()[i] = 0.0;
            mb.frictions_mut()[i] = 0.0;
        }
        let mut disp = vec![0.0f32; n];
        let root = mb
            .link(self.root_link)
            .ok_or_else(|| anyhow!("no root link"))?
            .assembly_id();
        // Planar root DOFs in order: x, z, pitch (rotation about +Y: forward lean positive).
        disp[root + 2] = spec.pitch;
        for j in 0..JOINTS {
            let dof = mb
                .link(self.link[j])
                .ok_or_else(|| anyhow!("no link for joint {j}"))?
                .assembly_id();
            mb.damping_mut()[dof] = self.damping[j];
            mb.frictions_mut()[dof] = self.coulomb[j];
            if spec.exo_attached {
                mb.armature_mut()[dof] = ARMATURE[j];
            }
            disp[dof] = spec.angles[j];
        }
        mb.apply_displacements(&disp);
        mb.forward_kinematics(&self.world.bodies, false);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
        Ok(())
    }

    /// Total mass of the model, kg.
    pub fn total_mass(&self) -> f32 {
        self.total_mass
    }

    /// Viscous coefficient acting at each joint (exoskeleton + wearer), N m s/rad.
    pub fn joint_damping(&self) -> [f32; JOINTS] {
        self.damping
    }

    /// Coulomb friction at each joint, N m.
    pub fn joint_coulomb(&self) -> [f32; JOINTS] {
        self.coulomb
    }

    /// Steps the world by [`DT`] with the given joint torques (wearer + actuator + passive
    /// stiffness, N m, positive in the positive-angle direction) and the stabiliser's force
    /// (forward, up, N) and pitch torque (N m) on the pelvis.
    pub fn step(&mut self, joint_torque: &[f32; JOINTS], force: [f32; 2], pitch_torque: f32) {
        for h in self.child.iter().chain(self.parent.iter()) {
            if let Some(rb) = self.world.bodies.get_mut(*h) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
        for j in 0..JOINTS {
            let t = if joint_torque[j].is_finite() {
                joint_torque[j]
            } else {
                0.0
            };
            let axis = self.axis[j];
            if let Some(rb) = self.world.bodies.get_mut(self.child[j]) {
                rb.add_torque(axis * t, true);
            }
            if let Some(rb) = self.world.bodies.get_mut(self.parent[j]) {
                rb.add_torque(-axis * t, true);
            }
        }
        if let Some(rb) = self.world.bodies.get_mut(self.pelvis) {
            rb.add_force(Vector::new(force[0], 0.0, force[1]), true);
            rb.add_torque(Vector::new(0.0, pitch_torque, 0.0), true);
        }
        self.world.step();
    }

    /// Reads joint and trunk state and contact forces.
    pub fn state(&self) -> State {
        let mut s = State::default();
        let Some((mb, _)) = self.world.multibody_joints.get(self.multibody) else {
            return s;
        };
        let vel = mb.generalized_velocity();
        for j in 0..JOINTS {
            if let Some(l) = mb.link(self.link[j]) {
                let dof = l.assembly_id();
                // Revolute joints keep their angle in the first angular coordinate.
                s.angle[j] = l.joint().coords()[3];
                s.velocity[j] = vel.get(dof).copied().unwrap_or(0.0);
            }
        }
        if let Some(l) = mb.link(self.root_link) {
            let c = l.joint().coords();
            let dof = l.assembly_id();
            s.pelvis = [self.origin[0] + c[0], self.origin[1] + c[2]];
            s.pitch = c[4];
            s.pelvis_velocity = [
                vel.get(dof).copied().unwrap_or(0.0),
                vel.get(dof + 1).copied().unwrap_or(0.0),
            ];
            s.pitch_rate = vel.get(dof + 2).copied().unwrap_or(0.0);
        }
        for leg in 0..LEGS {
            s.heel[leg] = self.normal_force(self.heel[leg]);
            s.toe[leg] = self.normal_force(self.toe[leg]);
        }
        for (j, m) in &self.exo {
            if let (Some(rb), Some(jb)) = (
                self.world.bodies.get(m.body),
                self.world.bodies.get(self.child[*j]),
            ) {
                let com = rb.position().transform_point(m.com);
                let pivot = jb.translation();
                let lever = com - pivot;
                // Moment of gravity (0, 0, -m g) about the pivot, projected on the joint axis.
                let moment = lever.cross(Vector::new(0.0, 0.0, -m.mass * G));
                let axis_world = self.axis[*j];
                s.exo_gravity[*j] += moment.dot(axis_world);
            }
        }
        s
    }

    /// World pose of every URDF link, by link name (for the Foxglove `/tf` channel,
    /// `crate::foxglove`).
    pub fn link_poses(&self) -> impl Iterator<Item = (&str, Pose)> + '_ {
        self.links.iter().filter_map(|(name, body, in_body)| {
            let rb = self.world.bodies.get(*body)?;
            Some((name.as_str(), *rb.position() * *in_body))
        })
    }

    /// Normal contact force on one collider, N (friction not included).
    fn normal_force(&self, c: ColliderHandle) -> f32 {
        self.world
            .narrow_phase
            .contact_pairs_with(c)
            .map(|p| p.total_impulse_magnitude())
            .sum::<f32>()
            / DT
    }
}

/// Helper for tests and scenarios: which leg a joint index belongs to.
pub fn leg_of(j: usize) -> Leg {
    Joint::ALL[j % JOINTS].leg()
}
