//! The table: the product of the offline build and the one thing executors
//! read (docs/design.md, "The table format").
//!
//! One flat, position-independent byte layout serves on disk, in an iceoryx2
//! shared-memory sample and in memory:
//!
//! ```text
//! 0   header, 64 bytes, little-endian:
//!       magic "PARACORD" | format version u32 | header length u32 (64)
//!       metadata length u64 | body offset u64 | body length u64
//!       metadata CRC-32 u32 | body CRC-32 u32 | 12 reserved bytes | header CRC-32 u32
//! 64  metadata: bincode (serde, standard config) of [`TableMeta`]
//!     padding to a multiple of 8
//!     body: named sections at 8-aligned offsets given in the metadata
//!       "offsets"  u32 × (states + 1)  entries of state s are offsets[s]..offsets[s+1]
//!       "losses"   u32 × entries × N   loss vector of each entry, in stages
//!       "next"     u16 × entries       index of the continuing entry in the successor
//!       "actions"  u8  × entries × N   per-robot action: 0 halt, k > 0 the k-th move
//!       "poses"    f64 × 3 × Σ cells   [x, y, theta] of every robot's every cell
//!       "roadmap"  (roadmap tables only) bincode of one
//!                  [`RoadmapGeometry`] per robot: its cell graph, start and goal
//!       "goal_sets" (free motion, optional) bincode of each robot's sorted goal set
//!       "units"    (coordinated tables only) bincode of one [`UnitPlan`] per
//!                  super-robot: its robots and its plan's cells at every boundary
//! ```
//!
//! A *coordinated* table (a component of robots cut into groups, each
//! group's selected strategy run as one super-robot's plan) lists the
//! component's robots (up to 64) and poses as any fixed-path table, but its
//! entry sections are over the super-robots (at most 8): N in "losses" and
//! "actions" is their count, action 1 runs the next stage of the
//! super-robot's plan, and a joint state is the stage boundary each plan
//! stands at (index lexicographic over the super-robots). Its view maps
//! robots' cells to that state and back through the plans, so every lookup
//! answers per robot as in any table; loss vectors per robot are walked out.
//!
//! A *navigation-function* table (roadmap and free-motion problems only)
//! replaces the four entry sections by three:
//!
//! ```text
//!       "navigation" u32 × N       the whole weights β it was built for
//!       "cost"       u32 × states  Σ βᵢ·Lᵢ of the state's one strategy (u32::MAX: none)
//!       "policy"     u16 × states  its joint action, packed: Σ aᵢ·Πₖ₍ₖ>ᵢ₎ rₖ with
//!                                  rᵢ = 1 + the most steps out of one of robot i's cells
//! ```
//!
//! Its view answers the same lookups: a reached state has one entry (global
//! index = the state), its action bytes unpack from the policy, every move
//! continues at the successor's one entry and halting every robot ends it;
//! loss vectors are walked out (see [`TableView::entry_losses`]).
//! [`select::select`] takes that one entry whatever the weights.
//!
//! State index is lexicographic over the robots' cells, robot 0 most
//! significant. Fixed-path tables have one move per robot (1 = advance one
//! cell; start = every robot at cell 0, goal = every robot at its last cell).
//! Roadmap tables add the "roadmap" section: action k > 0 moves a robot along
//! the k-th step out of its cell, and start and goal cells are recorded per
//! robot. The section is small (it grows with cells, not joint states) and is
//! decoded and checked once when the layout is parsed.
//!
//! A fleet of independent groups is stored as a *table set*, one such table
//! per group ([`set`]).
//!
//! [`TableView::parse`] checks the header, the metadata and every section's
//! bounds in time independent of the table's size; every offset and
//! next-index is checked again when a lookup follows it. The body checksum is
//! verified by [`TableView::verify_body`] (done when loading a file).

mod header;
mod meta;
pub mod select;
pub mod set;
mod view;
mod write;

pub use header::{FORMAT_VERSION, HEADER_LEN, MAGIC, SET_MAGIC};

/// The next-index of an entry with no continuation: the goal's halt-all.
pub const NO_NEXT: u16 = u16::MAX;

/// A navigation-function table's cost at a joint state with no strategy.
pub const NAV_UNREACHABLE: u32 = u32::MAX;
pub use meta::{ProblemKind, RobotMeta, Section, ShapeMeta, ShapeMetaError, TableMeta, UnitPlan};
pub use set::{set_to_bytes, FleetBuf, FleetLayout, GroupLayout, SetGroup, SetMeta};
pub use view::{
    BadAction, TableBuf, TableFileError, TableLayout, TableLoadError, TableLookupError, TableView,
};
pub use write::{
    to_bytes, write, write_bytes_file, write_file, NavArrays, TableArrays, TableBody, TableParts,
};
