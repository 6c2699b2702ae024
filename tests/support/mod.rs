//! What the two test binaries share (`tests/fleet/main.rs` and
//! `tests/offline/main.rs` each include this directory as `mod support`).
//!
//! - [`harness`]: the one way the tests start processes (the `paracord`
//!   binary under a watchdog, daemons, fleets one at a time, private
//!   directories), with [`json`]'s readers of its JSON output.
//! - [`fleet`]: a fleet of real processes started by hand (publisher,
//!   executors, trackers) and what its run reports.
//! - [`instances`], [`roadmap_search`], [`free_search`]: seeded instance
//!   generators and independent brute-force references for the property
//!   tests of the fixed-path, roadmap and free-motion tables, on a geometry
//!   of their own ([`planar`]) and their own random numbers ([`rng`]).
//!
//! Each binary uses part of this, so unused items are expected here.

#![allow(dead_code)]

pub mod fleet;
pub mod free_search;
pub mod harness;
pub mod instances;
pub mod json;
pub mod output_schema;
pub mod planar;
pub mod rng;
pub mod roadmap_search;
