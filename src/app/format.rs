//! How core values are written in files: the serde forms of the types of
//! the analytic core and of the simulator, which carry no serde themselves.
//!
//! Each `…Def` mirrors a core type field for field (serde's remote derive,
//! so a field added to the core type without its form here fails to
//! compile); [`Ser`] serialises a core value through its form. Names as
//! files write them: a working mode is its number, a matrix `"A"`, `"B"` or
//! `"K"`, an R reading `"circumradius"` or `"inradius"`, enumerations in
//! snake_case.

use crate::analysis::approach::Target;
use crate::analysis::grid::{Grid, Matrix};
use crate::analysis::isotropy::IsotropicPose;
use crate::analysis::maps::Indices;
use crate::kinematics::design::{Family, RReading};
use crate::kinematics::dk::Assembly;
use crate::kinematics::geometry::Pose;
use crate::kinematics::mode::WorkingMode;
use crate::sim::{
    Actuation, MassModel, Path, ProbeMasses, ProbeResult, ProbeSettings, ProbeStatus, ProbeTiming, SimSettings,
    Topology, TrajectorySettings, TrajectoryStatus,
};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A core value serialised through its form `F` (one of the `…Def` types).
pub struct Ser<'a, T, F>(pub &'a T, pub std::marker::PhantomData<F>);

/// Serialises `value` through its remote form: `ser::<PoseDef, _>(&pose)`.
pub fn ser<F, T>(value: &T) -> Ser<'_, T, F> {
    Ser(value, std::marker::PhantomData)
}

/// A remote form: serialises a core value of type `T`.
pub trait Form<T> {
    /// Serialises `value`.
    fn write<S: Serializer>(value: &T, s: S) -> Result<S::Ok, S::Error>;
}

impl<T, F: Form<T>> Serialize for Ser<'_, T, F> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        F::write(self.0, s)
    }
}

macro_rules! form {
    ($def:ident, $t:ty) => {
        impl Form<$t> for $def {
            fn write<S: Serializer>(value: &$t, s: S) -> Result<S::Ok, S::Error> {
                $def::serialize(value, s)
            }
        }
    };
}

/// A working mode as a file writes it: its number, 1..8.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mode(pub WorkingMode);

impl Serialize for Mode {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        ModeDef::serialize(&self.0, s)
    }
}

impl<'de> Deserialize<'de> for Mode {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Mode, D::Error> {
        let n = i64::deserialize(d)?;
        WorkingMode::new(n).map(Mode).map_err(serde::de::Error::custom)
    }
}

/// The form of [`WorkingMode`]: its number.
pub struct ModeDef;

impl ModeDef {
    /// Writes the mode number.
    pub fn serialize<S: Serializer>(m: &WorkingMode, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_i64(i64::from(m.number()))
    }
}
form!(ModeDef, WorkingMode);

/// The form of [`Matrix`]: `"A"`, `"B"` or `"K"`.
#[derive(Serialize, Deserialize)]
#[serde(remote = "Matrix")]
pub enum MatrixDef {
    /// Abar.
    A,
    /// B.
    B,
    /// Kbar.
    K,
}
form!(MatrixDef, Matrix);

/// A matrix as a scenario names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct MatrixKey(#[serde(with = "MatrixDef")] pub Matrix);

/// The form of [`RReading`]: `"circumradius"` or `"inradius"`.
#[derive(Serialize, Deserialize)]
#[serde(remote = "RReading", rename_all = "lowercase")]
pub enum RReadingDef {
    /// d = R/2.
    Circumradius,
    /// d = R.
    Inradius,
}

/// An R reading as a scenario names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Reading(#[serde(with = "RReadingDef")] pub RReading);

/// The form of [`Pose`].
#[derive(Serialize)]
#[serde(remote = "Pose")]
pub struct PoseDef {
    x: f64,
    y: f64,
    theta: f64,
}
form!(PoseDef, Pose);

/// The form of [`Grid`].
#[derive(Serialize)]
#[serde(remote = "Grid")]
pub struct GridDef {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    nx: usize,
    ny: usize,
}
form!(GridDef, Grid);

/// The form of [`Indices`].
#[derive(Serialize)]
#[serde(remote = "Indices")]
pub struct IndicesDef {
    resolution: usize,
    #[serde(rename = "S_grid")]
    s_grid: f64,
    kappa_mean: f64,
    kappa_mean_xyt: f64,
}
form!(IndicesDef, Indices);

/// An assembly mode as written: the pose, the residual, the working mode,
/// the diagonal of B (`B_diag`, and as `m` for a 3-PRR, where b_i = m_i),
/// det A and kappa(Abar).
#[derive(Serialize)]
pub struct AssemblyOut {
    #[serde(flatten, with = "PoseDef")]
    pose: Pose,
    residual: f64,
    #[serde(with = "ModeDef")]
    mode: WorkingMode,
    #[serde(skip_serializing_if = "Option::is_none")]
    m: Option<[f64; 3]>,
    #[serde(rename = "det_A")]
    det_a: f64,
    #[serde(rename = "kappa_A")]
    kappa_a: f64,
    #[serde(rename = "B_diag")]
    b_diag: [f64; 3],
}

impl AssemblyOut {
    /// The record of `a`, a solution of a design of `family`.
    pub fn of(family: Family, a: &Assembly) -> AssemblyOut {
        AssemblyOut {
            pose: a.pose,
            residual: a.residual,
            mode: a.mode,
            m: (family == Family::Prr).then_some(a.diag_b),
            det_a: a.det_a,
            kappa_a: a.kappa_a,
            b_diag: a.diag_b,
        }
    }
}

/// The form of [`IsotropicPose`].
#[derive(Serialize)]
#[serde(remote = "IsotropicPose")]
pub struct IsotropicPoseDef {
    #[serde(with = "ModeDef")]
    mode: WorkingMode,
    #[serde(with = "PoseDef")]
    pose: Pose,
    kappa_k: f64,
    kappa_a: f64,
    kappa_b: f64,
    isotropic: bool,
    gamma: [f64; 3],
    paper_l: [f64; 3],
    pair_l: [Option<f64>; 3],
    serial_margin: f64,
}
form!(IsotropicPoseDef, IsotropicPose);

/// The form of [`Target`].
#[derive(Serialize)]
#[serde(remote = "Target", rename_all = "lowercase", tag = "kind")]
pub enum TargetDef {
    /// det A = 0.
    Parallel,
    /// m_i = 0 of one leg.
    Serial {
        /// 0-based.
        leg: usize,
    },
}
form!(TargetDef, Target);

/// The form of [`Topology`]: `platform_rooted`, `ground_rooted`, `all_impulse`.
#[derive(Serialize, Deserialize)]
#[serde(remote = "Topology", rename_all = "snake_case")]
pub enum TopologyDef {
    /// Tree rooted at the platform.
    PlatformRooted,
    /// Tree rooted at the ground.
    GroundRooted,
    /// No tree.
    AllImpulse,
}

/// A topology as a scenario names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub struct TopologyKey(#[serde(with = "TopologyDef")] pub Topology);

/// The form of [`Actuation`]: `spring` or `kinematic`.
#[derive(Serialize, Deserialize)]
#[serde(remote = "Actuation", rename_all = "snake_case")]
pub enum ActuationDef {
    /// Force-based motors.
    Spring,
    /// Kinematic sliders.
    Kinematic,
}

/// An actuation as a scenario names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub struct ActuationKey(#[serde(with = "ActuationDef")] pub Actuation);

/// The form of [`MassModel`].
#[derive(Serialize)]
#[serde(remote = "MassModel")]
pub struct MassModelDef {
    slider_mass: f64,
    link_mass: f64,
    platform_mass: f64,
    slider_inertia: Option<f64>,
    link_inertia: Option<f64>,
    platform_inertia: Option<f64>,
}

/// The form of [`SimSettings`].
#[derive(Serialize)]
#[serde(remote = "SimSettings")]
pub struct SimSettingsDef {
    #[serde(with = "TopologyDef")]
    topology: Topology,
    #[serde(with = "ActuationDef")]
    actuation: Actuation,
    #[serde(with = "MassModelDef")]
    masses: MassModel,
    k: [f64; 3],
    c: [f64; 3],
    dt: f64,
    substeps: usize,
    pgs_iterations: usize,
    warmstart_joints: bool,
}

/// The form of [`ProbeMasses`].
#[derive(Serialize)]
#[serde(remote = "ProbeMasses", rename_all = "snake_case")]
pub enum ProbeMassesDef {
    /// Quasi-static masses.
    QuasiStatic {
        /// rad/s.
        omega: f64,
        /// Relative mass of platform and links.
        light_ratio: f64,
    },
    /// The model's masses.
    Model,
}

/// The form of [`ProbeSettings`].
#[derive(Serialize)]
#[serde(remote = "ProbeSettings")]
pub struct ProbeSettingsDef {
    #[serde(with = "SimSettingsDef")]
    sim: SimSettings,
    #[serde(with = "ProbeMassesDef")]
    masses: ProbeMasses,
    amplitude: f64,
    tolerance: f64,
    calm_steps: usize,
    max_steps: usize,
    jacobian: bool,
    divergence: f64,
}
form!(ProbeSettingsDef, ProbeSettings);

/// The form of [`ProbeStatus`].
#[derive(Serialize)]
#[serde(remote = "ProbeStatus", rename_all = "snake_case")]
pub enum ProbeStatusDef {
    /// Settled.
    Converged,
    /// Out of steps.
    NotConverged,
    /// Blew up.
    Diverged,
    /// Cannot be assembled.
    Unreachable,
    /// No analytic compliance.
    Singular,
    /// Settings refused.
    InvalidSettings,
}
form!(ProbeStatusDef, ProbeStatus);

/// The form of [`ProbeTiming`].
#[derive(Serialize)]
#[serde(remote = "ProbeTiming")]
pub struct ProbeTimingDef {
    wall_s: f64,
}

type Rows = [[f64; 3]; 3];

/// The form of [`ProbeResult`].
#[derive(Serialize)]
#[serde(remote = "ProbeResult")]
pub struct ProbeResultDef {
    #[serde(with = "PoseDef")]
    pose: Pose,
    #[serde(with = "ModeDef")]
    mode: WorkingMode,
    #[serde(with = "ProbeStatusDef")]
    status: ProbeStatus,
    converged: bool,
    message: Option<String>,
    kappa_k: Option<f64>,
    kappa_kx_sqrt: Option<f64>,
    kappa_k_sim: Option<f64>,
    kappa_k_abs_err: Option<f64>,
    compliance_sim: Option<Rows>,
    compliance: Option<Rows>,
    compliance_rel_err: Option<f64>,
    forces_sim: Option<Rows>,
    forces: Option<Rows>,
    forces_rel_err: Option<f64>,
    jacobian_sim: Option<Rows>,
    jacobian: Option<Rows>,
    jacobian_rel_err: Option<f64>,
    loads: Option<[f64; 3]>,
    rho_steps: Option<[f64; 3]>,
    steps: u64,
    steps_max: u64,
    residual: f64,
    peak_constraint_violation: f64,
    #[serde(with = "ProbeTimingDef")]
    timing: ProbeTiming,
}
form!(ProbeResultDef, ProbeResult);

/// The form of [`TrajectorySettings`].
#[derive(Serialize)]
#[serde(remote = "TrajectorySettings")]
pub struct TrajectorySettingsDef {
    #[serde(with = "SimSettingsDef")]
    sim: SimSettings,
    speed: f64,
    ramp_time: f64,
    hold: f64,
    record_every: usize,
    divergence: f64,
}
form!(TrajectorySettingsDef, TrajectorySettings);

/// Poses as a list of [`PoseDef`] forms.
fn ser_poses<S: Serializer>(v: &[Pose], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(v.iter().map(ser::<PoseDef, _>))
}

/// The form of [`Path`].
#[derive(Serialize)]
#[serde(remote = "Path", rename_all = "snake_case", tag = "kind")]
pub enum PathDef {
    /// A straight segment.
    Segment {
        /// Start.
        #[serde(with = "PoseDef")]
        from: Pose,
        /// End.
        #[serde(with = "PoseDef")]
        to: Pose,
    },
    /// An arc.
    Circle {
        /// Centre (m).
        centre: [f64; 2],
        /// Radius (m).
        radius: f64,
        /// Start angle (rad).
        start: f64,
        /// Swept angle (rad).
        sweep: f64,
        /// Orientation (rad).
        theta: f64,
    },
    /// Waypoints.
    Waypoints {
        /// The poses.
        #[serde(serialize_with = "ser_poses")]
        poses: Vec<Pose>,
    },
}
form!(PathDef, Path);

/// The form of [`TrajectoryStatus`].
#[derive(Serialize)]
#[serde(remote = "TrajectoryStatus", rename_all = "snake_case")]
pub enum TrajectoryStatusDef {
    /// Whole path simulated.
    Completed,
    /// Stopped.
    Diverged,
}
form!(TrajectoryStatusDef, TrajectoryStatus);
