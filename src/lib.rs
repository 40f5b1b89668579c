#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod analysis;
pub mod app;
pub mod cpu;
pub mod kinematics;
pub mod parallel;
pub mod plot;
pub mod sim;

pub use kinematics::design::{Design, Family, RReading};
pub use kinematics::error::{DesignError, Unreachable};
pub use kinematics::geometry::Pose;
pub use kinematics::ik::Posture;
pub use kinematics::jacobian::Jacobians;
pub use kinematics::mode::WorkingMode;
