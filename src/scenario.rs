//! Scenario files: the JSON form of INTERFACE.md, parsed and validated once
//! into a [`Scenario`] that cannot be invalid.
//!
//! [`ScenarioFile`] mirrors the JSON exactly (it is also the source of the JSON
//! Schema in `schemas/scenario.schema.json`); [`Scenario`] is the checked form
//! the rest of the library works with.

use std::fmt;
use std::path::Path as FsPath;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::geometry::{Path, Shape};
use crate::math::Real;

/// The most robots one scenario may hold (the coordination space grows as the
/// product of the robots' cell counts, and joint actions as 2^N).
pub const MAX_ROBOTS: usize = 8;

/// The most joint states a table may have.
pub const MAX_STATES: u64 = 1 << 31;

/// How collisions between moving robots are judged (DESIGN.md §1).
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
    pub fn as_str(self) -> &'static str {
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

/// A scenario file exactly as written (INTERFACE.md, "Scenario file").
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
    /// Waypoints `[x, y]` (heading 0) or `[x, y, theta]` (heading in radians,
    /// interpolated linearly in arc length along each segment). At least two.
    #[schemars(inner(length(min = 2, max = 3)))]
    pub path: Vec<Vec<f64>>,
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
    /// The fixed path it follows.
    pub path: Path,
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
    /// Default priorities, one per robot (all 1 when the file gives none).
    pub weights: Vec<Real>,
    /// FNV-1a hash of the canonical JSON of the file, recorded in tables.
    pub hash: u64,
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
pub fn validate(label: &str, raw: &ScenarioFile) -> Result<Scenario, ScenarioError> {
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
                Err(msg) => {
                    bad(&mut problems, format!("{at}.shape.polygon.vertices"), msg);
                    None
                }
            },
        };
        let path = match Path::from_waypoints(&r.path) {
            Ok(p) => Some(p),
            Err((k, msg)) => {
                let field = match k {
                    Some(k) => format!("{at}.path[{k}]"),
                    None => format!("{at}.path"),
                };
                bad(&mut problems, field, msg);
                None
            }
        };
        if let (Some(shape), Some(path)) = (shape, path) {
            robots.push(Robot {
                name: r.name.clone(),
                shape,
                speed: r.speed,
                path,
            });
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

    if problems.is_empty() {
        // Size of the coordination space, before any geometry is computed.
        let mut states: u64 = 1;
        for (i, r) in robots.iter().enumerate() {
            let cells = crate::cspace::cell_count(r.path.length(), r.speed, raw.dt);
            if cells > u32::MAX as u64 {
                bad(
                    &mut problems,
                    format!("robots[{i}].path"),
                    format!(
                        "gives {cells} cells at speed {} and dt {}; too many",
                        r.speed, raw.dt
                    ),
                );
            }
            states = states.saturating_mul(cells + 1);
        }
        if states > MAX_STATES {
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
                for (what, pick) in [("start", 0usize), ("goal", 1usize)] {
                    let pa = if pick == 0 {
                        robots[a].path.start_pose()
                    } else {
                        robots[a].path.end_pose()
                    };
                    let pb = if pick == 0 {
                        robots[b].path.start_pose()
                    } else {
                        robots[b].path.end_pose()
                    };
                    if !crate::geometry::static_clear(&robots[a].shape, &pa, &robots[b].shape, &pb) {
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
        weights,
        hash: fnv1a64(&canonical),
    })
}

/// The JSON Schema of scenario files, generated from [`ScenarioFile`].
pub fn json_schema() -> serde_json::Value {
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
pub fn fnv1a64(bytes: &[u8]) -> u64 {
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
