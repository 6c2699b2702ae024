//! Scenario files: the JSON form of docs/reference.md, parsed and validated once
//! into a [`Scenario`] that cannot be invalid.
//!
//! [`ScenarioFile`] mirrors the JSON exactly (it is also the source of the JSON
//! Schema in `schemas/scenario.schema.json`); [`Scenario`] is the checked form
//! the rest of the library works with.

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path as FsPath;
use std::sync::Arc;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::model::geometry::{Path, Pose, Shape};
use crate::model::math::Real;
use crate::model::roadmap::{Roadmap, RobotRoadmap};

/// The most robots one scenario may hold: a fleet of several independent
/// groups ([`crate::build::groups`]) may be larger than one table.
pub const MAX_ROBOTS: usize = 64;

/// The most robots one table (one group of robots that meet) may hold: its
/// coordination space grows as the product of the robots' cell counts, and
/// joint actions as 2^N.
pub const MAX_TABLE_ROBOTS: usize = 8;

/// The most joint states a table may have.
pub const MAX_STATES: u64 = 1 << 31;

/// How collisions between moving robots are judged (docs/design.md, "The model").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CollisionModel {
    /// Robots move in one clock; a transition is invalid if they overlap at any instant.
    #[default]
    Synchronous,
    /// A transition is invalid if the regions the robots sweep during the stage overlap,
    /// whatever their relative timing: plans stay collision-free when a robot is late.
    DelayRobust,
}

impl CollisionModel {
    /// The name used in scenario files and JSON output.
    pub(crate) fn as_str(self) -> &'static str {
        match self {
            CollisionModel::Synchronous => "synchronous",
            CollisionModel::DelayRobust => "delay_robust",
        }
    }
}

impl fmt::Display for CollisionModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A scenario file exactly as written (docs/reference.md, "Scenario file").
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(title = "paracord scenario")]
pub struct ScenarioFile {
    /// Name of the scenario, copied into tables and reports.
    pub name: String,
    /// Seconds per stage; must be > 0.
    pub dt: f64,
    /// `synchronous` (default) or `delay_robust`.
    #[serde(default)]
    pub collision_model: CollisionModel,
    /// The robots, at least one.
    pub robots: Vec<RobotFile>,
    /// Default priorities: one positive number per robot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<Vec<f64>>,
    /// Named roadmaps that robots refer to with `"roadmap": "NAME"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roadmaps: Option<BTreeMap<String, RoadmapFile>>,
    /// `time_away` (default, the paper's) or `arrival` (multi-agent path
    /// finding's sum-of-costs convention). On fixed paths the two coincide.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loss: Option<LossConvention>,
    /// Free motion: the bounded workspace (with convex obstacles) that
    /// free-motion robots (`start: [x, y]` and a `goal` region) move in.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub workspace: Option<WorkspaceFile>,
    /// Free motion: each robot's lattice, `grid4` (default: 4 headings) or
    /// `hex` (6 headings), anchored at its start with spacing speed * dt.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lattice: Option<LatticeKind>,
    /// Build the paper's weighted navigation function for these weights
    /// instead of the Pareto table (roadmap and free-motion scenarios, loss
    /// `time_away`): one cost and one joint action per joint state.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objective: Option<ObjectiveFile>,
}

/// What a navigation-function table minimises (docs/reference.md, "The navigation function").
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveFile {
    /// One whole number 1..=10000 per robot: the table minimises Σ βᵢ·Lᵢ.
    pub weights: Vec<f64>,
}

/// The largest weight of a navigation function (so that no cost overflows).
pub const MAX_NAV_WEIGHT: u32 = 10_000;

/// The workspace of free-motion robots (docs/reference.md, "Free-motion scenarios").
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WorkspaceFile {
    /// `[[xmin, ymin], [xmax, ymax]]`: every point of a robot's body stays inside.
    pub bounds: [[f64; 2]; 2],
    /// Convex obstacles, each a list of vertices `[x, y]` counter-clockwise;
    /// give a non-convex obstacle as several convex ones.
    #[serde(default)]
    pub obstacles: Vec<Vec<[f64; 2]>>,
}

/// The lattice free-motion robots move on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
pub enum LatticeKind {
    /// Square lattice: points start + h * (a, b), 4 headings.
    #[default]
    #[serde(rename = "grid4")]
    Grid4,
    /// Hexagonal lattice: points start + h * (a + b / 2, b * sqrt(3) / 2), 6 headings.
    #[serde(rename = "hex")]
    Hex,
}

/// Where a robot starts: a roadmap node's name, or `[x, y]` for a free-motion robot.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(untagged)]
pub enum StartFile {
    /// Roadmap node the robot starts at.
    Node(String),
    /// Free motion: the point `[x, y]` the robot starts at (its lattice's anchor).
    Point([f64; 2]),
}

impl<'de> Deserialize<'de> for StartFile {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = StartFile;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a roadmap node's name, or [x, y] for a free-motion robot")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<StartFile, E> {
                Ok(StartFile::Node(v.to_string()))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<StartFile, A::Error> {
                <[f64; 2]>::deserialize(serde::de::value::SeqAccessDeserializer::new(seq))
                    .map(StartFile::Point)
            }
        }
        d.deserialize_any(V)
    }
}

/// Where a robot must end: a roadmap node's name, or a goal region for a free-motion robot.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(untagged)]
pub enum GoalFile {
    /// Roadmap node the robot must reach.
    Node(String),
    /// Free motion: the region its goal set of cells lies in.
    Region(GoalRegionFile),
}

impl<'de> Deserialize<'de> for GoalFile {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = GoalFile;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a roadmap node's name, or a goal region { \"center\": [x, y], \"radius\": r } or { \"polygon\": [[x, y], ...] }")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<GoalFile, E> {
                Ok(GoalFile::Node(v.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<GoalFile, A::Error> {
                GoalRegionFile::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(GoalFile::Region)
            }
        }
        d.deserialize_any(V)
    }
}

/// A goal region: a disc (`center` and `radius`) or a convex polygon (`polygon`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GoalRegionFile {
    /// Disc: its centre `[x, y]` (with `radius`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<[f64; 2]>,
    /// Disc: its radius, > 0; a lattice point at distance <= radius from the centre is in the goal set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Polygon: convex, counter-clockwise vertices `[x, y]`; a lattice point inside or on it is in the goal set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polygon: Option<Vec<[f64; 2]>>,
}

/// Which loss each robot counts (docs/reference.md, "Roadmap scenarios").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum LossConvention {
    /// A stage costs a robot unless it begins the stage at its goal and stays there.
    #[default]
    TimeAway,
    /// A robot's loss is the stage of its final arrival at its goal.
    Arrival,
}

impl LossConvention {
    /// The name used in scenario files and JSON output.
    pub(crate) fn as_str(self) -> &'static str {
        match self {
            LossConvention::TimeAway => "time_away",
            LossConvention::Arrival => "arrival",
        }
    }
}

/// A roadmap: named nodes and undirected edges between them.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RoadmapFile {
    /// Node name → `[x, y]`.
    pub nodes: BTreeMap<String, [f64; 2]>,
    /// Edges `[from, to]` (a straight segment) or `[from, to, [[x, y], ...]]`
    /// (a polyline through the given intermediate points).
    #[schemars(with = "Vec<EdgeSchema>")]
    pub edges: Vec<EdgeFile>,
}

/// One roadmap edge: `[from, to]` or `[from, to, [[x, y], ...]]`.
#[derive(Clone, Debug, PartialEq)]
pub struct EdgeFile {
    /// Node it starts at (its cells are cut from here).
    pub from: String,
    /// Node it ends at.
    pub to: String,
    /// Intermediate points, in order from `from` to `to`.
    pub via: Vec<[f64; 2]>,
}

/// The JSON Schema shape of [`EdgeFile`].
#[derive(JsonSchema)]
#[serde(untagged)]
#[allow(dead_code)]
enum EdgeSchema {
    /// `[from, to]`: a straight segment.
    Straight(String, String),
    /// `[from, to, [[x, y], ...]]`: a polyline.
    Polyline(String, String, Vec<[f64; 2]>),
}

impl Serialize for EdgeFile {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeSeq;
        let mut seq = s.serialize_seq(Some(if self.via.is_empty() { 2 } else { 3 }))?;
        seq.serialize_element(&self.from)?;
        seq.serialize_element(&self.to)?;
        if !self.via.is_empty() {
            seq.serialize_element(&self.via)?;
        }
        seq.end()
    }
}

impl<'de> Deserialize<'de> for EdgeFile {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = EdgeFile;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an edge [from, to] or [from, to, [[x, y], ...]]")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<EdgeFile, A::Error> {
                use serde::de::Error;
                let from: String = seq
                    .next_element()?
                    .ok_or_else(|| A::Error::invalid_length(0, &self))?;
                let to: String = seq
                    .next_element()?
                    .ok_or_else(|| A::Error::invalid_length(1, &self))?;
                let via: Vec<[f64; 2]> = seq.next_element()?.unwrap_or_default();
                if seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    return Err(A::Error::invalid_length(4, &self));
                }
                Ok(EdgeFile { from, to, via })
            }
        }
        d.deserialize_seq(V)
    }
}

/// A robot's roadmap: the name of a top-level one, or one given inline.
#[derive(Clone, Debug, Serialize, JsonSchema)]
#[serde(untagged)]
pub enum RoadmapRef {
    /// The name of an entry of the scenario's `roadmaps`.
    Named(String),
    /// A roadmap of this robot's own.
    Inline(RoadmapFile),
}

impl<'de> Deserialize<'de> for RoadmapRef {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = RoadmapRef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("the name of a roadmap in `roadmaps`, or a roadmap object { \"nodes\": ..., \"edges\": ... }")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<RoadmapRef, E> {
                Ok(RoadmapRef::Named(v.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<RoadmapRef, A::Error> {
                RoadmapFile::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(RoadmapRef::Inline)
            }
        }
        d.deserialize_any(V)
    }
}

/// One robot of a scenario file.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// Unique, non-empty name.
    pub name: String,
    /// The robot's body in its own frame.
    pub shape: ShapeFile,
    /// Metres per second while moving; must be > 0.
    pub speed: f64,
    /// A fixed path: waypoints `[x, y]` (heading 0) or `[x, y, theta]`
    /// (heading in radians, interpolated linearly in arc length along each
    /// segment). At least two. Give either `path` or `roadmap`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(inner(length(min = 2, max = 3)))]
    pub path: Option<Vec<Vec<f64>>>,
    /// A roadmap to move on instead of a fixed path: the name of an entry of
    /// `roadmaps`, or a roadmap object of this robot's own. Needs `start` and `goal`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roadmap: Option<RoadmapRef>,
    /// Roadmap node the robot starts at; or, for a free-motion robot (no
    /// `path`, no `roadmap`), the point `[x, y]` it starts at.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<StartFile>,
    /// Roadmap node the robot must reach; or, for a free-motion robot, its
    /// goal region `{ "center": [x, y], "radius": r }` or `{ "polygon": [[x, y], ...] }`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal: Option<GoalFile>,
}

/// A robot body: a disc or a convex polygon.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeFile {
    /// A disc centred on the robot's reference point.
    Disc(DiscFile),
    /// A convex polygon, vertices counter-clockwise, in the robot's frame.
    Polygon(PolygonFile),
}

/// `{ "radius": r }`.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DiscFile {
    /// Radius in metres; must be > 0.
    pub radius: f64,
}

/// `{ "vertices": [[x, y], ...] }`.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PolygonFile {
    /// At least three vertices, convex, counter-clockwise.
    pub vertices: Vec<[f64; 2]>,
}

/// A validated robot.
#[derive(Clone, Debug)]
pub struct Robot {
    /// Unique name.
    pub name: String,
    /// Body.
    pub shape: Shape,
    /// Metres per second.
    pub speed: Real,
    /// Where it moves: a fixed path or a roadmap.
    pub route: Route,
}

/// Where a robot moves.
#[derive(Clone, Debug)]
pub enum Route {
    /// Along a fixed path, forward only (paper §III).
    Path(Path),
    /// On a roadmap, from a start node to a goal node (paper §IV).
    Roadmap(RobotRoadmap),
}

impl Robot {
    /// The fixed path, for a robot on one.
    pub fn path(&self) -> Option<&Path> {
        match &self.route {
            Route::Path(p) => Some(p),
            Route::Roadmap(_) => None,
        }
    }

    /// Pose where the robot starts.
    pub(crate) fn start_pose(&self) -> Pose {
        match &self.route {
            Route::Path(p) => p.start_pose(),
            Route::Roadmap(r) => node_pose(r, r.start),
        }
    }

    /// Pose where the robot must end.
    pub(crate) fn goal_pose(&self) -> Pose {
        match &self.route {
            Route::Path(p) => p.end_pose(),
            Route::Roadmap(r) => node_pose(r, r.goal),
        }
    }
}

/// Pose of a robot standing on roadmap node `n`: the heading its first
/// incident edge gives there (0 on plain roadmaps).
fn node_pose(r: &RobotRoadmap, n: usize) -> Pose {
    for e in &r.map.edges {
        if e.from == n {
            return e.path.start_pose();
        }
        if e.to == n {
            return e.path.end_pose();
        }
    }
    let at = r.map.nodes[n].at;
    Pose {
        x: at[0],
        y: at[1],
        theta: 0.0,
    }
}

/// A validated scenario: every field checked, robots clear of each other at
/// their starts and goals.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Name from the file.
    pub name: String,
    /// Seconds per stage.
    pub dt: Real,
    /// How collisions are judged.
    pub collision_model: CollisionModel,
    /// The robots, in file order.
    pub robots: Vec<Robot>,
    /// Which loss each robot counts.
    pub loss: LossConvention,
    /// Default priorities, one per robot (all 1 when the file gives none).
    pub weights: Vec<Real>,
    /// Weights of the navigation function to build instead of the Pareto
    /// table (from `objective`, or `paracord build --weights`).
    pub objective: Option<Vec<u32>>,
    /// FNV-1a hash of the canonical JSON of the file, recorded in tables.
    pub hash: u64,
}

impl Scenario {
    /// The scenario cut down to `robots` (indices, ascending): their robots,
    /// weights and objective, everything else as it is (name and hash
    /// included, so a group's table names the fleet's scenario).
    pub fn subset(&self, robots: &[usize]) -> Scenario {
        Scenario {
            name: self.name.clone(),
            dt: self.dt,
            collision_model: self.collision_model,
            robots: robots.iter().map(|&r| self.robots[r].clone()).collect(),
            loss: self.loss,
            weights: robots.iter().map(|&r| self.weights[r]).collect(),
            objective: self
                .objective
                .as_ref()
                .map(|w| robots.iter().map(|&r| w[r]).collect()),
            hash: self.hash,
        }
    }

    /// Whether this is a roadmap scenario (some robot moves on a roadmap;
    /// fixed-path robots then take part as one-edge roadmaps).
    pub(crate) fn is_roadmap(&self) -> bool {
        self.robots.iter().any(|r| matches!(r.route, Route::Roadmap(_)))
    }
}

/// One problem found in a scenario: where, and what.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// Field path such as `robots[1].speed`.
    pub field: String,
    /// What is wrong, naming the value.
    pub message: String,
}

/// Why a scenario could not be loaded. Displays as one line per problem,
/// each starting with the file name.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: cannot read the scenario: {error}")]
    Read {
        /// File name as given.
        file: String,
        /// The I/O error.
        error: std::io::Error,
    },
    /// The JSON is malformed, has an unknown field or a value of the wrong type.
    #[error("{file}: {}{message}", if path.is_empty() || path == "." { String::new() } else { format!("{path}: ") })]
    Parse {
        /// File name as given.
        file: String,
        /// Field path where parsing stopped.
        path: String,
        /// The parser's message.
        message: String,
    },
    /// The JSON parsed but some values are invalid.
    #[error("{}", problems.iter().map(|p| format!("{file}: {}: {}", p.field, p.message)).collect::<Vec<_>>().join("\n"))]
    Invalid {
        /// File name as given.
        file: String,
        /// Every problem found, in file order.
        problems: Vec<Problem>,
    },
}

impl ScenarioError {
    /// The problems of an `Invalid` error (empty for other kinds).
    pub fn problems(&self) -> &[Problem] {
        match self {
            ScenarioError::Invalid { problems, .. } => problems,
            _ => &[],
        }
    }
}

/// Reads and validates a scenario file.
pub fn load(file: &FsPath) -> Result<Scenario, ScenarioError> {
    let label = file.display().to_string();
    let text = std::fs::read_to_string(file).map_err(|error| ScenarioError::Read {
        file: label.clone(),
        error,
    })?;
    parse(&label, &text)
}

/// Parses and validates scenario JSON; `label` names the source in errors.
pub fn parse(label: &str, text: &str) -> Result<Scenario, ScenarioError> {
    let parse_error = |path: String, message: String| ScenarioError::Parse {
        file: label.to_string(),
        path,
        message,
    };
    match text.trim_start().chars().next() {
        Some('{') => {}
        Some(_) => {
            return Err(parse_error(
                String::new(),
                "a scenario is a JSON object ({ \"name\": ..., \"dt\": ..., \"robots\": [...] })".into(),
            ))
        }
        None => return Err(parse_error(String::new(), "the file is empty".into())),
    }
    let mut de = serde_json::Deserializer::from_str(text);
    let raw: ScenarioFile = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        // serde_path_to_error marks a position it cannot name with `?`.
        let path = e.path().to_string().replace(".?", "").replace('?', "");
        parse_error(path, e.inner().to_string())
    })?;
    de.end()
        .map_err(|e| parse_error(String::new(), format!("unexpected text after the scenario: {e}")))?;
    validate(label, &raw)
}

/// Validates a parsed scenario file into a [`Scenario`], reporting every problem found.
pub(crate) fn validate(label: &str, raw: &ScenarioFile) -> Result<Scenario, ScenarioError> {
    let mut problems: Vec<Problem> = Vec::new();

    if raw.name.trim().is_empty() {
        bad(&mut problems, "name".into(), "must not be empty".into());
    }
    if !(raw.dt.is_finite() && raw.dt > 0.0) {
        bad(&mut problems, "dt".into(), format!("must be > 0, got {}", raw.dt));
    }
    if raw.robots.is_empty() {
        bad(
            &mut problems,
            "robots".into(),
            "must list at least one robot".into(),
        );
    }
    if raw.robots.len() > MAX_ROBOTS {
        bad(
            &mut problems,
            "robots".into(),
            format!(
                "at most {MAX_ROBOTS} robots are supported, got {}",
                raw.robots.len()
            ),
        );
    }

    let mut maps: BTreeMap<String, Option<Arc<Roadmap>>> = BTreeMap::new();
    for (name, file) in raw.roadmaps.iter().flatten() {
        let map = crate::model::roadmap::check(&format!("roadmaps.{name}"), file, &mut problems);
        maps.insert(name.clone(), map.map(Arc::new));
    }

    // Free motion: which robots are free-motion robots, and their workspace.
    let free: Vec<bool> = raw.robots.iter().map(is_free).collect();
    let any_free = free.iter().any(|f| *f);
    let workspace = match &raw.workspace {
        Some(w) => crate::model::free::check_workspace("workspace", w, &mut problems),
        None => None,
    };
    if any_free && raw.workspace.is_none() {
        bad(
            &mut problems,
            "workspace".into(),
            "missing: free-motion robots (start [x, y] and a goal region) move in a workspace { \"bounds\": [[xmin, ymin], [xmax, ymax]], \"obstacles\": [...] }".into(),
        );
    }
    if !any_free && !raw.robots.is_empty() {
        for (field, given) in [
            ("workspace", raw.workspace.is_some()),
            ("lattice", raw.lattice.is_some()),
        ] {
            if given {
                bad(
                    &mut problems,
                    field.into(),
                    "only free-motion robots (start [x, y] and a goal region) use it; this scenario has none"
                        .into(),
                );
            }
        }
    }
    if any_free && free.iter().any(|f| !*f) {
        let names = |want: bool| {
            raw.robots
                .iter()
                .zip(&free)
                .filter(|(_, f)| **f == want)
                .map(|(r, _)| r.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        bad(
            &mut problems,
            "robots".into(),
            format!(
                "free-motion robots ({}) and robots on fixed paths or roadmaps ({}) cannot share a scenario; give every robot start [x, y] and a goal region",
                names(true),
                names(false)
            ),
        );
    }
    let lattice = raw.lattice.unwrap_or_default();

    let mut robots = Vec::with_capacity(raw.robots.len());
    for (i, r) in raw.robots.iter().enumerate() {
        let at = format!("robots[{i}]");
        if r.name.trim().is_empty() {
            bad(&mut problems, format!("{at}.name"), "must not be empty".into());
        } else if let Some(j) = raw.robots[..i].iter().position(|o| o.name == r.name) {
            bad(
                &mut problems,
                format!("{at}.name"),
                format!("duplicate robot name {:?} (also robots[{j}])", r.name),
            );
        }
        if !(r.speed.is_finite() && r.speed > 0.0) {
            bad(
                &mut problems,
                format!("{at}.speed"),
                format!("must be > 0, got {}", r.speed),
            );
        }
        let shape = match &r.shape {
            ShapeFile::Disc(d) => {
                if d.radius.is_finite() && d.radius > 0.0 {
                    Some(Shape::disc(d.radius))
                } else {
                    bad(
                        &mut problems,
                        format!("{at}.shape.disc.radius"),
                        format!("must be > 0, got {}", d.radius),
                    );
                    None
                }
            }
            ShapeFile::Polygon(p) => match Shape::convex_polygon(&p.vertices) {
                Ok(s) => Some(s),
                Err(e) => {
                    bad(
                        &mut problems,
                        format!("{at}.shape.polygon.vertices"),
                        e.to_string(),
                    );
                    None
                }
            },
        };
        let route = if free[i] {
            let h = r.speed * raw.dt;
            match (&shape, &workspace) {
                (Some(shape), Some(ws)) if h.is_finite() && h > 0.0 => {
                    free_route(&at, r, shape, h, lattice, ws, &mut problems)
                }
                _ => {
                    // Its lattice cannot be laid out; still check its fields.
                    free_fields(&at, r, &mut problems);
                    None
                }
            }
        } else {
            route_of(&at, r, &maps, &mut problems)
        };
        // A robot needs a second cell: a table's robot has at least two
        // (a roadmap of one node, or a lattice of one cell, has one).
        let route = match route {
            Some(Route::Roadmap(m)) if m.map.nodes.len() < 2 => {
                problems.push(Problem {
                    field: at.clone(),
                    message: format!(
                        "{} holds a single {}, where the robot starts and ends: a robot needs at least two cells",
                        m.map.label,
                        if free[i] { "lattice cell" } else { "node" }
                    ),
                });
                None
            }
            other => other,
        };
        if let (Some(shape), Some(route)) = (shape, route) {
            robots.push(Robot {
                name: r.name.clone(),
                shape,
                speed: r.speed,
                route,
            });
        }
    }
    if robots.iter().any(|r| matches!(r.route, Route::Roadmap(_))) {
        // Fixed-path robots in a roadmap scenario move on their path as a
        // one-edge roadmap (so they may also back up).
        for r in &mut robots {
            if let Route::Path(p) = &r.route {
                let map = Roadmap::from_path(format!("{}.path", r.name), p.clone());
                r.route = Route::Roadmap(RobotRoadmap {
                    map: Arc::new(map),
                    start: 0,
                    goal: 1,
                    goals: vec![1],
                });
            }
        }
    }

    let weights = match &raw.weights {
        None => vec![1.0; raw.robots.len()],
        Some(w) => {
            if w.len() != raw.robots.len() {
                bad(
                    &mut problems,
                    "weights".into(),
                    format!(
                        "needs one weight per robot ({}), got {}",
                        raw.robots.len(),
                        w.len()
                    ),
                );
            }
            for (i, x) in w.iter().enumerate() {
                if !(x.is_finite() && *x > 0.0) {
                    bad(
                        &mut problems,
                        format!("weights[{i}]"),
                        format!("must be > 0, got {x}"),
                    );
                }
            }
            w.clone()
        }
    };

    if problems.is_empty() && any_free {
        let cells: Vec<u64> = robots
            .iter()
            .map(|r| match &r.route {
                Route::Roadmap(m) => m.map.nodes.len() as u64,
                Route::Path(_) => 0,
            })
            .collect();
        let states = cells.iter().fold(1u64, |s, c| s.saturating_mul(*c));
        if states > MAX_STATES {
            let each: Vec<String> = robots
                .iter()
                .zip(&cells)
                .map(|(r, c)| format!("{}: {c} cells", r.name))
                .collect();
            bad(
                &mut problems,
                "robots".into(),
                format!(
                    "the joint lattice has {states} joint states ({}); at most {MAX_STATES} are supported (raise dt or speed, or shrink the workspace)",
                    each.join(", ")
                ),
            );
        }
        let total: u64 = cells.iter().sum();
        if total > crate::model::free::MAX_FREE_CELLS {
            let each: Vec<String> = robots
                .iter()
                .zip(&cells)
                .map(|(r, c)| format!("{}: {c}", r.name))
                .collect();
            bad(
                &mut problems,
                "robots".into(),
                format!(
                    "the lattices hold {total} cells in all ({}); at most {} are supported, since a table records every cell's steps (raise dt or speed, or shrink the workspace)",
                    each.join(", "),
                    crate::model::free::MAX_FREE_CELLS
                ),
            );
        }
        if problems.is_empty() {
            designate_goals(&mut robots);
        }
    }

    if problems.is_empty() && !any_free {
        // Size of the coordination space, before any geometry is computed.
        let mut counts: Vec<u64> = Vec::with_capacity(robots.len());
        for (i, r) in robots.iter().enumerate() {
            let (cells, field) = match &r.route {
                Route::Path(p) => (
                    crate::model::cells::cell_count(p.length(), r.speed, raw.dt),
                    "path",
                ),
                // Saturating: a route far too long for its step says so
                // below instead of overflowing.
                Route::Roadmap(m) => (
                    m.map
                        .edges
                        .iter()
                        .map(|e| crate::model::cells::cell_count(e.path.length(), r.speed, raw.dt) - 1)
                        .fold(m.map.nodes.len() as u64, u64::saturating_add)
                        .saturating_sub(1),
                    "roadmap",
                ),
            };
            if cells > u32::MAX as u64 {
                bad(
                    &mut problems,
                    format!("robots[{i}].{field}"),
                    format!(
                        "gives {cells} cells at speed {} and dt {}; too many",
                        r.speed, raw.dt
                    ),
                );
            }
            counts.push(cells.saturating_add(1));
        }
        // A fleet larger than one table may still split into independent
        // groups, which only its pairwise tables tell (the build decides,
        // build::groups); a pair larger than a table is refused here, since
        // its pairwise table alone would be that large.
        let states = counts.iter().fold(1u64, |s, c| s.saturating_mul(*c));
        let pair_too_large = (0..counts.len())
            .any(|a| (a + 1..counts.len()).any(|b| counts[a].saturating_mul(counts[b]) > MAX_STATES));
        if states > MAX_STATES && (pair_too_large || robots.len() < 2) {
            bad(&mut problems,
                "robots".into(),
                format!(
                    "the coordination space has {states} joint states; at most {MAX_STATES} are supported (raise dt or shorten paths)"
                ),
            );
        }
    }

    if problems.is_empty() {
        // Robots must be clear of each other where they start and where they stop.
        for a in 0..robots.len() {
            for b in a + 1..robots.len() {
                // Free-motion robots have goal sets: only their starts must be apart.
                let checks: &[(&str, usize)] = if any_free {
                    &[("start", 0)]
                } else {
                    &[("start", 0), ("goal", 1)]
                };
                for &(what, pick) in checks {
                    let pose = |r: &Robot| if pick == 0 { r.start_pose() } else { r.goal_pose() };
                    let (pa, pb) = (pose(&robots[a]), pose(&robots[b]));
                    if !crate::model::geometry::static_clear(&robots[a].shape, &pa, &robots[b].shape, &pb) {
                        bad(
                            &mut problems,
                            "robots".into(),
                            format!(
                                "robots {} and {} overlap at their {what} positions",
                                robots[a].name, robots[b].name
                            ),
                        );
                    }
                }
            }
        }
    }

    let objective = raw.objective.as_ref().and_then(|o| {
        let mut problems_here = Vec::new();
        let w = objective_weights(&o.weights, &mut problems_here);
        if !raw.robots.is_empty() && o.weights.len() != raw.robots.len() {
            problems_here.push(Problem {
                field: "objective.weights".into(),
                message: format!(
                    "needs one weight per robot ({}), got {}",
                    raw.robots.len(),
                    o.weights.len()
                ),
            });
        }
        if raw.loss == Some(LossConvention::Arrival) {
            problems_here.push(Problem {
                field: "objective".into(),
                message: "a navigation function needs loss \"time_away\" (with \"arrival\" a stage's cost depends on the future); drop the objective to build the Pareto table".into(),
            });
        }
        if !robots.is_empty() && !robots.iter().any(|r| matches!(r.route, Route::Roadmap(_))) {
            problems_here.push(Problem {
                field: "objective".into(),
                message: "a navigation function needs robots on roadmaps or in free motion; these are on fixed paths, whose Pareto table is small".into(),
            });
        }
        let ok = problems_here.is_empty();
        problems.extend(problems_here);
        w.filter(|_| ok)
    });

    if !problems.is_empty() {
        return Err(ScenarioError::Invalid {
            file: label.to_string(),
            problems,
        });
    }
    let canonical = serde_json::to_vec(raw).unwrap_or_default();
    Ok(Scenario {
        name: raw.name.clone(),
        dt: raw.dt,
        collision_model: raw.collision_model,
        robots,
        loss: raw.loss.unwrap_or_default(),
        weights,
        objective,
        hash: fnv1a64(&canonical),
    })
}

/// Checks a navigation function's weights: whole numbers 1..=[`MAX_NAV_WEIGHT`],
/// each problem named `objective.weights[i]`; `None` after adding problems.
pub(crate) fn objective_weights(weights: &[f64], problems: &mut Vec<Problem>) -> Option<Vec<u32>> {
    let mut out = Vec::with_capacity(weights.len());
    for (i, w) in weights.iter().enumerate() {
        if w.fract() == 0.0 && *w >= 1.0 && *w <= MAX_NAV_WEIGHT as f64 {
            out.push(*w as u32);
        } else {
            problems.push(Problem {
                field: format!("objective.weights[{i}]"),
                message: format!("must be a whole number 1..={MAX_NAV_WEIGHT}, got {w}"),
            });
        }
    }
    (out.len() == weights.len()).then_some(out)
}

/// The route of robot file `r` (at field path `at`), or `None` after adding its problems.
fn route_of(
    at: &str,
    r: &RobotFile,
    maps: &BTreeMap<String, Option<Arc<Roadmap>>>,
    problems: &mut Vec<Problem>,
) -> Option<Route> {
    let mut bad = |field: String, message: String| problems.push(Problem { field, message });
    match (&r.path, &r.roadmap) {
        (Some(_), Some(_)) => {
            bad(
                at.to_string(),
                "gives both a path and a roadmap; a robot follows one of them".into(),
            );
            None
        }
        (None, None) => {
            bad(
                at.to_string(),
                "needs a `path` (fixed path), a `roadmap` with `start` and `goal`, or (free motion) `start: [x, y]` and a `goal` region".into(),
            );
            None
        }
        (Some(path), None) => {
            for (field, v) in [
                ("start", node_name_start(&r.start)),
                ("goal", node_name_goal(&r.goal)),
            ] {
                if let Some(v) = v {
                    bad(
                        format!("{at}.{field}"),
                        format!("{v:?}: start and goal nodes are for robots on roadmaps; this robot has a fixed path"),
                    );
                }
            }
            match Path::from_waypoints(path) {
                Ok(p) => Some(Route::Path(p)),
                Err((k, msg)) => {
                    let field = match k {
                        Some(k) => format!("{at}.path[{k}]"),
                        None => format!("{at}.path"),
                    };
                    bad(field, msg);
                    None
                }
            }
        }
        (None, Some(rm)) => {
            let map: Arc<Roadmap> = match rm {
                RoadmapRef::Named(name) => match maps.get(name) {
                    Some(Some(m)) => m.clone(),
                    // Its own problems are already reported.
                    Some(None) => return None,
                    None => {
                        let known: Vec<&str> = maps.keys().map(|k| k.as_str()).collect();
                        bad(
                            format!("{at}.roadmap"),
                            if known.is_empty() {
                                format!("unknown roadmap {name:?}: the scenario declares no `roadmaps`")
                            } else {
                                format!("unknown roadmap {name:?} (roadmaps: {})", known.join(", "))
                            },
                        );
                        return None;
                    }
                },
                RoadmapRef::Inline(file) => {
                    let mut own = Vec::new();
                    let m = crate::model::roadmap::check(&format!("{at}.roadmap"), file, &mut own);
                    let failed = m.is_none();
                    for p in own {
                        bad(p.field, p.message);
                    }
                    if failed {
                        return None;
                    }
                    Arc::new(m?)
                }
            };
            let mut node = |field: &str, v: &Option<String>| -> Option<usize> {
                let Some(name) = v else {
                    bad(
                        format!("{at}.{field}"),
                        format!("a robot on a roadmap needs a {field} node (missing field `{field}`)"),
                    );
                    return None;
                };
                let found = map.node(name);
                if found.is_none() {
                    bad(
                        format!("{at}.{field}"),
                        format!("unknown node {name:?} on roadmap {}", map.label),
                    );
                }
                found
            };
            let start = node("start", &node_name_start(&r.start).cloned());
            let goal = node("goal", &node_name_goal(&r.goal).cloned());
            let (start, goal) = (start?, goal?);
            if !map.connected(start, goal) {
                bad(
                    format!("{at}.goal"),
                    format!(
                        "node {:?} cannot be reached from the start node {:?} on roadmap {}",
                        map.nodes[goal].name, map.nodes[start].name, map.label
                    ),
                );
                return None;
            }
            Some(Route::Roadmap(RobotRoadmap {
                map,
                start,
                goal,
                goals: vec![goal],
            }))
        }
    }
}

/// A roadmap start node's name (free-motion starts are routed elsewhere).
fn node_name_start(v: &Option<StartFile>) -> Option<&String> {
    match v {
        Some(StartFile::Node(n)) => Some(n),
        _ => None,
    }
}

/// A roadmap goal node's name (free-motion goals are routed elsewhere).
fn node_name_goal(v: &Option<GoalFile>) -> Option<&String> {
    match v {
        Some(GoalFile::Node(n)) => Some(n),
        _ => None,
    }
}

/// Whether robot file `r` is a free-motion robot: `start: [x, y]` or a goal region.
fn is_free(r: &RobotFile) -> bool {
    matches!(r.start, Some(StartFile::Point(_))) || matches!(r.goal, Some(GoalFile::Region(_)))
}

/// Checks the fields of free-motion robot `r` (at `at`) that do not need
/// its lattice; returns its start point and goal region when they are usable.
fn free_fields(
    at: &str,
    r: &RobotFile,
    problems: &mut Vec<Problem>,
) -> Option<([f64; 2], crate::model::free::GoalRegion)> {
    let before = problems.len();
    if r.path.is_some() || r.roadmap.is_some() {
        problems.push(Problem {
            field: at.to_string(),
            message: format!(
                "a free-motion robot (start [x, y] and a goal region) moves in the workspace; it takes no {}",
                if r.path.is_some() { "path" } else { "roadmap" }
            ),
        });
    }
    let start = match &r.start {
        Some(StartFile::Point(p)) => Some(*p),
        Some(StartFile::Node(n)) => {
            problems.push(Problem {
                field: format!("{at}.start"),
                message: format!("a free-motion robot starts at a point [x, y], got the node name {n:?}"),
            });
            None
        }
        None => {
            problems.push(Problem {
                field: format!("{at}.start"),
                message: "a free-motion robot needs a start [x, y] (missing field `start`)".into(),
            });
            None
        }
    };
    let goal = match &r.goal {
        Some(GoalFile::Region(g)) => crate::model::free::check_goal(&format!("{at}.goal"), g, problems),
        Some(GoalFile::Node(n)) => {
            problems.push(Problem {
                field: format!("{at}.goal"),
                message: format!(
                    "a free-motion robot's goal is a region {{ \"center\": [x, y], \"radius\": r }} or {{ \"polygon\": [...] }}, got the node name {n:?}"
                ),
            });
            None
        }
        None => {
            problems.push(Problem {
                field: format!("{at}.goal"),
                message: "a free-motion robot needs a goal region (missing field `goal`)".into(),
            });
            None
        }
    };
    if problems.len() > before {
        return None;
    }
    Some((start?, goal?))
}

/// The route of free-motion robot `r`: its lattice over `ws` as a roadmap
/// with its goal set, or `None` after adding its problems.
fn free_route(
    at: &str,
    r: &RobotFile,
    shape: &Shape,
    h: Real,
    kind: LatticeKind,
    ws: &crate::model::free::Workspace,
    problems: &mut Vec<Problem>,
) -> Option<Route> {
    let (start, goal) = free_fields(at, r, problems)?;
    let input = crate::model::free::LatticeInput {
        at,
        name: &r.name,
        shape,
        start,
        h,
        kind,
        goal: &goal,
    };
    let g = crate::model::free::lattice(&input, ws, problems)?;
    Some(Route::Roadmap(RobotRoadmap {
        map: Arc::new(g.map),
        start: g.start,
        goal: g.goals[0],
        goals: g.goals,
    }))
}

/// Designates each free-motion robot's goal cell, where the table's
/// strategies end when they can: robot by robot, the first cell of its goal
/// set (nearest the region's centre) whose body is clear of the cells
/// designated before it, or its first cell when none is.
fn designate_goals(robots: &mut [Robot]) {
    let mut taken: Vec<(Shape, Pose)> = Vec::new();
    for r in robots.iter_mut() {
        let shape = r.shape.clone();
        if let Route::Roadmap(m) = &mut r.route {
            let pose_of = |c: usize| {
                let at = m.map.nodes[c].at;
                Pose {
                    x: at[0],
                    y: at[1],
                    theta: 0.0,
                }
            };
            let pick = m
                .goals
                .iter()
                .copied()
                .find(|&c| {
                    taken
                        .iter()
                        .all(|(s, p)| crate::model::geometry::static_clear(&shape, &pose_of(c), s, p))
                })
                .unwrap_or(m.goals[0]);
            m.goal = pick;
            taken.push((shape, pose_of(pick)));
        }
    }
}

/// The JSON Schema of scenario files, generated from [`ScenarioFile`].
pub(crate) fn json_schema() -> serde_json::Value {
    let schema = schemars::schema_for!(ScenarioFile);
    serde_json::to_value(&schema).unwrap_or(serde_json::Value::Null)
}

/// The JSON Schema as the pretty-printed text kept at `schemas/scenario.schema.json`.
pub fn json_schema_text() -> String {
    let mut text = serde_json::to_string_pretty(&json_schema()).unwrap_or_default();
    text.push('\n');
    text
}

/// 64-bit FNV-1a: a small, stable, non-cryptographic hash for scenario identity.
pub(crate) fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn bad(problems: &mut Vec<Problem>, field: String, message: String) {
    problems.push(Problem { field, message });
}
