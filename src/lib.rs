//! paracord: every Pareto-optimal joint plan for robots with independent
//! goals, computed offline into a flat table that executors read zero-copy.
//!
//! The library follows one scenario through its layers (docs/design.md, "Layout of the source"), each
//! folder one layer, imports pointing down only:
//! [`model`] → [`cspace`] → [`solver`] → [`table`] → [`build`] →
//! [`fleet`] → [`plot`]; [`ros`] sits on [`fleet`] and drives ROS 2 robots, [`bridge`] joins the hosts of a fleet over Zenoh, [`import`] reads foreign formats into scenarios,
//! [`bench`](mod@bench) holds the benchmark suites and [`cli`] is the command line.
//!
//! From a scenario to its minimal strategies, in memory:
//!
//! ```
//! use paracord::build::{build, BuildOptions};
//! use paracord::model::scenario;
//! use paracord::progress::Silent;
//! use paracord::table::{self, select, TableView};
//!
//! let text = std::fs::read_to_string("scenarios/crossing.json")?;
//! let scenario = scenario::parse("crossing.json", &text)?;
//! let built = build(&scenario, BuildOptions::default(), &Silent)?;
//! let bytes = table::to_bytes(built.parts()); // the same bytes as a table file
//! let view = TableView::parse(&bytes)?; // zero-copy, validated, O(1) in table size
//! let losses: Vec<Vec<u32>> = select::all_from(&view, view.start_state())?
//!     .into_iter()
//!     .map(|walk| walk.losses)
//!     .collect();
//! assert_eq!(losses, vec![vec![10, 12], vec![14, 10]]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod bench;
pub mod bridge;
pub mod build;
pub mod cli;
pub mod cspace;
pub mod fleet;
pub mod import;
pub mod model;
pub mod plot;
pub mod progress;
pub mod ros;
pub mod solver;
pub mod table;
