//! The settings of the simulated mechanism: topology, actuation, masses,
//! the solver, their stated ranges and the cost model (see [`crate::sim`]).

use super::SimError;
use crate::kinematics::design::{Design, Legs};
use crate::kinematics::error::number;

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

impl MassModel {
    /// The three inertias `[slider, link, platform]` (kg·m²) for `design`,
    /// r its platform's mean radius. What "slider" and "link" are in each
    /// family, and the derived values:
    ///
    /// | family | slider (the actuated body) | link (the passive body) |
    /// |---|---|---|
    /// | PRR | slider on its rail, `m·(r/4)²/2` (a small block) | link A_iB_i, `m·l²/12`, l the longest link |
    /// | RPR | piston (the sliding part, ends at B_i), `m·s²/12` | cylinder (pivots at A_i), `m·s²/12`; s the longest `rho_min` |
    /// | RRR | proximal link A_iC_i, `m·l1²/12` | distal link C_iB_i, `m·l2²/12`; the longest of each |
    ///
    /// Every rod has its centre of mass at its middle; the platform is a
    /// disc, `m·r²/2`.
    pub fn inertias(&self, design: &Design) -> [f64; 3] {
        let r = design.platform().mean_radius();
        let longest = |f: &dyn Fn(usize) -> f64| (0..3).map(f).fold(0.0, f64::max);
        let (slider, link) = match design.legs() {
            Legs::Prr(legs) => {
                let l = longest(&|i| legs[i].l);
                (
                    self.slider_mass * (r / 4.0).powi(2) / 2.0,
                    self.link_mass * l * l / 12.0,
                )
            }
            Legs::Rpr(legs) => {
                let s = longest(&|i| legs[i].stroke[0]);
                (self.slider_mass * s * s / 12.0, self.link_mass * s * s / 12.0)
            }
            Legs::Rrr(legs) => {
                let (l1, l2) = (longest(&|i| legs[i].l1), longest(&|i| legs[i].l2));
                (self.slider_mass * l1 * l1 / 12.0, self.link_mass * l2 * l2 / 12.0)
            }
        };
        [
            self.slider_inertia.unwrap_or(slider),
            self.link_inertia.unwrap_or(link),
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

/// A length per unit of each actuated coordinate: 1 (m per m) for a 3-PRR
/// or 3-RPR, the proximal length l1_i (m per rad) for a 3-RRR. Joint rates
/// times it are speeds (m/s); generalised inertias over its square are
/// masses (kg).
pub fn joint_scale(design: &Design) -> [f64; 3] {
    match design.legs() {
        Legs::Rrr(l) => l.map(|g| g.l1),
        _ => [1.0; 3],
    }
}
