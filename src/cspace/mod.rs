//! Coordination spaces (DESIGN.md §1, "cylindrical structure"): the pairwise
//! validity tables that let the solvers look collisions up instead of
//! computing them. [`fixed_path`] cuts robots' paths into cells and tests
//! every pair of cells and stage motions; [`roadmap`] does the same over
//! roadmap cell graphs.

pub mod fixed_path;
pub mod roadmap;
