//! paracord: every Pareto-optimal joint plan for robots with independent
//! goals, computed offline into a flat table that executors read zero-copy.
//!
//! The library follows one scenario through its layers (DESIGN.md §6), each
//! folder one layer, imports pointing down only:
//! [`model`] → [`cspace`] → [`solver`] → [`table`] → [`build`] →
//! [`fleet`] → [`plot`]; [`import`] reads foreign formats into scenarios,
//! [`bench`] holds the benchmark suites and [`cli`] is the command line.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod bench;
pub mod build;
pub mod cli;
pub mod cspace;
pub mod fleet;
pub mod import;
pub mod model;
pub mod plot;
pub mod progress;
pub mod solver;
pub mod table;
