//! Solvers: from a coordination space to the minimal strategies M(s) of every
//! joint state, laid out as the table's arrays.
//!
//! `fixed_path` is the paper's §III dynamic program, `roadmap` the §IV one
//! (label-setting over cycles, after `ideal` has settled the states where
//! no robot hinders another). Both produce the same [`Solution`] shape.
//! `navigation` is the §V weighted navigation function over the roadmap
//! coordination space: one cost and one joint action per joint state
//! ([`navigation::NavSolution`]).

pub mod fixed_path;
mod ideal;
mod joint;
pub mod navigation;
pub mod prioritised;
pub mod roadmap;

/// Each robot's loss in a joint plan under the arrival convention: per
/// robot, the stages before it is at its goal (`goals[r]`) for good.
/// `cells` holds every stage boundary, one cell per robot.
pub fn arrivals(cells: &[Vec<u32>], goals: &[u32]) -> Vec<u32> {
    goals
        .iter()
        .enumerate()
        .map(|(r, &goal)| {
            cells
                .iter()
                .rposition(|b| b[r] != goal)
                .map_or(0, |k| k as u32 + 1)
        })
        .collect()
}

/// `next` value of an entry that has no continuation (the goal's halt-all entry).
pub(crate) const NO_NEXT: u16 = u16::MAX;

/// The minimal strategies of every joint state, as flat arrays.
///
/// Entry `e` of state `s` (state index: lexicographic over the robots'
/// cells, robot 0 most significant) lies at `offsets[s] + e`, for
/// `e < offsets[s+1] - offsets[s]`; its loss vector is
/// `losses[(offsets[s]+e)*N ..][..N]`, its per-robot action bytes
/// `actions[(offsets[s]+e)*N ..][..N]` (0 halt, k > 0 the k-th move: on fixed paths 1 = advance), and `next` is the
/// index of the continuing entry in the successor state. Each state's entries
/// are sorted by loss vector, ascending lexicographically.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Solution {
    /// Number of robots N.
    pub robots: usize,
    /// Cells per robot.
    pub cells: Vec<u32>,
    /// States + 1 entry offsets.
    pub offsets: Vec<u32>,
    /// N losses per entry.
    pub losses: Vec<u32>,
    /// Continuation index per entry.
    pub next: Vec<u16>,
    /// N action bytes per entry.
    pub actions: Vec<u8>,
    /// States whose robots are clear of each other.
    pub valid_states: u64,
    /// Largest number of minimal strategies at one state.
    pub max_entries: u32,
}

impl Solution {
    /// Number of entries (minimal strategies summed over all states).
    pub(crate) fn entries(&self) -> u64 {
        self.next.len() as u64
    }
}

/// Why a solve could not finish.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    /// The scenario is not one this solver handles.
    #[error("{0}")]
    Unsupported(String),
    /// More robots than the solver handles.
    #[error(
        "the solvers handle 1 to {} robots, got {robots}",
        crate::model::scenario::MAX_TABLE_ROBOTS
    )]
    TooManyRobots {
        /// Robots in the scenario.
        robots: usize,
    },
    /// The joint space is larger than one table holds.
    #[error(
        "robots: the coordination space has {} joint states; at most {limit} are supported (raise dt or shorten paths)",
        count(*.states),
        limit = crate::model::scenario::MAX_STATES
    )]
    TooManyStates {
        /// Joint states.
        states: u64,
    },
    /// Robots that meet form one group, and its joint space is larger than
    /// one table holds.
    #[error(
        "robots: {} meet, so they form one group, and its coordination space has {} joint states; at most {limit} are supported (raise dt, shorten their paths, or keep them apart)",
        .robots.join(", "),
        count(*.states),
        limit = crate::model::scenario::MAX_STATES
    )]
    GroupTooLarge {
        /// The group's robots, by name.
        robots: Vec<String>,
        /// Its joint states.
        states: u64,
    },
    /// Robots that meet form one group with more robots than one table holds.
    #[error(
        "robots: {} meet, so they form one group of {} robots; one table holds at most {limit}",
        .robots.join(", "),
        .robots.len(),
        limit = crate::model::scenario::MAX_TABLE_ROBOTS
    )]
    GroupTooManyRobots {
        /// The group's robots, by name.
        robots: Vec<String>,
    },
    /// A component too large for one table could not be solved as
    /// coordinated groups.
    #[error("robots: {}: {why}", .robots.join(", "))]
    CannotCoordinate {
        /// The robots concerned, by name.
        robots: Vec<String>,
        /// Why, naming the groups.
        why: String,
    },
    /// The fleet splits into independent groups, but one table for the
    /// whole fleet would be larger than a table holds.
    #[error(
        "robots: the fleet splits into {} independent groups ({}), but one table for the whole fleet would hold {} robots and {} joint states, more than a table holds (at most {max_robots} robots and {limit} joint states); build it group by group (`paracord build` without --joint writes a table set, `paracord solve` lists each group's strategies)",
        .groups.len(),
        list_groups(.groups),
        .groups.iter().map(Vec::len).sum::<usize>(),
        count(*.states),
        max_robots = crate::model::scenario::MAX_TABLE_ROBOTS,
        limit = crate::model::scenario::MAX_STATES
    )]
    SplitsIntoGroups {
        /// Each group's robots, by name.
        groups: Vec<Vec<String>>,
        /// Joint states of the whole fleet.
        states: u64,
    },
    /// More entries than a table can index.
    #[error("the table would hold more than {entries} entries, more than a table can index")]
    TooManyEntries {
        /// Entries reached.
        entries: u64,
    },
    /// One state has more minimal strategies than an entry index can hold.
    #[error("joint state {state:?} has {count} minimal strategies, more than a table can index")]
    TooManyStrategies {
        /// The state.
        state: Vec<u32>,
        /// Its strategy count.
        count: usize,
    },
}

/// A joint-state count as a message gives it: "more than 18446744073709551615"
/// when the product saturated.
pub(crate) fn count(states: u64) -> String {
    match states {
        u64::MAX => format!("more than {}", u64::MAX),
        n => n.to_string(),
    }
}

/// Groups of robots as a message names them: `[r0, r1], [r2]`.
pub(crate) fn list_groups(groups: &[Vec<String>]) -> String {
    groups
        .iter()
        .map(|g| format!("[{}]", g.join(", ")))
        .collect::<Vec<_>>()
        .join(", ")
}
