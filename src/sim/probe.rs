//! Static probes: the compliance, the force transmission and the kinematic
//! Jacobian of the simulated mechanism at one pose, measured by loading it
//! and letting it settle, compared with the analytic statics (`docs/model.md`,
//! "Statics").
//!
//! A probe runs twelve settles from the assembled rest state, each in a
//! fresh world: the wrench `±w_j·e_j` on the platform (j = F_x, F_y, M_z)
//! with the actuator targets at the inverse-kinematics coordinates, and
//! (optionally) the actuator targets moved by `±ε_j` with no load. Central
//! differences of the settled states give the columns of
//! `C_sim = ∂x/∂w`, `F_sim = ∂f/∂w` and `J_sim = ∂x/∂rho`; the second-order
//! terms cancel, the third-order ones are `O(amplitude²)`.
//!
//! **Load scaling.** `w_j = δ / |T·C·e_j|` and `ε_j = δ / |T·J·e_j|` with the
//! analytic C and J, `T = diag(1, 1, L)` and `δ = amplitude·design.scale()`:
//! every load moves the platform by δ in the normalised displacement
//! `(dx, dy, L·dθ)`, however close the pose is to a singularity. The
//! actuator steps are capped at δ (`ε_j = δ / max(|T·J·e_j|, 1)`): near a
//! serial singularity of leg i the platform barely responds to rho_i, and an
//! uncapped step would leave the linear regime.
//!
//! **Equilibrium criterion.** After each step the residual
//! `r = dt·max(|v|∞, |v - v_prev|∞) / δ` is formed from the normalised
//! platform twist `v = (ẋ, ẏ, L·θ̇)` together with the slider rates ρ̇_i:
//! the displacement the mechanism made in the last step and the change of
//! that displacement, both relative to the probe displacement. A settle has
//! converged when `r <= tolerance` for `calm_steps` consecutive steps. With
//! the default quasi-static settings (omega·dt = 3) the implicit step shrinks
//! the state error ~3× per step (`1/sqrt(1 + (omega·dt)²)`), so the error
//! left is below `r/2`; a slow creep (contraction factor q near 1) leaves up
//! to `r·q/(1-q)`, which is why the criterion is relative to δ and must hold
//! over several consecutive steps. A settle that exhausts
//! `max_steps` reports `converged = false` with its last residual.

use super::SimError;
use super::model::{Actuation, MassModel, Mechanism, SimSettings, bad, count_in, in_range, joint_scale};
use crate::kinematics::conditioning::kappa;
use crate::kinematics::design::Design;
use crate::kinematics::error::number;
use crate::kinematics::geometry::{Pose, normalised_norm};
use crate::kinematics::ik::{PIN, Posture};
use crate::kinematics::jacobian::{Jacobians, SINGULAR_KAPPA};
use crate::kinematics::mode::WorkingMode;
use crate::kinematics::statics::{Statics, actuator_forces, normalised_stiffness};
use crate::parallel::Parallelism;
use nalgebra::{Matrix3, Vector3};
use std::time::Instant;

/// Which masses the probe simulates with. The static equilibrium does not
/// depend on the masses; they only decide how fast the mechanism settles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ProbeMasses {
    /// Slider i of mass `k_i / omega²` (kg) and every other body
    /// `light_ratio` times the mean slider mass. The Cartesian mass matrix is
    /// then `Kᵀ·diag(m)·K + O(light_ratio) = K_x / omega² + ...`: every mode
    /// has the angular frequency `omega` (rad/s) whatever the conditioning of
    /// the pose, so one time step suits every pose.
    QuasiStatic {
        /// Common modal angular frequency (rad/s).
        omega: f64,
        /// Mass of the platform and of each link relative to the mean slider mass.
        light_ratio: f64,
    },
    /// The masses of `ProbeSettings::sim` as given.
    Model,
}

/// How a probe is run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeSettings {
    /// The simulated mechanism: topology, actuator stiffness `k` and damping
    /// `c`, time step, substeps, PGS iterations (and masses, with
    /// [`ProbeMasses::Model`]). `actuation` must be `spring`.
    pub sim: SimSettings,
    /// Mass model used for the probe.
    pub masses: ProbeMasses,
    /// Probe displacement relative to `design.scale()`.
    pub amplitude: f64,
    /// Equilibrium residual threshold (relative to the probe displacement).
    pub tolerance: f64,
    /// Consecutive steps the residual must stay below `tolerance`.
    pub calm_steps: usize,
    /// Step limit of one settle.
    pub max_steps: usize,
    /// Also measure the kinematic Jacobian (six more settles).
    pub jacobian: bool,
    /// A constraint violation above `divergence·design.scale()` (m), or a
    /// displacement above `1/amplitude` times the probe displacement, stops
    /// a settle as diverged.
    pub divergence: f64,
}

impl Default for ProbeSettings {
    /// Quasi-static masses at omega = 30 rad/s with light_ratio 1e-6,
    /// dt = 0.1 s (omega·dt = 3), 1 substep, 32 PGS iterations, no motor
    /// damping (the implicit step damps), amplitude 1e-6, tolerance 1e-7
    /// over 3 steps, 2000 steps max per settle.
    fn default() -> Self {
        ProbeSettings {
            sim: SimSettings {
                dt: 0.1,
                substeps: 1,
                pgs_iterations: 32,
                c: [0.0; 3],
                ..SimSettings::default()
            },
            masses: ProbeMasses::QuasiStatic {
                omega: 30.0,
                light_ratio: 1e-6,
            },
            amplitude: 1e-6,
            tolerance: 1e-7,
            calm_steps: 3,
            max_steps: 2000,
            jacobian: true,
            divergence: 1e-3,
        }
    }
}

impl ProbeSettings {
    /// The settings actually simulated on `design` (masses resolved; the
    /// light bodies are `light_ratio` times the mean actuated mass in kg,
    /// a 3-RRR's generalised inertias k_i/omega² divided by l1_i²).
    pub fn resolved(&self, design: &Design) -> SimSettings {
        let mut s = self.sim;
        if let ProbeMasses::QuasiStatic { omega, light_ratio } = self.masses {
            let w2 = omega * omega;
            let l = joint_scale(design);
            let mean = (0..3).map(|i| s.k[i] / (l[i] * l[i])).sum::<f64>() / 3.0 / w2;
            let light = light_ratio * mean;
            s.masses = MassModel {
                slider_mass: mean,
                link_mass: light,
                platform_mass: light,
                slider_inertia: None,
                link_inertia: None,
                platform_inertia: None,
            };
        }
        s
    }

    fn per_slider_masses(&self) -> Option<[f64; 3]> {
        match self.masses {
            ProbeMasses::QuasiStatic { omega, .. } => Some(self.sim.k.map(|k| k / (omega * omega))),
            ProbeMasses::Model => None,
        }
    }

    /// Checks the settings against their stated ranges
    /// ([`PROBE_LIMITS`] and the mechanism's [`super::model::LIMITS`]).
    /// The probe's own settings are checked first, so that an error names
    /// the setting given, not a mass derived from it.
    pub fn validate(&self) -> Result<(), SimError> {
        let l = PROBE_LIMITS;
        if let ProbeMasses::QuasiStatic { omega, light_ratio } = self.masses {
            in_range("omega", omega, l.omega, "rad/s")?;
            in_range("light_ratio", light_ratio, l.light_ratio, "")?;
        }
        in_range("amplitude", self.amplitude, l.amplitude, "")?;
        in_range("tolerance", self.tolerance, l.tolerance, "")?;
        // The residual is relative to the probe displacement, so it cannot
        // resolve less than one ulp of a position relative to it: measured
        // floors are 0.9 to 9 times eps/amplitude (amplitudes 1e-10 to
        // 1e-4, two poses). Below that no probe can ever settle.
        let floor = f64::EPSILON / self.amplitude;
        if self.tolerance < floor {
            return Err(bad(
                "tolerance",
                number(self.tolerance),
                &format!(
                    "at least eps/amplitude = {floor:.1e} (with amplitude = {}): below it the residual cannot resolve the probe displacement, and no probe would settle",
                    number(self.amplitude)
                ),
            ));
        }
        in_range("divergence", self.divergence, l.divergence, "")?;
        count_in("calm_steps", self.calm_steps, l.calm_steps)?;
        count_in("max_steps", self.max_steps, l.max_steps)?;
        if self.calm_steps > self.max_steps {
            return Err(bad(
                "calm_steps",
                self.calm_steps,
                &format!(
                    "at most max_steps = {} (a settle must be able to stay calm for calm_steps steps within max_steps)",
                    self.max_steps
                ),
            ));
        }
        if self.sim.actuation != Actuation::Spring {
            return Err(bad(
                "actuation",
                "kinematic",
                "spring (a probe measures the actuator springs)",
            ));
        }
        // The mechanism as given (with quasi-static masses, the slider masses
        // k/omega² and the light bodies are derived from settings checked
        // above, so they are finite and positive).
        self.sim.validate()
    }

    /// Settles of one probe: ± loads along three directions, and ± actuator
    /// steps for the Jacobian.
    pub fn settles(&self) -> u64 {
        if self.jacobian { 12 } else { 6 }
    }

    /// The most solver work one probe may take ([`SimSettings::work_per_step`]
    /// units): every settle at its step limit.
    pub fn max_total_work(&self) -> f64 {
        (self.settles() * self.max_steps as u64) as f64 * self.sim.work_per_step()
    }
}

/// The stated ranges of the probe's own settings (inclusive).
#[derive(Debug, Clone, Copy)]
pub struct ProbeLimits {
    /// Modal angular frequency of the quasi-static masses (rad/s).
    pub omega: (f64, f64),
    /// Platform and link mass relative to the sliders'.
    pub light_ratio: (f64, f64),
    /// Probe displacement relative to the design's size.
    pub amplitude: (f64, f64),
    /// Equilibrium residual threshold.
    pub tolerance: (f64, f64),
    /// Divergence threshold.
    pub divergence: (f64, f64),
    /// Consecutive calm steps.
    pub calm_steps: (usize, usize),
    /// Step limit of one settle.
    pub max_steps: (usize, usize),
}

/// The ranges of [`ProbeSettings`].
pub const PROBE_LIMITS: ProbeLimits = ProbeLimits {
    omega: (1e-3, 1e6),
    light_ratio: (1e-12, 1.0),
    amplitude: (1e-12, 1e-2),
    tolerance: (1e-15, 1e-1),
    divergence: (1e-9, 1.0),
    calm_steps: (1, 1000),
    max_steps: (1, 1_000_000),
};

/// Outcome of a probe.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProbeStatus {
    /// Every settle met the equilibrium criterion.
    Converged,
    /// Some settle ran out of steps (see `residual`).
    NotConverged,
    /// Some settle blew up (non-finite state, exploding constraint violation
    /// or displacement); see `message`.
    Diverged,
    /// The pose cannot be assembled in the working mode.
    Unreachable,
    /// The analytic compliance does not exist (serial or parallel
    /// singularity, kappa(Kbar) <= 1e-9): nothing to scale the loads with.
    Singular,
    /// The settings were refused.
    InvalidSettings,
}

/// Wall-clock cost of a probe (not reproducible; excluded from the
/// bit-identity guarantees).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ProbeTiming {
    /// Whole probe, building the worlds included (s).
    pub wall_s: f64,
}

pub use crate::kinematics::geometry::Rows;
use crate::kinematics::geometry::to_rows as rows;

fn rel_err(sim: &Matrix3<f64>, an: &Matrix3<f64>) -> f64 {
    (sim - an).norm() / an.norm()
}

/// Everything one probe measured, next to the analytic values.
///
/// Matrices are rows; columns are indexed by the load direction
/// (F_x, F_y, M_z) or by the actuator (rho_1..3).
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeResult {
    /// The pose probed.
    pub pose: Pose,
    /// Its working mode.
    pub mode: WorkingMode,
    /// Outcome.
    pub status: ProbeStatus,
    /// `status == Converged`.
    pub converged: bool,
    /// What went wrong, if anything.
    pub message: Option<String>,
    /// Analytic kappa(Kbar) of the pose.
    pub kappa_k: Option<f64>,
    /// Analytic `sqrt(kappa(Kbar_x))` (equals kappa(Kbar) when the k_i are equal).
    pub kappa_kx_sqrt: Option<f64>,
    /// Simulated `sqrt(kappa(T⁻¹·K_x,sim·T⁻¹))`, `K_x,sim = C_sim⁻¹`.
    pub kappa_k_sim: Option<f64>,
    /// `|kappa_k_sim - kappa_k|` when the k_i are equal (then
    /// `sqrt(kappa(Kbar_x)) = kappa(Kbar)`, `docs/model.md`), else
    /// `|kappa_k_sim - kappa_kx_sqrt|`.
    pub kappa_k_abs_err: Option<f64>,
    /// Simulated compliance (m/N, m/(N·m), rad/N, rad/(N·m)).
    pub compliance_sim: Option<Rows>,
    /// Analytic compliance `J·diag(1/k)·Jᵀ`.
    pub compliance: Option<Rows>,
    /// `|C_sim - C|_F / |C|_F`.
    pub compliance_rel_err: Option<f64>,
    /// Simulated actuator forces per unit wrench (N/N, N/(N·m)).
    pub forces_sim: Option<Rows>,
    /// Analytic `-K⁻ᵀ`.
    pub forces: Option<Rows>,
    /// `|F_sim - F|_F / |F|_F`.
    pub forces_rel_err: Option<f64>,
    /// Simulated `∂(x, y, theta)/∂rho` (1, 1, rad/m).
    pub jacobian_sim: Option<Rows>,
    /// Analytic `J = K⁻¹`.
    pub jacobian: Option<Rows>,
    /// `|J_sim - J|_F / |J|_F`.
    pub jacobian_rel_err: Option<f64>,
    /// Probe wrench magnitudes `w_j` (N, N, N·m).
    pub loads: Option<[f64; 3]>,
    /// Probe actuator displacements `ε_j` (m).
    pub rho_steps: Option<[f64; 3]>,
    /// Steps of all settles.
    pub steps: u64,
    /// Steps of the slowest settle.
    pub steps_max: u64,
    /// Largest final equilibrium residual over the settles (relative to δ).
    pub residual: f64,
    /// Largest constraint violation seen in any settle (m).
    pub peak_constraint_violation: f64,
    /// Wall time.
    pub timing: ProbeTiming,
}

impl ProbeResult {
    fn flagged(pose: Pose, mode: WorkingMode, status: ProbeStatus, message: String) -> ProbeResult {
        ProbeResult {
            pose,
            mode,
            status,
            converged: false,
            message: Some(message),
            kappa_k: None,
            kappa_kx_sqrt: None,
            kappa_k_sim: None,
            kappa_k_abs_err: None,
            compliance_sim: None,
            compliance: None,
            compliance_rel_err: None,
            forces_sim: None,
            forces: None,
            forces_rel_err: None,
            jacobian_sim: None,
            jacobian: None,
            jacobian_rel_err: None,
            loads: None,
            rho_steps: None,
            steps: 0,
            steps_max: 0,
            residual: f64::NAN,
            peak_constraint_violation: f64::NAN,
            timing: ProbeTiming::default(),
        }
    }
}

/// One settle's outcome.
#[derive(Debug, Clone, Copy)]
struct Settled {
    /// `(dx, dy, dtheta)` from the rest pose (m, m, rad).
    displacement: Vector3<f64>,
    /// Actuator forces (N).
    forces: Vector3<f64>,
    steps: u64,
    converged: bool,
    residual: f64,
    peak_violation: f64,
    diverged: Option<&'static str>,
}

/// The platform twist `(xdot, ydot, L·thetadot)` and the joint rates as
/// speeds (a 3-RRR's angular rates times l1_i), all in m/s.
fn state_rates(m: &Mechanism, char_len: f64) -> [f64; 6] {
    let t = m.twist();
    let r = m.q_dot();
    let l = m.q_scale();
    [t[0], t[1], char_len * t[2], r[0] * l[0], r[1] * l[1], r[2] * l[2]]
}

/// Steps `m` until the equilibrium criterion holds (see the module docs).
fn settle(m: &mut Mechanism, rest: Pose, delta: f64, ps: &ProbeSettings) -> Settled {
    let design = m.design().clone();
    let cl = design.char_len();
    let dt = m.settings().dt;
    let limit_violation = ps.divergence * design.scale();
    let limit_disp = delta / ps.amplitude;
    let mut prev = state_rates(m, cl);
    let mut calm = 0;
    let mut residual = f64::INFINITY;
    let mut peak: f64 = 0.0;
    let mut diverged = None;
    let mut converged = false;
    for _ in 0..ps.max_steps {
        m.step();
        let v = state_rates(m, cl);
        let viol = m.constraint_violation();
        let mut vmax: f64 = 0.0;
        let mut amax: f64 = 0.0;
        for i in 0..6 {
            vmax = vmax.max(v[i].abs());
            amax = amax.max((v[i] - prev[i]).abs());
        }
        prev = v;
        residual = dt * vmax.max(amax) / delta;
        if !viol.is_finite() || !residual.is_finite() || !m.is_finite() {
            diverged = Some("the state became non-finite");
            break;
        }
        peak = peak.max(viol);
        if viol > limit_violation {
            diverged = Some("the constraint violation exploded");
            break;
        }
        let p = m.pose();
        let disp = normalised_norm(p.x - rest.x, p.y - rest.y, m.rotation_since_build(), cl);
        if disp > limit_disp {
            diverged = Some("the displacement exploded");
            break;
        }
        if residual <= ps.tolerance {
            calm += 1;
            if calm >= ps.calm_steps {
                converged = true;
                break;
            }
        } else {
            calm = 0;
        }
    }
    let p = m.pose();
    Settled {
        displacement: Vector3::new(p.x - rest.x, p.y - rest.y, m.rotation_since_build()),
        forces: Vector3::from(m.actuator_forces()),
        steps: m.steps(),
        converged,
        residual,
        peak_violation: peak,
        diverged,
    }
}

/// Probes the static response of the simulated mechanism at `pose` in
/// `mode` (see the module docs). Never panics: unreachable and singular
/// poses, refused settings, diverging or unsettled probes come back
/// flagged with a message.
pub fn probe(design: &Design, pose: Pose, mode: WorkingMode, settings: &ProbeSettings) -> ProbeResult {
    let start = Instant::now();
    let mut r = probe_inner(design, pose, mode, settings);
    r.timing.wall_s = start.elapsed().as_secs_f64();
    r
}

/// The analytic statics a probe is scaled by and compared with.
struct Analytic {
    kappa_k: f64,
    statics: Statics,
    /// J = K⁻¹.
    j: Matrix3<f64>,
    /// -K⁻ᵀ: actuator forces per unit wrench (columns).
    f: Matrix3<f64>,
}

/// The analytic statics at `q`, or the flagged result of a singular pose.
fn analytic(design: &Design, q: &Posture, k: [f64; 3]) -> Result<Analytic, (ProbeStatus, String, Option<f64>)> {
    let jac = Jacobians::new(q, design.char_len());
    let kappa_k = jac.kappa_k();
    let (statics, j) = match Statics::new(&jac, k).zip(jac.j_matrix()) {
        Some(a) if kappa_k > SINGULAR_KAPPA && a.0.compliance.iter().all(|v| v.is_finite()) => a,
        _ => {
            return Err((
                ProbeStatus::Singular,
                format!(
                    "singular pose: kappa(Kbar) = {kappa_k:.3e}, kappa(Abar) = {:.3e}, kappa(B) = {:.3e}; \
                     no finite analytic compliance to scale the probe loads with",
                    jac.kappa_a(),
                    jac.kappa_b()
                ),
                Some(kappa_k),
            ));
        }
    };
    let mut f = Matrix3::zeros();
    for col in 0..3 {
        let mut w = Vector3::zeros();
        w[col] = 1.0;
        match actuator_forces(&jac, w) {
            Some(v) => f.set_column(col, &v),
            None => return Err((ProbeStatus::Singular, "singular pose: A is not invertible".into(), None)),
        }
    }
    Ok(Analytic { kappa_k, statics, j, f })
}

fn probe_inner(design: &Design, pose: Pose, mode: WorkingMode, ps: &ProbeSettings) -> ProbeResult {
    if let Err(e) = ps.validate() {
        return ProbeResult::flagged(pose, mode, ProbeStatus::InvalidSettings, e.to_string());
    }
    // Pinned as the maps pin: a map's maximiser may sit on a stroke end,
    // a rounding error outside (the simulator has no stroke limits).
    let q = match design.inverse_pinned(pose, mode, PIN * design.scale()) {
        Ok(q) => q,
        Err(e) => return ProbeResult::flagged(pose, mode, ProbeStatus::Unreachable, format!("pose unreachable: {e}")),
    };
    let an = match analytic(design, &q, ps.sim.k) {
        Ok(a) => a,
        Err((status, message, kappa_k)) => {
            let mut r = ProbeResult::flagged(pose, mode, status, message);
            r.kappa_k = kappa_k;
            return r;
        }
    };
    let t = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, design.char_len()));
    let delta = ps.amplitude * design.scale();
    let loads: [f64; 3] = std::array::from_fn(|j| delta / (t * an.statics.compliance.column(j)).norm());
    // At most δ of actuator motion: near a serial singularity of leg i,
    // `|T·J·e_i|` -> 0 and δ/|T·J·e_i| would leave the linear regime.
    let rho_steps: [f64; 3] = std::array::from_fn(|j| delta / (t * an.j.column(j)).norm().max(1.0));
    let runs = match settle_all(design, pose, mode, &q, ps, delta, loads, rho_steps) {
        Ok(r) => r,
        Err(e) => return ProbeResult::flagged(pose, mode, ProbeStatus::InvalidSettings, e.to_string()),
    };
    measured(design, pose, mode, ps, &an, &runs, loads, rho_steps)
}

/// The settles of a probe from the assembled rest state, each in a fresh
/// world: `±w_j` on the platform, then (with the Jacobian) `±ε_j` on the
/// actuator targets.
#[allow(clippy::too_many_arguments)]
fn settle_all(
    design: &Design,
    pose: Pose,
    mode: WorkingMode,
    q: &Posture,
    ps: &ProbeSettings,
    delta: f64,
    loads: [f64; 3],
    rho_steps: [f64; 3],
) -> Result<Vec<Settled>, SimError> {
    let sim = ps.resolved(design);
    let qs = ps.per_slider_masses();
    let build = || -> Result<Mechanism, SimError> { Mechanism::with_masses(design, pose, mode, &sim, qs) };

    let mut runs: Vec<Settled> = Vec::with_capacity(12);
    let n_kinds = if ps.jacobian { 2 } else { 1 };
    for kind in 0..n_kinds {
        for j in 0..3 {
            for sign in [1.0, -1.0] {
                let mut m = build()?;
                if kind == 0 {
                    let mut w = [0.0; 3];
                    w[j] = sign * loads[j];
                    m.set_wrench(w);
                } else {
                    let mut rho = q.q;
                    rho[j] += sign * rho_steps[j];
                    m.set_targets(rho, [0.0; 3]);
                }
                runs.push(settle(&mut m, pose, delta, ps));
            }
        }
    }
    Ok(runs)
}

/// The probe's result from its settles: central differences of the
/// settled states against the analytic statics.
#[allow(clippy::too_many_arguments)]
fn measured(
    design: &Design,
    pose: Pose,
    mode: WorkingMode,
    ps: &ProbeSettings,
    an: &Analytic,
    runs: &[Settled],
    loads: [f64; 3],
    rho_steps: [f64; 3],
) -> ProbeResult {
    let t = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, design.char_len()));
    let (c_an, j_an, f_an, kappa_k, statics) = (an.statics.compliance, an.j, an.f, an.kappa_k, &an.statics);
    let column = |run: usize, scale: f64, pick: fn(&Settled) -> Vector3<f64>| -> Vector3<f64> {
        (pick(&runs[run]) - pick(&runs[run + 1])) / (2.0 * scale)
    };
    let mut c_sim = Matrix3::zeros();
    let mut f_sim = Matrix3::zeros();
    for (j, &w) in loads.iter().enumerate() {
        c_sim.set_column(j, &column(2 * j, w, |s| s.displacement));
        f_sim.set_column(j, &column(2 * j, w, |s| s.forces));
    }
    let j_sim = ps.jacobian.then(|| {
        let mut m = Matrix3::zeros();
        for (j, &e) in rho_steps.iter().enumerate() {
            m.set_column(j, &column(6 + 2 * j, e, |s| s.displacement));
        }
        m
    });

    let steps = runs.iter().map(|s| s.steps).sum();
    let steps_max = runs.iter().map(|s| s.steps).max().unwrap_or(0);
    let residual = runs.iter().map(|s| s.residual).fold(0.0, f64::max);
    let peak = runs.iter().map(|s| s.peak_violation).fold(0.0, f64::max);
    let diverged = runs.iter().find_map(|s| s.diverged);
    let all_converged = runs.iter().all(|s| s.converged);
    let (status, message) = match diverged {
        Some(why) => (
            ProbeStatus::Diverged,
            Some(format!(
                "a settle diverged: {why} (peak constraint violation {peak:.3e} m)"
            )),
        ),
        None if !all_converged => (
            ProbeStatus::NotConverged,
            Some(format!(
                "not settled within {} steps: residual {residual:.3e} > tolerance {:.1e}",
                ps.max_steps, ps.tolerance
            )),
        ),
        None => (ProbeStatus::Converged, None),
    };

    let kappa_kx_sqrt = kappa(&normalised_stiffness(&statics.stiffness, design.char_len())).sqrt();
    // kappa(T⁻¹ K_x T⁻¹) = kappa((T⁻¹ K_x T⁻¹)⁻¹) = kappa(T C T).
    let kappa_k_sim = kappa(&(t * c_sim * t)).sqrt();
    let finite = |m: &Matrix3<f64>| m.iter().all(|v| v.is_finite());
    let ok = diverged.is_none() && finite(&c_sim) && finite(&f_sim);
    // A settled state whose differences are not finite numbers measured
    // nothing: never report it as converged.
    let measurable =
        ok && kappa_k_sim.is_finite() && rel_err(&c_sim, &c_an).is_finite() && rel_err(&f_sim, &f_an).is_finite();
    let (status, message) = if status == ProbeStatus::Converged && !measurable {
        (
            ProbeStatus::Diverged,
            Some("the settled states gave non-finite compliance or forces (nothing was measured)".to_string()),
        )
    } else {
        (status, message)
    };
    ProbeResult {
        pose,
        mode,
        status,
        converged: status == ProbeStatus::Converged,
        message,
        kappa_k: Some(kappa_k),
        kappa_kx_sqrt: Some(kappa_kx_sqrt),
        kappa_k_sim: ok.then_some(kappa_k_sim),
        kappa_k_abs_err: ok.then_some({
            let k = ps.sim.k;
            let reference = if k[0] == k[1] && k[1] == k[2] {
                kappa_k
            } else {
                kappa_kx_sqrt
            };
            (kappa_k_sim - reference).abs()
        }),
        compliance_sim: ok.then(|| rows(&c_sim)),
        compliance: Some(rows(&c_an)),
        compliance_rel_err: ok.then(|| rel_err(&c_sim, &c_an)),
        forces_sim: ok.then(|| rows(&f_sim)),
        forces: Some(rows(&f_an)),
        forces_rel_err: ok.then(|| rel_err(&f_sim, &f_an)),
        jacobian_sim: j_sim.filter(|m| ok && finite(m)).map(|m| rows(&m)),
        jacobian: Some(rows(&j_an)),
        jacobian_rel_err: j_sim.filter(|m| ok && finite(m)).map(|m| rel_err(&m, &j_an)),
        loads: Some(loads),
        rho_steps: Some(rho_steps),
        steps,
        steps_max,
        residual,
        peak_constraint_violation: peak,
        timing: ProbeTiming::default(),
    }
}

/// [`probe`] at every `(pose, mode)`, in parallel (one world per
/// settle, nothing shared), in input order, on `par`. The results (all but
/// `timing`) are the same bits whatever the number of threads: each probe
/// is a deterministic single-threaded computation.
pub fn probe_batch(
    design: &Design,
    poses: &[(Pose, WorkingMode)],
    settings: &ProbeSettings,
    par: &Parallelism,
    progress: &(dyn Fn(usize) + Sync),
) -> Vec<ProbeResult> {
    par.map(poses.len(), |i| {
        let (pose, mode) = poses[i];
        let r = probe(design, pose, mode, settings);
        progress(1);
        r
    })
}
