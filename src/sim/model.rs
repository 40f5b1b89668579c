//! The rapier model of one planar three-leg mechanism (3-PRR, 3-RPR, 3-RRR)
//! at one pose: bodies, joints, actuators and the read-back of pose, joint
//! coordinates, actuator forces and constraint violation. See the module
//! docs of [`crate::sim`] and `docs/model.md` for the topology choice.
//!
//! Every conversion between the analytic core's nalgebra vectors and rapier's
//! glam vectors happens in this file (`to_glam`, `from_glam`).

use super::SimError;
pub use super::settings::*;
use crate::kinematics::design::{Design, Family, Legs};
use crate::kinematics::geometry::{Pose, Rail, V2, angle_diff, cross, wrap_angle};
use crate::kinematics::ik::{PIN, Posture};
use crate::kinematics::legs::{PrrLeg, RprLeg, RrrLeg};
use crate::kinematics::mode::WorkingMode;
use rapier2d_f64::prelude::{
    GenericJoint, ImpulseJointHandle, IntegrationParameters, JointAxis, MassProperties, MotorModel,
    MultibodyJointHandle, PhysicsWorld, Pose as GPose, PrismaticJointBuilder, RevoluteJointBuilder, RigidBodyBuilder,
    RigidBodyHandle, Rotation, Vector,
};

fn to_glam(v: V2) -> Vector {
    Vector::new(v.x, v.y)
}

fn from_glam(v: Vector) -> V2 {
    V2::new(v.x, v.y)
}

/// One leg's geometry, as the simulator builds it.
#[derive(Debug, Clone, Copy)]
enum LegGeom {
    Prr(PrrLeg),
    Rpr(RprLeg),
    Rrr(RrrLeg),
}

fn leg_geoms(design: &Design) -> [LegGeom; 3] {
    match design.legs() {
        Legs::Prr(l) => l.map(LegGeom::Prr),
        Legs::Rpr(l) => l.map(LegGeom::Rpr),
        Legs::Rrr(l) => l.map(LegGeom::Rrr),
    }
}

/// Where the actuator state lives.
#[derive(Debug, Clone, Copy)]
enum Actuators {
    /// Motorised impulse joints (the loop-closing cut of the platform-rooted
    /// topology, or every joint of the all-impulse one): PRR ground–slider
    /// prismatics, RPR cylinder–piston prismatics, RRR ground–proximal
    /// revolutes. `half_angle`: an angular motor on a joint attached to a
    /// multibody link, whose spring rapier writes in `sin(angle/2)` (see
    /// [`Mechanism::set_targets`]).
    Impulse {
        handles: [ImpulseJointHandle; 3],
        axis: JointAxis,
        half_angle: bool,
    },
    /// Motorised multibody joints (the ground-rooted tree); the joint
    /// coordinate is q_i minus the build-time `q0[i]`.
    Multibody {
        handles: [MultibodyJointHandle; 3],
        axis: JointAxis,
    },
    /// Kinematic actuated bodies (PRR sliders, RRR proximal links).
    Kinematic,
}

/// The simulated mechanism: a rapier world holding one planar three-leg
/// mechanism (3-PRR, 3-RPR or 3-RRR; the bodies and joints of each are in
/// the module docs of [`crate::sim`]).
///
/// Frames: everything is in the base frame of `docs/model.md`. Each body is
/// built with rotation 0, so the platform orientation is `theta0` plus the
/// platform body's rotation (unwrapped step by step, so it is continuous).
pub struct Mechanism {
    world: PhysicsWorld,
    design: Design,
    legs: [LegGeom; 3],
    settings: SimSettings,
    mode: WorkingMode,
    theta0: f64,
    /// Platform rotation relative to the build orientation, unwrapped (rad).
    dtheta: f64,
    platform: RigidBodyHandle,
    /// Per leg, the body next to the ground: slider (PRR), cylinder (RPR),
    /// proximal link (RRR). Its origin is A_i.
    first: [RigidBodyHandle; 3],
    /// Per leg, the body next to the platform: link (PRR, origin A_i),
    /// piston (RPR, origin B_i), distal link (RRR, origin C_i).
    second: [RigidBodyHandle; 3],
    actuators: Actuators,
    /// Body-local anchors: B_i on the platform (relative to P), B_i on the
    /// second body, the middle joint on the first body (C_i - A_i for a
    /// 3-RRR, 0 otherwise).
    platform_anchor: [V2; 3],
    second_anchor_b: [V2; 3],
    first_anchor_mid: [V2; 3],
    /// Build-time directions of the RPR legs (unit, in the cylinder's frame).
    axis0: [V2; 3],
    /// Offset of the motor coordinate: rapier's coordinate is `q - q0`
    /// (the build coordinates for a 3-RRR and for multibody motors, 0 for
    /// the PRR's and RPR's impulse motors, whose frames read q itself).
    q0: [f64; 3],
    targets: [f64; 3],
    /// The targets in rapier's motor coordinate, `targets - q0`; for a
    /// 3-RRR unwrapped step by step (the IK angles wrap at ±pi, the motor
    /// coordinate does not).
    motor_targets: [f64; 3],
    target_vels: [f64; 3],
    wrench: [f64; 3],
    steps: u64,
}

impl std::fmt::Debug for Mechanism {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mechanism")
            .field("family", &self.design.family())
            .field("topology", &self.settings.topology)
            .field("actuation", &self.settings.actuation)
            .field("mode", &self.mode)
            .field("steps", &self.steps)
            .field("pose", &self.pose())
            .field("q", &self.q())
            .field("targets", &self.targets)
            .field("wrench", &self.wrench)
            .finish_non_exhaustive()
    }
}

/// The bodies of one mechanism, inserted at the posture (every body at
/// rotation 0, so the joint angles start at 0), with the body-local anchors.
struct Bodies {
    ground: RigidBodyHandle,
    platform: RigidBodyHandle,
    first: [RigidBodyHandle; 3],
    second: [RigidBodyHandle; 3],
    platform_anchor: [V2; 3],
    second_anchor_b: [V2; 3],
    first_anchor_mid: [V2; 3],
}

/// The quasi-static masses of a probe: the actuated body of leg i has the
/// generalised inertia `m[i]` in its coordinate (kg for a slider or a
/// piston, kg·m² for a proximal link), every other body is light.
pub(crate) type QuasiStatic = Option<[f64; 3]>;

impl Bodies {
    fn insert(world: &mut PhysicsWorld, design: &Design, q: &Posture, s: &SimSettings, qs: QuasiStatic) -> Bodies {
        let m = &s.masses;
        let p = q.pose.p();
        let kinematic = s.actuation == Actuation::Kinematic;
        let dynamic = |at: V2, com: V2, mass: f64, inertia: f64| {
            RigidBodyBuilder::dynamic()
                .translation(to_glam(at))
                .additional_mass_properties(MassProperties::new(to_glam(com), mass, inertia))
                .can_sleep(false)
                .build()
        };
        let kinematic_at = |at: V2| {
            RigidBodyBuilder::kinematic_position_based()
                .translation(to_glam(at))
                .can_sleep(false)
                .build()
        };
        let [i_slider, i_link, i_platform] = m.inertias(design);
        let ground = world.insert_body(RigidBodyBuilder::fixed().build());
        let platform = world.insert_body(dynamic(p, V2::zeros(), m.platform_mass, i_platform));
        let (first, second, second_anchor_b, first_anchor_mid);
        match design.legs() {
            Legs::Prr(_) => {
                // The slider masses: `slider_mass`, or the quasi-static k/omega²
                // (its inertia derived from that mass when not given).
                let masses = qs.unwrap_or([m.slider_mass; 3]);
                let i_sl: [f64; 3] = std::array::from_fn(|i| {
                    MassModel {
                        slider_mass: masses[i],
                        ..*m
                    }
                    .inertias(design)[0]
                });
                second = std::array::from_fn(|i| world.insert_body(dynamic(q.a[i], q.l[i] * 0.5, m.link_mass, i_link)));
                first = std::array::from_fn(|i| {
                    if kinematic {
                        world.insert_body(kinematic_at(q.a[i]))
                    } else {
                        world.insert_body(dynamic(q.a[i], V2::zeros(), masses[i], i_sl[i]))
                    }
                });
                second_anchor_b = q.l;
                first_anchor_mid = [V2::zeros(); 3];
            }
            Legs::Rpr(legs) => {
                // Piston i ends at B_i and slides in cylinder i, pivoted at A_i.
                // Quasi-static: the piston's mass sits at A_i (so the leg's
                // rotation carries no heavy mass: the kinetic energy is
                // m_i·rhodot_i²/2 plus light terms), both bodies' inertias light.
                let light = m.link_mass;
                second = std::array::from_fn(|i| {
                    let u = q.l[i];
                    let rho = q.q[i];
                    let body = match qs {
                        Some(ms) => dynamic(q.b[i], -u * rho, ms[i], light * rho * rho / 12.0),
                        None => dynamic(q.b[i], -u * (legs[i].stroke[0] * 0.5), m.slider_mass, i_slider),
                    };
                    world.insert_body(body)
                });
                first = std::array::from_fn(|i| {
                    let u = q.l[i];
                    let body = match qs {
                        Some(_) => dynamic(q.a[i], V2::zeros(), light, light * q.q[i] * q.q[i] / 12.0),
                        None => dynamic(q.a[i], u * (legs[i].stroke[0] * 0.5), m.link_mass, i_link),
                    };
                    world.insert_body(body)
                });
                second_anchor_b = [V2::zeros(); 3];
                first_anchor_mid = [V2::zeros(); 3];
            }
            Legs::Rrr(_) => {
                // Quasi-static: the proximal link's mass sits at its pivot A_i
                // and its inertia about A_i is the generalised inertia.
                second = std::array::from_fn(|i| world.insert_body(dynamic(q.c[i], q.l[i] * 0.5, m.link_mass, i_link)));
                first = std::array::from_fn(|i| {
                    let arm = q.c[i] - q.a[i];
                    if kinematic {
                        world.insert_body(kinematic_at(q.a[i]))
                    } else {
                        let body = match qs {
                            Some(ms) => dynamic(q.a[i], V2::zeros(), ms[i] / arm.norm_squared(), ms[i]),
                            None => dynamic(q.a[i], arm * 0.5, m.slider_mass, i_slider),
                        };
                        world.insert_body(body)
                    }
                });
                second_anchor_b = std::array::from_fn(|i| q.b[i] - q.c[i]);
                first_anchor_mid = std::array::from_fn(|i| q.c[i] - q.a[i]);
            }
        }
        Bodies {
            ground,
            platform,
            first,
            second,
            platform_anchor: std::array::from_fn(|i| q.b[i] - p),
            second_anchor_b,
            first_anchor_mid,
        }
    }
}

/// The joints of one mechanism at its posture, for each topology. Per leg:
/// J1 ground–first body, J2 first–second body, J3 second body–platform
/// (PRR: prismatic, revolute A_i, revolute B_i; RPR: revolute A_i,
/// prismatic, revolute B_i; RRR: revolutes at A_i, C_i and B_i).
struct Joints<'a> {
    legs: [LegGeom; 3],
    q: &'a Posture,
    s: &'a SimSettings,
}

fn revolute(anchor1: V2, anchor2: V2) -> GenericJoint {
    RevoluteJointBuilder::new()
        .local_anchor1(to_glam(anchor1))
        .local_anchor2(to_glam(anchor2))
        .contacts_enabled(false)
        .build()
        .into()
}

impl Joints<'_> {
    fn kinematic(&self) -> bool {
        self.s.actuation == Actuation::Kinematic
    }

    /// J3: revolute at B_i (platform→second body).
    fn rev_b(&self, b: &Bodies, i: usize) -> GenericJoint {
        revolute(b.platform_anchor[i], b.second_anchor_b[i])
    }

    /// J2 of a PRR: revolute at A_i (link→slider).
    fn rev_a(&self) -> GenericJoint {
        revolute(V2::zeros(), V2::zeros())
    }

    /// J2 of a RRR: revolute at C_i, `proximal_first` or distal first.
    fn rev_c(&self, b: &Bodies, i: usize, proximal_first: bool) -> GenericJoint {
        if proximal_first {
            revolute(b.first_anchor_mid[i], V2::zeros())
        } else {
            revolute(V2::zeros(), b.first_anchor_mid[i])
        }
    }

    /// J1 of a RPR: passive revolute at A_i (ground→cylinder).
    fn rpr_base(&self, i: usize) -> GenericJoint {
        revolute(self.q.a[i], V2::zeros())
    }

    /// J1 of a RRR: motorised revolute at A_i (ground→proximal); its
    /// coordinate is the proximal's rotation since the build, so the
    /// target is `q - q0` (0 at the build).
    fn rrr_base(&self, i: usize) -> GenericJoint {
        RevoluteJointBuilder::new()
            .local_anchor1(to_glam(self.q.a[i]))
            .local_anchor2(Vector::ZERO)
            .contacts_enabled(false)
            .motor_model(MotorModel::ForceBased)
            .motor_position(0.0, self.s.k[i], self.s.c[i])
            .build()
            .into()
    }

    /// J2 of a RPR: the motorised prismatic cylinder→piston along the leg.
    /// As an impulse joint its frames are the bodies' origins (A_i on the
    /// cylinder, B_i on the piston), so its coordinate is rho_i; as a
    /// multibody joint the frames must coincide at the build (B_i on both),
    /// so its coordinate is `rho_i - rho_i(build)`.
    fn rpr_leg(&self, i: usize, multibody: bool) -> GenericJoint {
        let u = self.q.l[i];
        let rot = Rotation::new(u.y.atan2(u.x));
        let rho = self.q.q[i];
        let (anchor1, target) = if multibody { (u * rho, 0.0) } else { (V2::zeros(), rho) };
        let mut j: GenericJoint = PrismaticJointBuilder::new(Vector::X)
            .contacts_enabled(false)
            .motor_model(MotorModel::ForceBased)
            .motor_position(target, self.s.k[i], self.s.c[i])
            .build()
            .into();
        j.local_frame1 = GPose::from_parts(to_glam(anchor1), rot);
        j.local_frame2 = GPose::from_parts(Vector::ZERO, rot);
        j
    }

    /// Prismatic along rail i: frame1 on the ground at c_i with x along
    /// e_i, frame2 on the slider at `anchor2` with the same world direction.
    /// The joint coordinate is e_i·(A_i - c_i) = rho_i (impulse joint).
    fn prismatic(&self, i: usize, rail: Rail, anchor2: V2) -> GenericJoint {
        let rot = Rotation::new(rail.angle);
        let mut j: GenericJoint = PrismaticJointBuilder::new(Vector::X)
            .contacts_enabled(false)
            .motor_model(MotorModel::ForceBased)
            .motor_position(self.q.q[i], self.s.k[i], self.s.c[i])
            .build()
            .into();
        j.local_frame1 = GPose::from_parts(to_glam(rail.c), rot);
        j.local_frame2 = GPose::from_parts(to_glam(anchor2), rot);
        j
    }

    fn rail(&self, i: usize) -> Rail {
        match self.legs[i] {
            LegGeom::Prr(g) => g.rail,
            _ => unreachable!("rails belong to PRR legs"),
        }
    }

    /// The motorised J1 of each leg as impulse joints to the ground (PRR
    /// prismatics, RRR revolutes), or none with kinematic actuators.
    /// `generic`: the first bodies are multibody links.
    fn impulse_actuators(&self, world: &mut PhysicsWorld, b: &Bodies, generic: bool) -> Actuators {
        if self.kinematic() {
            return Actuators::Kinematic;
        }
        match self.legs[0] {
            LegGeom::Prr(_) => Actuators::Impulse {
                handles: std::array::from_fn(|i| {
                    world.insert_impulse_joint(b.ground, b.first[i], self.prismatic(i, self.rail(i), V2::zeros()))
                }),
                axis: JointAxis::LinX,
                half_angle: false,
            },
            _ => Actuators::Impulse {
                handles: std::array::from_fn(|i| world.insert_impulse_joint(b.ground, b.first[i], self.rrr_base(i))),
                axis: JointAxis::AngX,
                half_angle: generic,
            },
        }
    }

    /// The actuated joints close the loops as impulse joints; everything
    /// else is a multibody tree rooted at the platform (and, for the RPR
    /// cylinders, below the actuators, a tree rooted at the ground).
    fn platform_rooted(&self, world: &mut PhysicsWorld, b: &Bodies) -> Actuators {
        match self.legs[0] {
            LegGeom::Rpr(_) => {
                for i in 0..3 {
                    world
                        .insert_multibody_joint(b.platform, b.second[i], self.rev_b(b, i))
                        .expect("tree joint platform→piston");
                    world
                        .insert_multibody_joint(b.ground, b.first[i], self.rpr_base(i))
                        .expect("tree joint ground→cylinder");
                }
                Actuators::Impulse {
                    handles: std::array::from_fn(|i| {
                        world.insert_impulse_joint(b.first[i], b.second[i], self.rpr_leg(i, false))
                    }),
                    axis: JointAxis::LinX,
                    half_angle: false,
                }
            }
            LegGeom::Prr(_) | LegGeom::Rrr(_) => {
                let prr = matches!(self.legs[0], LegGeom::Prr(_));
                for i in 0..3 {
                    world
                        .insert_multibody_joint(b.platform, b.second[i], self.rev_b(b, i))
                        .expect("tree joint platform→link");
                    let mid = if prr { self.rev_a() } else { self.rev_c(b, i, false) };
                    if self.kinematic() {
                        world.insert_impulse_joint(b.second[i], b.first[i], mid);
                    } else {
                        world
                            .insert_multibody_joint(b.second[i], b.first[i], mid)
                            .expect("tree joint link→slider");
                    }
                }
                self.impulse_actuators(world, b, true)
            }
        }
    }

    /// Tree ground→first_i→second_i, second_1→platform; the revolutes of
    /// legs 2 and 3 at the platform close the loops.
    fn ground_rooted(&self, world: &mut PhysicsWorld, b: &Bodies) -> Actuators {
        let mut handles = Vec::with_capacity(3);
        for i in 0..3 {
            match self.legs[i] {
                LegGeom::Prr(g) => {
                    // Multibody coordinates start at 0: put the slider's anchor
                    // at c_i - A_i in its own frame, so q_i = rho_i - rho_i(build).
                    let mut pj = self.prismatic(i, g.rail, g.rail.c - self.q.a[i]);
                    pj.motors[JointAxis::LinX as usize].target_pos = 0.0;
                    handles.push(
                        world
                            .insert_multibody_joint(b.ground, b.first[i], pj)
                            .expect("tree joint ground→slider"),
                    );
                    world
                        .insert_multibody_joint(b.first[i], b.second[i], self.rev_a())
                        .expect("tree joint slider→link");
                }
                LegGeom::Rpr(_) => {
                    world
                        .insert_multibody_joint(b.ground, b.first[i], self.rpr_base(i))
                        .expect("tree joint ground→cylinder");
                    handles.push(
                        world
                            .insert_multibody_joint(b.first[i], b.second[i], self.rpr_leg(i, true))
                            .expect("tree joint cylinder→piston"),
                    );
                }
                LegGeom::Rrr(_) => {
                    handles.push(
                        world
                            .insert_multibody_joint(b.ground, b.first[i], self.rrr_base(i))
                            .expect("tree joint ground→proximal"),
                    );
                    world
                        .insert_multibody_joint(b.first[i], b.second[i], self.rev_c(b, i, true))
                        .expect("tree joint proximal→distal");
                }
            }
        }
        // second_1→platform closes the tree; the other two close loops.
        let mut r = self.rev_b(b, 0);
        r.flip();
        world
            .insert_multibody_joint(b.second[0], b.platform, r)
            .expect("tree joint link→platform");
        for (i, &second) in b.second.iter().enumerate().skip(1) {
            world.insert_impulse_joint(b.platform, second, self.rev_b(b, i));
        }
        let axis = match self.legs[0] {
            LegGeom::Rrr(_) => JointAxis::AngX,
            _ => JointAxis::LinX,
        };
        Actuators::Multibody {
            handles: [handles[0], handles[1], handles[2]],
            axis,
        }
    }

    /// No tree: every joint an impulse joint.
    fn all_impulse(&self, world: &mut PhysicsWorld, b: &Bodies) -> Actuators {
        match self.legs[0] {
            LegGeom::Rpr(_) => {
                let mut handles = Vec::with_capacity(3);
                for i in 0..3 {
                    world.insert_impulse_joint(b.platform, b.second[i], self.rev_b(b, i));
                    handles.push(world.insert_impulse_joint(b.first[i], b.second[i], self.rpr_leg(i, false)));
                }
                for i in 0..3 {
                    world.insert_impulse_joint(b.ground, b.first[i], self.rpr_base(i));
                }
                Actuators::Impulse {
                    handles: [handles[0], handles[1], handles[2]],
                    axis: JointAxis::LinX,
                    half_angle: false,
                }
            }
            LegGeom::Prr(_) | LegGeom::Rrr(_) => {
                let prr = matches!(self.legs[0], LegGeom::Prr(_));
                for i in 0..3 {
                    world.insert_impulse_joint(b.platform, b.second[i], self.rev_b(b, i));
                    let mid = if prr { self.rev_a() } else { self.rev_c(b, i, false) };
                    world.insert_impulse_joint(b.second[i], b.first[i], mid);
                }
                self.impulse_actuators(world, b, false)
            }
        }
    }
}

/// What the family refuses of the settings: kinematic actuators on a 3-RPR.
pub(crate) fn check_family(design: &Design, settings: &SimSettings) -> Result<(), SimError> {
    if settings.actuation == Actuation::Kinematic && design.family() == Family::Rpr {
        return Err(bad(
            "actuation",
            "kinematic for a 3-RPR",
            "spring (a 3-RPR's actuated bodies turn with the legs, so they cannot follow a prescribed path on their own)",
        ));
    }
    Ok(())
}

impl Mechanism {
    /// Builds the mechanism at `pose` in working mode `mode`, at rest, with
    /// the actuator targets at the inverse-kinematics coordinates.
    pub fn new(design: &Design, pose: Pose, mode: WorkingMode, settings: &SimSettings) -> Result<Mechanism, SimError> {
        settings.validate()?;
        Mechanism::with_masses(design, pose, mode, settings, None)
    }

    /// [`Mechanism::new`] with the probe's quasi-static masses when `qs` is
    /// given (see [`QuasiStatic`]), else the settings' mass model.
    pub(crate) fn with_masses(
        design: &Design,
        pose: Pose,
        mode: WorkingMode,
        settings: &SimSettings,
        qs: QuasiStatic,
    ) -> Result<Mechanism, SimError> {
        settings.validate_dynamics()?;
        // The masses come checked: from `masses` (in `LIMITS.mass`, see
        // `new` and `ProbeSettings::validate`) or the quasi-static k/omega²,
        // finite and > 0 for every k and omega in their ranges.
        debug_assert!(qs.is_none_or(|m| m.iter().all(|m| m.is_finite() && *m > 0.0)));
        check_family(design, settings)?;
        let q = design.inverse_pinned(pose, mode, PIN * design.scale())?;
        Ok(Mechanism::from_posture(design, &q, settings, qs))
    }

    fn from_posture(design: &Design, q: &Posture, s: &SimSettings, qs: QuasiStatic) -> Mechanism {
        let mut world = PhysicsWorld {
            gravity: Vector::ZERO,
            integration_parameters: IntegrationParameters {
                dt: s.dt,
                num_solver_iterations: s.substeps,
                num_internal_pgs_iterations: s.pgs_iterations,
                warmstart_joints: s.warmstart_joints,
                ..IntegrationParameters::default()
            },
            ..PhysicsWorld::default()
        };
        let legs = leg_geoms(design);
        let bodies = Bodies::insert(&mut world, design, q, s, qs);
        let joints = Joints { legs, q, s };
        let actuators = match s.topology {
            Topology::PlatformRooted => joints.platform_rooted(&mut world, &bodies),
            Topology::GroundRooted => joints.ground_rooted(&mut world, &bodies),
            Topology::AllImpulse => joints.all_impulse(&mut world, &bodies),
        };
        // The motor coordinate's offset: PRR and RPR impulse motors read
        // rho_i itself; multibody motors and the RRR's revolutes read the
        // motion since the build.
        let q0 = match (design.family(), actuators) {
            (Family::Rrr, _) | (_, Actuators::Multibody { .. }) => q.q,
            _ => [0.0; 3],
        };
        // rapier gives every multibody revolute DoF a damping of 0.1 N·m·s;
        // the mechanism has no joint friction.
        let mb_handles: Vec<MultibodyJointHandle> = world.multibody_joints.iter().map(|(h, ..)| h).collect();
        for h in mb_handles {
            if let Some((mb, _)) = world.multibody_joints.get_mut(h) {
                mb.damping_mut().fill(0.0);
            }
        }
        let Bodies {
            ground: _,
            platform,
            first,
            second,
            platform_anchor,
            second_anchor_b,
            first_anchor_mid,
        } = bodies;
        let mut m = Mechanism {
            world,
            design: design.clone(),
            legs,
            settings: *s,
            mode: q.mode,
            theta0: q.pose.theta,
            dtheta: 0.0,
            platform,
            first,
            second,
            actuators,
            platform_anchor,
            second_anchor_b,
            first_anchor_mid,
            axis0: match design.family() {
                Family::Rpr => q.l,
                _ => [V2::zeros(); 3],
            },
            q0,
            targets: q.q,
            motor_targets: std::array::from_fn(|i| q.q[i] - q0[i]),
            target_vels: [0.0; 3],
            wrench: [0.0; 3],
            steps: 0,
        };
        if let Actuators::Impulse { half_angle: true, .. } = m.actuators {
            // The built motors carry k; the half-angle law needs 2k (target 0).
            m.set_targets(q.q, [0.0; 3]);
        }
        m
    }

    /// The design simulated.
    pub fn design(&self) -> &Design {
        &self.design
    }

    /// The settings the mechanism was built with.
    pub fn settings(&self) -> &SimSettings {
        &self.settings
    }

    /// The working mode the mechanism was assembled in.
    pub fn mode(&self) -> WorkingMode {
        self.mode
    }

    /// Steps taken since the build.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Simulated time since the build (s).
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.settings.dt
    }

    /// The stiffness rapier is given for motor i: k_i, or `2·k_i` for a
    /// half-angle motor, whose torque is then `2k_i·sin((t - a)/2)
    /// = k_i·(t - a)·(1 - (t - a)²/24 + ...)` (see [`Mechanism::set_targets`]).
    fn motor_stiffness(&self, i: usize) -> f64 {
        match self.actuators {
            Actuators::Impulse { half_angle: true, .. } => 2.0 * self.settings.k[i],
            _ => self.settings.k[i],
        }
    }

    /// Sets the actuator targets: positions q (m, or rad for a 3-RRR) and
    /// velocities qdot (the motor's velocity feed-forward). Kinematic
    /// actuated bodies move to `q` over the next step.
    ///
    /// rapier trap (0.36.1, `motor_angular_generic`): an angular motor on an
    /// impulse joint attached to a multibody link (the RRR's platform-rooted
    /// cut) writes its spring as `k·(sin(t/2) - sin(a/2))`, a stiffness of
    /// `k·cos(t/2)/2` in the angle, while the same motor between two rigid
    /// bodies, or on a multibody joint, is linear in the angle. Such motors
    /// carry their target in the joint's ground frame instead (`local_frame1`
    /// turned by t, rapier's target 0) and get the stiffness 2k: the torque
    /// is `2k·sin((t - a)/2)`, a spring k to second order in t - a, at any t.
    /// (The implicit damping rapier adds, dt times the stiffness, is then
    /// 2k·dt rather than k·dt.)
    ///
    /// A 3-RRR's targets are angles in (-pi, pi]; the motor coordinate is
    /// the rotation since the build, unwrapped from one call to the next,
    /// so a proximal link may cross ±pi.
    pub fn set_targets(&mut self, q: [f64; 3], q_dot: [f64; 3]) {
        #[allow(clippy::needless_range_loop)] // i indexes four per-leg arrays
        for i in 0..3 {
            self.motor_targets[i] = match self.legs[i] {
                LegGeom::Rrr(_) => self.motor_targets[i] + angle_diff(q[i], self.targets[i]),
                _ => q[i] - self.q0[i],
            };
        }
        self.targets = q;
        self.target_vels = q_dot;
        let c = self.settings.c;
        match self.actuators {
            Actuators::Impulse {
                handles,
                axis,
                half_angle,
            } => {
                for i in 0..3 {
                    let k = self.motor_stiffness(i);
                    let mut t = self.motor_targets[i];
                    if let Some(j) = self.world.impulse_joints.get_mut(handles[i], true) {
                        if half_angle {
                            j.data.local_frame1 = GPose::from_parts(j.data.local_frame1.translation, Rotation::new(t));
                            t = 0.0;
                        }
                        j.data.set_motor(axis, t, q_dot[i], k, c[i]);
                    }
                }
            }
            Actuators::Multibody { handles, axis } => {
                for i in 0..3 {
                    if let Some((mb, id)) = self.world.multibody_joints.get_mut(handles[i])
                        && let Some(link) = mb.link_mut(id)
                    {
                        link.joint
                            .data
                            .set_motor(axis, self.motor_targets[i], q_dot[i], self.settings.k[i], c[i]);
                    }
                }
            }
            Actuators::Kinematic => {
                for (i, &qi) in q.iter().enumerate() {
                    match self.legs[i] {
                        LegGeom::Prr(g) => {
                            let a = g.rail.point(qi);
                            if let Some(b) = self.world.bodies.get_mut(self.first[i]) {
                                b.set_next_kinematic_translation(to_glam(a));
                            }
                        }
                        LegGeom::Rrr(_) => {
                            let turn = Rotation::new(qi - self.q0[i]);
                            if let Some(b) = self.world.bodies.get_mut(self.first[i]) {
                                b.set_next_kinematic_rotation(turn);
                            }
                        }
                        LegGeom::Rpr(_) => unreachable!("kinematic 3-RPR refused at the build"),
                    }
                }
            }
        }
    }

    /// The actuator targets (m, or rad for a 3-RRR).
    pub fn targets(&self) -> [f64; 3] {
        self.targets
    }

    /// Sets the external wrench `(F_x, F_y, M_z)` (N, N, N·m) acting on the
    /// platform at P; it stays until changed.
    pub fn set_wrench(&mut self, w: [f64; 3]) {
        self.wrench = w;
        if let Some(b) = self.world.bodies.get_mut(self.platform) {
            // rapier accumulates user forces until reset.
            b.reset_forces(true);
            b.reset_torques(true);
            b.add_force(Vector::new(w[0], w[1]), true);
            b.add_torque(w[2], true);
        }
    }

    /// The external wrench on the platform (N, N, N·m).
    pub fn wrench(&self) -> [f64; 3] {
        self.wrench
    }

    /// Advances the simulation by one step of `dt`.
    pub fn step(&mut self) {
        let before = self.platform_angle();
        self.world.step();
        self.steps += 1;
        let after = self.platform_angle();
        self.dtheta += angle_diff(after, before);
    }

    fn platform_angle(&self) -> f64 {
        self.world.bodies[self.platform].rotation().angle()
    }

    fn body_point(&self, h: RigidBodyHandle, local: V2) -> V2 {
        from_glam(self.world.bodies[h].position().transform_point(to_glam(local)))
    }

    /// The velocity (m/s) of the body-local point `local` of body `h`.
    fn point_velocity(&self, h: RigidBodyHandle, local: V2) -> V2 {
        let b = &self.world.bodies[h];
        let arm = self.body_point(h, local) - from_glam(b.center_of_mass());
        let v = from_glam(b.linvel());
        v + V2::new(-arm.y, arm.x) * b.angvel()
    }

    /// The world direction of RPR leg i's cylinder axis.
    fn cylinder_axis(&self, i: usize) -> V2 {
        let r = self.world.bodies[self.first[i]].rotation();
        from_glam(r.transform_vector(to_glam(self.axis0[i])))
    }

    /// The platform pose (m, m, rad); theta is continuous (not wrapped).
    pub fn pose(&self) -> Pose {
        let t = self.world.bodies[self.platform].translation();
        Pose::new(t.x, t.y, self.theta0 + self.dtheta)
    }

    /// Platform rotation since the build (rad), unwrapped: more precise than
    /// `pose().theta - theta0` for small displacements.
    pub fn rotation_since_build(&self) -> f64 {
        self.dtheta
    }

    /// Platform twist `(xdot, ydot, thetadot)` (m/s, m/s, rad/s).
    pub fn twist(&self) -> [f64; 3] {
        let b = &self.world.bodies[self.platform];
        let v = b.linvel();
        [v.x, v.y, b.angvel()]
    }

    /// Platform points B_i (m).
    pub fn platform_points(&self) -> [V2; 3] {
        std::array::from_fn(|i| self.body_point(self.platform, self.platform_anchor[i]))
    }

    /// Actuated joint coordinates q_i: rho_i = e_i·(A_i - c_i) (m) of a
    /// 3-PRR; the leg length along the cylinder axis (m) of a 3-RPR; the
    /// proximal angle (rad, in (-pi, pi]) of a 3-RRR.
    pub fn q(&self) -> [f64; 3] {
        std::array::from_fn(|i| match self.legs[i] {
            LegGeom::Prr(g) => {
                let a = self.body_point(self.first[i], V2::zeros());
                g.rail.e.dot(&(a - g.rail.c))
            }
            LegGeom::Rpr(_) => {
                let a = self.body_point(self.first[i], V2::zeros());
                let b = self.body_point(self.second[i], V2::zeros());
                self.cylinder_axis(i).dot(&(b - a))
            }
            LegGeom::Rrr(_) => {
                let turn = self.world.bodies[self.first[i]].rotation().angle();
                wrap_angle(self.q0[i] + turn)
            }
        })
    }

    /// Joint rates qdot_i (m/s, or rad/s for a 3-RRR).
    pub fn q_dot(&self) -> [f64; 3] {
        std::array::from_fn(|i| match self.legs[i] {
            LegGeom::Prr(g) => g.rail.e.dot(&from_glam(self.world.bodies[self.first[i]].linvel())),
            LegGeom::Rpr(_) => {
                let va = self.point_velocity(self.first[i], V2::zeros());
                let vb = self.point_velocity(self.second[i], V2::zeros());
                self.cylinder_axis(i).dot(&(vb - va))
            }
            LegGeom::Rrr(_) => self.world.bodies[self.first[i]].angvel(),
        })
    }

    /// A length per unit of each actuated coordinate (m per m, or the
    /// proximal length l1_i per rad of a 3-RRR): joint rates times this are
    /// the speeds of the actuated bodies' far ends.
    pub fn q_scale(&self) -> [f64; 3] {
        joint_scale(&self.design)
    }

    /// Actuator forces f_i (N, or N·m for a 3-RRR): the generalised force
    /// each actuator applies along +q_i (`docs/model.md`, "Statics";
    /// `f = -K⁻ᵀ·w` at equilibrium): on the slider along +e_i, on the piston
    /// outwards along the leg, on the proximal link counter-clockwise.
    ///
    /// Impulse-joint motors: rapier keeps the last substep's motor impulse
    /// along the joint axis; the force on the actuated body along +q_i is
    /// `-impulse / h` with `h = dt / substeps` (sign and scale checked
    /// against `f = -K⁻ᵀ·w` and against the motor law in `tests/sim.rs`).
    /// While the targets move with more than one substep, this is the last
    /// substep's force, which includes a lag term (module docs). Multibody
    /// motors do not write their impulse back; their force is the motor law
    /// (see [`Mechanism::motor_law_forces`]). Kinematic actuators: NaN.
    pub fn actuator_forces(&self) -> [f64; 3] {
        match self.actuators {
            Actuators::Impulse { handles, axis, .. } => {
                let sub = self.settings.substep();
                std::array::from_fn(|i| {
                    self.world
                        .impulse_joints
                        .get(handles[i])
                        .map_or(f64::NAN, |j| -j.data.motors[axis as usize].impulse / sub)
                })
            }
            Actuators::Multibody { .. } => self.motor_law_forces(),
            Actuators::Kinematic => [f64::NAN; 3],
        }
    }

    /// The motor law at the current state:
    /// `k·(target - q) + c·(target_vel - qdot)` (N, or N·m), or for a
    /// half-angle motor (see [`Mechanism::set_targets`])
    /// `2k·sin((target - q)/2) + c·(target_vel - qdot)`. Equal to [`Mechanism::actuator_forces`] at
    /// equilibrium.
    pub fn motor_law_forces(&self) -> [f64; 3] {
        let q = self.q();
        let qd = self.q_dot();
        let s = &self.settings;
        let half = matches!(self.actuators, Actuators::Impulse { half_angle: true, .. });
        std::array::from_fn(|i| {
            let damping = s.c[i] * (self.target_vels[i] - qd[i]);
            if half {
                self.motor_stiffness(i) * (0.5 * angle_diff(self.targets[i], q[i])).sin() + damping
            } else {
                let gap = match self.legs[i] {
                    LegGeom::Rrr(_) => angle_diff(self.targets[i], q[i]),
                    _ => self.targets[i] - q[i],
                };
                s.k[i] * gap + damping
            }
        })
    }

    /// The largest violation (m) of the closure constraints. 3-PRR: for
    /// each leg `| |B_i - A_i| - l |` (B_i on the platform, A_i on the
    /// slider), the rail distance `|n_i·(A_i - c_i)|`, and the gaps of the
    /// two revolute joints (platform–link at B_i, link–slider at A_i).
    /// 3-RPR: the gaps of the revolutes at A_i (cylinder–ground) and B_i
    /// (piston–platform), the piston's distance from the cylinder axis and
    /// their relative rotation times the leg length. 3-RRR: the gaps of the
    /// revolutes at A_i, C_i and B_i. NaN if any body state is not finite.
    pub fn constraint_violation(&self) -> f64 {
        let b = self.platform_points();
        let mut worst: f64 = 0.0;
        #[allow(clippy::needless_range_loop)] // i indexes five per-leg arrays
        for i in 0..3 {
            let terms = match self.legs[i] {
                LegGeom::Prr(g) => {
                    let a = self.body_point(self.first[i], V2::zeros());
                    let lb = self.body_point(self.second[i], self.second_anchor_b[i]);
                    let la = self.body_point(self.second[i], V2::zeros());
                    [
                        ((b[i] - a).norm() - g.l).abs(),
                        g.rail.n.dot(&(a - g.rail.c)).abs(),
                        (lb - b[i]).norm(),
                        (la - a).norm(),
                    ]
                }
                LegGeom::Rpr(g) => {
                    let a = self.body_point(self.first[i], V2::zeros());
                    let pb = self.body_point(self.second[i], V2::zeros());
                    let axis = self.cylinder_axis(i);
                    let turn = angle_diff(
                        self.world.bodies[self.second[i]].rotation().angle(),
                        self.world.bodies[self.first[i]].rotation().angle(),
                    );
                    [
                        (a - g.a).norm(),
                        (pb - b[i]).norm(),
                        cross(axis, pb - a).abs(),
                        (turn * (pb - a).norm()).abs(),
                    ]
                }
                LegGeom::Rrr(g) => {
                    let a = self.body_point(self.first[i], V2::zeros());
                    let c1 = self.body_point(self.first[i], self.first_anchor_mid[i]);
                    let c2 = self.body_point(self.second[i], V2::zeros());
                    let db = self.body_point(self.second[i], self.second_anchor_b[i]);
                    [(a - g.a).norm(), (c1 - c2).norm(), (db - b[i]).norm(), 0.0]
                }
            };
            for t in terms {
                if !t.is_finite() {
                    return f64::NAN;
                }
                worst = worst.max(t);
            }
        }
        worst
    }

    /// True when every body's position and velocity is finite.
    pub fn is_finite(&self) -> bool {
        self.world.bodies.iter().all(|(_, b)| {
            let p = b.position();
            p.translation.is_finite() && p.rotation.is_finite() && b.linvel().is_finite() && b.angvel().is_finite()
        })
    }
}
