//! Keys that several study kinds share, declared once with their rules:
//! the map keys (`resolution`, `box`, `samples`), the orientation
//! (`theta` or `theta_deg`), actuator stiffness `k`, sweep ranges, and the
//! probe settings table `[study.sim]`.

use crate::app::format::TopologyKey;
use crate::kinematics::design::{Design, Family};
use crate::kinematics::error::number;
use crate::sim::{MAX_SIM_WORK, ProbeMasses, ProbeSettings, SUBSTEP_WORK, SimError, SimSettings};
use serde::Deserialize;

/// A key of a study (relative to its table, such as `resolution` or
/// `sim`) and what is wrong with it.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyError {
    /// The key, as written in the file.
    pub key: &'static str,
    /// What is wrong and what was expected.
    pub message: String,
}

impl KeyError {
    /// `key`: `message`.
    pub fn new(key: &'static str, message: impl Into<String>) -> KeyError {
        KeyError {
            key,
            message: message.into(),
        }
    }
}

/// Whether every number is finite.
pub fn finite_all(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Most entries of a list key (`poses`, `rho`, `waypoints`).
pub const MAX_LIST: usize = 10_000;

/// Largest |x|, |y| of a pose, a centre or a joint coordinate (m): every
/// length of a design is at most 1e6 m (`Design::build`), so anything
/// beyond is far outside any workspace.
pub const COORDINATE_LIMIT: f64 = 1e7;

/// Largest |angle| (rad) of a pose or a path.
pub const ANGLE_LIMIT: f64 = 1e6;

/// Largest |theta_deg| (degrees): [`ANGLE_LIMIT`] in degrees, rounded down
/// to 5.7e7.
pub const ANGLE_LIMIT_DEG: f64 = 5.7e7;

/// Largest |component| of a wrench (N, N·m).
pub const WRENCH_LIMIT: f64 = 1e12;

/// Most cells per side of a map.
pub const MAX_RESOLUTION: usize = 4001;

/// A map's box must lie within this many design sizes of O (the workspace
/// lies within one), and be at least 1e-6 of the design size wide.
pub const BOX_REACH: f64 = 10.0;

/// Most orientation samples one study may evaluate over its maps: cells ×
/// samples per interval, summed over the maps; about a quarter of an hour
/// of one core (`docs/scenarios.md`, "Limits"). Measured with the release
/// binary, one thread, 2026-12-16: `isoloci indices --design
/// scenarios/paper.toml --matrix K --mode 1 --resolution 1001 --threads 1`
/// counts 1001² × 48 = 4.8e7 samples and takes 31.0 s of user time (32.4 s
/// for Abar in WM2), 1.5e6 samples per second; so 1.5e9 samples are 16 to
/// 17 minutes (the reviewers measured 2.4e6 per second with more samples
/// per interval: 10 minutes). Re-measured on a quieter machine: resolution
/// 501 (1.2e7 samples) in 6.3 s of user time, 1.9e6 samples per second, so
/// 13 minutes.
pub const MAX_MAP_SAMPLES: f64 = 1.5e9;

/// Most cells of any one grid a study computes, counting the grids at twice
/// the resolution of `global_indices` with `convergence` and of
/// `paper_claims`' finer checks: a 4001 × 4001 grid. Measured: a
/// `kappa_map` at resolution 1001 peaks at 171 MB of resident memory and
/// writes a 69 MB CSV (about 170 B and 70 B per cell), so the largest grid
/// needs about 2.7 GB and writes about 1.1 GB.
pub const MAX_GRID_CELLS: usize = MAX_RESOLUTION * MAX_RESOLUTION;

/// Checks a list's length.
pub fn check_list(key: &'static str, n: usize, what: &str) -> Result<(), KeyError> {
    if n == 0 {
        Err(KeyError::new(key, format!("empty (expected at least one {what})")))
    } else if n > MAX_LIST {
        Err(KeyError::new(key, format!("{n} entries (expected at most {MAX_LIST})")))
    } else {
        Ok(())
    }
}

/// Numbers for a message, `[a, b, c]`, each as [`number`] writes it.
pub fn numbers(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|&x| number(x)).collect();
    format!("[{}]", parts.join(", "))
}

/// `entry N ` of a list (0-based `i`), or nothing.
fn entry(i: Option<usize>) -> String {
    i.map_or_else(String::new, |i| format!("entry {} ", i + 1))
}

/// Checks a pose `[x, y, theta]` (entry `i` of `key`, 0-based, when a list).
/// The command line's `--pose` takes the same rule.
pub fn check_pose(key: &'static str, i: Option<usize>, p: &[f64; 3]) -> Result<(), KeyError> {
    let ok =
        finite_all(p) && p[0].abs() <= COORDINATE_LIMIT && p[1].abs() <= COORDINATE_LIMIT && p[2].abs() <= ANGLE_LIMIT;
    if ok {
        return Ok(());
    }
    Err(KeyError::new(
        key,
        format!(
            "{}{} (expected [x, y, theta] with |x|, |y| <= {COORDINATE_LIMIT:e} m and |theta| <= {ANGLE_LIMIT:e} rad)",
            entry(i),
            numbers(p)
        ),
    ))
}

/// Checks joint coordinates `[q_1, q_2, q_3]` of a `family` design (entry
/// `i` of `key`, 0-based, when a list); the command line's `--q` takes the
/// same rule.
pub fn check_joints(key: &'static str, i: Option<usize>, q: &[f64; 3], family: Family) -> Result<(), KeyError> {
    // A 3-RRR's joints are angles.
    let (limit, unit) = match family {
        Family::Rrr => (ANGLE_LIMIT, "rad"),
        _ => (COORDINATE_LIMIT, "m"),
    };
    if finite_all(q) && q.iter().all(|v| v.abs() <= limit) {
        return Ok(());
    }
    Err(KeyError::new(
        key,
        format!(
            "{}{} (expected joint coordinates within ±{limit:e} {unit})",
            i.map_or_else(String::new, |i| format!("entry {} is ", i + 1)),
            numbers(q)
        ),
    ))
}

/// Checks a wrench `[F_x, F_y, M_z]`; the command line's `--wrench` takes
/// the same rule.
pub fn check_wrench(key: &'static str, w: &[f64; 3]) -> Result<(), KeyError> {
    if finite_all(w) && w.iter().all(|v| v.abs() <= WRENCH_LIMIT) {
        return Ok(());
    }
    Err(KeyError::new(
        key,
        format!(
            "{} (expected [F_x, F_y, M_z] in N, N, N·m, each within ±{WRENCH_LIMIT:e})",
            numbers(w)
        ),
    ))
}

/// Which of the shared map keys a kind takes, and their defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapRule {
    /// Default `resolution` (cells per side).
    pub resolution: usize,
    /// Largest `resolution` accepted.
    pub max_resolution: usize,
    /// Why the largest is what it is, for the message.
    pub per_cell: &'static str,
    /// Whether `box` is taken.
    pub bounds: bool,
    /// Whether `samples` is taken.
    pub samples: bool,
}

/// The map keys of a study: grid resolution, box, orientation samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapKeys {
    /// Cells per side.
    pub resolution: usize,
    /// Box `[x0, x1, y0, y1]` (m); None: a square around the workspace.
    pub bounds: Option<[f64; 4]>,
    /// Orientation scan samples per reachable interval; None: the default.
    pub samples: Option<usize>,
}

impl MapKeys {
    /// Checks the keys against their rule and the design: the box finite,
    /// within [`BOX_REACH`] design sizes of O and not degenerate.
    pub fn check(&self, rule: &MapRule, design: &Design) -> Result<(), KeyError> {
        if !(2..=rule.max_resolution).contains(&self.resolution) {
            return Err(KeyError::new(
                "resolution",
                format!(
                    "{} (expected 2..{} cells per side{})",
                    self.resolution, rule.max_resolution, rule.per_cell
                ),
            ));
        }
        if let Some(b) = self.bounds {
            let [x0, x1, y0, y1] = b;
            let reach = BOX_REACH * design.scale();
            let min = 1e-6 * design.scale();
            if !(finite_all(&b) && x1 - x0 >= min && y1 - y0 >= min && b.iter().all(|v| v.abs() <= reach)) {
                return Err(KeyError::new(
                    "box",
                    format!(
                        "{b:?} (expected [x0, x1, y0, y1] with x0 < x1, y0 < y1, each within ±{reach} m: {BOX_REACH} times the design size d + r + l, m)"
                    ),
                ));
            }
        }
        if let Some(n) = self.samples
            && !(4..=100_000).contains(&n)
        {
            return Err(KeyError::new(
                "samples",
                format!("{n} (expected 4..100000 orientations per interval)"),
            ));
        }
        Ok(())
    }

    /// Orientation samples of `maps` kappa* maps on this grid.
    pub fn samples_of(&self, maps: f64) -> f64 {
        let n = self.resolution as f64;
        n * n * self.samples.unwrap_or(crate::analysis::maps::Search::default().samples) as f64 * maps
    }

    /// The key that makes the map work large: `samples` when raised above
    /// its default, else `resolution`.
    pub fn cost_key(&self) -> &'static str {
        if self
            .samples
            .is_some_and(|s| s > crate::analysis::maps::Search::default().samples)
        {
            "samples"
        } else {
            "resolution"
        }
    }
}

/// Checks a study's map work against [`MAX_MAP_SAMPLES`], as the error of
/// `resolution` (see [`check_map_cost_of`]).
pub fn check_map_cost(samples: f64) -> Result<(), KeyError> {
    check_map_cost_of(samples, "resolution")
}

/// Checks a study's map work against [`MAX_MAP_SAMPLES`], as the error of
/// `key`, the key that makes it large.
pub fn check_map_cost_of(samples: f64, key: &'static str) -> Result<(), KeyError> {
    if samples <= MAX_MAP_SAMPLES {
        Ok(())
    } else {
        Err(KeyError::new(
            key,
            format!(
                "the study would evaluate {samples:.2e} orientations (expected at most {MAX_MAP_SAMPLES:e}, about a quarter of an hour of one core: lower resolution or samples, or split the study)"
            ),
        ))
    }
}

/// Checks that a grid of `n` × `n` cells that a study computes (at twice its
/// resolution, say) stays within [`MAX_GRID_CELLS`], as the error of `key`.
pub fn check_grid_cells(key: &'static str, n: usize, what: &str) -> Result<(), KeyError> {
    if n.saturating_mul(n) <= MAX_GRID_CELLS {
        Ok(())
    } else {
        Err(KeyError::new(
            key,
            format!(
                "{what} computes a {n} × {n} grid (expected at most {MAX_RESOLUTION} × {MAX_RESOLUTION} cells, about 2.7 GB of memory)"
            ),
        ))
    }
}

/// Checks a study's simulation work (in the units of
/// [`SimSettings::work_per_step`], counted at the step limits) against
/// [`MAX_SIM_WORK`], as the error of `key`, the key that makes it large;
/// `levers` says what may be lowered.
pub fn check_sim_work(work: f64, what: &str, key: &'static str, levers: &str) -> Result<(), KeyError> {
    if work <= MAX_SIM_WORK {
        Ok(())
    } else {
        Err(KeyError::new(
            key,
            format!(
                "{what} may need {work:.2e} solver units if every settle runs to its step limit (expected at most {MAX_SIM_WORK:e} units, about an hour of one core: lower {levers})"
            ),
        ))
    }
}

/// Whether a kind takes an orientation (`theta` in rad, or `theta_deg`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OrientationRule {
    /// No orientation key.
    None,
    /// One of `theta`, `theta_deg` is required.
    Required,
    /// One of them may be given.
    Optional,
}

/// Checks `theta` / `theta_deg` against the rule; the orientation (rad).
pub fn orientation(rule: OrientationRule, theta: Option<f64>, theta_deg: Option<f64>) -> Result<Option<f64>, KeyError> {
    match (theta, theta_deg) {
        (Some(_), Some(_)) => Err(KeyError::new(
            "theta_deg",
            "given together with theta (expected one of them)",
        )),
        (None, None) if rule == OrientationRule::Required => {
            Err(KeyError::new("theta", "missing (expected theta in rad, or theta_deg)"))
        }
        (None, None) => Ok(None),
        (Some(t), None) if !(t.is_finite() && t.abs() <= ANGLE_LIMIT) => Err(KeyError::new(
            "theta",
            format!(
                "{} (expected a finite angle, |theta| <= {ANGLE_LIMIT:e} rad)",
                number(t)
            ),
        )),
        (None, Some(t)) if !(t.is_finite() && t.abs() <= ANGLE_LIMIT_DEG) => Err(KeyError::new(
            "theta_deg",
            format!(
                "{} (expected a finite angle in degrees, |theta_deg| <= {ANGLE_LIMIT_DEG:e}, the {ANGLE_LIMIT:e} rad of theta)",
                number(t)
            ),
        )),
        (Some(t), None) => Ok(Some(t)),
        (None, Some(t)) => Ok(Some(t.to_radians())),
    }
}

/// Actuator stiffness: one value for all three actuators, or one each (N/m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stiffness {
    /// The same k for all actuators.
    One(f64),
    /// k_1, k_2, k_3.
    Three([f64; 3]),
}

impl<'de> Deserialize<'de> for Stiffness {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Stiffness, D::Error> {
        one_or_three(
            d,
            "a stiffness in N/m: one number (k = 1.0e4) or one per actuator (k = [k1, k2, k3])",
        )
        .map(|v| match v {
            OneOrThree::One(k) => Stiffness::One(k),
            OneOrThree::Three(k) => Stiffness::Three(k),
        })
    }
}

/// One number or three.
enum OneOrThree {
    One(f64),
    Three([f64; 3]),
}

/// Reads one number, or an array of exactly three, saying `expected`
/// otherwise.
fn one_or_three<'de, D: serde::Deserializer<'de>>(d: D, expected: &'static str) -> Result<OneOrThree, D::Error> {
    struct V(&'static str);
    impl<'de> serde::de::Visitor<'de> for V {
        type Value = OneOrThree;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str(self.0)
        }
        fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<OneOrThree, E> {
            Ok(OneOrThree::One(v))
        }
        fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<OneOrThree, E> {
            Ok(OneOrThree::One(v as f64))
        }
        fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<OneOrThree, E> {
            Ok(OneOrThree::One(v as f64))
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<OneOrThree, A::Error> {
            numbers_of(seq, 3, self.0).map(|v| OneOrThree::Three([v[0], v[1], v[2]]))
        }
    }
    d.deserialize_any(V(expected))
}

/// Reads a sequence of exactly `n` numbers.
fn numbers_of<'de, A: serde::de::SeqAccess<'de>>(
    mut seq: A,
    n: usize,
    expected: &'static str,
) -> Result<Vec<f64>, A::Error> {
    struct Exp(&'static str);
    impl serde::de::Expected for Exp {
        fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str(self.0)
        }
    }
    let mut out = Vec::with_capacity(n);
    while let Some(v) = seq.next_element::<f64>()? {
        out.push(v);
    }
    if out.len() != n {
        return Err(serde::de::Error::invalid_length(out.len(), &Exp(expected)));
    }
    Ok(out)
}

/// An array of exactly `N` numbers: longer or shorter arrays are refused
/// (serde's own `[f64; N]` would silently drop extra entries).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fixed<const N: usize>(pub [f64; N]);

impl<const N: usize> std::ops::Deref for Fixed<N> {
    type Target = [f64; N];
    fn deref(&self) -> &[f64; N] {
        &self.0
    }
}

impl<'de, const N: usize> Deserialize<'de> for Fixed<N> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Fixed<N>, D::Error> {
        struct V<const N: usize>;
        impl<'de, const N: usize> serde::de::Visitor<'de> for V<N> {
            type Value = Fixed<N>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "an array of exactly {N} numbers")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<Fixed<N>, A::Error> {
                let expected: &'static str = match N {
                    2 => "an array of exactly 2 numbers",
                    3 => "an array of exactly 3 numbers",
                    4 => "an array of exactly 4 numbers",
                    _ => "an array of the stated length",
                };
                let v = numbers_of(seq, N, expected)?;
                Ok(Fixed(std::array::from_fn(|i| v[i])))
            }
        }
        d.deserialize_seq(V::<N>)
    }
}

impl<const N: usize> serde::Serialize for Fixed<N> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl Stiffness {
    /// The three stiffnesses (N/m).
    pub fn values(self) -> [f64; 3] {
        match self {
            Stiffness::One(k) => [k; 3],
            Stiffness::Three(k) => k,
        }
    }

    /// Checks every stiffness against the simulator's range (the statics
    /// take the same, and so does the command line's `--k`).
    pub fn check(self) -> Result<(), KeyError> {
        let k = self.values();
        let (lo, hi) = crate::sim::LIMITS.k;
        if k.iter().all(|v| v.is_finite() && *v >= lo && *v <= hi) {
            Ok(())
        } else {
            let given = match self {
                Stiffness::One(k) => number(k),
                Stiffness::Three(k) => numbers(&k),
            };
            Err(KeyError::new(
                "k",
                format!("{given} (expected stiffnesses in [{lo:e}, {hi:e}] N/m)"),
            ))
        }
    }
}

/// Largest design ratio of a sweep (R/r, l/r).
pub const RATIO_LIMIT: f64 = 1e6;

/// A sweep range `[start, stop, step]`, or a single value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// One value.
    One(f64),
    /// `[start, stop, step]`: start + k·step up to stop, which is the last
    /// value when it lies within step/1000 of start + k·step; no value
    /// exceeds stop.
    Steps([f64; 3]),
}

impl<'de> Deserialize<'de> for Range {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Range, D::Error> {
        one_or_three(d, "one value or a range [start, stop, step]").map(|v| match v {
            OneOrThree::One(v) => Range::One(v),
            OneOrThree::Three(v) => Range::Steps(v),
        })
    }
}

impl Range {
    /// The values of the range: `start + k·step` while they do not exceed
    /// `stop`; the last is `stop` itself when it is within step/1000 of it
    /// (so `[1, 2, 0.333334]` ends at 2, not at 2.000002).
    pub fn values(&self) -> Vec<f64> {
        match *self {
            Range::One(v) => vec![v],
            Range::Steps([a, b, h]) => {
                let n = ((b - a) / h + 1e-3).floor() as usize;
                let mut v: Vec<f64> = (0..=n).map(|k| a + k as f64 * h).filter(|&x| x <= b).collect();
                match v.last_mut() {
                    Some(last) if b - *last <= h / 1000.0 => *last = b,
                    Some(_) if a + n as f64 * h > b => v.push(b),
                    _ => {}
                }
                v
            }
        }
    }

    /// The step (infinite for a single value).
    pub fn step(&self) -> f64 {
        match *self {
            Range::Steps([_, _, h]) => h,
            Range::One(_) => f64::INFINITY,
        }
    }

    /// Checks a range of any finite values (a design key swept by `vary`;
    /// each design is checked on its own), as the error of `key`.
    pub fn check_finite(&self, key: &str) -> Result<(), String> {
        match *self {
            Range::One(v) if v.is_finite() => Ok(()),
            Range::Steps([a, b, h]) if finite_all(&[a, b, h]) && b >= a && h > 0.0 => {
                if (b - a) / h > 10_000.0 {
                    Err(format!("{key}: more than 10 000 steps"))
                } else {
                    Ok(())
                }
            }
            _ => Err(format!(
                "{key}: expected a value or [start, stop, step] with start <= stop and step > 0, all finite"
            )),
        }
    }

    /// Checks a range of ratios, as the error of `key`.
    pub fn check(&self, key: &'static str) -> Result<(), KeyError> {
        match *self {
            Range::One(v) if v.is_finite() && v > 0.0 && v <= RATIO_LIMIT => Ok(()),
            Range::Steps([a, b, h]) if finite_all(&[a, b, h]) && a > 0.0 && b >= a && h > 0.0 && b <= RATIO_LIMIT => {
                let steps = (b - a) / h;
                if steps > 10_000.0 {
                    Err(KeyError::new(
                        key,
                        format!(
                            "{} is {} steps (expected [start, stop, step] with (stop - start)/step <= 10 000)",
                            numbers(&[a, b, h]),
                            number(steps.floor())
                        ),
                    ))
                } else {
                    Ok(())
                }
            }
            _ => Err(KeyError::new(
                key,
                format!(
                    "expected a ratio in (0, {RATIO_LIMIT:e}] or [start, stop, step] with 0 < start <= stop <= {RATIO_LIMIT:e} and step > 0"
                ),
            )),
        }
    }
}

/// Solver and probe settings of the sim studies that probe (`sim_probe`,
/// `sim_map`, `singularity_approach`): the optional `[study.sim]` table.
/// Unset keys take [`ProbeSettings::default`]'s values.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeKeys {
    /// Actuator damping (N·s/m).
    pub c: Option<f64>,
    /// Time step (s).
    pub dt: Option<f64>,
    /// Substeps per step.
    pub substeps: Option<usize>,
    /// PGS iterations per substep.
    pub pgs_iterations: Option<usize>,
    /// `"platform_rooted"`, `"ground_rooted"` or `"all_impulse"`.
    pub topology: Option<TopologyKey>,
    /// Modal angular frequency of the quasi-static masses (rad/s).
    pub omega: Option<f64>,
    /// Platform and link mass relative to the slider masses.
    pub light_ratio: Option<f64>,
    /// Probe displacement relative to the design's size.
    pub amplitude: Option<f64>,
    /// Equilibrium residual threshold, relative to the probe displacement.
    pub tolerance: Option<f64>,
    /// Consecutive steps below the tolerance.
    pub calm_steps: Option<usize>,
    /// Step limit of one settle.
    pub max_steps: Option<usize>,
    /// Also measure the kinematic Jacobian.
    pub jacobian: Option<bool>,
}

impl ProbeKeys {
    /// The probe settings for actuator stiffness `k` (N/m).
    pub fn settings(&self, k: [f64; 3]) -> ProbeSettings {
        let d = ProbeSettings::default();
        let (omega0, light0) = match d.masses {
            ProbeMasses::QuasiStatic { omega, light_ratio } => (omega, light_ratio),
            ProbeMasses::Model => (30.0, 1e-6),
        };
        ProbeSettings {
            sim: SimSettings {
                k,
                c: self.c.map_or(d.sim.c, |c| [c; 3]),
                dt: self.dt.unwrap_or(d.sim.dt),
                substeps: self.substeps.unwrap_or(d.sim.substeps),
                pgs_iterations: self.pgs_iterations.unwrap_or(d.sim.pgs_iterations),
                topology: self.topology.map_or(d.sim.topology, |t| t.0),
                ..d.sim
            },
            masses: ProbeMasses::QuasiStatic {
                omega: self.omega.unwrap_or(omega0),
                light_ratio: self.light_ratio.unwrap_or(light0),
            },
            amplitude: self.amplitude.unwrap_or(d.amplitude),
            tolerance: self.tolerance.unwrap_or(d.tolerance),
            calm_steps: self.calm_steps.unwrap_or(d.calm_steps),
            max_steps: self.max_steps.unwrap_or(d.max_steps),
            jacobian: self.jacobian.unwrap_or(d.jacobian),
            divergence: d.divergence,
        }
    }

    /// Checks `k` and the settings it makes with these keys, and that
    /// `probes` probes stay within [`MAX_SIM_WORK`] at their step limits.
    /// `count` is the study's key that sets the number of probes
    /// (`resolution`, `poses`, `per_decade`): the cost error names it,
    /// unless a `sim` setting raised above its default weighs more.
    pub fn check(&self, k: Stiffness, probes: f64, count: &'static str) -> Result<(), KeyError> {
        k.check()?;
        let settings = self.settings(k.values());
        settings.validate().map_err(sim_key)?;
        let d = ProbeSettings::default();
        // How far each setting raises the work above its default.
        let raised = [
            ("sim.max_steps", settings.max_steps as f64 / d.max_steps as f64),
            ("sim.substeps", settings.sim.substeps as f64 / d.sim.substeps as f64),
            (
                "sim.pgs_iterations",
                (settings.sim.pgs_iterations as f64 + SUBSTEP_WORK) / (d.sim.pgs_iterations as f64 + SUBSTEP_WORK),
            ),
        ];
        let key = raised
            .iter()
            .filter(|(_, r)| *r > 1.0)
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(count, |(k, _)| k);
        check_sim_work(
            probes * settings.max_total_work(),
            &format!(
                "{} probes of {} settles of at most {} steps, {} solver units each,",
                number(probes),
                settings.settles(),
                settings.max_steps,
                settings.sim.work_per_step()
            ),
            key,
            &format!("{count}, sim.max_steps, sim.substeps or sim.pgs_iterations, or set sim.jacobian = false"),
        )
    }
}

/// The key path of a setting of the `sim` table (`sim.dt`), for messages.
fn sim_path(field: &str) -> &'static str {
    const PATHS: [(&str, &str); 24] = [
        ("actuation", "sim.actuation"),
        ("c", "sim.c"),
        ("dt", "sim.dt"),
        ("substeps", "sim.substeps"),
        ("pgs_iterations", "sim.pgs_iterations"),
        ("topology", "sim.topology"),
        ("omega", "sim.omega"),
        ("light_ratio", "sim.light_ratio"),
        ("amplitude", "sim.amplitude"),
        ("tolerance", "sim.tolerance"),
        ("calm_steps", "sim.calm_steps"),
        ("max_steps", "sim.max_steps"),
        ("jacobian", "sim.jacobian"),
        ("divergence", "sim.divergence"),
        ("slider_mass", "sim.slider_mass"),
        ("link_mass", "sim.link_mass"),
        ("platform_mass", "sim.platform_mass"),
        ("slider_inertia", "sim.slider_inertia"),
        ("link_inertia", "sim.link_inertia"),
        ("platform_inertia", "sim.platform_inertia"),
        ("ramp_time", "sim.ramp_time"),
        ("hold", "sim.hold"),
        ("record_every", "sim.record_every"),
        ("warmstart_joints", "sim.warmstart_joints"),
    ];
    PATHS.iter().find(|(f, _)| *f == field).map_or("sim", |(_, p)| p)
}

/// A refused sim setting as the error of the key that set it: `k` for the
/// stiffness, `speed`, else the setting's path in the `sim` table
/// (`sim.dt`).
pub fn sim_key(e: SimError) -> KeyError {
    match e {
        SimError::BadSettings { field, value, expected } => match field {
            "k" => KeyError::new("k", format!("{value} (expected {expected})")),
            "speed" => KeyError::new("speed", format!("{value} (expected {expected})")),
            _ => match sim_path(field) {
                "sim" => KeyError::new("sim", format!("{field} = {value} (expected {expected})")),
                path => KeyError::new(path, format!("{value} (expected {expected})")),
            },
        },
        other => KeyError::new("sim", other.to_string()),
    }
}
