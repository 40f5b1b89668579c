//! `isoloci run`: every study of a scenario, into one results folder with a
//! `summary.json` and a `report.md`. The folder is staged and swapped in
//! only when every study has succeeded.

use crate::app::output::{IoError, OutputError, Refused, Staging, write_json};
use crate::app::progress::Progress;
use crate::app::scenario::{DesignTable, Scenario};
use crate::app::study::{Ctx, MapCache, SetCounts, StudyError, StudyOutput, run_study};
use crate::parallel::Parallelism;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One study's entry in `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct StudyRecord {
    /// Study name.
    pub name: String,
    /// Study kind.
    pub kind: String,
    /// The design it ran on, when the file names its designs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub design: Option<String>,
    /// Wall time (s).
    pub seconds: f64,
    /// The kappa* sets it computed and those it was served from the run's
    /// cache (absent for a study without kappa* maps).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kappa_star_sets: Option<SetCounts>,
    /// What it wrote and found.
    #[serde(flatten)]
    pub output: StudyOutput,
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// isoloci version that wrote it.
    pub isoloci: &'static str,
    /// Scenario file.
    pub scenario: String,
    /// The design as validated (for the paper's: R with its reading, L,
    /// stroke), when the file has one bare design table.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub design: Option<DesignTable>,
    /// The rail offset d the paper's design resolves to (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rail_offset: Option<f64>,
    /// The named designs, as validated, by name.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub designs: Option<std::collections::BTreeMap<String, DesignTable>>,
    /// What is degenerate about the designs (an empty workspace), for
    /// people and scripts; each study lists its own in its record.
    pub warnings: Vec<String>,
    /// The studies, in order.
    pub studies: Vec<StudyRecord>,
}

/// The default output folder: `results/<scenario file stem>/`.
pub fn default_out_dir(scenario: &Scenario) -> PathBuf {
    Path::new("results").join(scenario.stem())
}

/// How a run is carried out.
pub struct RunOptions<'a> {
    /// Where maps, sweeps and probe batches run. Results do not depend on
    /// it.
    pub par: &'a Parallelism,
    /// Progress within long studies.
    pub progress: &'a dyn Progress,
}

/// A run that did not complete.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The output folder was refused before any work (an input error).
    #[error(transparent)]
    Refused(#[from] Refused),
    /// Writing the results failed.
    #[error(transparent)]
    Io(#[from] IoError),
    /// A study failed.
    #[error("study {name:?}: {why}")]
    Study {
        /// Its name.
        name: String,
        /// Why (shown in the message, so not also chained as a source).
        why: StudyError,
    },
}

impl From<OutputError> for RunError {
    fn from(e: OutputError) -> RunError {
        match e {
            OutputError::Refused(r) => RunError::Refused(r),
            OutputError::Io(e) => RunError::Io(e),
        }
    }
}

/// What a run tells its caller as it goes.
#[derive(Debug, Clone, Copy)]
pub enum Event<'a> {
    /// Study `index` (1-based) of `of`, named `name`, starts.
    Study {
        /// 1-based position.
        index: usize,
        /// Number of studies.
        of: usize,
        /// Its name.
        name: &'a str,
    },
    /// Something people should know (stale staging folders removed).
    Note(&'a str),
    /// Something that went wrong without failing the run (the previous
    /// results could not be deleted once the new ones were in place).
    Warning(&'a str),
}

/// Runs every study of `scenario` into `out` (a folder that does not exist
/// or that an earlier run made: see [`crate::app::output`]); `on_event` is told
/// each study before it starts, what the start-up cleaned up, and what the
/// commit could not clean up. On error nothing at `out` changes.
pub fn run(
    scenario: &Scenario,
    out: &Path,
    options: &RunOptions,
    mut on_event: impl FnMut(Event),
) -> Result<Summary, RunError> {
    let staging = Staging::new(out)?;
    for note in staging.notes() {
        on_event(Event::Note(note));
    }
    let design: Vec<String> = scenario
        .designs
        .iter()
        .flat_map(|d| design_warnings(d.name.as_deref(), &d.design))
        .collect();
    let mut studies = Vec::new();
    let n = scenario.studies.len();
    let maps = MapCache::new(scenario.studies.iter().map(|s| s.map_needs()).collect());
    for (i, spec) in scenario.studies.iter().enumerate() {
        maps.enter(i);
        on_event(Event::Study {
            index: i + 1,
            of: n,
            name: spec.name(),
        });
        let t0 = Instant::now();
        let ctx = Ctx {
            design: &spec.common().design,
            dir: staging.dir(),
            par: options.par,
            progress: options.progress,
            maps: &maps,
        };
        let mut output = run_study(&ctx, spec.as_ref()).map_err(|why| RunError::Study {
            name: spec.name().to_string(),
            why,
        })?;
        // What the design's own warnings say is said once, at the top.
        output.warnings.retain(|w| !design.contains(w));
        studies.push(StudyRecord {
            name: spec.name().to_string(),
            kind: spec.kind().to_string(),
            design: spec.common().design_name.clone(),
            seconds: t0.elapsed().as_secs_f64(),
            kappa_star_sets: Some(maps.counts()).filter(|c| c.computed + c.from_cache > 0),
            output,
        });
    }
    let bare = scenario.designs.iter().find(|d| d.name.is_none());
    let named: std::collections::BTreeMap<String, DesignTable> = scenario
        .designs
        .iter()
        .filter_map(|d| Some((d.name.clone()?, d.table.clone())))
        .collect();
    let summary = Summary {
        isoloci: env!("CARGO_PKG_VERSION"),
        scenario: scenario.path.display().to_string(),
        design: bare.map(|d| d.table.clone()),
        rail_offset: bare.and_then(|d| d.design.paper()).map(|p| p.d),
        designs: (!named.is_empty()).then_some(named),
        warnings: design,
        studies,
    };
    let report = report_md(scenario, &summary);
    let report_path = staging.dir().join("report.md");
    std::fs::write(&report_path, report).map_err(|error| IoError {
        path: report_path,
        error,
    })?;
    write_json(&staging.dir().join("summary.json"), &summary)?;
    let committed = staging.commit()?;
    for w in &committed.warnings {
        on_event(Event::Warning(w));
    }
    Ok(summary)
}

/// What is degenerate about a design itself (`name` when the file names
/// it; the `indices` command says the same); a study does not repeat these.
pub fn design_warnings(name: Option<&str>, d: &crate::kinematics::design::Design) -> Vec<String> {
    let which = name.map_or_else(String::new, |n| format!(" {n:?}"));
    let empty = match d.paper() {
        Some(p) if p.stroke.is_none() => crate::kinematics::workspace::polygon(d, p).is_empty(),
        _ => false,
    };
    if !crate::kinematics::workspace::scan_finds_workspace(d) {
        return vec![format!(
            "the design{which}'s workspace is empty or thinner than the scan that finds it (a {0} × {0} grid over the disc of radius {1} m): no point was found reachable at any orientation, so maps, areas and indices see nothing",
            128,
            crate::kinematics::error::number(d.scale())
        )];
    }
    if let (true, Some(p)) = (empty, d.paper()) {
        vec![format!(
            "the design{which}'s workspace is empty: with r = {} m, l = {} m and rail offset {} m no point is reachable at any orientation",
            p.r, p.l, p.d
        )]
    } else {
        Vec::new()
    }
}

fn report_md(scenario: &Scenario, summary: &Summary) -> String {
    let mut s = format!(
        "# isoloci report: {}

",
        scenario.path.display()
    );
    for d in &scenario.designs {
        match &d.name {
            None => {
                s += &format!(
                    "Design: {}.

",
                    crate::app::text::design_sentence(&d.design)
                )
            }
            Some(n) => {
                s += &format!(
                    "Design {n:?}: {}.

",
                    crate::app::text::design_sentence(&d.design)
                )
            }
        }
    }
    for w in &summary.warnings {
        s += &format!("**Warning:** {w}.\n\n");
    }
    for st in &summary.studies {
        s += &st.output.report;
        for w in &st.output.warnings {
            s += &format!("\n**Warning:** {w}.\n");
        }
        s += &format!("\n_Files: {}. {:.3} s._\n\n", st.output.files.join(", "), st.seconds);
    }
    let rows: Vec<&crate::app::study::Agreement> = summary.studies.iter().flat_map(|st| &st.output.agreement).collect();
    if !rows.is_empty() {
        s += "## Simulation against analysis\n\nHow far the simulated mechanism (rapier2d-f64) agrees with the closed-form analysis, study by study, and where it stops agreeing.\n\n| study | compared | over | worst disagreement | where it stops agreeing |\n|---|---|---|---|---|\n";
        for r in rows {
            s += &format!(
                "| {} | {} | {} | {} | {} |\n",
                r.study, r.what, r.range, r.worst, r.frontier
            );
        }
        s += "\n";
    }
    s
}
