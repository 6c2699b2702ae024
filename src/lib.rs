//! paracord: every Pareto-optimal joint plan for robots with independent
//! goals, computed offline into a flat table that executors read zero-copy.
//!
//! The library follows one scenario through its stages (DESIGN.md §6):
//! [`scenario`] → [`geometry`] → [`cspace`] → [`solver`] → [`table`] →
//! [`select`]; [`build`] runs the offline half end to end and [`cli`] is the
//! command-line program's logic.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod bench;
pub mod build;
pub mod cli;
pub mod control;
pub mod cspace;
pub mod demo;
pub mod executor;
pub mod geometry;
pub mod import;
pub mod ipc;
pub mod math;
pub mod pareto;
pub mod plot;
pub mod progress;
pub mod publisher;
pub mod report;
pub mod roadmap;
pub mod scenario;
pub mod select;
pub mod solver;
pub mod synthetic;
pub mod table;
pub mod tracker;
