//! The rapier model of one 3-PRR at one pose: bodies, joints, actuators and
//! the read-back of pose, joint coordinates, actuator forces and constraint
//! violation. See the module docs of [`crate::sim`] for the topology choice.
//!
//! Every conversion between the analytic core's nalgebra vectors and rapier's
//! glam vectors happens in this file (`to_glam`, `from_glam`).

use super::SimError;
use crate::kinematics::design::{Design, Legs};
use crate::kinematics::error::number;
use crate::kinematics::geometry::{Pose, Rail, V2, angle_diff};
use crate::kinematics::ik::Posture;
use crate::kinematics::legs::PrrLeg;
use crate::kinematics::mode::WorkingMode;
use rapier2d_f64::prelude::{
    GenericJoint, ImpulseJointHandle, IntegrationParameters, JointAxis, MassProperties, MotorModel,
    MultibodyJointHandle, PhysicsWorld, Pose as GPose, PrismaticJointBuilder, RevoluteJointBuilder, RigidBodyBuilder,
    RigidBodyHandle, Rotation, Vector,
};

/// How the closed chain is cut into a reduced-coordinate tree plus
/// loop-closing impulse joints (see the measured table in [`crate::sim`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Topology {
    /// Multibody tree rooted at the platform (platform→link_i→slider_i
    /// revolutes); the three motorised prismatic joints slider_i–ground are
    /// the loop-closing impulse joints. The default: the most accurate.
    #[default]
    PlatformRooted,
    /// Multibody tree rooted at the ground (ground→slider_i prismatic,
    /// slider_i→link_i revolute, link_1→platform revolute); link_2–platform
    /// and link_3–platform revolutes close the loops as impulse joints.
    GroundRooted,
    /// No multibody: all nine joints are impulse joints.
    AllImpulse,
}

/// How the actuators move the sliders.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Actuation {
    /// Each prismatic joint carries a force-based motor (rapier's
    /// `MotorModel::ForceBased`): a spring of stiffness `k_i` (N/m) and a
    /// damper `c_i` (N·s/m) about its target position and target velocity.
    #[default]
    Spring,
    /// Ideal actuators: the sliders are kinematic bodies that follow the
    /// targets exactly (pure kinematics; no actuator force is measured).
    Kinematic,
}

/// Masses (kg) and moments of inertia about the centre of mass (kg·m²) of
/// the moving bodies. An inertia left `None` is derived from the geometry:
/// link `m·l²/12` (a slender rod, centre of mass at mid-length), platform
/// `m·r²/2` (a disc of radius r), slider `m·(r/4)²/2` (a small block; its
/// rotation is locked by the rail, so this only conditions the solver).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassModel {
    /// Mass of each slider (kg); its centre of mass is at A_i.
    pub slider_mass: f64,
    /// Mass of each link (kg); its centre of mass is at the middle of A_iB_i.
    pub link_mass: f64,
    /// Mass of the platform (kg); its centre of mass is at P.
    pub platform_mass: f64,
    /// Slider inertia (kg·m²), or derived.
    pub slider_inertia: Option<f64>,
    /// Link inertia (kg·m²), or derived.
    pub link_inertia: Option<f64>,
    /// Platform inertia (kg·m²), or derived.
    pub platform_inertia: Option<f64>,
}

impl Default for MassModel {
    fn default() -> Self {
        MassModel {
            slider_mass: 0.5,
            link_mass: 0.2,
            platform_mass: 1.0,
            slider_inertia: None,
            link_inertia: None,
            platform_inertia: None,
        }
    }
}

/// The legs of a 3-PRR design (the family the simulator builds).
pub(crate) fn prr_legs(design: &Design) -> Option<[PrrLeg; 3]> {
    match design.legs() {
        Legs::Prr(l) => Some(*l),
        _ => None,
    }
}

impl MassModel {
    /// The three inertias `[slider, link, platform]` (kg·m²) for `design`
    /// (r its platform's mean radius, l its longest link).
    pub fn inertias(&self, design: &Design) -> [f64; 3] {
        let r = design.platform().mean_radius();
        let l = prr_legs(design).map_or(r, |legs| legs.iter().map(|g| g.l).fold(0.0, f64::max));
        [
            self.slider_inertia
                .unwrap_or(self.slider_mass * (r / 4.0).powi(2) / 2.0),
            self.link_inertia.unwrap_or(self.link_mass * l * l / 12.0),
            self.platform_inertia.unwrap_or(self.platform_mass * r * r / 2.0),
        ]
    }
}

/// Everything that defines the simulated mechanism besides its geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimSettings {
    /// Tree / loop-closure split.
    pub topology: Topology,
    /// Spring motors or ideal (kinematic) actuators.
    pub actuation: Actuation,
    /// Masses and inertias.
    pub masses: MassModel,
    /// Actuator stiffnesses k_i (N/m).
    pub k: [f64; 3],
    /// Actuator damping c_i (N·s/m).
    pub c: [f64; 3],
    /// Time step (s).
    pub dt: f64,
    /// Substeps per step (rapier's `num_solver_iterations`).
    pub substeps: usize,
    /// Projected Gauss–Seidel iterations per substep
    /// (rapier's `num_internal_pgs_iterations`).
    pub pgs_iterations: usize,
    /// Warm-start the impulse joints from the previous step's impulses
    /// (rapier's `warmstart_joints`).
    pub warmstart_joints: bool,
}

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            topology: Topology::PlatformRooted,
            actuation: Actuation::Spring,
            masses: MassModel::default(),
            k: [1.0e4; 3],
            c: [200.0; 3],
            dt: 1.0 / 1000.0,
            substeps: 1,
            pgs_iterations: 4,
            warmstart_joints: false,
        }
    }
}

/// The stated range of every simulator setting (inclusive), in SI units.
/// They keep every simulation finite and bounded in cost; the defaults sit
/// well inside.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Body masses (kg).
    pub mass: (f64, f64),
    /// Moments of inertia (kg·m²).
    pub inertia: (f64, f64),
    /// Actuator stiffness (N/m).
    pub k: (f64, f64),
    /// Actuator damping (N·s/m).
    pub c: (f64, f64),
    /// Time step (s).
    pub dt: (f64, f64),
    /// Substeps per step.
    pub substeps: (usize, usize),
    /// PGS iterations per substep.
    pub pgs_iterations: (usize, usize),
}

/// The ranges of [`SimSettings`].
pub const LIMITS: Limits = Limits {
    mass: (1e-12, 1e6),
    inertia: (1e-18, 1e6),
    k: (1e-3, 1e12),
    c: (0.0, 1e12),
    dt: (1e-7, 10.0),
    substeps: (1, 64),
    pgs_iterations: (1, 1024),
};

/// A range bound for a message: `0`, `1`, `1e12`, `1e-7`.
fn bound(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else {
        format!("{v:e}").trim_end_matches("e0").to_string()
    }
}

/// `v` in `[lo, hi]` (finite), or the error of `field`.
pub(crate) fn in_range(field: &'static str, v: f64, (lo, hi): (f64, f64), unit: &str) -> Result<(), SimError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        Err(bad(
            field,
            number(v),
            &format!("a value in [{}, {}]{unit}", bound(lo), bound(hi)),
        ))
    }
}

/// The most solver work one study may ask for, in units of
/// [`SimSettings::work_per_step`], counted at the step limits (probes
/// × settles × `max_steps`, or the steps of a trajectory).
///
/// Measured with the release binary on one core of this project's 2-core
/// machine (`isoloci run --threads 1`, user time / steps; 2026-12-16):
/// probes that never settle (`calm_steps = 1000`, `tolerance = 1e-15`), at
/// substeps × PGS iterations 1×1, 1×32, 1×128, 1×1024, 4×32, 16×4, 64×1,
/// 64×32: 26.5, 46.7, 147, 792, 207, 440, 1558, 2611 µs per step, that is
/// 0.66 to 0.93 µs per unit; trajectories (physical masses, 1×4, 1×32,
/// 1×256, 8×4, 8×32): 49, 80, 203, 291, 408 µs per step, 0.64 to 1.45 µs
/// per unit (their per-step bookkeeping weighs at low settings).
/// Re-measured on a quieter machine (one probe of 12 settles of 1000 steps,
/// `calm_steps = max_steps = 1000`, `tolerance = 2.3e-10`): 1×32 in 0.43 s,
/// 36 µs per step, 0.58 µs per unit; 4×128 in 3.88 s, 323 µs per step,
/// 0.51 µs per unit. So 4e9 units are 35 minutes to 1.6 hours, about an
/// hour, of one core if every settle runs to its limit;
/// probes that settle (19 to 44 steps at the defaults) take a small
/// fraction of that.
pub const MAX_SIM_WORK: f64 = 4e9;

/// The per-substep cost of a step beyond its PGS iterations, in PGS
/// iterations (fitted to the measurements of [`MAX_SIM_WORK`]: about 25 µs
/// per substep against 0.8 µs per iteration).
pub const SUBSTEP_WORK: f64 = 30.0;

/// `n` in `[lo, hi]`, or the error of `field`.
pub(crate) fn count_in(field: &'static str, n: usize, (lo, hi): (usize, usize)) -> Result<(), SimError> {
    if (lo..=hi).contains(&n) {
        Ok(())
    } else {
        Err(bad(field, n, &format!("{lo}..{hi}")))
    }
}

pub(crate) fn bad(field: &'static str, value: impl std::fmt::Display, expected: &str) -> SimError {
    SimError::BadSettings {
        field,
        value: value.to_string(),
        expected: expected.to_string(),
    }
}

impl SimSettings {
    /// The solver work of one step: `substeps × (pgs_iterations +`
    /// [`SUBSTEP_WORK`]`)`, about 0.8 µs each (see [`MAX_SIM_WORK`]).
    pub fn work_per_step(&self) -> f64 {
        self.substeps as f64 * (self.pgs_iterations as f64 + SUBSTEP_WORK)
    }

    /// Checks that every setting lies in its stated range ([`LIMITS`]);
    /// an error names the setting as the scenario's `sim` table does.
    pub fn validate(&self) -> Result<(), SimError> {
        let m = &self.masses;
        for (field, v) in [
            ("slider_mass", m.slider_mass),
            ("link_mass", m.link_mass),
            ("platform_mass", m.platform_mass),
        ] {
            in_range(field, v, LIMITS.mass, "kg")?;
        }
        for (field, v) in [
            ("slider_inertia", m.slider_inertia),
            ("link_inertia", m.link_inertia),
            ("platform_inertia", m.platform_inertia),
        ] {
            if let Some(v) = v {
                in_range(field, v, LIMITS.inertia, "kg·m²")?;
            }
        }
        self.validate_dynamics()
    }

    /// [`SimSettings::validate`] but for the masses: for a probe, whose
    /// quasi-static masses are derived from k and omega (checked there).
    pub(crate) fn validate_dynamics(&self) -> Result<(), SimError> {
        for i in 0..3 {
            in_range("k", self.k[i], LIMITS.k, "N/m")?;
            in_range("c", self.c[i], LIMITS.c, "N·s/m")?;
        }
        in_range("dt", self.dt, LIMITS.dt, "s")?;
        count_in("substeps", self.substeps, LIMITS.substeps)?;
        count_in("pgs_iterations", self.pgs_iterations, LIMITS.pgs_iterations)?;
        if self.actuation == Actuation::Kinematic && self.topology == Topology::GroundRooted {
            return Err(bad(
                "actuation",
                "kinematic with topology ground_rooted",
                "topology platform_rooted or all_impulse for kinematic actuators",
            ));
        }
        Ok(())
    }

    /// The solver substep h = dt / substeps (s).
    pub fn substep(&self) -> f64 {
        self.dt / self.substeps as f64
    }
}

fn to_glam(v: V2) -> Vector {
    Vector::new(v.x, v.y)
}

fn from_glam(v: Vector) -> V2 {
    V2::new(v.x, v.y)
}

/// Where the actuator state lives.
#[derive(Debug, Clone, Copy)]
enum Actuators {
    /// Motorised prismatic impulse joints slider_i–ground.
    Impulse([ImpulseJointHandle; 3]),
    /// Motorised multibody prismatic joints ground→slider_i; the joint
    /// coordinate q_i is rho_i minus the build-time `rho0[i]`.
    Multibody([MultibodyJointHandle; 3]),
    /// Kinematic sliders.
    Kinematic,
}

/// The simulated mechanism: a rapier world holding one 3-PRR.
///
/// Frames: everything is in the base frame of `docs/model.md`. Each body is
/// built with rotation 0, so the platform orientation is `theta0` plus the
/// platform body's rotation (unwrapped step by step, so it is continuous).
pub struct Mechanism {
    world: PhysicsWorld,
    design: Design,
    legs: [PrrLeg; 3],
    settings: SimSettings,
    mode: WorkingMode,
    theta0: f64,
    /// Platform rotation relative to the build orientation, unwrapped (rad).
    dtheta: f64,
    platform: RigidBodyHandle,
    links: [RigidBodyHandle; 3],
    sliders: [RigidBodyHandle; 3],
    actuators: Actuators,
    /// Body-local anchors: B_i on the platform, B_i on link i (A_i is the
    /// origin of link i and of slider i).
    platform_anchor: [V2; 3],
    link_anchor_b: [V2; 3],
    rho0: [f64; 3],
    targets: [f64; 3],
    target_vels: [f64; 3],
    wrench: [f64; 3],
    steps: u64,
}

impl std::fmt::Debug for Mechanism {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mechanism")
            .field("topology", &self.settings.topology)
            .field("actuation", &self.settings.actuation)
            .field("mode", &self.mode)
            .field("steps", &self.steps)
            .field("pose", &self.pose())
            .field("rho", &self.rho())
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
    links: [RigidBodyHandle; 3],
    sliders: [RigidBodyHandle; 3],
    /// B_i on the platform, relative to P.
    platform_anchor: [V2; 3],
    /// B_i on link i, relative to A_i.
    link_anchor_b: [V2; 3],
}

impl Bodies {
    fn insert(
        world: &mut PhysicsWorld,
        design: &Design,
        q: &Posture,
        s: &SimSettings,
        slider_masses: [f64; 3],
    ) -> Bodies {
        let [_, i_link, i_platform] = s.masses.inertias(design);
        let i_slider: [f64; 3] = std::array::from_fn(|i| {
            MassModel {
                slider_mass: slider_masses[i],
                ..s.masses
            }
            .inertias(design)[0]
        });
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
        let ground = world.insert_body(RigidBodyBuilder::fixed().build());
        let platform = world.insert_body(dynamic(p, V2::zeros(), m.platform_mass, i_platform));
        let links: [RigidBodyHandle; 3] =
            std::array::from_fn(|i| world.insert_body(dynamic(q.a[i], q.l[i] * 0.5, m.link_mass, i_link)));
        let sliders: [RigidBodyHandle; 3] = std::array::from_fn(|i| {
            if kinematic {
                world.insert_body(
                    RigidBodyBuilder::kinematic_position_based()
                        .translation(to_glam(q.a[i]))
                        .can_sleep(false)
                        .build(),
                )
            } else {
                world.insert_body(dynamic(q.a[i], V2::zeros(), slider_masses[i], i_slider[i]))
            }
        });
        Bodies {
            ground,
            platform,
            links,
            sliders,
            platform_anchor: std::array::from_fn(|i| q.b[i] - p),
            link_anchor_b: q.l,
        }
    }
}

/// The joints of one mechanism at its posture, for each topology.
struct Joints<'a> {
    legs: [PrrLeg; 3],
    q: &'a Posture,
    s: &'a SimSettings,
}

impl Joints<'_> {
    /// Revolute at B_i (platform→link_i).
    fn rev_b(&self, b: &Bodies, i: usize) -> GenericJoint {
        RevoluteJointBuilder::new()
            .local_anchor1(to_glam(b.platform_anchor[i]))
            .local_anchor2(to_glam(b.link_anchor_b[i]))
            .contacts_enabled(false)
            .build()
            .into()
    }

    /// Revolute at A_i (link_i→slider_i).
    fn rev_a(&self) -> GenericJoint {
        RevoluteJointBuilder::new()
            .local_anchor1(Vector::ZERO)
            .local_anchor2(Vector::ZERO)
            .contacts_enabled(false)
            .build()
            .into()
    }

    /// Prismatic along rail i: frame1 on the ground at c_i with x along
    /// e_i, frame2 on the slider at `anchor2` with the same world direction.
    /// The joint coordinate is e_i·(A_i - c_i) = rho_i (impulse joint).
    fn prismatic(&self, i: usize, anchor2: V2) -> GenericJoint {
        let rail = self.legs[i].rail;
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

    fn kinematic(&self) -> bool {
        self.s.actuation == Actuation::Kinematic
    }

    /// The motorised prismatic joints slider_i–ground as impulse joints (or
    /// none with kinematic sliders).
    fn impulse_actuators(&self, world: &mut PhysicsWorld, b: &Bodies) -> Actuators {
        if self.kinematic() {
            Actuators::Kinematic
        } else {
            Actuators::Impulse(std::array::from_fn(|i| {
                world.insert_impulse_joint(b.ground, b.sliders[i], self.prismatic(i, V2::zeros()))
            }))
        }
    }

    /// Tree platform→link_i→slider_i; the prismatic joints close the loops.
    fn platform_rooted(&self, world: &mut PhysicsWorld, b: &Bodies) -> Actuators {
        for i in 0..3 {
            world
                .insert_multibody_joint(b.platform, b.links[i], self.rev_b(b, i))
                .expect("tree joint platform→link");
            if self.kinematic() {
                world.insert_impulse_joint(b.links[i], b.sliders[i], self.rev_a());
            } else {
                world
                    .insert_multibody_joint(b.links[i], b.sliders[i], self.rev_a())
                    .expect("tree joint link→slider");
            }
        }
        self.impulse_actuators(world, b)
    }

    /// Tree ground→slider_i→link_i, link_1→platform; the revolutes of links
    /// 2 and 3 at the platform close the loops.
    fn ground_rooted(&self, world: &mut PhysicsWorld, b: &Bodies) -> Actuators {
        // Multibody coordinates start at 0: put the slider's anchor at
        // c_i - A_i in its own frame, so q_i = rho_i - rho_i(build).
        let rails = self.legs.map(|g| g.rail);
        let mut handles = Vec::with_capacity(3);
        for (i, rail) in rails.iter().enumerate() {
            let mut pj = self.prismatic(i, rail.c - self.q.a[i]);
            pj.motors[JointAxis::LinX as usize].target_pos = 0.0;
            handles.push(
                world
                    .insert_multibody_joint(b.ground, b.sliders[i], pj)
                    .expect("tree joint ground→slider"),
            );
            world
                .insert_multibody_joint(b.sliders[i], b.links[i], self.rev_a())
                .expect("tree joint slider→link");
        }
        // link_1→platform closes the tree; the other two close loops.
        let mut r = self.rev_b(b, 0);
        r.flip();
        world
            .insert_multibody_joint(b.links[0], b.platform, r)
            .expect("tree joint link→platform");
        for (i, &link) in b.links.iter().enumerate().skip(1) {
            world.insert_impulse_joint(b.platform, link, self.rev_b(b, i));
        }
        Actuators::Multibody([handles[0], handles[1], handles[2]])
    }

    /// No tree: every joint an impulse joint.
    fn all_impulse(&self, world: &mut PhysicsWorld, b: &Bodies) -> Actuators {
        for i in 0..3 {
            world.insert_impulse_joint(b.platform, b.links[i], self.rev_b(b, i));
            world.insert_impulse_joint(b.links[i], b.sliders[i], self.rev_a());
        }
        self.impulse_actuators(world, b)
    }
}

impl Mechanism {
    /// Builds the mechanism at `pose` in working mode `mode`, at rest, with
    /// the actuator targets at the inverse-kinematics coordinates.
    pub fn new(design: &Design, pose: Pose, mode: WorkingMode, settings: &SimSettings) -> Result<Mechanism, SimError> {
        settings.validate()?;
        Mechanism::with_slider_masses(design, pose, mode, settings, [settings.masses.slider_mass; 3])
    }

    /// [`Mechanism::new`] with one mass per slider (kg), replacing
    /// `masses.slider_mass` (the slider inertia is derived per slider when
    /// `masses.slider_inertia` is None).
    pub(crate) fn with_slider_masses(
        design: &Design,
        pose: Pose,
        mode: WorkingMode,
        settings: &SimSettings,
        slider_masses: [f64; 3],
    ) -> Result<Mechanism, SimError> {
        settings.validate_dynamics()?;
        // The masses come checked: from `masses.slider_mass` (in
        // `LIMITS.mass`, see `new` and `ProbeSettings::validate`) or the
        // quasi-static k/omega², finite and > 0 for every k and omega in
        // their ranges.
        debug_assert!(slider_masses.iter().all(|m| m.is_finite() && *m > 0.0));
        let legs = prr_legs(design).ok_or(SimError::Family {
            family: design.family().as_str(),
        })?;
        let q = design.inverse(pose, mode)?;
        Ok(Mechanism::from_posture(design, legs, &q, settings, slider_masses))
    }

    fn from_posture(
        design: &Design,
        legs: [PrrLeg; 3],
        q: &Posture,
        s: &SimSettings,
        slider_masses: [f64; 3],
    ) -> Mechanism {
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
        let bodies = Bodies::insert(&mut world, design, q, s, slider_masses);
        let joints = Joints { legs, q, s };
        let (actuators, rho0) = match s.topology {
            Topology::PlatformRooted => (joints.platform_rooted(&mut world, &bodies), [0.0; 3]),
            Topology::GroundRooted => (joints.ground_rooted(&mut world, &bodies), q.q),
            Topology::AllImpulse => (joints.all_impulse(&mut world, &bodies), [0.0; 3]),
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
            links,
            sliders,
            platform_anchor,
            link_anchor_b,
        } = bodies;
        Mechanism {
            world,
            design: design.clone(),
            legs,
            settings: *s,
            mode: q.mode,
            theta0: q.pose.theta,
            dtheta: 0.0,
            platform,
            links,
            sliders,
            actuators,
            platform_anchor,
            link_anchor_b,
            rho0,
            targets: q.q,
            target_vels: [0.0; 3],
            wrench: [0.0; 3],
            steps: 0,
        }
    }

    /// The design simulated.
    pub fn design(&self) -> &Design {
        &self.design
    }

    /// The rails.
    fn rails(&self) -> [Rail; 3] {
        self.legs.map(|g| g.rail)
    }

    /// The link lengths l_i (m).
    fn lengths(&self) -> [f64; 3] {
        self.legs.map(|g| g.l)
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

    /// Sets the actuator targets: positions rho (m) and velocities rhodot
    /// (m/s, the motor's velocity feed-forward). Kinematic sliders move to
    /// `rho` over the next step.
    pub fn set_targets(&mut self, rho: [f64; 3], rho_dot: [f64; 3]) {
        self.targets = rho;
        self.target_vels = rho_dot;
        match self.actuators {
            Actuators::Impulse(h) => {
                for i in 0..3 {
                    if let Some(j) = self.world.impulse_joints.get_mut(h[i], true) {
                        j.data.set_motor(
                            JointAxis::LinX,
                            rho[i],
                            rho_dot[i],
                            self.settings.k[i],
                            self.settings.c[i],
                        );
                    }
                }
            }
            Actuators::Multibody(h) => {
                for i in 0..3 {
                    if let Some((mb, id)) = self.world.multibody_joints.get_mut(h[i])
                        && let Some(link) = mb.link_mut(id)
                    {
                        link.joint.data.set_motor(
                            JointAxis::LinX,
                            rho[i] - self.rho0[i],
                            rho_dot[i],
                            self.settings.k[i],
                            self.settings.c[i],
                        );
                    }
                }
            }
            Actuators::Kinematic => {
                for (i, &r) in rho.iter().enumerate() {
                    let a = self.rails()[i].point(r);
                    if let Some(b) = self.world.bodies.get_mut(self.sliders[i]) {
                        b.set_next_kinematic_translation(to_glam(a));
                    }
                }
            }
        }
    }

    /// The actuator targets (m).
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

    /// Slider points A_i (m).
    pub fn slider_points(&self) -> [V2; 3] {
        std::array::from_fn(|i| self.body_point(self.sliders[i], V2::zeros()))
    }

    /// Platform points B_i (m).
    pub fn platform_points(&self) -> [V2; 3] {
        std::array::from_fn(|i| self.body_point(self.platform, self.platform_anchor[i]))
    }

    /// Joint coordinates rho_i = e_i·(A_i - c_i) (m).
    pub fn rho(&self) -> [f64; 3] {
        let a = self.slider_points();
        let rails = self.rails();
        std::array::from_fn(|i| rails[i].e.dot(&(a[i] - rails[i].c)))
    }

    /// Joint rates (m/s): slider velocities along e_i.
    pub fn rho_dot(&self) -> [f64; 3] {
        let rails = self.rails();
        std::array::from_fn(|i| rails[i].e.dot(&from_glam(self.world.bodies[self.sliders[i]].linvel())))
    }

    /// Actuator forces f_i (N): the force each actuator applies to its
    /// slider along +e_i (`docs/model.md`, "Statics"; `f = -K⁻ᵀ·w` at equilibrium).
    ///
    /// Impulse-joint motors: rapier keeps the last substep's motor impulse
    /// along the joint axis; the force on the slider along +e_i is
    /// `-impulse / h` with `h = dt / substeps` (sign and scale checked
    /// against `f = -K⁻ᵀ·w` and against the motor law in `tests/sim.rs`).
    /// While the targets move with more than one substep, this is the last
    /// substep's force, which includes a lag term (module docs). Multibody
    /// motors do not write their impulse back; their force is the motor law
    /// `k·(target - rho) + c·(target_vel - rhodot)`. Kinematic sliders: NaN.
    pub fn actuator_forces(&self) -> [f64; 3] {
        match self.actuators {
            Actuators::Impulse(h) => {
                let sub = self.settings.substep();
                std::array::from_fn(|i| {
                    self.world
                        .impulse_joints
                        .get(h[i])
                        .map_or(f64::NAN, |j| -j.data.motors[JointAxis::LinX as usize].impulse / sub)
                })
            }
            Actuators::Multibody(_) => self.motor_law_forces(),
            Actuators::Kinematic => [f64::NAN; 3],
        }
    }

    /// The motor law `k·(target - rho) + c·(target_vel - rhodot)` (N) at the
    /// current state: equal to [`Mechanism::actuator_forces`] at equilibrium.
    pub fn motor_law_forces(&self) -> [f64; 3] {
        let rho = self.rho();
        let rd = self.rho_dot();
        let s = &self.settings;
        std::array::from_fn(|i| s.k[i] * (self.targets[i] - rho[i]) + s.c[i] * (self.target_vels[i] - rd[i]))
    }

    /// The largest violation (m) of the closure constraints: for each leg,
    /// `| |B_i - A_i| - l |` (B_i on the platform, A_i on the slider), the
    /// rail distance `|n_i·(A_i - c_i)|`, and the gaps of the two revolute
    /// joints (platform–link at B_i, link–slider at A_i). NaN if any body
    /// state is not finite.
    pub fn constraint_violation(&self) -> f64 {
        let a = self.slider_points();
        let b = self.platform_points();
        let rails = self.rails();
        let lengths = self.lengths();
        let mut worst: f64 = 0.0;
        for i in 0..3 {
            let lb = self.body_point(self.links[i], self.link_anchor_b[i]);
            let la = self.body_point(self.links[i], V2::zeros());
            let terms = [
                ((b[i] - a[i]).norm() - lengths[i]).abs(),
                rails[i].n.dot(&(a[i] - rails[i].c)).abs(),
                (lb - b[i]).norm(),
                (la - a[i]).norm(),
            ];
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
