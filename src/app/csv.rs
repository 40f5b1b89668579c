//! CSV: tables built in memory and written at once, and the one number
//! format of every CSV.

use crate::app::output::{IoError, io};
use std::fmt::Write as _;
use std::path::Path;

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

    /// Appends a row of numbers, each as [`num`] writes it, without a
    /// string per cell (the maps' CSVs are tens of thousands of rows).
    pub fn nums(&mut self, cells: &[f64]) {
        debug_assert_eq!(cells.len(), self.columns, "CSV row width");
        for (k, &v) in cells.iter().enumerate() {
            if k > 0 {
                self.text.push(',');
            }
            push_num(&mut self.text, v);
        }
        self.text.push('\n');
    }

    /// A row of cells already written as text (not escaped: numbers), then
    /// of numbers, as [`Csv::nums`] writes them.
    pub fn prefixed_nums(&mut self, text: &[&str], cells: &[f64]) {
        debug_assert_eq!(text.len() + cells.len(), self.columns, "CSV row width");
        for (k, t) in text.iter().enumerate() {
            if k > 0 {
                self.text.push(',');
            }
            self.text.push_str(t);
        }
        for (k, &v) in cells.iter().enumerate() {
            if k > 0 || !text.is_empty() {
                self.text.push(',');
            }
            push_num(&mut self.text, v);
        }
        self.text.push('\n');
    }

    /// Writes the table to `path`.
    pub fn write(&self, path: &Path) -> Result<(), IoError> {
        std::fs::write(path, &self.text).map_err(io(path))
    }
}

/// A number for CSV: shortest round-trip decimal, `NaN` for missing values.
pub fn num(v: f64) -> String {
    let mut s = String::new();
    push_num(&mut s, v);
    s
}

/// Appends [`num`]`(v)` to `out`, in place (no string per number).
///
/// The text is Rust's `{}` for f64: shortest round-trip digits, positional
/// notation. A faster shortest-digits writer (zmij, Schubfach) was tried
/// and left out: where two shortest candidates are equally close it rounds
/// half up where Rust rounds half to even (1 value in ~10⁶ of random bits,
/// e.g. -1372088713925819.25 is `-1372088713925819.2` here, `.3` there),
/// and the CSVs are to stay byte-identical from one version to the next.
#[inline]
pub fn push_num(out: &mut String, v: f64) {
    if v.is_nan() {
        out.push_str("NaN");
    } else {
        let _ = write!(out, "{v}");
    }
}

/// A boolean for CSV.
pub fn flag(b: bool) -> String {
    if b { "true".into() } else { "false".into() }
}
