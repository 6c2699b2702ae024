//! The self-description every table carries in its metadata block.

use serde::{Deserialize, Serialize};

use crate::model::geometry::{PolygonError, Shape};
use crate::model::scenario::{CollisionModel, LossConvention};

/// Which problem class a table solves (docs/design.md, "The model").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ProblemKind {
    /// Robots on fixed paths (paper §III).
    FixedPaths,
    /// Robots on independent roadmaps (paper §IV); the body has a "roadmap" section.
    Roadmaps,
}

/// What the table says about one robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotMeta {
    /// Name from the scenario.
    pub name: String,
    /// Number of cells (goal cell + 1).
    pub cells: u32,
    /// Metres per second.
    pub speed: f64,
    /// Body, for trackers and run reports.
    pub shape: ShapeMeta,
    /// Waypoints `[x, y, theta]` of the fixed path (empty for a robot on a
    /// roadmap: its cell graph is in the "roadmap" section).
    pub path: Vec<[f64; 3]>,
}

/// A robot body as recorded in a table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ShapeMeta {
    /// Disc of this radius.
    Disc(f64),
    /// Convex polygon, counter-clockwise vertices in the robot frame.
    Polygon(Vec<[f64; 2]>),
}

impl ShapeMeta {
    /// The body as a geometry shape, or why the recorded shape is unusable.
    pub(crate) fn shape(&self) -> Result<Shape, ShapeMetaError> {
        match self {
            ShapeMeta::Disc(r) if r.is_finite() && *r > 0.0 => Ok(Shape::disc(*r)),
            ShapeMeta::Disc(r) => Err(ShapeMetaError::Radius { radius: *r }),
            ShapeMeta::Polygon(v) => Ok(Shape::convex_polygon(v)?),
        }
    }
}

/// Why a robot body recorded in a table is unusable.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ShapeMetaError {
    /// A disc radius that is not a positive number.
    #[error("disc radius {radius}")]
    Radius {
        /// The radius recorded.
        radius: f64,
    },
    /// A polygon that is not convex and counter-clockwise.
    #[error(transparent)]
    Polygon(#[from] PolygonError),
}

/// Where one named section of the body lies, relative to the body's start.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Section {
    /// Section name.
    pub name: String,
    /// Byte offset from the body's start.
    pub offset: u64,
    /// Length in bytes.
    pub len: u64,
}

/// One super-robot of a *coordinated* table (docs/design.md, "Coordinated
/// groups"): robots that run one fixed plan together, halting together. A
/// coordinated table's "units" section holds one per super-robot (bincode
/// of a list of these); its entries' losses and action bytes are per
/// super-robot (1 = run the next stage of its plan), its joint states the
/// product of the plans' stage boundaries.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct UnitPlan {
    /// Its robots, as indices into the table's robots, in the order of the
    /// plan's columns.
    pub robots: Vec<u32>,
    /// Its robots' cells at every stage boundary of its plan: first every
    /// robot at cell 0, last every robot at its goal; from one boundary to
    /// the next each robot stays or advances one cell, and some robot advances.
    pub plan: Vec<Vec<u32>>,
}

/// The self-description of a table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableMeta {
    /// Scenario name.
    pub scenario: String,
    /// Hash of the scenario it was built from.
    pub scenario_hash: u64,
    /// Problem class.
    pub problem: ProblemKind,
    /// Collision model the table is valid for.
    pub collision_model: CollisionModel,
    /// Loss convention.
    pub loss: LossConvention,
    /// Seconds per stage.
    pub dt: f64,
    /// The robots, in scenario order.
    pub robots: Vec<RobotMeta>,
    /// Default priorities from the scenario.
    pub weights: Vec<f64>,
    /// Joint states (product of cell counts).
    pub states: u64,
    /// States whose robots are clear of each other.
    pub valid_states: u64,
    /// Entries (minimal strategies summed over states).
    pub entries: u64,
    /// Largest number of entries at one state.
    pub max_entries: u32,
    /// Pairwise collision checks made by the build.
    pub collision_checks: u64,
    /// Wall-clock seconds the build took.
    pub build_seconds: f64,
    /// Program and version that built it.
    pub built_by: String,
    /// The body's sections.
    pub sections: Vec<Section>,
}

impl TableMeta {
    /// The first recorded number that no build writes (a non-finite or
    /// non-positive dt, speed or weight, a non-finite coordinate), named by
    /// its field path, e.g. `robots[1].shape.polygon[0][1] = NaN`.
    pub(crate) fn bad_number(&self) -> Option<String> {
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !positive(self.dt) {
            return Some(format!("dt = {}", self.dt));
        }
        for (i, w) in self.weights.iter().enumerate() {
            if !positive(*w) {
                return Some(format!("weights[{i}] = {w}"));
            }
        }
        for (i, r) in self.robots.iter().enumerate() {
            if !positive(r.speed) {
                return Some(format!("robots[{i}].speed = {}", r.speed));
            }
            match &r.shape {
                ShapeMeta::Disc(radius) if !positive(*radius) => {
                    return Some(format!("robots[{i}].shape.disc = {radius}"));
                }
                ShapeMeta::Disc(_) => {}
                ShapeMeta::Polygon(v) => {
                    for (k, p) in v.iter().enumerate() {
                        if let Some(a) = p.iter().position(|x| !x.is_finite()) {
                            return Some(format!("robots[{i}].shape.polygon[{k}][{a}] = {}", p[a]));
                        }
                    }
                }
            }
            for (k, p) in r.path.iter().enumerate() {
                if let Some(a) = p.iter().position(|x| !x.is_finite()) {
                    return Some(format!("robots[{i}].path[{k}][{a}] = {}", p[a]));
                }
            }
        }
        None
    }
}
