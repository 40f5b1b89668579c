#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod approach;
pub mod conditioning;
pub mod design;
pub mod dk;
pub mod error;
pub mod eval;
pub mod geometry;
pub mod grid;
pub mod ik;
pub mod isotropy;
pub mod jacobian;
pub mod maps;
pub mod mode;
pub mod optimize;
pub mod output;
pub mod plot;
pub mod progress;
pub mod run;
pub mod scenario;
pub mod sim;
pub mod statics;
pub mod study;
pub mod text;
pub mod workspace;

pub use design::{Design, DesignSpec, RReading};
pub use error::{DesignError, Unreachable};
pub use eval::{Evaluation, Load};
pub use geometry::Pose;
pub use ik::Posture;
pub use jacobian::Jacobians;
pub use mode::WorkingMode;
