//! Analyses built on the core: kappa maps and global indices over a grid,
//! isotropic poses, walks towards singularities, and the small optimisers
//! they use.

pub mod approach;
pub mod assembly;
pub mod contour;
pub mod dexterous;
pub mod edges;
pub mod enclosure;
pub mod grid;
pub mod isotropy;
pub mod loci;
pub mod maps;
pub mod optimize;
pub mod pareto;
