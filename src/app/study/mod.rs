//! Studies: the registry of study kinds, what every study shares, and one
//! module per kind.
//!
//! A kind is one module that owns its spec (a serde struct of its own keys),
//! the spec's validation, its computation and its outputs, by implementing
//! [`Spec`]; [`KINDS`] lists them, one line each. The keys every study
//! shares (`name`, `kind`, `design`, and where the kind takes them `R_is`,
//! the map keys `resolution`, `box`, `samples` and the orientation `theta`
//! / `theta_deg`) are declared once ([`Shared`], [`Common`]) and taken out
//! of the table before the kind's own keys are read. Each kind says which
//! designs it runs on ([`Spec::RUNS_ON`]).

mod assembly_mode_change;
mod cache;
mod design_vary;
mod dexterous_workspace;
mod direct_kinematics;
mod figures;
mod fixed_orientation_map;
mod front_comparison;
mod global_indices;
mod isotropy;
mod kappa_map;
mod kappa_map_panels;
mod objectives;
mod paper;
mod paper_claims;
mod poses;
mod probing;
mod sim_map;
mod sim_probe;
mod sim_trajectory;
mod singularity_approach;
mod singularity_loci;
mod sweep;
mod sweep_rows;
mod synthesis;
mod workspace;

pub use cache::{MapCache, MapKey, MapNeed, Means, SetCounts};

use crate::app::format::Reading;
use crate::app::keys::{Fixed, KeyError, MapKeys, MapRule, OrientationRule, orientation};
use crate::app::output::IoError;
use crate::app::progress::Progress;
use crate::app::scenario::NamedDesign;
use crate::kinematics::design::{Design, Family, RReading};
use crate::kinematics::mode::WorkingMode;
use crate::parallel::Parallelism;
use serde::Deserialize;
use serde::de::DeserializeOwned;
use std::path::Path;
use toml::de::{DeTable, DeValue, ValueDeserializer};

/// The registry: every study kind, as `kind = "..."` names it.
pub static KINDS: &[Kind] = &[
    kind::<poses::Poses>(),
    kind::<direct_kinematics::DirectKinematics>(),
    kind::<isotropy::Isotropy>(),
    kind::<kappa_map::KappaMap>(),
    kind::<kappa_map_panels::KappaMapPanels>(),
    kind::<fixed_orientation_map::FixedOrientationMap>(),
    kind::<singularity_loci::SingularityLoci>(),
    kind::<global_indices::GlobalIndices>(),
    kind::<sweep::Sweep>(),
    kind::<paper_claims::PaperClaims>(),
    kind::<sim_probe::SimProbe>(),
    kind::<sim_trajectory::SimTrajectory>(),
    kind::<sim_map::SimMap>(),
    kind::<singularity_approach::SingularityApproach>(),
    kind::<workspace::Workspace>(),
    kind::<assembly_mode_change::AssemblyModeChange>(),
    kind::<dexterous_workspace::DexterousWorkspace>(),
    kind::<synthesis::Synthesis>(),
    kind::<front_comparison::FrontComparison>(),
];

/// The kind names, in registry order.
pub fn kind_names() -> Vec<&'static str> {
    KINDS.iter().map(|k| k.name).collect()
}

/// Which shared keys a kind takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shared {
    /// `R_is`: the study reads the design's R its own way.
    pub r_is: bool,
    /// The map keys, with their defaults.
    pub map: Option<MapRule>,
    /// `theta` / `theta_deg`.
    pub orientation: OrientationRule,
}

impl Shared {
    /// Only `name` and `kind`.
    pub const NONE: Shared = Shared {
        r_is: false,
        map: None,
        orientation: OrientationRule::None,
    };
}

/// The designs a kind runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunsOn {
    /// Every family and geometry.
    Any,
    /// The paper's symmetric 3-PRR (`[design]` with r, l and R).
    Paper,
    /// A symmetric design: the paper's, or a symmetric 3-RPR or 3-RRR
    /// `[design]`.
    Symmetric,
    /// A 3-RPR of any geometry.
    Rpr,
}

impl RunsOn {
    /// Whether `d` is one of them.
    pub fn accepts(self, d: &Design) -> bool {
        match self {
            RunsOn::Any => true,
            RunsOn::Rpr => d.family() == Family::Rpr,
            RunsOn::Paper => d.paper().is_some(),
            RunsOn::Symmetric => !matches!(d.origin(), crate::kinematics::design::Origin::Mechanism),
        }
    }

    /// What it runs on, for messages and the docs.
    pub fn describe(self) -> &'static str {
        match self {
            RunsOn::Any => "any design",
            RunsOn::Rpr => "a 3-RPR (any geometry)",
            RunsOn::Paper => "the paper's symmetric 3-PRR ([design] with r, l and R or rail_offset)",
            RunsOn::Symmetric => "a symmetric [design] (the paper's 3-PRR, or family = \"RPR\" | \"RRR\")",
        }
    }
}

/// The paper's parameters of a design that a kind with
/// [`RunsOn::Paper`] runs on (the parser has checked it is one).
pub(crate) fn paper_of(d: &Design) -> &crate::kinematics::design::Paper {
    d.paper()
        .expect("a kind that runs on the paper's design is given only the paper's design")
}

/// What a design is, for messages: `the paper's 3-PRR`, `a 3-RRR`.
pub(crate) fn what_design(d: &Design) -> String {
    match d.paper() {
        Some(_) => "the paper's symmetric 3-PRR".into(),
        None => format!("a 3-{}", d.family().as_str()),
    }
}

/// The shared keys of one study, as given.
#[derive(Debug, Clone, PartialEq)]
pub struct Common {
    /// Study name (also the stem of its output files).
    pub name: String,
    /// The kind, as written.
    pub kind: &'static str,
    /// The design it runs on (re-read with its `R_is`).
    pub design: Design,
    /// The design's name, when the file names its designs.
    pub design_name: Option<String>,
    /// The study's own reading of R, when given.
    pub r_is: Option<RReading>,
    /// The map keys, for kinds that take them.
    pub map: Option<MapKeys>,
    /// The orientation (rad), when given.
    pub theta: Option<f64>,
}

impl Common {
    /// The map keys (for kinds whose [`Shared::map`] is set).
    pub fn map(&self) -> MapKeys {
        self.map.expect("a kind that takes map keys has them")
    }
}

/// What a study kind provides: its keys (the serde struct), their
/// validation, its computation and its files.
pub trait Spec: DeserializeOwned + std::fmt::Debug + Send + Sync + 'static {
    /// `kind = "..."`.
    const KIND: &'static str;
    /// The shared keys it takes.
    const SHARED: Shared;
    /// The designs it runs on.
    const RUNS_ON: RunsOn = RunsOn::Any;
    /// Whether it computes on a design (false: it reads earlier studies'
    /// files, and a file that names its designs need not name one for it).
    const USES_DESIGN: bool = true;
    /// Checks what serde cannot (ranges, lengths, combinations, the cost),
    /// on the design the study runs on (re-read with its `R_is`).
    fn validate(&self, _common: &Common, _design: &Design) -> Result<(), KeyError> {
        Ok(())
    }
    /// Every file the study may write, relative to the run folder (a
    /// superset where what is written depends on the results).
    fn outputs(&self, common: &Common) -> Vec<String>;
    /// Computes the study and writes its files into `ctx.dir`.
    fn run(&self, ctx: &Ctx, common: &Common) -> Result<StudyOutput, StudyError>;
    /// The kappa* maps it will ask the run's cache for ([`cache`]): a
    /// plan, so that studies sharing a map share one computation.
    fn map_needs(&self, _common: &Common) -> Vec<MapNeed> {
        Vec::new()
    }
    /// The earlier studies whose files it reads.
    fn references(&self, _common: &Common) -> Vec<Reference> {
        Vec::new()
    }
    /// The columns its main CSV has, for a later study to read.
    fn provides(&self, _common: &Common) -> Vec<String> {
        Vec::new()
    }
}

/// A study that another reads: its name, under which key, and the kind it
/// must be.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// The key that names it (`fronts[2]`).
    pub key: String,
    /// The study's name.
    pub name: String,
    /// The kind it must be.
    pub kind: &'static str,
    /// The columns it must have.
    pub columns: Vec<String>,
}

/// `name.ext` for each extension.
pub(crate) fn files(name: &str, exts: &[&str]) -> Vec<String> {
    exts.iter().map(|e| format!("{name}.{e}")).collect()
}

/// One study of a scenario, ready to run.
pub trait Study: std::fmt::Debug + Send + Sync {
    /// The shared keys.
    fn common(&self) -> &Common;
    /// Every file it may write (see [`Spec::outputs`]).
    fn outputs(&self) -> Vec<String>;
    /// Computes it and writes its files into `ctx.dir`.
    fn run(&self, ctx: &Ctx) -> Result<StudyOutput, StudyError>;
    /// The kappa* maps it will ask for (see [`Spec::map_needs`]).
    fn map_needs(&self) -> Vec<MapNeed> {
        Vec::new()
    }
    /// The earlier studies it reads (see [`Spec::references`]).
    fn references(&self) -> Vec<Reference> {
        Vec::new()
    }
    /// The columns of its main CSV (see [`Spec::provides`]).
    fn provides(&self) -> Vec<String> {
        Vec::new()
    }
    /// The study's name.
    fn name(&self) -> &str {
        &self.common().name
    }
    /// Its kind, as written in the file.
    fn kind(&self) -> &'static str {
        self.common().kind
    }
}

#[derive(Debug)]
struct Typed<S> {
    common: Common,
    spec: S,
}

impl<S: Spec> Study for Typed<S> {
    fn common(&self) -> &Common {
        &self.common
    }
    fn outputs(&self) -> Vec<String> {
        self.spec.outputs(&self.common)
    }
    fn run(&self, ctx: &Ctx) -> Result<StudyOutput, StudyError> {
        self.spec.run(ctx, &self.common)
    }
    fn map_needs(&self) -> Vec<MapNeed> {
        self.spec.map_needs(&self.common)
    }
    fn references(&self) -> Vec<Reference> {
        self.spec.references(&self.common)
    }
    fn provides(&self) -> Vec<String> {
        self.spec.provides(&self.common)
    }
}

/// A study table that cannot be read, with where (byte offsets into the
/// file's text) when known.
#[derive(Debug)]
pub enum TableError {
    /// A TOML type error or an unknown key (located by toml).
    Toml(toml::de::Error),
    /// A key whose value is refused.
    Key {
        /// The key error.
        error: KeyError,
        /// Where its value is.
        span: Option<std::ops::Range<usize>>,
    },
    /// A key the kind does not take (`unknown_key`).
    Unknown {
        /// The key, as written.
        key: String,
        /// What is wrong and what the kind takes.
        message: String,
        /// Where it is.
        span: Option<std::ops::Range<usize>>,
    },
}

/// serde's refusal of a key the kind's own table does not have lists only
/// the kind's own keys ("unknown field `resolutoin`, expected `matrix` or
/// `mode`"): completed with every key the kind takes, the shared ones too,
/// and the one nearest to what was written. `top` is the study table's own
/// keys: an unknown key of a table inside it keeps serde's message.
fn unknown_key<S: Spec>(e: toml::de::Error, top: &[String]) -> TableError {
    let parsed = e
        .message()
        .strip_prefix("unknown field `")
        .and_then(|rest| rest.split_once('`'));
    let Some((field, tail)) = parsed.filter(|(field, _)| top.iter().any(|k| k == field)) else {
        return TableError::Toml(e);
    };
    let mut keys: Vec<&str> = shared_keys(S::SHARED)
        .into_iter()
        .filter(|&k| S::USES_DESIGN || k != "design")
        .collect();
    keys.insert(1, "kind");
    // serde names the expected fields between backticks.
    keys.extend(tail.split('`').skip(1).step_by(2));
    let near = keys
        .iter()
        .map(|k| (edit_distance(field, k), *k))
        .min()
        .filter(|&(d, k)| d <= 2.max(k.len() / 3));
    let message = format!(
        "unknown field `{field}`{} (kind {:?} takes {})",
        near.map_or_else(String::new, |(_, k)| format!(", did you mean `{k}`?")),
        S::KIND,
        keys.join(", ")
    );
    TableError::Unknown {
        key: field.to_string(),
        message,
        span: e.span(),
    }
}

/// The shared keys a kind with these rules reads from its table, in order
/// (`name` and `design` always: a kind that takes no design refuses one).
fn shared_keys(rules: Shared) -> Vec<&'static str> {
    let mut keys = vec!["name", "design"];
    if rules.r_is {
        keys.push("R_is");
    }
    if let Some(m) = rules.map {
        keys.push("resolution");
        if m.bounds {
            keys.push("box");
        }
        if m.samples {
            keys.push("samples");
        }
    }
    if rules.orientation != OrientationRule::None {
        keys.extend(["theta", "theta_deg"]);
    }
    keys
}

/// The Levenshtein distance between two keys (in characters).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for j in 0..b.len() {
            let next = (diag + usize::from(ca != b[j])).min(row[j] + 1).min(row[j + 1] + 1);
            diag = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

/// One entry of the registry.
pub struct Kind {
    /// `kind = "..."`.
    pub name: &'static str,
    /// The designs it runs on.
    pub runs_on: RunsOn,
    parse: ParseFn,
}

/// Reads a study table as one kind.
type ParseFn = fn(toml::Spanned<DeTable<'_>>, &[NamedDesign]) -> Result<Box<dyn Study>, TableError>;

impl Kind {
    /// Reads a study table (without its `kind` key) as this kind, on one of
    /// the scenario's `designs`.
    pub fn parse(
        &self,
        table: toml::Spanned<DeTable<'_>>,
        designs: &[NamedDesign],
    ) -> Result<Box<dyn Study>, TableError> {
        (self.parse)(table, designs)
    }
}

const fn kind<S: Spec>() -> Kind {
    Kind {
        name: S::KIND,
        runs_on: S::RUNS_ON,
        parse: parse::<S>,
    }
}

/// The design a study names (`design = "NAME"`), or the file's one bare
/// design.
fn pick<'a>(designs: &'a [NamedDesign], name: Option<&str>) -> Result<&'a NamedDesign, KeyError> {
    let names = || {
        designs
            .iter()
            .filter_map(|d| d.name.as_deref())
            .map(|n| format!("{n:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let named = designs.iter().any(|d| d.name.is_some());
    match (name, named) {
        (None, false) => Ok(&designs[0]),
        (Some(n), false) => Err(KeyError::new(
            "design",
            format!(
                "{n:?} names no design: the file has one bare design table (expected no design key, or named [designs.NAME] / [mechanisms.NAME] tables)"
            ),
        )),
        (None, true) => Err(KeyError::new(
            "design",
            format!(
                "missing (the file names its designs: expected design = one of {})",
                names()
            ),
        )),
        (Some(n), true) => designs
            .iter()
            .find(|d| d.name.as_deref() == Some(n))
            .ok_or_else(|| KeyError::new("design", format!("unknown design {n:?} (expected one of {})", names()))),
    }
}

/// Checks that every mode of `modes` (given as `key`) exists in the
/// design's family (a 3-RPR has only working mode 1).
pub(crate) fn check_family_modes(
    design: &Design,
    key: &'static str,
    modes: impl IntoIterator<Item = WorkingMode>,
) -> Result<(), KeyError> {
    let have = design.modes();
    for m in modes {
        if !have.contains(&m) {
            return Err(KeyError::new(
                key,
                format!(
                    "working mode {} does not exist on {} (expected {})",
                    m.number(),
                    what_design(design),
                    if have.len() == 1 {
                        "1: it has one working mode".to_string()
                    } else {
                        "1..8".to_string()
                    }
                ),
            ));
        }
    }
    Ok(())
}

/// The shared keys as a table holds them.
#[derive(Deserialize)]
struct SharedKeys {
    name: String,
    design: Option<String>,
    #[serde(rename = "R_is")]
    r_is: Option<Reading>,
    resolution: Option<usize>,
    #[serde(rename = "box")]
    bounds: Option<Fixed<4>>,
    samples: Option<usize>,
    theta: Option<f64>,
    theta_deg: Option<f64>,
}

/// A deserializer over the table `t`, located at `span` of the file.
fn table_de<'a>(span: &std::ops::Range<usize>, t: DeTable<'a>) -> ValueDeserializer<'a> {
    ValueDeserializer::from(toml::Spanned::new(span.clone(), DeValue::Table(t)))
}

fn parse<S: Spec>(table: toml::Spanned<DeTable<'_>>, designs: &[NamedDesign]) -> Result<Box<dyn Study>, TableError> {
    let span = table.span();
    let mut rest = table.into_inner();
    let rules = S::SHARED;
    let mut taken = DeTable::new();
    let mut take = |key: &str| {
        if let Some((k, v)) = rest.remove_entry(key) {
            taken.insert(k, v);
        }
    };
    for key in shared_keys(rules) {
        take(key);
    }
    let spans: Vec<(String, std::ops::Range<usize>)> =
        taken.iter().map(|(k, v)| (k.get_ref().to_string(), v.span())).collect();
    let at = |key: &str| spans.iter().find(|(k, _)| k == key).map(|(_, s)| s.clone());
    let keys = SharedKeys::deserialize(table_de(&span, taken)).map_err(TableError::Toml)?;
    let key_error = |error: KeyError| TableError::Key {
        span: at(error.key),
        error,
    };
    let theta = orientation(rules.orientation, keys.theta, keys.theta_deg).map_err(key_error)?;
    // A kind that reads other studies' files needs no design of its own.
    let named = match (S::USES_DESIGN, keys.design.as_deref()) {
        (false, None) => &designs[0],
        (false, Some(_)) => {
            return Err(key_error(KeyError::new(
                "design",
                format!(
                    "kind {:?} reads earlier studies' files and takes no design (expected no design key)",
                    S::KIND
                ),
            )));
        }
        (true, name) => pick(designs, name).map_err(key_error)?,
    };
    if !S::RUNS_ON.accepts(&named.design) {
        return Err(key_error(KeyError::new(
            "design",
            format!(
                "kind {:?} runs on {}; the design{} is {}",
                S::KIND,
                S::RUNS_ON.describe(),
                named.name.as_ref().map_or_else(String::new, |n| format!(" {n:?}")),
                what_design(&named.design)
            ),
        )));
    }
    let r_is = keys.r_is.map(|r| r.0);
    // The study runs on the design re-read with its R_is.
    let design = match (r_is, named.design.paper()) {
        (Some(_), Some(p)) if matches!(p.given, crate::kinematics::design::Offset::D(_)) => {
            return Err(key_error(KeyError::new(
                "R_is",
                "given, but the design gives rail_offset, not R: R_is reads R (expected no R_is, or R in the design)",
            )));
        }
        (Some(r), Some(p)) if r != p.reading => {
            self::reread(&named.design, r).map_err(|e| key_error(KeyError::new("R_is", e.to_string())))?
        }
        (Some(_), None) => {
            return Err(key_error(KeyError::new(
                "R_is",
                format!(
                    "given, but R_is reads the paper's R and the design is {} (expected no R_is)",
                    what_design(&named.design)
                ),
            )));
        }
        _ => named.design.clone(),
    };
    let map = rules.map.map(|m| MapKeys {
        resolution: keys.resolution.unwrap_or(m.resolution),
        bounds: keys.bounds.map(|b| b.0),
        samples: keys.samples,
    });
    if let (Some(m), Some(rule)) = (&map, &rules.map) {
        m.check(rule, &design).map_err(key_error)?;
    }
    let common = Common {
        name: keys.name,
        kind: S::KIND,
        design,
        design_name: named.name.clone(),
        r_is,
        map,
        theta,
    };
    let top: Vec<String> = rest.keys().map(|k| k.get_ref().to_string()).collect();
    let spec = S::deserialize(table_de(&span, rest)).map_err(|e| unknown_key::<S>(e, &top))?;
    spec.validate(&common, &common.design).map_err(key_error)?;
    Ok(Box::new(Typed { common, spec }))
}

/// What a study wrote.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StudyOutput {
    /// Files written, relative to the run folder.
    pub files: Vec<String>,
    /// A one-line human summary of the result.
    pub summary: String,
    /// Markdown for the run's `report.md` (a heading and tables or figures).
    #[serde(skip)]
    pub report: String,
    /// What is degenerate or doubtful about the result (an empty map, a
    /// probe that measured nothing), for people and scripts.
    pub warnings: Vec<String>,
    /// Rows for the run's "simulation against analysis" table (sim studies).
    #[serde(skip)]
    pub agreement: Vec<Agreement>,
}

/// One row of the run's "simulation against analysis" table.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Agreement {
    /// The study.
    pub study: String,
    /// What was compared.
    pub what: String,
    /// Where (range of analytic kappa, or mode).
    pub range: String,
    /// The worst agreement measured there.
    pub worst: String,
    /// Where it stops agreeing.
    pub frontier: String,
}

/// Why a study could not complete.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// Writing a result failed.
    #[error(transparent)]
    Io(#[from] IoError),
    /// The study cannot be computed as asked (e.g. a derived design that
    /// cannot exist).
    #[error("{0}")]
    Invalid(String),
    /// A figure could not be drawn.
    #[error("plot {0}")]
    Plot(String),
}

/// What every study gets: the design, the folder to write into, where
/// parallel work runs and a progress sink.
pub struct Ctx<'a> {
    /// The scenario's design.
    pub design: &'a Design,
    /// Output folder (the run's staging folder).
    pub dir: &'a Path,
    /// Where maps, sweeps and probe batches run.
    pub par: &'a Parallelism,
    /// Progress sink.
    pub progress: &'a dyn Progress,
    /// The run's kappa* maps, shared between studies.
    pub maps: &'a MapCache,
}

impl Ctx<'_> {
    /// The same context on another design.
    pub fn with_design<'b>(&'b self, design: &'b Design) -> Ctx<'b> {
        Ctx {
            design,
            dir: self.dir,
            par: self.par,
            progress: self.progress,
            maps: self.maps,
        }
    }
}

/// Runs one study on its design (`ctx.design` is replaced by the study's
/// own: the design it names, re-read with its `R_is`).
pub fn run_study(ctx: &Ctx, study: &dyn Study) -> Result<StudyOutput, StudyError> {
    study.run(&ctx.with_design(&study.common().design))
}

/// The design with the same r, l, L, stroke and value of R, R read as
/// `reading`.
pub(crate) fn reread(d: &Design, reading: RReading) -> Result<Design, StudyError> {
    d.with_reading(reading)
        .map_err(|e| StudyError::Invalid(format!("R read as the {}: {e}", reading.as_str())))
}

/// A design's description for titles: R/r, l/r and the R reading of the
/// paper's design; the family and its ratios otherwise.
pub(crate) fn design_tag(d: &Design) -> String {
    use crate::kinematics::design::{Origin, Shorthand};
    match d.origin() {
        Origin::Paper(p) => format!(
            "R/r = {:.3}, l/r = {:.3}, R as {}",
            p.big_r() / p.r,
            p.l / p.r,
            p.reading.as_str()
        ),
        Origin::Shorthand(Shorthand::Rpr { r, big_r, stroke, .. }) => format!(
            "3-RPR, R/r = {:.3}, stroke/r = [{:.3}, {:.3}]",
            big_r / r,
            stroke[0] / r,
            stroke[1] / r
        ),
        Origin::Shorthand(Shorthand::Rrr { r, big_r, lengths, .. }) => format!(
            "3-RRR, R/r = {:.3}, l1/r = {:.3}, l2/r = {:.3}",
            big_r / r,
            lengths[0] / r,
            lengths[1] / r
        ),
        Origin::Mechanism => format!("3-{} mechanism", d.family().as_str()),
    }
}
