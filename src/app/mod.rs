//! The application layer: scenario files, the studies they ask for, the run
//! that writes their results, and the output for people. The file formats
//! (serde) live here and only here.

pub mod csv;
pub mod eval;
pub mod format;
pub mod keys;
pub mod output;
pub mod progress;
pub mod run;
pub mod scenario;
pub mod study;
pub mod text;
