//! The design of a planar three-leg mechanism: a platform (three points
//! beta_i in its own frame), three legs of one family ([`Legs`]: 3-PRR,
//! 3-RPR or 3-RRR, any geometry) and the characteristic length L
//! (`docs/model.md`, "Mechanism families").
//!
//! Constructors: [`Design::build`] (the paper's symmetric 3-PRR from r, l
//! and R or the rail offset d; `docs/model.md`, "The two readings of R"),
//! [`Design::symmetric`] (the symmetric shorthands of every family) and
//! [`Design::mechanism`] (any geometry). A [`Design`] cannot exist with a
//! length out of [`LENGTHS`], a degenerate platform (collinear points), an
//! empty stroke or an unbounded workspace. How a file writes a design is
//! the scenario layer's business.

use crate::kinematics::error::{DesignError, number};
use crate::kinematics::geometry::{Rail, V2, cross, rails};
use crate::kinematics::legs::{PrrLeg, RprLeg, RrrLeg};
use crate::kinematics::mode::WorkingMode;

/// How the paper's `R` is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RReading {
    /// `R` is the circumradius of the rail triangle: `d = R/2` (default; the
    /// reading under which the paper's isotropy statement holds).
    #[default]
    Circumradius,
    /// `R` is the inradius of the rail triangle: `d = R` (the paper's text).
    Inradius,
}

impl RReading {
    /// Rail offset d (m) for a given R (m).
    pub fn rail_offset(self, big_r: f64) -> f64 {
        match self {
            RReading::Circumradius => big_r / 2.0,
            RReading::Inradius => big_r,
        }
    }

    /// R (m) for a given rail offset d (m).
    pub fn big_r(self, d: f64) -> f64 {
        match self {
            RReading::Circumradius => 2.0 * d,
            RReading::Inradius => d,
        }
    }

    /// Its name: `circumradius` or `inradius`.
    pub fn as_str(self) -> &'static str {
        match self {
            RReading::Circumradius => "circumradius",
            RReading::Inradius => "inradius",
        }
    }
}

/// The rail offset of a design: the paper's R under a reading, or d itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Offset {
    /// The paper's R (m) and how it is read.
    R(f64, RReading),
    /// The rail offset d (m); R is then read as the circumradius (R = 2d).
    D(f64),
}

/// The mechanism families.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Family {
    /// Actuated prismatic joints on rails, then two revolutes.
    Prr,
    /// Base revolutes, actuated prismatic legs, platform revolutes.
    Rpr,
    /// Actuated base revolutes, elbow revolutes, platform revolutes.
    Rrr,
}

impl Family {
    /// `PRR`, `RPR` or `RRR`.
    pub fn as_str(self) -> &'static str {
        match self {
            Family::Prr => "PRR",
            Family::Rpr => "RPR",
            Family::Rrr => "RRR",
        }
    }

    /// The working modes the family has: eight for PRR and RRR (the signs of
    /// the three b_i), one for RPR.
    pub fn modes(self) -> &'static [WorkingMode] {
        match self {
            Family::Prr | Family::Rrr => &WorkingMode::ALL,
            Family::Rpr => &WorkingMode::ALL[..1],
        }
    }

    /// The unit of the actuated coordinates: `m`, or `rad` for a 3-RRR.
    pub fn joint_unit(self) -> &'static str {
        match self {
            Family::Rrr => "rad",
            _ => "m",
        }
    }

    /// The unit of the actuator forces: `N`, or `N·m` for a 3-RRR.
    pub fn force_unit(self) -> &'static str {
        match self {
            Family::Rrr => "N·m",
            _ => "N",
        }
    }

    /// The unit of the actuator stiffnesses k_i: `N/m`, or `N·m/rad` for a
    /// 3-RRR.
    pub fn stiffness_unit(self) -> &'static str {
        match self {
            Family::Rrr => "N·m/rad",
            _ => "N/m",
        }
    }
}

/// The three legs, all of one family.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Legs {
    /// A 3-PRR.
    Prr([PrrLeg; 3]),
    /// A 3-RPR.
    Rpr([RprLeg; 3]),
    /// A 3-RRR.
    Rrr([RrrLeg; 3]),
}

impl Legs {
    /// The family.
    pub fn family(&self) -> Family {
        match self {
            Legs::Prr(_) => Family::Prr,
            Legs::Rpr(_) => Family::Rpr,
            Legs::Rrr(_) => Family::Rrr,
        }
    }
}

/// The platform: the points beta_i in its frame (P the origin), held as
/// `beta_i = radius_i·w_i` with w_i a unit vector, so that
/// `B_i = P + radius_i·R(theta)·w_i` (the paper's `b_i = p + r·R(theta)·n_i`
/// exactly).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Platform {
    /// |beta_i| (m).
    pub radius: [f64; 3],
    /// beta_i / |beta_i| (unit; (1, 0) where beta_i = 0).
    pub dir: [V2; 3],
}

impl Platform {
    /// The platform with points `beta` (m): refused if the three are
    /// collinear (a platform that is a segment), non-finite or out of
    /// [`LENGTHS`].
    pub fn from_points(beta: [V2; 3]) -> Result<Platform, DesignError> {
        let span = (0..3).map(|i| (beta[i] - beta[(i + 1) % 3]).norm()).fold(0.0, f64::max);
        let ok = beta
            .iter()
            .all(|b| b.x.is_finite() && b.y.is_finite() && b.norm() <= LENGTHS.1);
        let area2 = cross(beta[1] - beta[0], beta[2] - beta[0]).abs();
        if !ok || span.partial_cmp(&LENGTHS.0).is_none_or(|o| o.is_lt()) || area2 <= 1e-9 * span * span {
            return Err(DesignError {
                param: "platform",
                value: format!("{:?}", beta.map(|b| [b.x, b.y])),
                expected: format!(
                    "three platform points that are not collinear, each within {:e} m of P",
                    LENGTHS.1
                ),
            });
        }
        let radius = beta.map(|b| b.norm());
        let dir = std::array::from_fn(|i| {
            if radius[i] > 0.0 {
                beta[i] / radius[i]
            } else {
                V2::new(1.0, 0.0)
            }
        });
        Ok(Platform { radius, dir })
    }

    /// The points beta_i (m).
    pub fn points(&self) -> [V2; 3] {
        std::array::from_fn(|i| self.dir[i] * self.radius[i])
    }

    /// The mean of |beta_i| (m): `r_p`, behind the default L = sqrt(2)·r_p
    /// (exactly r when the three are equal).
    pub fn mean_radius(&self) -> f64 {
        let [a, b, c] = self.radius;
        if a == b && b == c { a } else { (a + b + c) / 3.0 }
    }

    /// The largest |beta_i| (m).
    pub fn max_radius(&self) -> f64 {
        self.radius[0].max(self.radius[1]).max(self.radius[2])
    }
}

/// Everything that defines the paper's symmetric 3-PRR, before validation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignParams {
    /// Platform circumradius r (m).
    pub r: f64,
    /// Leg length l (m).
    pub l: f64,
    /// Rail offset.
    pub offset: Offset,
    /// Characteristic length L (m); None: sqrt(2)·r.
    pub char_len: Option<f64>,
    /// Actuator stroke `[rho_min, rho_max]` (m); None: unlimited rails.
    pub stroke: Option<[f64; 2]>,
}

/// The parameters of the paper's symmetric 3-PRR (`docs/model.md`,
/// "Frames and geometry"): what the design was built from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Paper {
    /// Platform circumradius r (m).
    pub r: f64,
    /// Leg length l (m).
    pub l: f64,
    /// Rail offset d (m).
    pub d: f64,
    /// How R is read.
    pub reading: RReading,
    /// Stroke (m), if limited.
    pub stroke: Option<[f64; 2]>,
    /// The rail offset as given: R with its reading, or d.
    pub given: Offset,
    /// L as given (None: the default sqrt(2)·r).
    pub char_len: Option<f64>,
}

impl Paper {
    /// The paper's R (m) under this design's reading.
    pub fn big_r(&self) -> f64 {
        self.reading.big_r(self.d)
    }
}

/// The symmetric shorthands of the 3-RPR and 3-RRR (`docs/model.md`,
/// "Symmetric designs"): base pivots `A_i = R·(cos g_i, sin g_i)`,
/// platform points `beta_i = r·(cos(g_i + offset), sin(g_i + offset))`,
/// `g_i = pi/2 + (i-1)·2pi/3`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shorthand {
    /// A symmetric 3-RPR.
    Rpr {
        /// Platform radius (m).
        r: f64,
        /// Base radius (m).
        big_r: f64,
        /// Leg stroke (m).
        stroke: [f64; 2],
        /// Platform offset (rad).
        offset: f64,
        /// L (m), when given.
        char_len: Option<f64>,
    },
    /// A symmetric 3-RRR.
    Rrr {
        /// Platform radius (m).
        r: f64,
        /// Base radius (m).
        big_r: f64,
        /// Proximal and distal lengths (m).
        lengths: [f64; 2],
        /// Platform offset (rad).
        offset: f64,
        /// L (m), when given.
        char_len: Option<f64>,
    },
}

impl Shorthand {
    /// The keys both shorthands have, to read or set: r, R (m), the offset
    /// (rad) and L.
    pub fn common_mut(&mut self) -> (&mut f64, &mut f64, &mut f64, &mut Option<f64>) {
        match self {
            Shorthand::Rpr {
                r,
                big_r,
                offset,
                char_len,
                ..
            }
            | Shorthand::Rrr {
                r,
                big_r,
                offset,
                char_len,
                ..
            } => (r, big_r, offset, char_len),
        }
    }

    /// The same keys, read: `(r, R, offset, L)`.
    pub fn common(&self) -> (f64, f64, f64, Option<f64>) {
        let mut s = *self;
        let (r, big_r, offset, char_len) = s.common_mut();
        (*r, *big_r, *offset, *char_len)
    }
}

/// What a design was built from: the paper's parameters, a shorthand, or
/// nothing (a general mechanism).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Origin {
    /// The paper's symmetric 3-PRR.
    Paper(Paper),
    /// A symmetric 3-RPR or 3-RRR.
    Shorthand(Shorthand),
    /// Any geometry.
    Mechanism,
}

/// A validated planar three-leg mechanism.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    legs: Legs,
    platform: Platform,
    char_len: f64,
    scale: f64,
    origin: Origin,
}

/// The range of every length of a design (m): wide enough for any
/// mechanism, narrow enough that every product the analysis forms (up to
/// the sixth power of the size, in the direct kinematics) stays finite
/// and normal.
pub const LENGTHS: (f64, f64) = (1e-6, 1e6);

/// A length of a design: finite and in [`LENGTHS`], or the error of
/// `param`.
pub fn check_length(param: &'static str, v: f64) -> Result<f64, DesignError> {
    let (lo, hi) = LENGTHS;
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(DesignError {
            param,
            value: number(v),
            expected: format!("a length in [{lo:e}, {hi:e}] m"),
        })
    }
}

/// A stroke: `lo < hi`, both within ±[`LENGTHS`].1 (and above `min` when
/// given: the legs of a 3-RPR need rho_min > 0).
fn stroke(param: &'static str, [lo, hi]: [f64; 2], min: Option<f64>) -> Result<[f64; 2], DesignError> {
    let max = LENGTHS.1;
    let ok = lo.is_finite() && hi.is_finite() && lo < hi && lo.abs() <= max && hi.abs() <= max;
    match min {
        Some(m) if !(ok && lo >= m) => Err(DesignError {
            param,
            value: format!("[{}, {}]", number(lo), number(hi)),
            expected: format!("[rho_min, rho_max] with {m:e} <= rho_min < rho_max <= {max:e} m"),
        }),
        None if !ok => Err(DesignError {
            param,
            value: format!("[{}, {}]", number(lo), number(hi)),
            expected: format!("[rho_min, rho_max] with rho_min < rho_max, each within ±{max:e} m"),
        }),
        _ => Ok([lo, hi]),
    }
}

/// The symmetric base and platform directions `g_i = pi/2 + (i-1)·2pi/3`.
fn symmetric_angle(i: usize) -> f64 {
    std::f64::consts::FRAC_PI_2 + i as f64 * 2.0 * std::f64::consts::PI / 3.0
}

impl Design {
    /// The paper's 3-PRR from r, l and rail offset d (m), with L =
    /// sqrt(2)·r and no stroke limit; the R reading defaults to
    /// circumradius (R = 2d).
    pub fn new(r: f64, l: f64, d: f64) -> Result<Design, DesignError> {
        Design::build(&DesignParams {
            r,
            l,
            offset: Offset::D(d),
            char_len: None,
            stroke: None,
        })
    }

    /// The paper's 3-PRR from r, l and R under the given reading (m).
    pub fn with_big_r(r: f64, l: f64, big_r: f64, reading: RReading) -> Result<Design, DesignError> {
        Design::build(&DesignParams {
            r,
            l,
            offset: Offset::R(big_r, reading),
            char_len: None,
            stroke: None,
        })
    }

    /// Validates the paper's symmetric 3-PRR: every length finite and in
    /// [`LENGTHS`], a non-empty stroke. Rail i is at the offset d from O
    /// with direction `alpha_i = pi + (i-1)·2pi/3`, platform point i at
    /// `r·n_i` (`docs/model.md`, "Frames and geometry").
    pub fn build(p: &DesignParams) -> Result<Design, DesignError> {
        let r = check_length("r", p.r)?;
        let l = check_length("l", p.l)?;
        let (d, reading) = match p.offset {
            Offset::R(big_r, reading) => (reading.rail_offset(check_length("R", big_r)?), reading),
            Offset::D(d) => (check_length("rail_offset", d)?, RReading::Circumradius),
        };
        let char_len = match p.char_len {
            Some(v) => check_length("L", v)?,
            None => std::f64::consts::SQRT_2 * r,
        };
        let stroke = p.stroke.map(|s| stroke("stroke", s, None)).transpose()?;
        let rails = rails(d);
        Ok(Design {
            legs: Legs::Prr(rails.map(|rail| PrrLeg { rail, l, stroke })),
            platform: Platform {
                radius: [r; 3],
                dir: rails.map(|rail| rail.n),
            },
            char_len,
            scale: d + r + l,
            origin: Origin::Paper(Paper {
                r,
                l,
                d,
                reading,
                stroke,
                given: p.offset,
                char_len: p.char_len,
            }),
        })
    }

    /// A symmetric 3-RPR or 3-RRR (`docs/model.md`, "Symmetric designs").
    pub fn symmetric(s: &Shorthand) -> Result<Design, DesignError> {
        let (r, big_r, offset, char_len) = s.common();
        let r = check_length("r", r)?;
        let big_r = check_length("R", big_r)?;
        if !(offset.is_finite() && offset.abs() <= 1e6) {
            return Err(DesignError {
                param: "offset_deg",
                value: number(offset.to_degrees()),
                expected: "a finite angle (degrees)".into(),
            });
        }
        let base: [V2; 3] = std::array::from_fn(|i| {
            let (sn, cs) = symmetric_angle(i).sin_cos();
            V2::new(cs, sn) * big_r
        });
        let beta: [V2; 3] = std::array::from_fn(|i| {
            let (sn, cs) = (symmetric_angle(i) + offset).sin_cos();
            V2::new(cs, sn) * r
        });
        let legs = match *s {
            Shorthand::Rpr { stroke: st, .. } => {
                let st = stroke("stroke", st, Some(LENGTHS.0))?;
                Legs::Rpr(base.map(|a| RprLeg { a, stroke: st }))
            }
            Shorthand::Rrr { lengths: [l1, l2], .. } => {
                let l1 = check_length("lengths[0]", l1)?;
                let l2 = check_length("lengths[1]", l2)?;
                Legs::Rrr(base.map(|a| RrrLeg { a, l1, l2 }))
            }
        };
        let mut d = Design::mechanism(legs, beta, char_len)?;
        d.origin = Origin::Shorthand(*s);
        Ok(d)
    }

    /// A mechanism of any geometry: three legs of one family and the
    /// platform points `beta` (m); L = sqrt(2)·(mean |beta_i|) unless given.
    /// Errors name the parameter as `leg[i].key` (i = 1, 2, 3) or
    /// `platform`.
    pub fn mechanism(legs: Legs, beta: [V2; 3], char_len: Option<f64>) -> Result<Design, DesignError> {
        let platform = Platform::from_points(beta)?;
        let legs = check_legs(legs)?;
        let char_len = match char_len {
            Some(v) => check_length("L", v)?,
            None => {
                let v = std::f64::consts::SQRT_2 * platform.mean_radius();
                check_length("L", v)?
            }
        };
        let scale = general_scale(&legs, &platform)?;
        Ok(Design {
            legs,
            platform,
            char_len,
            scale,
            origin: Origin::Mechanism,
        })
    }

    /// The same design with another characteristic length L (m).
    pub fn with_char_len(&self, char_len: f64) -> Result<Design, DesignError> {
        let mut d = self.clone();
        d.char_len = check_length("L", char_len)?;
        match &mut d.origin {
            Origin::Paper(p) => p.char_len = Some(d.char_len),
            Origin::Shorthand(Shorthand::Rpr { char_len: c, .. } | Shorthand::Rrr { char_len: c, .. }) => {
                *c = Some(d.char_len)
            }
            Origin::Mechanism => {}
        }
        Ok(d)
    }

    /// The paper's 3-PRR with another stroke `[rho_min, rho_max]` (m), or
    /// none.
    pub fn with_stroke(&self, stroke: Option<[f64; 2]>) -> Result<Design, DesignError> {
        Design::build(&DesignParams {
            stroke,
            ..self.params()?
        })
    }

    /// The paper's 3-PRR with the same r, l, L, stroke and value of R, R
    /// read as `reading` (the rail offset changes). An error (of `R_is`)
    /// when the design was given by its rail offset: there is no R to read
    /// another way.
    pub fn with_reading(&self, reading: RReading) -> Result<Design, DesignError> {
        let p = self.params()?;
        let Offset::R(big_r, _) = p.offset else {
            return Err(DesignError {
                param: "R_is",
                value: reading.as_str().into(),
                expected: "R_is only for a design given by R (this one gives rail_offset, which is already d)".into(),
            });
        };
        Design::build(&DesignParams {
            offset: Offset::R(big_r, reading),
            ..p
        })
    }

    /// The paper's 3-PRR with R = [`Paper::big_r`] (for a design given by
    /// its rail offset d, R = 2d) read as `reading`: the paper's two
    /// readings of one R, compared by `paper_claims`.
    pub fn with_r_read_as(&self, reading: RReading) -> Result<Design, DesignError> {
        let p = self.params()?;
        let big_r = self.paper().map_or(0.0, |p| p.big_r());
        Design::build(&DesignParams {
            offset: Offset::R(big_r, reading),
            ..p
        })
    }

    /// The parameters that rebuild the paper's 3-PRR as it was given (R
    /// with its reading or d; L when given); an error for other designs.
    pub fn params(&self) -> Result<DesignParams, DesignError> {
        let p = self.paper().ok_or_else(|| DesignError {
            param: "family",
            value: self.family().as_str().into(),
            expected: "the paper's symmetric 3-PRR ([design] with r, l and R)".into(),
        })?;
        Ok(DesignParams {
            r: p.r,
            l: p.l,
            offset: p.given,
            char_len: p.char_len,
            stroke: p.stroke,
        })
    }

    /// The family.
    pub fn family(&self) -> Family {
        self.legs.family()
    }

    /// The legs.
    pub fn legs(&self) -> &Legs {
        &self.legs
    }

    /// The platform.
    pub fn platform(&self) -> &Platform {
        &self.platform
    }

    /// What the design was built from.
    pub fn origin(&self) -> &Origin {
        &self.origin
    }

    /// The paper's parameters, when the design is the paper's symmetric
    /// 3-PRR.
    pub fn paper(&self) -> Option<&Paper> {
        match &self.origin {
            Origin::Paper(p) => Some(p),
            _ => None,
        }
    }

    /// A working mode as outputs name it: `WM2 (+,-,-)` with its branch
    /// signs, or `WM1` alone for a 3-RPR, whose legs have no branches.
    pub fn mode_label(&self, mode: WorkingMode) -> String {
        match self.family() {
            Family::Rpr => format!("WM{}", mode.number()),
            _ => mode.to_string(),
        }
    }

    /// The working modes of the design's family.
    pub fn modes(&self) -> &'static [WorkingMode] {
        self.family().modes()
    }

    /// Characteristic length L (m).
    pub fn char_len(&self) -> f64 {
        self.char_len
    }

    /// The stroke of leg `i` (0-based), if limited: `[rho_min, rho_max]` (m).
    pub fn leg_stroke(&self, i: usize) -> Option<[f64; 2]> {
        match &self.legs {
            Legs::Prr(l) => l[i].stroke,
            Legs::Rpr(l) => Some(l[i].stroke),
            Legs::Rrr(_) => None,
        }
    }

    /// Whether some actuated joint has a limited range that the reach bands
    /// do not hold: a 3-PRR with a stroke (its reach then depends on the
    /// working mode).
    pub fn has_prr_stroke(&self) -> bool {
        matches!(&self.legs, Legs::Prr(l) if l.iter().any(|g| g.stroke.is_some()))
    }

    /// The size of b_i for leg `i` (0-based) away from a serial singularity:
    /// l_i for a 3-PRR (|m_i| <= l_i), l1_i·l2_i for a 3-RRR (|b_i| <=
    /// l1_i·l2_i), 1 for a 3-RPR (b_i = 1).
    pub fn b_scale(&self, i: usize) -> f64 {
        match &self.legs {
            Legs::Prr(l) => l[i].l,
            Legs::Rpr(_) => 1.0,
            Legs::Rrr(l) => l[i].l1 * l[i].l2,
        }
    }

    /// The rails of a 3-PRR.
    pub fn rails(&self) -> Option<[Rail; 3]> {
        match &self.legs {
            Legs::Prr(l) => Some(l.map(|g| g.rail)),
            _ => None,
        }
    }

    /// For the paper's 3-PRR, `g_i = n_i·p - d` (m) for P = (x, y): with
    /// infinite rails and the paper's symmetric platform,
    /// `h_i = g_i + r·cos(theta)`, so leg i reaches iff
    /// `|g_i + r·cos(theta)| <= l` (`docs/model.md`, "Isoconditioning loci
    /// and global indices").
    #[inline]
    pub fn rail_gap(&self, p: &Paper, i: usize, x: f64, y: f64) -> f64 {
        let n = match &self.legs {
            Legs::Prr(l) => l[i].rail.n,
            _ => unreachable!("the paper's design is a 3-PRR"),
        };
        n.x * x + n.y * y - p.d
    }

    /// For the paper's 3-PRR, `h_i = g_i + r·cos(theta)` (m) from P = (x, y)
    /// and `cos(theta)`: the signed distance of B_i from rail i, written
    /// through [`Self::rail_gap`] (the inverse kinematics forms it as
    /// `n_i·(b_i - c_i)`, equal up to rounding).
    #[inline]
    pub fn h_at(&self, p: &Paper, i: usize, x: f64, y: f64, cos_theta: f64) -> f64 {
        self.rail_gap(p, i, x, y) + p.r * cos_theta
    }

    /// A length scale of the mechanism (m): the radius of a disc about O
    /// that contains every reachable P, every B_i and every joint of a
    /// reachable pose (`d + r + l` for the paper's design); tolerances are
    /// relative to it.
    pub fn scale(&self) -> f64 {
        self.scale
    }
}

/// Checks each leg's points, lengths and strokes; errors name `leg[i].key`
/// with i = 1, 2, 3 (as the legs are numbered in messages).
fn check_legs(legs: Legs) -> Result<Legs, DesignError> {
    const PARAMS: [[&str; 5]; 3] = [
        [
            "leg[1].length",
            "leg[1].stroke",
            "leg[1].lengths",
            "leg[1].rail_point",
            "leg[1].base",
        ],
        [
            "leg[2].length",
            "leg[2].stroke",
            "leg[2].lengths",
            "leg[2].rail_point",
            "leg[2].base",
        ],
        [
            "leg[3].length",
            "leg[3].stroke",
            "leg[3].lengths",
            "leg[3].rail_point",
            "leg[3].base",
        ],
    ];
    let far = |param: &'static str, v: V2| -> Result<(), DesignError> {
        if v.x.is_finite() && v.y.is_finite() && v.norm() <= LENGTHS.1 {
            Ok(())
        } else {
            Err(DesignError {
                param,
                value: format!("[{}, {}]", number(v.x), number(v.y)),
                expected: format!("a point within {:e} m of O", LENGTHS.1),
            })
        }
    };
    match legs {
        Legs::Prr(mut ls) => {
            for (i, g) in ls.iter_mut().enumerate() {
                far(PARAMS[i][3], g.rail.c)?;
                g.l = check_length(PARAMS[i][0], g.l)?;
                g.stroke = g.stroke.map(|s| stroke(PARAMS[i][1], s, None)).transpose()?;
            }
            Ok(Legs::Prr(ls))
        }
        Legs::Rpr(mut ls) => {
            for (i, g) in ls.iter_mut().enumerate() {
                far(PARAMS[i][4], g.a)?;
                g.stroke = stroke(PARAMS[i][1], g.stroke, Some(LENGTHS.0))?;
            }
            Ok(Legs::Rpr(ls))
        }
        Legs::Rrr(mut ls) => {
            for (i, g) in ls.iter_mut().enumerate() {
                far(PARAMS[i][4], g.a)?;
                g.l1 = check_length(PARAMS[i][2], g.l1)?;
                g.l2 = check_length(PARAMS[i][2], g.l2)?;
            }
            Ok(Legs::Rrr(ls))
        }
    }
}

/// The scale of a general design: a bound R_P on |P| over the workspace,
/// plus the platform and the links; refused when the workspace is
/// unbounded (a 3-PRR with three parallel rails and no stroke).
fn general_scale(legs: &Legs, platform: &Platform) -> Result<f64, DesignError> {
    let rad = platform.max_radius();
    let min_over = |f: &dyn Fn(usize) -> f64| (0..3).map(f).fold(f64::INFINITY, f64::min);
    let max_over = |f: &dyn Fn(usize) -> f64| (0..3).map(f).fold(0.0, f64::max);
    let scale = match legs {
        Legs::Rpr(ls) => {
            let rp = min_over(&|i| ls[i].a.norm() + ls[i].stroke[1] + platform.radius[i]);
            (rp + rad).max(max_over(&|i| ls[i].a.norm()))
        }
        Legs::Rrr(ls) => {
            let rp = min_over(&|i| ls[i].a.norm() + ls[i].l1 + ls[i].l2 + platform.radius[i]);
            (rp + rad + max_over(&|i| ls[i].l2)).max(max_over(&|i| ls[i].a.norm() + ls[i].l1))
        }
        Legs::Prr(ls) => {
            let lmax = max_over(&|i| ls[i].l);
            let stroked = ls.iter().all(|g| g.stroke.is_some());
            let rp = if stroked {
                min_over(&|i| {
                    let [lo, hi] = ls[i].stroke.unwrap_or([0.0, 0.0]);
                    ls[i].rail.c.norm() + lo.abs().max(hi.abs()) + ls[i].l + platform.radius[i]
                })
            } else {
                // P lies in the strips |n_i·(P - c_i)| <= l_i + |beta_i| of
                // the rails without a stroke (and near the others).
                let strips: Vec<(V2, f64, f64)> = ls
                    .iter()
                    .enumerate()
                    .filter(|(_, g)| g.stroke.is_none())
                    .map(|(i, g)| (g.rail.n, g.rail.n.dot(&g.rail.c), g.l + platform.radius[i]))
                    .collect();
                let bound = strip_bound(&strips);
                let stroked_bound = min_over(&|i| match ls[i].stroke {
                    Some([lo, hi]) => ls[i].rail.c.norm() + lo.abs().max(hi.abs()) + ls[i].l + platform.radius[i],
                    None => f64::INFINITY,
                });
                bound.min(stroked_bound)
            };
            if !rp.is_finite() {
                return Err(DesignError {
                    param: "leg",
                    value: "rails without a stroke that are all parallel".into(),
                    expected: "rails in at least two directions, or a stroke (the workspace would be unbounded)".into(),
                });
            }
            rp + rad + lmax
        }
    };
    Ok(scale)
}

/// The largest |P| over the intersection of strips `|n·P - c| <= w`
/// (infinite if it is unbounded).
fn strip_bound(strips: &[(V2, f64, f64)]) -> f64 {
    let mut planes = Vec::new();
    for &(n, c, w) in strips {
        planes.push((n, c + w));
        planes.push((-n, -(c - w)));
    }
    let big = 4.0 * LENGTHS.1;
    let poly = crate::kinematics::workspace::intersect_half_planes(&planes, big);
    let r = poly.iter().map(|v| v.norm()).fold(0.0, f64::max);
    if r >= 0.999 * big { f64::INFINITY } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> DesignParams {
        DesignParams {
            r: 1.0,
            l: 2.0,
            offset: Offset::R(2.0, RReading::Circumradius),
            char_len: None,
            stroke: None,
        }
    }

    #[test]
    fn readings_of_r() {
        let d = Design::build(&params()).unwrap();
        assert_eq!(d.paper().unwrap().d, 1.0);
        let inradius = Design::build(&DesignParams {
            offset: Offset::R(2.0, RReading::Inradius),
            ..params()
        })
        .unwrap();
        assert_eq!(inradius.paper().unwrap().d, 2.0);
        assert_eq!(d.with_reading(RReading::Inradius).unwrap(), inradius);
        assert!((d.char_len() - 2f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn impossible_designs_are_refused_naming_the_parameter() {
        let cases: Vec<(DesignParams, &str)> = vec![
            (DesignParams { r: -1.0, ..params() }, "r"),
            (
                DesignParams {
                    l: f64::NAN,
                    ..params()
                },
                "l",
            ),
            (
                DesignParams {
                    offset: Offset::R(0.0, RReading::Circumradius),
                    ..params()
                },
                "R",
            ),
            (
                DesignParams {
                    offset: Offset::D(-1.0),
                    ..params()
                },
                "rail_offset",
            ),
            (
                DesignParams {
                    char_len: Some(f64::INFINITY),
                    ..params()
                },
                "L",
            ),
            (
                DesignParams {
                    stroke: Some([1.0, 1.0]),
                    ..params()
                },
                "stroke",
            ),
            (
                DesignParams {
                    stroke: Some([2.0, -1.0]),
                    ..params()
                },
                "stroke",
            ),
        ];
        for (p, param) in cases {
            let e = Design::build(&p).unwrap_err();
            assert_eq!(e.param, param, "{e}");
        }
    }
}
