//! What the end-to-end tests share: running a scenario text into a
//! temporary folder.

use isoloci::app::scenario::Scenario;
use std::path::PathBuf;

/// Writes `text` as a scenario, runs it on `threads` threads into a
/// temporary folder and returns the folder (kept alive by the guard) and
/// the run's output directory.
pub fn run_scenario(text: &str, threads: usize) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("s.toml");
    std::fs::write(&file, text).unwrap();
    let s = Scenario::load(&file).unwrap_or_else(|e| panic!("{e}"));
    let out = dir.path().join("out");
    let options = isoloci::app::run::RunOptions {
        par: &isoloci::parallel::Parallelism::threads(threads).unwrap(),
        progress: &isoloci::app::progress::Silent,
    };
    isoloci::app::run::run(&s, &out, &options, |_| {}).unwrap_or_else(|e| panic!("{e}"));
    (dir, out)
}

/// The design most tests use: the paper's (R/r = 2, l/r = 2, R as
/// circumradius). Not every test crate that includes this module uses it.
#[allow(dead_code)]
pub const DESIGN: &str = "[design]\nr = 1.0\nl = 2.0\nR = 2.0\n";
