//! The analytic core: the geometry of the mechanism, inverse and direct
//! kinematics, the Jacobian matrices and their conditioning, the statics
//! and the workspace. Pure functions of numbers: no I/O, no file formats,
//! no threads.

pub mod conditioning;
pub mod design;
pub mod dk;
pub mod error;
pub mod geometry;
pub mod ik;
pub mod jacobian;
pub mod legs;
pub mod mode;
pub mod statics;
pub mod workspace;
