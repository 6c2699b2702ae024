//! The executive (docs/design.md, "The executive"): the processes that run a fleet from a table.
//!
//! [`ipc`] defines every shared-memory message and service once; [`stage`]
//! is the stage protocol as a pure, clock-injected state machine; the
//! daemons ([`publisher`], [`executor`], [`tracker`], [`control`]) are thin
//! I/O loops around it; [`demo`] runs a whole fleet, [`report`] measures a
//! recorded run and [`trace`] is the run-trace file format.

pub mod control;
pub mod demo;
pub mod executor;
pub mod hosts;
pub mod ipc;
pub mod journal;
pub mod motion;
pub mod publisher;
pub mod report;
pub mod soak;
pub mod stage;
pub mod trace;
pub mod tracker;
