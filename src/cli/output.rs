//! The JSON that `paracord solve --json` and `paracord inspect --json` print,
//! as typed structs. The same types generate the JSON Schemas in `schemas/`
//! ([`super::schema`]), so a field added here is a field in the schema.
//!
//! The JSON is a contract scripts rely on (docs/reference.md): field names and
//! order, and how numbers are written, must not change.

use schemars::JsonSchema;
use serde::Serialize;

use crate::model::scenario::{CollisionModel, LossConvention};
use crate::table::ProblemKind;

/// What `paracord solve --json` prints (docs/reference.md, "`solve --json` output"): the
/// minimal strategies from one joint state.
#[derive(Debug, Serialize, JsonSchema)]
pub(crate) struct SolveOutput {
    /// Scenario name.
    pub scenario: String,
    /// Robot names.
    pub robots: Vec<String>,
    /// Seconds per stage.
    pub dt: f64,
    /// How collisions between moving robots were judged.
    pub collision_model: CollisionModel,
    /// The joint state the strategies start from, one cell per robot.
    pub from: Vec<u32>,
    /// Weights used for `selected`.
    pub weights: Vec<f64>,
    /// Index into `strategies` of the one minimising the weighted sum (absent when there are none).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "usize")]
    pub selected: Option<usize>,
    /// The minimal strategies, ascending by losses (empty when no
    /// collision-free plan takes every robot to its goal). For a fleet of
    /// several groups: the one joint plan the groups' selected strategies
    /// make.
    pub strategies: Vec<StrategyOutput>,
    /// For a fleet that splits into several groups: each group's robots and
    /// minimal strategies (absent for a fleet that is one group).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub groups: Option<Vec<GroupOutput>>,
    /// For a fleet with a component solved as coordinated groups: per such
    /// component, its groups and the super-robots' minimal schedules.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coordinations: Option<Vec<CoordinationOutput>>,
    /// With `--prioritised`: the priority order the robots were planned in
    /// (names); `strategies` then holds the one prioritised plan.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prioritised: Option<Vec<String>>,
}

/// A component of robots solved as coordinated groups (docs/reference.md,
/// "Coordinated groups").
#[derive(Debug, Serialize, JsonSchema)]
pub(crate) struct CoordinationOutput {
    /// Its groups' robots, by name, in group order (each also in `groups`,
    /// with `exact: false`).
    pub groups: Vec<Vec<String>>,
    /// The super-robots of each level, by their robots' names: level 0 is
    /// `groups`; when one coordination of them all would be too large, each
    /// further level's super-robots are unions of the level below's,
    /// coordinated alone, their selected schedule becoming their plan.
    pub levels: Vec<Vec<Vec<String>>>,
    /// The last level's minimal schedules from the start, ascending by
    /// losses: per schedule, per super-robot of the last level (per group
    /// when there is one level), the stages before its plan is done.
    pub losses: Vec<Vec<u32>>,
    /// Index into `losses` of the schedule the weights select (each
    /// super-robot weighs the sum of its robots' weights); the top-level
    /// joint plan follows it.
    pub selected: usize,
}

/// One group of a fleet of several groups, as `solve --json` prints it.
#[derive(Debug, Serialize, JsonSchema)]
pub(crate) struct GroupOutput {
    /// The group's robots, by name, in scenario order.
    pub robots: Vec<String>,
    /// Whether the group is an independent component of the fleet (its
    /// strategies are exactly those it has alone), else one of a component's
    /// coordinated groups (its strategies are those it has alone, and the
    /// selected one is coordinated with the other groups').
    pub exact: bool,
    /// Index into `strategies` of the one the group's weights select (absent when there are none).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "usize")]
    pub selected: Option<usize>,
    /// The group's minimal strategies from its robots' cells, ascending by
    /// losses; `losses`, `cells` and `poses` list the group's robots in the
    /// order of `robots`.
    pub strategies: Vec<StrategyOutput>,
}

/// One minimal strategy.
#[derive(Debug, Serialize, JsonSchema)]
pub(crate) struct StrategyOutput {
    /// Stages each robot spends before it is at its goal for good.
    pub losses: Vec<u32>,
    /// Joint state at every stage boundary.
    pub cells: Vec<Vec<u32>>,
    /// `[x, y, theta]` of every robot at every stage boundary.
    pub poses: Vec<Vec<[f64; 3]>>,
}

/// Which problem class a table solves, as `inspect` names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, JsonSchema)]
pub(crate) enum ProblemName {
    /// Robots on fixed paths.
    FixedPaths,
    /// Robots on independent roadmaps.
    Roadmaps,
}

impl ProblemName {
    /// The name as printed.
    pub(crate) fn as_str(self) -> &'static str {
        match self {
            ProblemName::FixedPaths => "FixedPaths",
            ProblemName::Roadmaps => "Roadmaps",
        }
    }
}

impl std::fmt::Display for ProblemName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl From<ProblemKind> for ProblemName {
    fn from(p: ProblemKind) -> ProblemName {
        match p {
            ProblemKind::FixedPaths => ProblemName::FixedPaths,
            ProblemKind::Roadmaps => ProblemName::Roadmaps,
        }
    }
}

/// What `paracord inspect --json` prints: what a table file holds.
#[derive(Debug, Serialize, JsonSchema)]
pub(crate) struct InspectOutput {
    /// The table file, as given on the command line.
    pub file: String,
    /// Table format version.
    pub format_version: u32,
    /// Scenario name.
    pub scenario: String,
    /// Hash of the scenario the table was built from: 16 hexadecimal digits.
    #[schemars(regex(pattern = r"^[0-9a-f]{16}$"))]
    pub scenario_hash: String,
    /// Problem class.
    pub problem: ProblemName,
    /// How collisions between moving robots were judged.
    pub collision_model: CollisionModel,
    /// Which loss each robot counts.
    #[schemars(with = "LossConvention")]
    pub loss: String,
    /// Seconds per stage.
    pub dt: f64,
    /// Per robot.
    pub robots: Vec<InspectRobot>,
    /// Default weights.
    pub weights: Vec<f64>,
    /// Joint states.
    pub states: u64,
    /// Joint states where no two robots overlap.
    pub valid_states: u64,
    /// Entries (minimal strategies summed over states).
    pub entries: u64,
    /// The most entries of any one state.
    pub max_entries_per_state: u32,
    /// Size of the table file.
    pub bytes: u64,
    /// Collision checks made while building it.
    pub collision_checks: u64,
    /// Seconds the build took.
    pub build_seconds: f64,
    /// `paracord VERSION`.
    pub built_by: String,
    /// Minimal strategies from the start state.
    pub start_strategies: u64,
    /// For a navigation-function table: the whole weights it was built for
    /// (one strategy per state, chosen by them; `set-weights` is refused).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub navigation_weights: Option<Vec<u32>>,
    /// For a table set: each group's table, in group order (the counts above
    /// are then summed over the groups, and `start_strategies` is the
    /// product of theirs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub groups: Option<Vec<InspectGroup>>,
}

/// One group's table of a table set, in an `inspect --json` report.
#[derive(Debug, Serialize, JsonSchema)]
pub(crate) struct InspectGroup {
    /// Its robots, by name, in scenario order.
    pub robots: Vec<String>,
    /// Joint states of its table.
    pub states: u64,
    /// Joint states whose robots are clear of each other.
    pub valid_states: u64,
    /// Entries (minimal strategies summed over states).
    pub entries: u64,
    /// Bytes of its table.
    pub bytes: u64,
    /// Minimal strategies from its start state.
    pub start_strategies: u64,
    /// For a coordinated table (a component cut into coordinated groups):
    /// its super-robots, each by its robots' names; its strategies are over
    /// these, each robot running its super-robot's plan.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub super_robots: Option<Vec<Vec<String>>>,
}

/// One robot of an `inspect --json` report.
#[derive(Debug, Serialize, JsonSchema)]
pub(crate) struct InspectRobot {
    /// Name.
    pub name: String,
    /// Cells on its path (fixed paths) or in its cell graph (roadmaps).
    pub cells: u32,
    /// Metres per second.
    pub speed: f64,
    /// Its cell in the start state.
    pub start_cell: u32,
    /// Its goal cell.
    pub goal_cell: u32,
    /// Roadmap tables: the robot's roadmap nodes.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "usize")]
    pub roadmap_nodes: Option<usize>,
    /// Roadmap tables: the robot's roadmap edges.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "usize")]
    pub roadmap_edges: Option<usize>,
    /// Tables with goal sets (free motion): the cells of the robot's goal
    /// set, ascending (`goal_cell` is the designated one among them).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Vec<u32>")]
    pub goal_set: Option<Vec<u32>>,
}
