//! The model (docs/design.md, "The model"): scenarios and their validation, the geometry
//! of robots and their motions, the cells each robot occupies, and loss
//! vectors with their Pareto order. Everything above this layer works on
//! these types; this layer imports nothing else of the crate.

pub mod cells;
pub mod free;
pub mod geometry;
pub mod math;
pub mod pareto;
pub mod roadmap;
pub mod scenario;
pub mod synthetic;
