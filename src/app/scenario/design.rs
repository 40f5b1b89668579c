//! The design tables of a scenario (`docs/scenarios.md`, "Designs"): the
//! paper's `[design]` (`docs/model.md`, "The two readings of R"), the
//! symmetric `[design]` shorthands of the 3-RPR and 3-RRR (`family =
//! "RPR" | "RRR"`), and `[mechanism]` (any family, any geometry), with the
//! rules on which keys go together. Errors name the key path
//! (`design.R`, `mechanism.leg[2].stroke`, `designs.wide.lengths[0]`) and,
//! where the key is written, its line.

use crate::app::format::Reading;
use crate::app::keys::{ANGLE_LIMIT, Fixed};
use crate::app::scenario::ScenarioError;
use crate::kinematics::design::{Design, DesignParams, Family, Legs, Offset, Origin, Shorthand, check_length};
use crate::kinematics::error::{DesignError, number};
use crate::kinematics::geometry::{Rail, V2};
use crate::kinematics::legs::{PrrLeg, RprLeg, RrrLeg};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::ops::Range;
use std::path::Path;
use toml::de::{DeTable, DeValue, ValueDeserializer};

/// The paper's `[design]` table, as written (lengths in metres).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSpec {
    /// Platform circumradius r (m).
    pub r: f64,
    /// Leg length l (m).
    pub l: f64,
    /// The paper's R (m), read according to `R_is`.
    #[serde(rename = "R", default, skip_serializing_if = "Option::is_none")]
    pub big_r: Option<f64>,
    /// Reading of R: `"circumradius"` (default) or `"inradius"`.
    #[serde(rename = "R_is", default, skip_serializing_if = "Option::is_none")]
    pub r_is: Option<Reading>,
    /// Rail offset d (m), instead of R.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rail_offset: Option<f64>,
    /// Characteristic length L (m); default sqrt(2)·r.
    #[serde(rename = "L", default, skip_serializing_if = "Option::is_none")]
    pub char_len: Option<f64>,
    /// Actuator stroke `[rho_min, rho_max]` (m); default unlimited.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stroke: Option<Fixed<2>>,
}

impl DesignSpec {
    /// The design this table describes; errors name the key (`R`,
    /// `rail_offset`, `R_is`, or the parameter the core refused).
    pub fn design(&self) -> Result<Design, DesignError> {
        // r and l first, as the design's own checks order them.
        check_length("r", self.r)?;
        check_length("l", self.l)?;
        let offset = match (self.big_r, self.rail_offset) {
            (Some(_), Some(_)) => {
                return Err(DesignError {
                    param: "rail_offset",
                    value: "given together with R".into(),
                    expected: "either R (with R_is) or rail_offset, not both".into(),
                });
            }
            (None, None) => {
                return Err(DesignError {
                    param: "R",
                    value: "missing".into(),
                    expected: "R (m, with R_is = \"circumradius\" | \"inradius\") or rail_offset (m)".into(),
                });
            }
            (Some(big_r), None) => Offset::R(big_r, self.r_is.map(|r| r.0).unwrap_or_default()),
            (None, Some(d)) => {
                if let Some(r) = self.r_is {
                    return Err(DesignError {
                        param: "R_is",
                        value: r.0.as_str().into(),
                        expected: "R_is only together with R (rail_offset is already d)".into(),
                    });
                }
                Offset::D(d)
            }
        };
        Design::build(&DesignParams {
            r: self.r,
            l: self.l,
            offset,
            char_len: self.char_len,
            stroke: self.stroke.map(|s| s.0),
        })
    }

    /// The table that rebuilds the paper's design `d`: R with its reading,
    /// L given (None for another design).
    pub fn of(d: &Design) -> Option<DesignSpec> {
        let p = d.paper()?;
        Some(DesignSpec {
            r: p.r,
            l: p.l,
            big_r: Some(p.big_r()),
            r_is: Some(Reading(p.reading)),
            rail_offset: None,
            char_len: Some(d.char_len()),
            stroke: p.stroke.map(Fixed),
        })
    }
}

/// A family as a file names it: `"PRR"`, `"RPR"` or `"RRR"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FamilyKey(pub Family);

impl<'de> Deserialize<'de> for FamilyKey {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<FamilyKey, D::Error> {
        let s = String::deserialize(d)?;
        family_of(&s).map(FamilyKey).ok_or_else(|| {
            serde::de::Error::invalid_value(serde::de::Unexpected::Str(&s), &"\"PRR\", \"RPR\" or \"RRR\"")
        })
    }
}

impl Serialize for FamilyKey {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.0.as_str())
    }
}

fn family_of(s: &str) -> Option<Family> {
    match s {
        "PRR" => Some(Family::Prr),
        "RPR" => Some(Family::Rpr),
        "RRR" => Some(Family::Rrr),
        _ => None,
    }
}

/// The symmetric `[design]` of a 3-RPR or 3-RRR (`docs/model.md`,
/// "Symmetric designs").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SymmetricSpec {
    /// `"RPR"` or `"RRR"`.
    pub family: FamilyKey,
    /// Platform radius r (m).
    pub r: f64,
    /// Base radius R (m): the circle of the base pivots.
    #[serde(rename = "R")]
    pub big_r: f64,
    /// RPR: the leg stroke `[rho_min, rho_max]` (m), required.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stroke: Option<Fixed<2>>,
    /// RRR: `[l1, l2]`, proximal and distal lengths (m), required.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lengths: Option<Fixed<2>>,
    /// The platform's angular offset from the base (degrees, default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset_deg: Option<f64>,
    /// Characteristic length L (m); default sqrt(2)·r.
    #[serde(rename = "L", default, skip_serializing_if = "Option::is_none")]
    pub char_len: Option<f64>,
}

impl SymmetricSpec {
    /// The design this table describes.
    pub fn design(&self) -> Result<Design, DesignError> {
        let offset = self.offset_deg.unwrap_or(0.0);
        if !(offset.is_finite() && offset.abs() <= ANGLE_LIMIT.to_degrees()) {
            return Err(DesignError {
                param: "offset_deg",
                value: number(offset),
                expected: format!("a finite angle within ±{:e} degrees", ANGLE_LIMIT.to_degrees()),
            });
        }
        let missing = |param: &'static str, what: &str| DesignError {
            param,
            value: "missing".into(),
            expected: format!("{what} (a symmetric 3-{} needs it)", self.family.0.as_str()),
        };
        let refused = |param: &'static str, what: &str| DesignError {
            param,
            value: "given".into(),
            expected: format!("no {param} on a 3-{} ({what})", self.family.0.as_str()),
        };
        let shorthand = match self.family.0 {
            Family::Rpr => {
                if self.lengths.is_some() {
                    return Err(refused("lengths", "its legs are telescopic: give their stroke"));
                }
                Shorthand::Rpr {
                    r: self.r,
                    big_r: self.big_r,
                    stroke: self
                        .stroke
                        .ok_or_else(|| missing("stroke", "stroke = [rho_min, rho_max] (m), 0 < rho_min"))?
                        .0,
                    offset: offset.to_radians(),
                    char_len: self.char_len,
                }
            }
            Family::Rrr => {
                if self.stroke.is_some() {
                    return Err(refused("stroke", "its actuators are revolute and turn freely"));
                }
                Shorthand::Rrr {
                    r: self.r,
                    big_r: self.big_r,
                    lengths: self
                        .lengths
                        .ok_or_else(|| missing("lengths", "lengths = [l1, l2] (m)"))?
                        .0,
                    offset: offset.to_radians(),
                    char_len: self.char_len,
                }
            }
            Family::Prr => unreachable!("a PRR [design] is the paper's table"),
        };
        Design::symmetric(&shorthand)
    }

    /// The table that rebuilds `d`, L given (None unless `d` is a
    /// symmetric 3-RPR or 3-RRR).
    pub fn of(d: &Design) -> Option<SymmetricSpec> {
        let Origin::Shorthand(s) = d.origin() else {
            return None;
        };
        Some(match *s {
            Shorthand::Rpr {
                r,
                big_r,
                stroke,
                offset,
                ..
            } => SymmetricSpec {
                family: FamilyKey(Family::Rpr),
                r,
                big_r,
                stroke: Some(Fixed(stroke)),
                lengths: None,
                offset_deg: Some(offset.to_degrees()),
                char_len: Some(d.char_len()),
            },
            Shorthand::Rrr {
                r,
                big_r,
                lengths,
                offset,
                ..
            } => SymmetricSpec {
                family: FamilyKey(Family::Rrr),
                r,
                big_r,
                stroke: None,
                lengths: Some(Fixed(lengths)),
                offset_deg: Some(offset.to_degrees()),
                char_len: Some(d.char_len()),
            },
        })
    }
}

/// One `[[mechanism.leg]]` table, as written; which keys it may hold
/// depends on the family.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegSpec {
    /// RPR, RRR: the base pivot A_i (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<Fixed<2>>,
    /// RRR: `[l1, l2]` (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lengths: Option<Fixed<2>>,
    /// RPR (required), PRR (optional): `[rho_min, rho_max]` (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stroke: Option<Fixed<2>>,
    /// PRR: the rail point c_i, where rho_i = 0 (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rail_point: Option<Fixed<2>>,
    /// PRR: the rail direction alpha_i (degrees).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rail_angle_deg: Option<f64>,
    /// PRR: the rail direction alpha_i (rad), instead of `rail_angle_deg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rail_angle: Option<f64>,
    /// PRR: the link length l_i (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
}

/// A `[mechanism]` table, as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MechanismSpec {
    /// `"PRR"`, `"RPR"` or `"RRR"`.
    pub family: FamilyKey,
    /// The platform points beta_1, beta_2, beta_3 in the platform frame (m).
    pub platform: Vec<Fixed<2>>,
    /// Characteristic length L (m); default sqrt(2)·(mean |beta_i|).
    #[serde(rename = "L", default, skip_serializing_if = "Option::is_none")]
    pub char_len: Option<f64>,
    /// The three legs, in order.
    pub leg: Vec<LegSpec>,
}

/// The keys each family's leg takes (the first are required).
fn leg_keys(f: Family) -> (&'static [&'static str], &'static [&'static str]) {
    match f {
        Family::Prr => (&["rail_point", "length"], &["rail_angle_deg", "rail_angle", "stroke"]),
        Family::Rpr => (&["base", "stroke"], &[]),
        Family::Rrr => (&["base", "lengths"], &[]),
    }
}

impl LegSpec {
    fn present(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        let mut add = |k: &'static str, b: bool| {
            if b {
                v.push(k);
            }
        };
        add("base", self.base.is_some());
        add("lengths", self.lengths.is_some());
        add("stroke", self.stroke.is_some());
        add("rail_point", self.rail_point.is_some());
        add("rail_angle_deg", self.rail_angle_deg.is_some());
        add("rail_angle", self.rail_angle.is_some());
        add("length", self.length.is_some());
        v
    }
}

/// The key path `leg[i].key` (i = 1, 2, 3), as a static string.
fn leg_param(i: usize, key: &str) -> &'static str {
    const KEYS: [&str; 7] = [
        "base",
        "lengths",
        "stroke",
        "rail_point",
        "rail_angle_deg",
        "rail_angle",
        "length",
    ];
    const PATHS: [[&str; 7]; 3] = [
        [
            "leg[1].base",
            "leg[1].lengths",
            "leg[1].stroke",
            "leg[1].rail_point",
            "leg[1].rail_angle_deg",
            "leg[1].rail_angle",
            "leg[1].length",
        ],
        [
            "leg[2].base",
            "leg[2].lengths",
            "leg[2].stroke",
            "leg[2].rail_point",
            "leg[2].rail_angle_deg",
            "leg[2].rail_angle",
            "leg[2].length",
        ],
        [
            "leg[3].base",
            "leg[3].lengths",
            "leg[3].stroke",
            "leg[3].rail_point",
            "leg[3].rail_angle_deg",
            "leg[3].rail_angle",
            "leg[3].length",
        ],
    ];
    let k = KEYS.iter().position(|&k| k == key).expect("a leg key");
    PATHS[i][k]
}

impl MechanismSpec {
    /// The design this table describes.
    pub fn design(&self) -> Result<Design, DesignError> {
        let family = self.family.0;
        if self.leg.len() != 3 {
            return Err(DesignError {
                param: "leg",
                value: format!("{} [[mechanism.leg]] tables", self.leg.len()),
                expected: "exactly three legs, in order".into(),
            });
        }
        if self.platform.len() != 3 {
            return Err(DesignError {
                param: "platform",
                value: format!("{} points", self.platform.len()),
                expected: "exactly three platform points [[x, y], [x, y], [x, y]] (m)".into(),
            });
        }
        let (required, optional) = leg_keys(family);
        for (i, g) in self.leg.iter().enumerate() {
            for k in g.present() {
                if !required.contains(&k) && !optional.contains(&k) {
                    return Err(DesignError {
                        param: leg_param(i, k),
                        value: "given".into(),
                        expected: format!(
                            "the keys of a {} leg: {} (`{k}` belongs to {})",
                            family.as_str(),
                            required.iter().chain(optional).copied().collect::<Vec<_>>().join(", "),
                            owner(k)
                        ),
                    });
                }
            }
            let have = g.present();
            if let Some(k) = required.iter().find(|k| !have.contains(k)) {
                return Err(DesignError {
                    param: leg_param(i, k),
                    value: "missing".into(),
                    expected: format!("{k} on every {} leg", family.as_str()),
                });
            }
        }
        let point = |v: Option<Fixed<2>>| v.map_or_else(V2::zeros, |p| V2::new(p[0], p[1]));
        let legs = match family {
            Family::Prr => {
                let mut legs = [PrrLeg {
                    rail: Rail::through(V2::zeros(), 0.0),
                    l: 0.0,
                    stroke: None,
                }; 3];
                for (i, g) in self.leg.iter().enumerate() {
                    legs[i] = PrrLeg {
                        rail: Rail::through(point(g.rail_point), rail_angle(i, g)?),
                        l: g.length.unwrap_or(f64::NAN),
                        stroke: g.stroke.map(|s| s.0),
                    };
                }
                Legs::Prr(legs)
            }
            Family::Rpr => Legs::Rpr(std::array::from_fn(|i| RprLeg {
                a: point(self.leg[i].base),
                stroke: self.leg[i].stroke.map_or([f64::NAN; 2], |s| s.0),
            })),
            Family::Rrr => Legs::Rrr(std::array::from_fn(|i| {
                let [l1, l2] = self.leg[i].lengths.map_or([f64::NAN; 2], |s| s.0);
                RrrLeg {
                    a: point(self.leg[i].base),
                    l1,
                    l2,
                }
            })),
        };
        let beta = std::array::from_fn(|i| V2::new(self.platform[i][0], self.platform[i][1]));
        let general = Design::mechanism(legs, beta, self.char_len)?;
        Ok(paper_equivalent(&general, self.char_len).unwrap_or(general))
    }
}

/// The paper's design, when a 3-PRR `[mechanism]` is it (to 1e-12 of its
/// size): rails through d·n_i with the paper's angles, platform points
/// r·n_i, equal links and strokes (`docs/scenarios.md`, "`[mechanism]`").
/// Built as the paper's design, it gets the paper's closed forms (the
/// workspace polygon, its exact area, the default box), so every output
/// agrees with the `[design]` file.
fn paper_equivalent(d: &Design, char_len: Option<f64>) -> Option<Design> {
    let Legs::Prr(legs) = d.legs() else {
        return None;
    };
    let tol = 1e-12 * d.scale();
    let paper = crate::kinematics::geometry::rails(1.0);
    let pl = d.platform();
    let (r, l) = (pl.radius[0], legs[0].l);
    let offset = legs[0].rail.c.dot(&legs[0].rail.n);
    let same = (0..3).all(|i| {
        let g = &legs[i];
        (g.rail.e - paper[i].e).norm() <= 1e-12
            && (g.rail.c - paper[i].n * offset).norm() <= tol
            && (g.l - l).abs() <= tol
            && g.stroke == legs[0].stroke
            && (pl.radius[i] - r).abs() <= tol
            && (pl.dir[i] - paper[i].n).norm() <= 1e-12
    });
    if !same || offset <= 0.0 {
        return None;
    }
    Design::build(&DesignParams {
        r,
        l,
        offset: Offset::D(offset),
        char_len,
        stroke: legs[0].stroke,
    })
    .ok()
}

/// Which family's legs a leg key belongs to, for messages.
fn owner(key: &str) -> &'static str {
    match key {
        "base" => "RPR and RRR legs",
        "lengths" => "RRR legs",
        "stroke" => "RPR and PRR legs",
        _ => "PRR legs",
    }
}

/// A PRR leg's rail angle (rad): exactly one of `rail_angle_deg` and
/// `rail_angle`, finite.
fn rail_angle(i: usize, g: &LegSpec) -> Result<f64, DesignError> {
    let (param, v) = match (g.rail_angle_deg, g.rail_angle) {
        (Some(d), None) => (leg_param(i, "rail_angle_deg"), d.to_radians()),
        (None, Some(r)) => (leg_param(i, "rail_angle"), r),
        (Some(_), Some(_)) => {
            return Err(DesignError {
                param: leg_param(i, "rail_angle"),
                value: "given together with rail_angle_deg".into(),
                expected: "one of rail_angle_deg (degrees) and rail_angle (rad)".into(),
            });
        }
        (None, None) => {
            return Err(DesignError {
                param: leg_param(i, "rail_angle_deg"),
                value: "missing".into(),
                expected: "the rail direction: rail_angle_deg (degrees) or rail_angle (rad)".into(),
            });
        }
    };
    if v.is_finite() && v.abs() <= ANGLE_LIMIT {
        Ok(v)
    } else {
        Err(DesignError {
            param,
            value: number(v),
            expected: format!("a finite angle within ±{ANGLE_LIMIT:e} rad"),
        })
    }
}

/// A design table as written: what `summary.json` echoes back.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum DesignTable {
    /// The paper's `[design]`.
    Paper(DesignSpec),
    /// A symmetric 3-RPR or 3-RRR `[design]`.
    Symmetric(SymmetricSpec),
    /// A `[mechanism]`.
    Mechanism(MechanismSpec),
}

impl DesignTable {
    /// The table as validated: the paper's and the shorthands rebuilt from
    /// the design (R with its reading, L given), a mechanism as written
    /// with its L.
    fn validated(self, d: &Design) -> DesignTable {
        match self {
            DesignTable::Paper(_) => DesignTable::Paper(DesignSpec::of(d).expect("the paper's design")),
            DesignTable::Symmetric(_) => DesignTable::Symmetric(SymmetricSpec::of(d).expect("a shorthand")),
            DesignTable::Mechanism(m) => DesignTable::Mechanism(MechanismSpec {
                char_len: Some(d.char_len()),
                ..m
            }),
        }
    }
}

/// Which table is read: `[design]` (the paper's or a shorthand) or
/// `[mechanism]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableKind {
    /// `[design]` or `[designs.NAME]`.
    Design,
    /// `[mechanism]` or `[mechanisms.NAME]`.
    Mechanism,
}

/// Where each key of a table is written: `r`, `leg[2].stroke`, ...
fn key_spans(t: &DeTable<'_>) -> HashMap<String, Range<usize>> {
    let mut out = HashMap::new();
    for (k, v) in t.iter() {
        out.insert(k.get_ref().to_string(), k.span());
        if let (true, DeValue::Array(items)) = (k.get_ref() == "leg", v.get_ref()) {
            for (i, item) in items.iter().enumerate() {
                out.insert(format!("leg[{}]", i + 1), item.span());
                if let DeValue::Table(lt) = item.get_ref() {
                    for (lk, _) in lt.iter() {
                        out.insert(format!("leg[{}].{}", i + 1, lk.get_ref()), lk.span());
                    }
                }
            }
        }
    }
    out
}

/// Reads one design table at key path `prefix` (`design`,
/// `designs.NAME`, `mechanism`, ...) of the file `path` with text `text`:
/// the table as validated, and the design.
pub fn read_table(
    path: &Path,
    text: &str,
    prefix: &str,
    kind: TableKind,
    value: toml::Spanned<DeValue<'_>>,
) -> Result<(DesignTable, Design), ScenarioError> {
    let span = value.span();
    let located = |key: String, message: String, at: usize| {
        let mut e = ScenarioError::new(path, Some(key), message);
        e.locate(text, at);
        e
    };
    let DeValue::Table(mut t) = value.into_inner() else {
        return Err(located(prefix.into(), "expected a table".into(), span.start));
    };
    let spans = key_spans(&t);
    let de_err = |e: toml::de::Error| ScenarioError::from_toml(path, text, &e);
    let table = match kind {
        TableKind::Mechanism => {
            let de = ValueDeserializer::from(toml::Spanned::new(span.clone(), DeValue::Table(t)));
            DesignTable::Mechanism(MechanismSpec::deserialize(de).map_err(de_err)?)
        }
        TableKind::Design => {
            let family = match t.get("family") {
                None => Family::Prr,
                Some(v) => match v.get_ref() {
                    DeValue::String(s) if family_of(s).is_some() => family_of(s).expect("checked"),
                    _ => {
                        return Err(located(
                            format!("{prefix}.family"),
                            "expected \"PRR\" (the paper's, the default), \"RPR\" or \"RRR\"".into(),
                            v.span().start,
                        ));
                    }
                },
            };
            if family == Family::Prr {
                t.remove("family");
                let de = ValueDeserializer::from(toml::Spanned::new(span.clone(), DeValue::Table(t)));
                DesignTable::Paper(DesignSpec::deserialize(de).map_err(de_err)?)
            } else {
                for k in ["R_is", "rail_offset", "l"] {
                    if let Some(s) = spans.get(k) {
                        return Err(located(
                            format!("{prefix}.{k}"),
                            format!(
                                "{k} belongs to the paper's 3-PRR (expected r, R, {}, offset_deg and L: in a 3-{} shorthand R is the base circumradius, with no second reading)",
                                if family == Family::Rpr { "stroke" } else { "lengths" },
                                family.as_str()
                            ),
                            s.start,
                        ));
                    }
                }
                let de = ValueDeserializer::from(toml::Spanned::new(span.clone(), DeValue::Table(t)));
                DesignTable::Symmetric(SymmetricSpec::deserialize(de).map_err(de_err)?)
            }
        }
    };
    let design = match &table {
        DesignTable::Paper(s) => s.design(),
        DesignTable::Symmetric(s) => s.design(),
        DesignTable::Mechanism(s) => s.design(),
    }
    .map_err(|e| {
        let at = spans
            .get(e.param)
            .or_else(|| spans.get(e.param.rsplit_once('.').map_or(e.param, |(a, _)| a)))
            .or_else(|| spans.get(e.param.split('[').next().unwrap_or(e.param)))
            .map_or(span.start, |s| s.start);
        located(
            format!("{prefix}.{}", e.param),
            format!("{} (expected {})", e.value, e.expected),
            at,
        )
    })?;
    Ok((table.validated(&design), design))
}
