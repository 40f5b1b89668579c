//! Running studies: each kind of `[[study]]` has a module that computes its
//! results and writes its files into the run's folder.

mod dk;
mod isotropy;
mod poses;

use crate::design::Design;
use crate::output::IoError;
use crate::scenario::StudySpec;
use std::path::Path;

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
}

/// Runs one study, writing into `dir`.
pub fn run_study(design: &Design, spec: &StudySpec, dir: &Path) -> Result<StudyOutput, IoError> {
    match spec {
        StudySpec::Poses(s) => poses::run(design, s, dir),
        StudySpec::DirectKinematics(s) => dk::run(design, s, dir),
        StudySpec::Isotropy(s) => isotropy::run(design, s, dir),
    }
}
