//! Scenario files: a design (`[design]` or `[mechanism]`, or several named
//! ones, `[designs.NAME]` and `[mechanisms.NAME]`) and a list of
//! `[[study]]` tables (TOML; the format is documented in
//! `docs/scenarios.md`).
//!
//! Every table rejects unknown keys. Errors name the file, the line and
//! column, the key (through the line quoted) and what was expected; a
//! semantic error (an impossible design, a duplicate study name) names its
//! key path, such as `design.r` or `study[2].name`. Each study table is read
//! by its kind ([`crate::app::study::KINDS`]).

mod design;
mod error;

pub use design::{DesignSpec, DesignTable, FamilyKey, LegSpec, MechanismSpec, SymmetricSpec};
pub use error::ScenarioError;

use crate::app::study::{KINDS, Study, TableError, kind_names};
use crate::kinematics::design::Design;
use design::{TableKind, read_table};
use std::path::{Path, PathBuf};

/// One design of a scenario.
#[derive(Debug, Clone)]
pub struct NamedDesign {
    /// Its name (`[designs.NAME]`), None for the one bare table.
    pub name: Option<String>,
    /// The table as validated.
    pub table: DesignTable,
    /// The validated design.
    pub design: Design,
}

/// A loaded and validated scenario.
#[derive(Debug)]
pub struct Scenario {
    /// Where it was read from.
    pub path: PathBuf,
    /// The designs: one unnamed, or the named ones in file order.
    pub designs: Vec<NamedDesign>,
    /// The studies, run in order.
    pub studies: Vec<Box<dyn Study>>,
}

fn read(path: &Path) -> Result<String, ScenarioError> {
    std::fs::read_to_string(path).map_err(|e| ScenarioError::new(path, None, format!("cannot read the file: {e}")))
}

/// Reads only the design table of any TOML file (`[design]` or
/// `[mechanism]`; other tables are ignored, so a scenario file works). A
/// file with named designs is refused: it holds more than one.
pub fn load_design(path: &Path, name: Option<&str>) -> Result<Design, ScenarioError> {
    let text = read(path)?;
    let root = toml::de::DeTable::parse(&text).map_err(|e| ScenarioError::from_toml(path, &text, &e))?;
    let mut table = root.into_inner();
    let designs = read_designs(path, &text, &mut table, 0)?;
    let names: Vec<String> = designs.iter().filter_map(|d| d.name.clone()).collect();
    match name {
        None if names.is_empty() => Ok(designs.into_iter().next().expect("one design").design),
        None => Err(ScenarioError::new(
            path,
            Some("designs".into()),
            format!(
                "the file holds named designs ({}); expected --name NAME to pick one",
                names.join(", ")
            ),
        )),
        Some(n) => match designs.into_iter().find(|d| d.name.as_deref() == Some(n)) {
            Some(d) => Ok(d.design),
            None if names.is_empty() => Err(ScenarioError::new(
                path,
                None,
                format!("--name {n:?}: the file has one unnamed design (expected no --name)"),
            )),
            None => Err(ScenarioError::new(
                path,
                None,
                format!("--name {n:?}: no such design (expected one of {})", names.join(", ")),
            )),
        },
    }
}

/// The design tables of a file, taken out of its top-level `table`: one
/// bare `[design]` or `[mechanism]`, or named ones in file order (errors
/// at byte `origin` when there is none).
fn read_designs(
    path: &Path,
    text: &str,
    table: &mut toml::de::DeTable<'_>,
    origin: usize,
) -> Result<Vec<NamedDesign>, ScenarioError> {
    use toml::de::DeValue;
    let at = |span: std::ops::Range<usize>, key: &str, message: String| {
        let mut out = ScenarioError::new(path, Some(key.into()), message);
        out.locate(text, span.start);
        out
    };
    let bare = [("design", TableKind::Design), ("mechanism", TableKind::Mechanism)];
    let named = [("designs", TableKind::Design), ("mechanisms", TableKind::Mechanism)];
    let mut out = Vec::new();
    let mut bare_span = None;
    for (key, kind) in bare {
        if let Some(v) = table.remove(key) {
            let span = v.span();
            if !out.is_empty() {
                return Err(at(
                    span,
                    key,
                    "a second design table (expected one of [design] and [mechanism], or named [designs.NAME] / [mechanisms.NAME] tables)".into(),
                ));
            }
            let (t, design) = read_table(path, text, key, kind, v)?;
            out.push(NamedDesign {
                name: None,
                table: t,
                design,
            });
            bare_span = Some(span);
        }
    }
    let mut entries = Vec::new();
    for (key, kind) in named {
        if let Some(v) = table.remove(key) {
            let span = v.span();
            if let Some(b) = &bare_span {
                return Err(at(
                    span.start.max(b.start)..span.end,
                    key,
                    "named designs together with a bare [design] or [mechanism] table (expected one or the other: with named designs, every study says which it uses with design = \"NAME\")".into(),
                ));
            }
            let DeValue::Table(t) = v.into_inner() else {
                return Err(at(span, key, format!("expected [{key}.NAME] tables")));
            };
            for (name, value) in t {
                let start = name.span().start;
                entries.push((start, key, kind, name.into_inner().into_owned(), value));
            }
        }
    }
    entries.sort_by_key(|e| e.0);
    for (start, key, kind, name, value) in entries {
        let path_key = format!("{key}.{name}");
        if !valid_name(&name) {
            return Err(at(
                start..start,
                &path_key,
                format!(
                    "{name:?} is not a usable design name (expected 1 to 100 letters, digits, '_' or '-', starting with a letter or digit)"
                ),
            ));
        }
        if out
            .iter()
            .any(|d: &NamedDesign| d.name.as_deref() == Some(name.as_str()))
        {
            return Err(at(
                start..start,
                &path_key,
                format!(
                    "{name:?} names an earlier design too (expected unique names across [designs] and [mechanisms])"
                ),
            ));
        }
        let (t, design) = read_table(path, text, &path_key, kind, value)?;
        out.push(NamedDesign {
            name: Some(name),
            table: t,
            design,
        });
    }
    if out.is_empty() {
        return Err(at(
            origin..origin,
            "design",
            "no [design] table (expected r, l and R or rail_offset; or a [mechanism] table; or named [designs.NAME] / [mechanisms.NAME] tables)".into(),
        ));
    }
    Ok(out)
}

/// A study name is a file stem: letters, digits, `_`, `-`, starting with a
/// letter or digit.
fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 100
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        && name.chars().next().is_some_and(|c| c.is_ascii_alphanumeric())
}

impl Scenario {
    /// Reads, parses and validates a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = read(path)?;
        Scenario::parse(path, &text)
    }

    /// Parses and validates scenario text (`path` is used in messages).
    pub fn parse(path: &Path, text: &str) -> Result<Scenario, ScenarioError> {
        // Each study's name was checked before it was validated.
        let (designs, studies) = parse_tables(path, text)?;
        check_outputs(path, &studies)?;
        check_references(path, &studies)?;
        Ok(Scenario {
            path: path.to_path_buf(),
            designs,
            studies,
        })
    }

    /// The first design (the only one unless the file names several).
    pub fn design(&self) -> &Design {
        &self.designs[0].design
    }

    /// The scenario file's stem (names the default output folder).
    pub fn stem(&self) -> String {
        self.path
            .file_stem()
            .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned())
    }
}

/// The tables of a scenario file: the designs and the studies.
type Tables = (Vec<NamedDesign>, Vec<Box<dyn Study>>);

/// Parses the document by hand at the top level so that every table is
/// deserialised straight from its spanned source: serde's internally tagged
/// enums buffer their content and would lose the line of a bad value.
fn parse_tables(path: &Path, text: &str) -> Result<Tables, ScenarioError> {
    use toml::de::{DeTable, DeValue};
    let err = |e: toml::de::Error| ScenarioError::from_toml(path, text, &e);
    let at = |span: std::ops::Range<usize>, key: Option<String>, message: String| {
        let mut out = ScenarioError::new(path, key, message);
        out.locate(text, span.start);
        out
    };
    let kinds = || kind_names().join(", ");
    let root = DeTable::parse(text).map_err(err)?;
    let root_span = root.span();
    let mut table = root.into_inner();
    let designs = read_designs(path, text, &mut table, root_span.start)?;
    let mut studies = Vec::new();
    // The names so far, in lower case.
    let mut names: Vec<String> = Vec::new();
    if let Some(list) = table.remove("study") {
        let span = list.span();
        let DeValue::Array(items) = list.into_inner() else {
            return Err(at(span, Some("study".into()), "expected [[study]] tables".into()));
        };
        for (i, item) in items.into_iter().enumerate() {
            let key = |k: &str| Some(format!("study[{}].{k}", i + 1));
            let span = item.span();
            let DeValue::Table(mut t) = item.into_inner() else {
                return Err(at(span, key(""), "expected a [[study]] table".into()));
            };
            let kind = t.remove("kind").ok_or_else(|| {
                at(
                    span.clone(),
                    key("kind"),
                    format!("missing (expected one of {})", kinds()),
                )
            })?;
            let kind_span = kind.span();
            let DeValue::String(kind) = kind.into_inner() else {
                return Err(at(
                    kind_span,
                    key("kind"),
                    format!("expected a string, one of {}", kinds()),
                ));
            };
            let Some(entry) = KINDS.iter().find(|k| k.name == kind.as_ref()) else {
                return Err(at(
                    kind_span,
                    key("kind"),
                    format!("unknown study kind {:?} (expected one of {})", kind.as_ref(), kinds()),
                ));
            };
            // The name first: before the study's (possibly costly)
            // validation, and located. One that is not a string is left
            // to the study's table, which says so.
            if let Some(v) = t.get("name")
                && let DeValue::String(name) = v.get_ref()
            {
                check_name(name, &names).map_err(|m| at(v.span(), key("name"), m))?;
                names.push(name.to_lowercase());
            }
            let study = entry
                .parse(toml::Spanned::new(span, t), &designs)
                .map_err(|e| match e {
                    TableError::Toml(e) => err(e),
                    TableError::Unknown { key: k, message, span } => {
                        let mut out = ScenarioError::new(path, key(&k), message);
                        if let Some(s) = span {
                            out.locate(text, s.start);
                        }
                        out
                    }
                    TableError::Key { error, span } => {
                        let mut out = ScenarioError::new(path, key(error.key), error.message);
                        if let Some(s) = span {
                            out.locate(text, s.start);
                        }
                        out
                    }
                })?;
            studies.push(study);
        }
    }
    if let Some((k, v)) = table.into_iter().next() {
        return Err(at(
            v.span(),
            Some(k.get_ref().to_string()),
            "unknown top-level key (expected a [design] or [mechanism] table, or named [designs.NAME] / [mechanisms.NAME] tables, and [[study]] tables)".into(),
        ));
    }
    Ok((designs, studies))
}

/// Names the run's own files take (`summary.json`, `report.md`).
const RUN_NAMES: [&str; 2] = ["summary", "report"];

/// Checks a study name: usable as a file stem, not one of [`RUN_NAMES`],
/// and not used by an earlier study (`earlier`, in lower case). Names are
/// compared without regard to case: on macOS and Windows `A.csv` and
/// `a.csv` are one file.
fn check_name(name: &str, earlier: &[String]) -> Result<(), String> {
    if !valid_name(name) {
        return Err(format!(
            "{name:?} is not a usable name (expected 1 to 100 letters, digits, '_' or '-', starting with a letter or digit: it names the output files)"
        ));
    }
    let lower = name.to_lowercase();
    if RUN_NAMES.contains(&lower.as_str()) {
        return Err(format!(
            "{name:?} is taken: the run writes summary.json and report.md itself (expected another name; summary and report are taken, in any case)"
        ));
    }
    if earlier.contains(&lower) {
        return Err(format!(
            "{name:?} is used by an earlier study (expected unique names, whatever their case: they name the output files, and on macOS and Windows names that differ only in case are one file)"
        ));
    }
    Ok(())
}

/// Every study another study reads (`front_comparison.fronts`) must be an
/// earlier study of the kind it reads.
fn check_references(path: &Path, studies: &[Box<dyn Study>]) -> Result<(), ScenarioError> {
    for (i, s) in studies.iter().enumerate() {
        for r in s.references() {
            let found = studies[..i].iter().find(|e| e.name() == r.name);
            if let Some(e) = found
                && e.kind() == r.kind
            {
                let has = e.provides();
                if let Some(c) = r.columns.iter().find(|c| !has.contains(c)) {
                    return Err(ScenarioError::new(
                        path,
                        Some(format!("study[{}].{}", i + 1, r.key)),
                        format!(
                            "{:?} writes no column {c} (its columns: {}; expected the objectives or constraints it was given)",
                            r.name,
                            has.join(", ")
                        ),
                    ));
                }
            }
            if found.is_none_or(|e| e.kind() != r.kind) {
                let what = match found {
                    Some(e) => format!("{:?} is a {} study", r.name, e.kind()),
                    None => format!("no study before this one is named {:?}", r.name),
                };
                return Err(ScenarioError::new(
                    path,
                    Some(format!("study[{}].{}", i + 1, r.key)),
                    format!("{what} (expected the name of an earlier {} study)", r.kind),
                ));
            }
        }
    }
    Ok(())
}

/// Files the run itself writes into the results folder.
const RUN_FILES: [&str; 3] = ["summary.json", "report.md", crate::app::output::MARKER];

/// No two studies may write the same file, and none may write the run's
/// own files (a study named `summary` would overwrite `summary.json`).
fn check_outputs(path: &Path, studies: &[Box<dyn Study>]) -> Result<(), ScenarioError> {
    // Keyed in lower case: on macOS and Windows `A_wm1.csv` and `a_wm1.csv`
    // are one file.
    let mut owner: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    for (i, s) in studies.iter().enumerate() {
        let key = Some(format!("study[{}].name", i + 1));
        for f in s.outputs() {
            let lower = f.to_lowercase();
            if RUN_FILES.iter().any(|r| r.to_lowercase() == lower) {
                return Err(ScenarioError::new(
                    path,
                    key,
                    format!(
                        "{:?} would write {f}, which the run writes itself (expected another name; summary and report are taken)",
                        s.name()
                    ),
                ));
            }
            if let Some(&j) = owner.get(&lower) {
                return Err(ScenarioError::new(
                    path,
                    key,
                    format!(
                        "{:?} would write {f}, which study[{}] ({:?}) writes too, whatever the case (expected names whose files do not collide)",
                        s.name(),
                        j + 1,
                        studies[j].name()
                    ),
                ));
            }
            owner.insert(lower, i);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Scenario, ScenarioError> {
        Scenario::parse(Path::new("t.toml"), text)
    }

    const DESIGN: &str = "[design]\nr = 1.0\nl = 2.0\nR = 2.0\n";

    #[test]
    fn a_minimal_scenario_parses() {
        let s = parse(&format!(
            "{DESIGN}[[study]]\nname = \"a\"\nkind = \"poses\"\nposes = [[0.0, 0.0, 0.0]]\n"
        ))
        .unwrap();
        assert_eq!(s.studies.len(), 1);
        assert_eq!(s.studies[0].kind(), "poses");
    }

    #[test]
    fn unknown_keys_are_refused_with_their_line() {
        let e = parse("[design]\nr = 1.0\nl = 2.0\nR = 2.0\nfoo = 3\n").unwrap_err();
        assert!(e.message.contains("unknown field `foo`"), "{e}");
        assert_eq!(e.location.map(|l| l.0), Some(5), "{e}");
        let e = parse(&format!(
            "{DESIGN}[[study]]\nname = \"a\"\nkind = \"poses\"\nposes = [[0.0, 0.0, 0.0]]\nresolutoin = 3\n"
        ))
        .unwrap_err();
        assert!(e.message.contains("resolutoin"), "{e}");
        // Every key the kind takes, the shared ones too, and the nearest.
        let e = parse(&format!(
            "{DESIGN}[[study]]\nname = \"a\"\nkind = \"kappa_map\"\nmatrix = \"K\"\nmode = 1\nresolutoin = 21\n"
        ))
        .unwrap_err();
        assert!(e.message.contains("did you mean `resolution`?"), "{e}");
        assert!(e.message.contains("takes name, kind, design, R_is, resolution"), "{e}");
        assert!(e.message.contains("matrix, mode"), "{e}");
        assert_eq!(e.key.as_deref(), Some("study[1].resolutoin"), "{e}");
        assert_eq!(e.location.map(|l| l.0), Some(10), "{e}");
        // Nothing near: no guess.
        let e = parse(&format!(
            "{DESIGN}[[study]]\nname = \"a\"\nkind = \"kappa_map\"\nmatrix = \"K\"\nmode = 1\nzzzzzz = 21\n"
        ))
        .unwrap_err();
        assert!(!e.message.contains("did you mean"), "{e}");
    }

    #[test]
    fn wrong_types_quote_the_line() {
        let e = parse("[design]\nr = \"one\"\nl = 2.0\nR = 2.0\n").unwrap_err();
        assert!(e.to_string().contains("r = \"one\""), "{e}");
    }

    #[test]
    fn semantic_errors_name_the_key() {
        let e = parse("[design]\nr = -1.0\nl = 2.0\nR = 2.0\n").unwrap_err();
        assert_eq!(e.key.as_deref(), Some("design.r"));
        let two = format!(
            "{DESIGN}[[study]]\nname = \"a\"\nkind = \"isotropy\"\n[[study]]\nname = \"a\"\nkind = \"isotropy\"\n"
        );
        assert_eq!(parse(&two).unwrap_err().key.as_deref(), Some("study[2].name"));
        let bad_mode = format!("{DESIGN}[[study]]\nname = \"a\"\nkind = \"isotropy\"\nmodes = [9]\n");
        assert!(parse(&bad_mode).unwrap_err().message.contains("working mode 9"));
    }

    #[test]
    fn shared_keys_are_located_and_named() {
        let e = parse(&format!(
            "{DESIGN}[[study]]\nname = \"a\"\nkind = \"kappa_map\"\nmatrix = \"K\"\nmode = 1\nresolution = 1\n"
        ))
        .unwrap_err();
        assert_eq!(e.key.as_deref(), Some("study[1].resolution"), "{e}");
        assert_eq!(e.location.map(|l| l.0), Some(10), "{e}");
        // A shared key a kind does not take is an unknown key of that kind.
        let e = parse(&format!(
            "{DESIGN}[[study]]\nname = \"a\"\nkind = \"poses\"\nposes = [[0.0, 0.0, 0.0]]\nresolution = 3\n"
        ))
        .unwrap_err();
        assert!(e.message.contains("unknown field `resolution`"), "{e}");
    }
}
