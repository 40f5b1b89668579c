//! Writing results: CSV and JSON files, and an output folder that is
//! replaced only when a run has completed (a failed run never leaves a
//! half-written result in place of a good one).

use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// An I/O failure, with the path it concerns.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct IoError {
    /// The file or folder.
    pub path: PathBuf,
    /// The underlying error.
    #[source]
    pub source: std::io::Error,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> IoError + '_ {
    move |source| IoError {
        path: path.to_path_buf(),
        source,
    }
}

/// A CSV table built in memory (results here are small) and written at once.
#[derive(Debug, Clone)]
pub struct Csv {
    text: String,
    columns: usize,
}

impl Csv {
    /// A table with the given header.
    pub fn new(header: &[&str]) -> Csv {
        Csv {
            text: header.join(",") + "\n",
            columns: header.len(),
        }
    }

    /// Appends a row; each cell is already formatted ([`num`], [`flag`], text).
    pub fn row(&mut self, cells: &[String]) {
        debug_assert_eq!(cells.len(), self.columns, "CSV row width");
        let escaped: Vec<String> = cells
            .iter()
            .map(|c| {
                if c.contains([',', '"', '\n']) {
                    format!("\"{}\"", c.replace('"', "\"\""))
                } else {
                    c.clone()
                }
            })
            .collect();
        let _ = writeln!(self.text, "{}", escaped.join(","));
    }

    /// Writes the table to `path`.
    pub fn write(&self, path: &Path) -> Result<(), IoError> {
        std::fs::write(path, &self.text).map_err(io(path))
    }
}

/// A number for CSV: shortest round-trip decimal, `NaN` for missing values.
pub fn num(v: f64) -> String {
    if v.is_nan() { "NaN".into() } else { format!("{v}") }
}

/// A boolean for CSV.
pub fn flag(b: bool) -> String {
    if b { "true".into() } else { "false".into() }
}

/// Writes `value` as pretty JSON to `path` (non-finite numbers become null).
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), IoError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| IoError {
        path: path.to_path_buf(),
        source: e.into(),
    })?;
    std::fs::write(path, text + "\n").map_err(io(path))
}

/// A folder being filled; [`Staging::commit`] moves it to its final place.
/// Dropped without commit, it removes itself.
#[derive(Debug)]
pub struct Staging {
    tmp: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl Staging {
    /// Starts a staging folder beside `target`.
    pub fn new(target: &Path) -> Result<Staging, IoError> {
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(io(&parent))?;
        let name = target
            .file_name()
            .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
        let tmp = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(io(&tmp))?;
        }
        std::fs::create_dir(&tmp).map_err(io(&tmp))?;
        Ok(Staging {
            tmp,
            target: target.to_path_buf(),
            committed: false,
        })
    }

    /// The folder to write into.
    pub fn dir(&self) -> &Path {
        &self.tmp
    }

    /// Replaces `target` with the staged folder.
    pub fn commit(mut self) -> Result<PathBuf, IoError> {
        if self.target.exists() {
            let old = self.tmp.with_extension("old");
            if old.exists() {
                std::fs::remove_dir_all(&old).map_err(io(&old))?;
            }
            std::fs::rename(&self.target, &old).map_err(io(&self.target))?;
            if let Err(e) = std::fs::rename(&self.tmp, &self.target) {
                // Put the previous result back before reporting.
                let _ = std::fs::rename(&old, &self.target);
                return Err(IoError {
                    path: self.target.clone(),
                    source: e,
                });
            }
            let _ = std::fs::remove_dir_all(&old);
        } else {
            std::fs::rename(&self.tmp, &self.target).map_err(io(&self.target))?;
        }
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}
